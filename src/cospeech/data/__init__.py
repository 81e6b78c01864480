"""Data: clips, transcripts, dataset layouts, preprocessing cache, DataModule, synthetic corpus."""

from cospeech.data.clip import FPS, SAMPLE_RATE, Clip, audio_frame_count, load_audio
from cospeech.data.transcript import Word, parse_transcript, read_transcript

__all__ = [
    "FPS",
    "SAMPLE_RATE",
    "Clip",
    "Word",
    "audio_frame_count",
    "load_audio",
    "parse_transcript",
    "read_transcript",
]
