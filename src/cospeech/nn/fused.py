"""Moved to :mod:`cospeech.execution.fused`: an old name of the same module."""

import sys

import cospeech.execution.fused as _moved

sys.modules[__name__] = _moved
