"""Moved to :mod:`cospeech.execution.free_run`: an old name of the same module."""

import sys

import cospeech.execution.free_run as _moved

sys.modules[__name__] = _moved
