"""Moved to :mod:`cospeech.execution.teacher_forced`: an old name of the same module."""

import sys

import cospeech.execution.teacher_forced as _moved

sys.modules[__name__] = _moved
