r"""Word timings for a recording on disk: a backend by name, the audio checked, a TSV written.

::

    from cospeech.transcribe import transcribe_file

    result = transcribe_file("speech.wav", "speech.tsv")                  # from the audio
    result = transcribe_file("speech.wav", "speech.tsv", text="Hi there")  # the text aligned
    print(result.summary(), *result.notes, sep="\\n")
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Callable, Sequence
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from cospeech.errors import ConfigError
from cospeech.transcribe.base import TRANSCRIBERS, Transcriber, Transcription, text_tokens

if TYPE_CHECKING:
    from cospeech.data.clip import Clip
    from cospeech.inference import GenerationInput

__all__ = [
    "DEFAULT_BACKEND",
    "load_transcriber",
    "transcribe_audio",
    "transcribe_clip",
    "transcribe_file",
    "transcribe_inputs",
]

#: The backend that works on a fresh install with the ``sphinx`` extra.
DEFAULT_BACKEND = "pocketsphinx"
#: The loudest 30 ms of a recording quieter than this RMS (-50 dBFS) is silence.
SILENCE_RMS = 10 ** (-50 / 20)
#: A "word" heard longer than this, seconds, is no word: a held tone or noise (music).
LONGEST_WORD = 2.0
#: Recognised words whose mean confidence is below this: not speech the model knows. With
#: PocketSphinx (the docs' measurements), real English sentences average 0.58 (7% of 3-second
#: ones fall below), music and German or French speech 0.22-0.31.
LOW_CONFIDENCE = 0.32


def load_transcriber(backend: str | Transcriber = DEFAULT_BACKEND, **options: Any) -> Transcriber:
    """A backend: an instance as it is, else built by registered name (or class path).

    Args:
        backend: ``"pocketsphinx"``, ``"faster_whisper"``, a dotted path to a subclass of
            :class:`Transcriber`, or an instance.
        **options: Its constructor's arguments (``model=`` for faster_whisper's folder);
            None values are left out, so command-line defaults stay the backend's.
    """
    if isinstance(backend, Transcriber):
        return backend
    cls = TRANSCRIBERS.get(backend)
    given = {k: v for k, v in options.items() if v is not None}
    try:
        built: Transcriber = cls(**given)
        return built
    except TypeError as exc:
        raise ConfigError(f"transcriber {backend!r}: {exc}") from None


def _loudest_rms(audio: NDArray[np.float32], rate: int) -> float:
    hop = max(rate * 3 // 100, 1)
    frames = len(audio) // hop
    if frames == 0:
        return float(np.sqrt(np.mean(np.square(audio, dtype=np.float64)))) if len(audio) else 0.0
    power = np.square(audio[: frames * hop], dtype=np.float64).reshape(frames, hop).mean(1)
    return float(np.sqrt(power.max()))


def transcribe_audio(
    audio: NDArray[np.float32], transcriber: Transcriber, text: str | None = None
) -> Transcription:
    """Word timings of speech at the backend's rate: ``text`` aligned, else transcribed.

    A silent recording gets no words and a note; an empty ``text`` is refused.

    Raises:
        ConfigError: ``text`` is given but has no words.
    """
    duration = len(audio) / transcriber.sample_rate
    tokens = None if text is None else text_tokens(text)
    if tokens is not None and not tokens:
        raise ConfigError("the text to align has no words (it is empty or only punctuation)")
    if _loudest_rms(audio, transcriber.sample_rate) < SILENCE_RMS:
        silent = Transcription([], duration, transcriber.name, unaligned=list(tokens or []))
        silent.notes.append("the audio is silent (below -50 dBFS throughout): no words")
        return silent
    if text is not None:
        return transcriber.align(audio, text)
    result = transcriber.transcribe(audio)
    long = [k for k, w in enumerate(result.words) if w.end - w.start > LONGEST_WORD]
    if long:
        result.notes.append(
            f"{len(long)} stretch(es) of sound over {LONGEST_WORD:g} s heard as one word were "
            "left out: not speech (music, a held tone, noise?)"
        )
        keep = [k for k in range(len(result.words)) if k not in set(long)]
        result.words = [result.words[k] for k in keep]
        if result.confidence is not None:
            result.confidence = [result.confidence[k] for k in keep]
    if result.confidence and float(np.mean(result.confidence)) < LOW_CONFIDENCE:
        result.notes.append(
            f"the words were recognised with low confidence (mean {np.mean(result.confidence):.2f}"
            f"): is this speech in the model's language? Check the transcript"
        )
    elif not result.words:
        result.notes.append("no words were recognised in the audio")
    return result


def transcribe_file(
    wav: str | PathLike[str],
    out: str | PathLike[str] | None = None,
    backend: str | Transcriber = DEFAULT_BACKEND,
    text: str | None = None,
    **options: Any,
) -> Transcription:
    """Word timings of a recording, written to ``out`` (a TSV, or a ``.TextGrid``) if given.

    With a ``text`` of which nothing could be placed, nothing is written (a file already at
    ``out`` stays as it was): the notes say why.

    Args:
        wav: The recording (any rate; stereo mixed down).
        out: The transcript to write, atomically; None to write nothing.
        backend: The backend's name or an instance (:func:`load_transcriber`).
        text: What is said, to align instead of transcribing.
        **options: The backend's constructor arguments.

    Raises:
        AudioError: The audio is missing or unreadable.
        ConfigError: The backend is unknown, not installed, or lacks its model.
    """
    from cospeech.data.clip import load_audio
    from cospeech.data.transcript import write_transcript

    transcriber = load_transcriber(backend, **options)
    with warnings.catch_warnings():  # the recogniser's rate is no feature rate: say nothing
        warnings.filterwarnings("ignore", message=r"audio resampled from \d+ Hz")
        audio, _ = load_audio(wav, transcriber.sample_rate)
    result = transcribe_audio(audio, transcriber, text)
    if out is not None and (text is None or result.words):
        write_transcript(result.words, out, result.duration)
    return result


def _warn(result: Transcription, where: object) -> None:
    for note in result.notes:
        warnings.warn(f"{where}: {note}", stacklevel=3)


def transcribe_clip(clip: Clip, transcriber: Transcriber) -> Clip:
    """The clip with its words transcribed from its audio (the notes as warnings)."""
    import librosa

    audio = clip.audio
    if clip.sample_rate != transcriber.sample_rate:
        audio = librosa.resample(
            audio, orig_sr=clip.sample_rate, target_sr=transcriber.sample_rate, res_type="soxr_hq"
        )
    result = transcribe_audio(audio.astype(np.float32, copy=False), transcriber)
    _warn(result, f"clip {clip.name!r}")
    return dataclasses.replace(clip, words=result.words)


def transcribe_inputs(
    items: Sequence[GenerationInput],
    transcriber: Transcriber,
    where: Callable[[GenerationInput], Path],
    reuse: bool = False,
    progress: bool = False,
    make_folders: bool = False,
) -> list[GenerationInput]:
    """The inputs, those without a transcript given one transcribed from their audio.

    Each transcript is written to ``where(item)`` and kept, so that the run can be repeated
    with it (``--tsv``); the notes become warnings naming the recording.

    Args:
        items: The inputs; those with a ``tsv``, or given as loaded clips, are left as they are.
        transcriber: The backend.
        where: The transcript file of an input.
        reuse: Keep a transcript already at ``where(item)`` (a rerun of a folder).
        progress: Show a progress bar.
        make_folders: Create the folder of each transcript.
    """
    from tqdm import tqdm

    todo = [k for k, item in enumerate(items) if item.tsv is None and not _is_clip(item)]
    out = list(items)
    for k in tqdm(todo, desc="transcribe", unit="clip", disable=not progress or not todo):
        path = where(items[k])
        if make_folders:
            path.parent.mkdir(parents=True, exist_ok=True)
        if not (reuse and path.is_file()):
            result = transcribe_file(items[k].wav, path, transcriber)
            _warn(result, items[k].wav)
        out[k] = dataclasses.replace(items[k], tsv=path)
    return out


def _is_clip(item: GenerationInput) -> bool:
    from cospeech.data.clip import Clip

    return isinstance(item.wav, Clip)
