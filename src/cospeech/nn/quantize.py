"""Moved to :mod:`cospeech.execution.quantize`: an old name of the same module."""

import sys

import cospeech.execution.quantize as _moved

sys.modules[__name__] = _moved
