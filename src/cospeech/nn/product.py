"""Moved to :mod:`cospeech.execution.product`: an old name of the same module."""

import sys

import cospeech.execution.product as _moved

sys.modules[__name__] = _moved
