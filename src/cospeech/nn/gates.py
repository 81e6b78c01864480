"""Moved to :mod:`cospeech.execution.gates`: an old name of the same module."""

import sys

import cospeech.execution.gates as _moved

sys.modules[__name__] = _moved
