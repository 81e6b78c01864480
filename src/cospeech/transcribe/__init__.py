"""Word timings from speech: transcription, and forced alignment of a known text.

Registered backends: ``pocketsphinx`` (offline, its English model in its wheel: ``pip install
cospeech[sphinx]``; transcribes and aligns) and ``faster_whisper`` (Whisper through CTranslate2,
a model folder of your own: ``pip install cospeech[whisper]``; transcribes). Add one by
subclassing :class:`Transcriber` and decorating it with ``@TRANSCRIBERS.register(name)``.
"""

from cospeech.transcribe.base import TRANSCRIBERS, Transcriber, Transcription, text_tokens
from cospeech.transcribe.files import (
    DEFAULT_BACKEND,
    load_transcriber,
    transcribe_audio,
    transcribe_clip,
    transcribe_file,
    transcribe_inputs,
)
from cospeech.transcribe.sphinx import PocketSphinx
from cospeech.transcribe.whisper import FasterWhisper

__all__ = [
    "DEFAULT_BACKEND",
    "TRANSCRIBERS",
    "FasterWhisper",
    "PocketSphinx",
    "Transcriber",
    "Transcription",
    "load_transcriber",
    "text_tokens",
    "transcribe_audio",
    "transcribe_clip",
    "transcribe_file",
    "transcribe_inputs",
]
