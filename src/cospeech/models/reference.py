"""Moved to :mod:`cospeech.models.tacotron2.reference`: an old name of the same module."""

import sys

import cospeech.models.tacotron2.reference as _moved

sys.modules[__name__] = _moved
