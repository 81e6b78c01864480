"""Whisper through faster-whisper (CTranslate2): transcription with word timestamps.

``pip install cospeech[whisper]`` brings faster-whisper; the model is yours to put on disk (a
CTranslate2 conversion such as Systran's ``faster-whisper-small``: a folder with ``model.bin``,
``config.json``, ``tokenizer.json`` and ``vocabulary.*``). It is loaded from that folder only,
never downloaded: cospeech runs where there is no network.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cospeech.data.transcript import Word
from cospeech.errors import ConfigError
from cospeech.transcribe.base import TRANSCRIBERS, Transcriber, Transcription

__all__ = ["MODEL_VARIABLE", "FasterWhisper"]

#: The environment variable naming the model folder when none is given.
MODEL_VARIABLE = "COSPEECH_WHISPER_MODEL"

_REQUIRED = ("model.bin", "config.json")


def model_folder(model: str | None) -> Path:
    """The CTranslate2 Whisper model folder ``model`` (or ``$COSPEECH_WHISPER_MODEL``), checked.

    Raises:
        ConfigError: None given, not a folder, or not a CTranslate2 model (one line each).
    """
    given = model or os.environ.get(MODEL_VARIABLE)
    if not given:
        raise ConfigError(
            "the faster_whisper backend needs a model folder on disk: --model DIR "
            f"(generate, preprocess: --transcribe-model DIR; or ${MODEL_VARIABLE}), a "
            "CTranslate2 Whisper model such as Systran's faster-whisper-small; nothing is "
            "downloaded"
        )
    path = Path(given).expanduser()
    if not path.is_dir():
        what = "no such folder" if not path.exists() else "not a folder"
        raise ConfigError(f"whisper model {path}: {what}; expected a CTranslate2 model folder")
    missing = [name for name in _REQUIRED if not (path / name).is_file()]
    if missing:
        raise ConfigError(
            f"whisper model {path}: no {' or '.join(missing)}; expected a CTranslate2 Whisper "
            "model folder (ct2-transformers-converter's output, or Systran's faster-whisper-*)"
        )
    if not any((path / name).is_file() for name in ("tokenizer.json", "vocabulary.json")):
        raise ConfigError(f"whisper model {path}: no tokenizer.json; the folder is incomplete")
    return path


@TRANSCRIBERS.register("faster_whisper")
class FasterWhisper(Transcriber):
    """Whisper (faster-whisper) with word timestamps, from a model folder on disk.

    Args:
        model: The CTranslate2 model folder; None for ``$COSPEECH_WHISPER_MODEL``.
        language: The spoken language's code (``"en"``), or None to detect it.
        device: ``"cpu"``, ``"cuda"`` or ``"auto"``.
        compute_type: CTranslate2's compute type (``"int8"`` is fastest on a CPU).
        beam_size: Beam width of the decoding.
        threads: CPU threads (0: CTranslate2's default).
    """

    def __init__(
        self,
        model: str | None = None,
        language: str | None = "en",
        device: str = "cpu",
        compute_type: str = "int8",
        beam_size: int = 5,
        threads: int = 0,
    ) -> None:
        self.model = model
        self.language = language
        self.device = device
        self.compute_type = compute_type
        self.beam_size = beam_size
        self.threads = threads
        self._whisper: Any = None

    def _loaded(self) -> Any:
        if self._whisper is None:
            path = model_folder(self.model)  # before the import: the likelier mistake first
            try:
                from faster_whisper import WhisperModel
            except ImportError:
                raise ConfigError(
                    "the faster_whisper backend needs faster-whisper: "
                    "pip install 'cospeech[whisper]'"
                ) from None
            try:
                self._whisper = WhisperModel(
                    str(path),
                    device=self.device,
                    compute_type=self.compute_type,
                    cpu_threads=self.threads,
                    local_files_only=True,
                )
            except (RuntimeError, ValueError, OSError) as exc:
                first = str(exc).strip().splitlines()[0] if str(exc).strip() else "unreadable"
                raise ConfigError(f"whisper model {path}: cannot load it: {first}") from None
        return self._whisper

    def transcribe(self, audio: NDArray[np.float32]) -> Transcription:
        """The words Whisper hears, with its word timestamps and probabilities."""
        whisper = self._loaded()
        segments, info = whisper.transcribe(
            np.ascontiguousarray(audio, dtype=np.float32),
            language=self.language,
            beam_size=self.beam_size,
            word_timestamps=True,
            condition_on_previous_text=False,  # a hallucinated line would repeat itself
        )
        words: list[Word] = []
        confidence: list[float] = []
        for segment in segments:
            for w in segment.words or ():
                text = w.word.strip()
                if text:
                    words.append(Word(float(w.start), max(float(w.end), float(w.start)), text))
                    confidence.append(float(w.probability))
        result = Transcription(words, len(audio) / self.sample_rate, self.name)
        result.confidence = confidence
        detected = getattr(info, "language", None)
        if self.language is None and detected is not None:
            share = float(getattr(info, "language_probability", 0.0))
            result.notes.append(f"language detected: {detected} ({share:.0%})")
        return result
