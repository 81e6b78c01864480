"""Moved to :mod:`cospeech.models.tacotron2.prenet`: an old name of the same module."""

import sys

import cospeech.models.tacotron2.prenet as _moved

sys.modules[__name__] = _moved
