"""Moved to :mod:`cospeech.execution.deferred`: an old name of the same module."""

import sys

import cospeech.execution.deferred as _moved

sys.modules[__name__] = _moved
