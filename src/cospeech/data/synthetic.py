"""A small, learnable synthetic corpus in the GENEA 2022 layout, or the 2023 dyadic one.

``write_synthetic_corpus(root)`` writes ``<split>/{wav,tsv,bvh}/`` and
``<split>/<split>_metadata.csv`` as the GENEA 2022 release lays them out (the test split without
``bvh``), with the synthetic 83-joint GENEA-like skeleton, and ``vectors.vec``, random word
vectors of its vocabulary in fastText's text format. The generative rule, which a model can learn
from the speech:

- **Speech.** Phrases of 3-9 syllables separated by pauses of 0.25-0.8 s. A syllable lasts
  0.14-0.3 s: a consonant-like noise burst, then a voiced vowel (fundamental plus harmonics) under
  a raised-cosine envelope. Pitch starts at the speaker's base (95-220 Hz) and declines over the
  phrase; each phrase has its own loudness (0.35-1).
- **Words.** Each 1-2 syllables are one word from a fixed vocabulary, written as a transcript row;
  some rows carry punctuation (``"well,"``), some hold two words (``"there is"``), some pauses hold
  a ``#laugh#`` row (with a breathy burst in the audio) or an empty row.
- **Motion, a function of the speech.** The audio's loudness per frame (RMS, 30 fps), normalised
  by the speaker's peak, drives a gesture signal ``g``: each syllable onset adds a stroke (quick
  rise, slower fall, peaking about 0.2 s after the onset, like beat gestures that follow stress),
  scaled by that loudness. The speaker's hands follow ``g`` with their own handedness and
  amplitude (arm raise, elbow bend, wrist flick); the head nods on onsets; the chest leans with
  the phrase loudness. In pauses ``g`` decays to the rest pose (arms down). A slow sway of a
  few degrees, with a phase per clip, is the part no model can predict.
- **Dyadic recordings** (``write_synthetic_dyadic_corpus``, the GENEA 2023 layout): two such clips
  of independent speech, the main agent's and its interlocutor's; the main agent also moves along
  with the interlocutor's gesture strokes and nods on them (:func:`synthesize_dyadic`), which only
  a model given the interlocutor's speech can predict.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable
from dataclasses import dataclass
from os import PathLike
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from cospeech.atomic import atomic_path
from cospeech.data.genea2023 import HEADER, INTERLOCUTOR, MAIN
from cospeech.motion import Motion, genea_skeleton, write_bvh

__all__ = [
    "SyntheticSpeaker",
    "synthesize_clip",
    "synthesize_dyadic",
    "write_synthetic_corpus",
    "write_synthetic_dyadic_corpus",
]

# fmt: off
VOCABULARY = (
    "yeah", "so", "I", "think", "that", "we", "well", "you", "know", "it", "was", "really",
    "like", "the", "thing", "is", "and", "then", "there", "what", "about", "this", "kind", "of",
    "people", "they", "said", "maybe", "right", "okay", "sure", "because", "actually", "just",
)
# fmt: on


@dataclass(frozen=True)
class SyntheticSpeaker:
    """A speaker's voice and gesture style.

    Args:
        base_pitch: Fundamental frequency at phrase start, Hz.
        right_hand: Weight of the right hand's gestures (0-1).
        left_hand: Weight of the left hand's gestures (0-1).
        amplitude: Overall gesture size, degrees.
    """

    base_pitch: float
    right_hand: float
    left_hand: float
    amplitude: float

    @classmethod
    def make(cls, index: int, n_speakers: int) -> SyntheticSpeaker:
        """The ``index``-th of ``n_speakers`` distinct speakers (deterministic)."""
        rng = np.random.default_rng(1000 + index)
        handedness = (index % 3) / 2  # 0: right-handed, 0.5: both, 1: left-handed
        return cls(
            base_pitch=95 + 125 * index / max(n_speakers - 1, 1),
            right_hand=1.0 - 0.7 * handedness,
            left_hand=0.3 + 0.7 * handedness,
            amplitude=float(rng.uniform(25, 45)),
        )


def _stroke(fps: float) -> NDArray[np.float64]:
    t = np.arange(int(0.9 * fps)) / fps
    kernel = (t / 0.2) * np.exp(1 - t / 0.2)  # peaks at 0.2 s
    normalized: NDArray[np.float64] = kernel / kernel.max()
    return normalized


def synthesize_clip(
    seconds: float,
    speaker: SyntheticSpeaker,
    seed: int,
    sample_rate: int = 44100,
    fps: float = 30.0,
) -> tuple[NDArray[np.float32], list[tuple[float, float, str]], Motion]:
    """One clip: ``(audio, transcript rows, motion)`` following the module's rule."""
    rng = np.random.default_rng(seed)
    audio, rows, onsets = _speech(seconds, speaker, rng, sample_rate)
    return audio, rows, _motion(audio, onsets, seconds, speaker, rng, sample_rate, fps)


Synthesized = tuple[NDArray[np.float32], list[tuple[float, float, str]], Motion]


def synthesize_dyadic(
    seconds: float,
    main: SyntheticSpeaker,
    interlocutor: SyntheticSpeaker,
    seed: int,
    sample_rate: int = 44100,
    fps: float = 30.0,
) -> tuple[Synthesized, Synthesized]:
    """One dyadic recording: the main agent's ``(audio, rows, motion)`` and the interlocutor's.

    The interlocutor's clip is :func:`synthesize_clip` with ``seed + 1``. The main agent's has
    the speech of :func:`synthesize_clip` with ``seed``, and its motion also moves along with the
    interlocutor: the interlocutor's gesture strokes (its syllable onsets, scaled by loudness)
    add 1.6 times themselves to the main agent's, and its head nods on them. Only a model given
    the interlocutor's speech can predict that part.
    """
    rng = np.random.default_rng(seed + 1)
    other_audio, other_rows, other_onsets = _speech(seconds, interlocutor, rng, sample_rate)
    other_motion = _motion(other_audio, other_onsets, seconds, interlocutor, rng, sample_rate, fps)
    frames = int(seconds * fps)
    other_drive = _drive(other_audio, other_onsets, frames, sample_rate, fps)
    rng = np.random.default_rng(seed)
    audio, rows, onsets = _speech(seconds, main, rng, sample_rate)
    motion = _motion(audio, onsets, seconds, main, rng, sample_rate, fps, other_drive)
    return (audio, rows, motion), (other_audio, other_rows, other_motion)


def _speech(
    seconds: float, speaker: SyntheticSpeaker, rng: np.random.Generator, sample_rate: int
) -> tuple[NDArray[np.float32], list[tuple[float, float, str]], list[float]]:
    """Audio, transcript rows and syllable onsets (seconds)."""
    n = int(seconds * sample_rate)
    audio = np.zeros(n)
    rows: list[tuple[float, float, str]] = []
    onsets: list[float] = []
    t = rng.uniform(0.2, 0.6)
    while t < seconds - 0.5:
        loudness = rng.uniform(0.35, 1.0)
        n_syllables = int(rng.integers(3, 10))
        word_start, in_word = t, 0
        word_len = int(rng.integers(1, 3))
        for k in range(n_syllables):
            length = rng.uniform(0.14, 0.3)
            if t + length > seconds - 0.3:
                break
            pitch = speaker.base_pitch * (1.15 - 0.3 * k / n_syllables) * rng.uniform(0.95, 1.05)
            _add_syllable(audio, t, length, pitch, loudness, sample_rate, rng)
            onsets.append(t)
            t += length
            in_word += 1
            if in_word == word_len or k == n_syllables - 1:
                rows.append((round(word_start, 3), round(t, 3), _token(rng)))
                word_start, in_word, word_len = t, 0, int(rng.integers(1, 3))
        pause = rng.uniform(0.25, 0.8)
        if rng.random() < 0.12 and t + pause < seconds:
            _add_laugh(audio, t + 0.05, pause - 0.1, sample_rate, rng)
            rows.append((round(t + 0.05, 3), round(t + pause - 0.05, 3), "#laugh#"))
        elif rng.random() < 0.05:
            rows.append((round(t + 0.05, 3), round(t + 0.1, 3), ""))
        t += pause
    return (0.5 * audio / max(np.abs(audio).max(), 1e-9)).astype(np.float32), rows, onsets


def _token(rng: np.random.Generator) -> str:
    word = str(rng.choice(VOCABULARY))
    roll = rng.random()
    if roll < 0.1:
        return word + str(rng.choice([",", ".", "?"]))
    if roll < 0.18:
        return f"{word} {rng.choice(VOCABULARY)}"
    return word


def _add_syllable(
    audio: NDArray[np.float64],
    start: float,
    length: float,
    pitch: float,
    loudness: float,
    rate: int,
    rng: np.random.Generator,
) -> None:
    i0, n = int(start * rate), int(length * rate)
    t = np.arange(n) / rate
    burst = int(0.03 * rate)
    audio[i0 : i0 + burst] += 0.15 * loudness * rng.normal(size=burst) * np.hanning(burst)
    envelope = np.sin(np.pi * t / length) ** 2
    phase = 2 * np.pi * np.cumsum(np.full(n, pitch) * np.linspace(1.0, 0.93, n)) / rate
    voiced = sum(np.sin(h * phase) / h for h in (1, 2, 3, 4))
    audio[i0 : i0 + n] += loudness * envelope * voiced


def _add_laugh(
    audio: NDArray[np.float64], start: float, length: float, rate: int, rng: np.random.Generator
) -> None:
    i0, n = int(start * rate), max(int(length * rate), 1)
    t = np.arange(n) / rate
    audio[i0 : i0 + n] += 0.2 * rng.normal(size=n) * (np.sin(2 * np.pi * 5 * t) > 0.3)


def _drive(
    audio: NDArray[np.float32], onsets: list[float], frames: int, rate: int, fps: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``(loudness, onset impulses, gesture signal g)`` per frame, each ``(frames,)``."""
    loud = _loudness(audio, frames, rate, fps)
    impulses = np.zeros(frames)
    for onset in onsets:
        k = int(onset * fps)
        if k < frames:
            impulses[k] += loud[min(k + 3, frames - 1)]
    g = np.clip(np.convolve(impulses, _stroke(fps))[:frames], 0, 1.5)
    return loud, impulses, g


def _motion(
    audio: NDArray[np.float32],
    onsets: list[float],
    seconds: float,
    speaker: SyntheticSpeaker,
    rng: np.random.Generator,
    rate: int,
    fps: float,
    other: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None = None,
) -> Motion:
    sk = genea_skeleton()
    frames = int(seconds * fps)
    loud, impulses, g = _drive(audio, onsets, frames, rate, fps)
    if other is not None:  # moving along with the interlocutor's strokes
        # 1.6, not 0.8: at 0.8 a tiny_dyadic model trained for 600 steps did not always learn
        # to use the interlocutor (tests/test_dyadic.py).
        g = g + 1.6 * other[2]
    phrase = np.convolve(loud, np.ones(int(fps)) / fps, mode="same")
    sway = np.sin(2 * np.pi * 0.13 * np.arange(frames) / fps + rng.uniform(0, 2 * np.pi))
    channels = np.broadcast_to(sk.rest_channels(), (frames, sk.n_channels)).copy()
    motion = Motion(sk, channels, 1.0 / fps)

    def rotate(joint: str, axis: str, degrees: NDArray[np.float64]) -> None:
        _rotate(motion, joint, axis, degrees)

    a = speaker.amplitude
    for side, weight, sign in (("r", speaker.right_hand, 1.0), ("l", speaker.left_hand, -1.0)):
        rotate(f"b_{side}_arm", "Z", sign * (75 - 0.8 * a * weight * g))  # arms down at rest
        rotate(f"b_{side}_arm", "Y", sign * 0.4 * a * weight * g)
        rotate(f"b_{side}_forearm", "Y", sign * (15 + 1.2 * a * weight * g))
        rotate(f"b_{side}_wrist", "X", 0.6 * a * weight * np.gradient(g) * fps / 10)
    rotate("b_head", "X", 0.25 * a * np.convolve(impulses, _stroke(fps) ** 3)[:frames])
    if other is not None:  # nods on the interlocutor's stresses
        rotate("b_head", "X", 0.8 * a * np.convolve(other[1], _stroke(fps) ** 3)[:frames])
    rotate("b_spine2", "X", 6 * phrase)
    rotate("b_spine1", "Z", 2.5 * sway)
    root = sk.position_columns(sk.index("body_world"))
    assert root is not None
    motion.channels[:, root[0]] += 0.3 * sway
    return motion


def _rotate(motion: Motion, joint: str, axis: str, degrees: NDArray[np.float64]) -> None:
    sk = motion.skeleton
    j = sk.index(joint)
    motion.channels[:, sk.rotation_columns(j)[sk.rotation_order(j).index(axis)]] += degrees


def _loudness(
    audio: NDArray[np.float32], frames: int, rate: int, fps: float
) -> NDArray[np.float64]:
    """Per-frame RMS of ``audio``, normalised by its peak, ``(frames,)`` in [0, 1]."""
    hop = int(rate / fps)
    rms = np.sqrt(
        np.add.reduceat(audio.astype(np.float64) ** 2, np.arange(0, frames * hop, hop)) / hop
    )
    loud: NDArray[np.float64] = np.clip(rms[:frames] / max(rms.max(), 1e-9), 0, 1)
    return loud


def _write_wav(path: Path, audio: NDArray[np.float32], rate: int) -> None:
    import soundfile

    # Encoded in memory and written by Python: libsndfile reports a full disk as "System error".
    buffer = io.BytesIO()
    soundfile.write(buffer, audio, rate, subtype="PCM_16", format="WAV")
    with atomic_path(path) as tmp:
        tmp.write_bytes(buffer.getvalue())


def write_synthetic_corpus(
    root: str | PathLike[str],
    clips: dict[str, int] | None = None,
    seconds: float = 20.0,
    n_speakers: int = 3,
    seed: int = 0,
    sample_rate: int = 44100,
    fps: float = 30.0,
) -> Path:
    """Writes the corpus and returns ``root``.

    Args:
        root: Destination folder (created).
        clips: Clips per split; default ``{"trn": 6, "val": 2, "tst": 1}``. Splits named ``tst``
            get no motion, as in the GENEA release.
        seconds: Length of each clip.
        n_speakers: Speakers, assigned in turn; metadata ids start at 1.
        seed: Equal seeds give equal corpora.
        sample_rate: Audio rate (44.1 kHz as GENEA 2022).
        fps: Frame rate of the motion (30 as GENEA 2022); the motion is made at it, not
            resampled.
    """
    speakers = [SyntheticSpeaker.make(i, n_speakers) for i in range(n_speakers)]

    def write(folder: Path, name: str, number: int, motion: bool) -> list[object]:
        speaker = number % n_speakers
        audio, rows, clip_motion = synthesize_clip(
            seconds, speakers[speaker], seed * 100003 + number, sample_rate, fps
        )
        _write_clip(folder, name, audio, rows, clip_motion if motion else None, sample_rate)
        return [name, "no_finger", speaker + 1]

    return _write_splits(Path(root), clips, seed, "synthetic", None, write)


def write_synthetic_dyadic_corpus(
    root: str | PathLike[str],
    clips: dict[str, int] | None = None,
    seconds: float = 20.0,
    n_speakers: int = 3,
    seed: int = 0,
    sample_rate: int = 44100,
    fps: float = 30.0,
) -> Path:
    """Writes a corpus in the GENEA 2023 dyadic layout and returns ``root``.

    Each recording is :func:`synthesize_dyadic`: independent speech, the main agent moving along
    with the interlocutor's strokes. ``<split>/main-agent/`` and ``<split>/interloctr/``
    hold ``wav``, ``tsv`` and ``bvh`` (no main-agent ``bvh`` in ``tst``), and
    ``<split>/<split>_metadata.csv`` the 2023 header and rows. Arguments as
    :func:`write_synthetic_corpus`; the main agent of recording ``k`` is speaker ``k mod n``, its
    interlocutor the next one.
    """
    speakers = [SyntheticSpeaker.make(i, n_speakers) for i in range(n_speakers)]

    def write(folder: Path, name: str, number: int, motion: bool) -> list[object]:
        main, other = number % n_speakers, (number + 1) % n_speakers
        (audio, rows, main_motion), (other_audio, other_rows, other_motion) = synthesize_dyadic(
            seconds, speakers[main], speakers[other], seed * 100003 + 2 * number, sample_rate, fps
        )
        _write_clip(folder / MAIN, name, audio, rows, main_motion if motion else None, sample_rate)
        _write_clip(folder / INTERLOCUTOR, name, other_audio, other_rows, other_motion, sample_rate)
        return [name, main + 1, "no_finger", other + 1, "no_finger"]

    return _write_splits(Path(root), clips, seed, "dyadic", list(HEADER), write)


def _write_splits(
    root: Path,
    clips: dict[str, int] | None,
    seed: int,
    kind: str,
    header: list[object] | None,
    write: Callable[[Path, str, int, bool], list[object]],
) -> Path:
    """Writes every split's recordings, metadata files and the word vectors; returns ``root``.

    ``write(split folder, name, number, with motion)`` writes one recording and returns its
    metadata row.
    """
    clips = clips or {"trn": 6, "val": 2, "tst": 1}
    number = 0
    for split, count in clips.items():
        (root / split).mkdir(parents=True, exist_ok=True)
        metadata = [header] if header else []
        for k in range(count):
            # The test split has no main-agent motion, as in the GENEA releases.
            metadata.append(write(root / split, f"{split}_{kind}_{k:03d}", number, split != "tst"))
            number += 1
        with open(root / split / f"{split}_metadata.csv", "w", newline="") as f:
            csv.writer(f).writerows(metadata)
    _write_vectors(root / "vectors.vec", seed)
    return root


def _write_clip(
    folder: Path,
    name: str,
    audio: NDArray[np.float32],
    rows: list[tuple[float, float, str]],
    motion: Motion | None,
    rate: int = 44100,
) -> None:
    """``folder/{wav,tsv}/name.*``, and ``folder/bvh/name.bvh`` when there is motion."""
    for kind in ("wav", "tsv") + (("bvh",) if motion is not None else ()):
        (folder / kind).mkdir(parents=True, exist_ok=True)
    _write_wav(folder / "wav" / f"{name}.wav", audio, rate)
    tsv = "".join(f"{s:g}\t{e:g}\t{w}\n" for s, e, w in rows)
    (folder / "tsv" / f"{name}.tsv").write_text(tsv, encoding="utf-8")
    if motion is not None:
        write_bvh(motion, folder / "bvh" / f"{name}.bvh")


def _write_vectors(path: Path, seed: int, dim: int = 300) -> None:
    """Random fastText-format vectors for the corpus vocabulary (its own ``crawl-300d-2M.vec``)."""
    rng = np.random.default_rng(seed + 7)
    words = sorted(set(VOCABULARY) | {"laugh"})
    lines = [f"{len(words)} {dim}"]
    lines += [w + " " + " ".join(f"{v:.4f}" for v in rng.normal(size=dim)) for w in words]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
