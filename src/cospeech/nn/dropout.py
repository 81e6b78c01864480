"""Moved to :mod:`cospeech.execution.dropout`: an old name of the same module."""

import sys

import cospeech.execution.dropout as _moved

sys.modules[__name__] = _moved
