"""The contract of a word-timing backend (:class:`cospeech.transcribe.Transcriber`)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cospeech.testing.examples import example, expect, sample_clip, spec_round_trip
from cospeech.transcribe import TRANSCRIBERS, Transcriber, Transcription, text_tokens

__all__ = ["check_transcriber"]

#: The text :func:`check_transcriber` asks an aligner to place.
TEXT = "Well, it's ten o'clock -- time to go home."


def _check_result(result: object, name: str, audio: NDArray[np.float32], rate: int) -> None:
    expect(isinstance(result, Transcription), f"{name}: returned {result!r}, not a Transcription")
    assert isinstance(result, Transcription)
    duration = len(audio) / rate
    expect(
        abs(result.duration - duration) < 1e-3,
        f"{name}: duration {result.duration}, audio {duration}",
    )
    last = 0.0
    for w in result.words:
        expect(0 <= w.start <= w.end, f"{name}: word {w} ends before it starts")
        expect(
            w.end <= duration + 0.05, f"{name}: word {w} ends after the audio ({duration:.2f} s)"
        )
        expect(w.start >= last - 1e-6, f"{name}: word {w} starts before the previous one ends")
        expect(bool(w.text.strip()), f"{name}: an empty word {w}")
        last = w.end
    if result.confidence is not None:
        expect(
            len(result.confidence) == len(result.words),
            f"{name}: {len(result.confidence)} confidences for {len(result.words)} words",
        )
        expect(all(0 <= c <= 1 for c in result.confidence), f"{name}: a confidence outside [0, 1]")


def check_transcriber(part: type[Transcriber] | Transcriber) -> None:
    """Checks a backend on synthetic speech-like audio and on silence.

    - :meth:`~cospeech.transcribe.Transcriber.transcribe` returns a
      :class:`~cospeech.transcribe.Transcription` of the audio's duration, its words in time
      order within the audio, non-empty, with one confidence in ``[0, 1]`` per word if any;
    - an aligner (one that overrides ``align``) accounts for every word of the text, placed
      in the text's order or listed as unaligned;
    - its spec rebuilds it.

    Args:
        part: The class (built with its :meth:`~cospeech.parts.Part.example_args`) or a backend.

    Raises:
        ContractError: Naming the rule it breaks.
    """
    import librosa

    backend = example(part)
    name = type(backend).__name__
    rate = backend.sample_rate
    clip = sample_clip(3.0)
    speech = librosa.resample(clip.audio, orig_sr=clip.sample_rate, target_sr=rate)
    speech = speech.astype(np.float32)
    quiet = (np.random.default_rng(0).standard_normal(rate) * 1e-3).astype(np.float32)
    for audio in (speech, quiet):
        _check_result(backend.transcribe(audio), name, audio, rate)
    if type(backend).align is not Transcriber.align:
        result = backend.align(speech, TEXT)
        _check_result(result, name, speech, rate)
        tokens = text_tokens(TEXT)
        placed = [w.text for w in result.words]
        expect(
            sorted(placed + result.unaligned) == sorted(tokens),
            f"{name}: align placed {placed} and left {result.unaligned}; expected each of "
            f"{tokens} in one of them",
        )
        order = [t for t in tokens if t in placed]
        expect(placed == order[: len(placed)], f"{name}: words placed out of the text's order")
    spec_round_trip(backend, TRANSCRIBERS)
