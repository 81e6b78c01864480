"""Moved to :mod:`cospeech.execution.context_split`: an old name of the same module."""

import sys

import cospeech.execution.context_split as _moved

sys.modules[__name__] = _moved
