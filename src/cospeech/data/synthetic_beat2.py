"""A small, learnable synthetic corpus in BEAT2's layout, with a synthetic SMPL-X model file.

``write_synthetic_beat2(root)`` writes a language folder as BEAT2 lays it out:
``smplxflame_30/<id>.npz`` (SMPL-X motion at 30 fps, BEAT2's keys and dtypes),
``wave16k/<id>.wav`` (16 kHz int16 speech), ``textgrid/<id>.TextGrid`` (a word and a phone
tier, as Montreal Forced Aligner writes), ``sem/<id>.txt`` (semantic gesture labels, BEAT2's
tab-separated lines) and ``train_test_split.csv``, and beside them
``SMPLX_NEUTRAL_2020.npz``, a model file of SMPL-X's layout
(:mod:`cospeech.motion.smplx.synthetic`; never the licensed one). Ids follow BEAT2's rule
(``2_alex_0_65_65``: speaker 2, a speech in the happiness block).

The speech and its rule are those of :mod:`cospeech.data.synthetic` (syllables, phrases,
pauses; a gesture signal from the stressed onsets), carried onto the SMPL-X skeleton: the
shoulders raise and the elbows bend with the gesture signal (each speaker's handedness and
size), the wrists flick on it and the fingers curl with it, the head nods on onsets, the jaw
opens with the loudness, the upper spine leans with the phrase, and a slow sway of the pelvis
with a phase per clip is the part no model can predict.
"""

from __future__ import annotations

import csv
import io
from os import PathLike
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from cospeech.atomic import atomic_path
from cospeech.data.synthetic import SyntheticSpeaker, _drive, _speech, _stroke, _write_wav
from cospeech.data.transcript import Word, format_textgrid
from cospeech.errors import ConfigError
from cospeech.motion.rotations import euler_to_matrix, matrix_to_axis_angle
from cospeech.motion.smplx import SMPLX_JOINTS, SmplxMotion, write_smplx_npz
from cospeech.motion.smplx.joints import LEFT_HAND, RIGHT_HAND
from cospeech.motion.smplx.synthetic import write_synthetic_model

__all__ = ["MODEL_FILE", "write_synthetic_beat2"]

#: The synthetic model file's name, beside the layout's folders.
MODEL_FILE = "SMPLX_NEUTRAL_2020.npz"
SAMPLE_RATE, FPS = 16000, 30.0
_NAMES = ("alex", "blair", "casey", "drew", "emery", "finley", "gray", "harper")
# A speech's start number in each emotion's block (BEAT's protocol), used in turn.
_STARTS = (1, 65, 73, 81, 87, 95, 103, 111)
_J = {name: j for j, name in enumerate(SMPLX_JOINTS)}


def _poses(
    audio: NDArray[np.float32], onsets: list[float], seconds: float, speaker: SyntheticSpeaker,
    rng: np.random.Generator,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:  # fmt: skip
    """``(poses (T, 55, 3), trans (T, 3), expressions (T, 100))`` of one clip."""
    frames = int(seconds * FPS)
    loud, impulses, g = _drive(audio, onsets, frames, SAMPLE_RATE, FPS)
    phrase = np.convolve(loud, np.ones(int(FPS)) / FPS, mode="same")
    sway = np.sin(2 * np.pi * 0.13 * np.arange(frames) / FPS + rng.uniform(0, 2 * np.pi))
    euler = np.zeros((frames, 55, 3))  # degrees about X, Y, Z, composed in that order
    a = speaker.amplitude
    for side, weight, sign in (
        ("right", speaker.right_hand, 1.0),
        ("left", speaker.left_hand, -1.0),
    ):
        euler[:, _J[f"{side}_shoulder"], 2] += sign * (75 - 0.8 * a * weight * g)  # arms down
        euler[:, _J[f"{side}_shoulder"], 1] += sign * 0.4 * a * weight * g
        euler[:, _J[f"{side}_elbow"], 1] += sign * (15 + 1.2 * a * weight * g)
        euler[:, _J[f"{side}_wrist"], 0] += 0.6 * a * weight * np.gradient(g) * FPS / 10
        hand = RIGHT_HAND if side == "right" else LEFT_HAND
        euler[:, list(hand), 2] += sign * 20 * weight * np.clip(g, 0, 1)[:, None]
    euler[:, _J["head"], 0] += 0.25 * a * np.convolve(impulses, _stroke(FPS) ** 3)[:frames]
    euler[:, _J["jaw"], 0] += 12 * loud
    euler[:, _J["spine3"], 0] += 6 * phrase
    euler[:, _J["spine1"], 2] += 2.5 * sway
    poses = matrix_to_axis_angle(euler_to_matrix(euler, "XYZ"))
    trans = np.zeros((frames, 3))
    trans[:, 0] = 0.003 * sway
    trans[:, 1] = 0.9
    expressions = np.zeros((frames, 100))
    expressions[:, 0] = 2 * loud  # the mouth opens with the voice, as the jaw does
    return poses, trans, expressions


def _textgrid(rows: list[tuple[float, float, str]], seconds: float) -> str:
    """A long-format TextGrid with a ``words`` tier and a ``phones`` tier (one phone a word)."""
    words = [Word(s, e, w) for s, e, w in rows if w and not w.startswith("#")]
    phones = [Word(w.start, w.end, w.text[:1].upper()) for w in words]
    return format_textgrid({"words": words, "phones": phones}, seconds)


def _semantic(rows: list[tuple[float, float, str]], rng: np.random.Generator) -> str:
    """BEAT2's ``sem/`` labels: every third word a gesture, tab-separated as BEAT2's."""
    words = [(s, e, w) for s, e, w in rows if w and not w.startswith("#")]
    lines = []
    for start, end, word in words[::3]:
        kind = ("beat", "deictic", "iconic", "metaphoric")[int(rng.integers(4))]
        weight = float(rng.choice((0.1, 0.3, 0.5, 0.7, 0.9)))
        lines.append(f"{kind}\t{start:.3f}\t{end:.3f}\t{end - start:.3f}\t{weight}\t{word}")
    return "\n".join(lines) + "\n"


def write_synthetic_beat2(
    root: str | PathLike[str],
    clips: dict[str, int] | None = None,
    seconds: float = 20.0,
    speakers: tuple[int, ...] = (1, 2, 3),
    seed: int = 0,
) -> Path:
    """Writes the corpus and returns ``root``.

    Args:
        root: The language folder to write (created).
        clips: Recordings per split type (``train``, ``val``, ``test``, ``additional``);
            default ``{"train": 6, "val": 2, "test": 2}``. Every one has its motion, as
            BEAT2's test recordings do.
        seconds: Length of each recording.
        speakers: BEAT2 speaker ids (from 1) the recordings are spread over, in turn.
        seed: Equal seeds give equal corpora.
    """
    root = Path(root)
    clips = {"train": 6, "val": 2, "test": 2} if clips is None else clips
    # Each speaker's ids come from 8 start numbers, each shifted by up to 5 (the emotion blocks
    # are 6 or more apart): 48 distinct recordings a speaker.
    most = 6 * len(_STARTS) * len(speakers)
    if sum(clips.values()) > most:
        raise ConfigError(
            f"{sum(clips.values())} recordings: at most {most} for {len(speakers)} speaker(s) "
            f"({6 * len(_STARTS)} each); give more speakers"
        )
    for folder in ("smplxflame_30", "wave16k", "textgrid", "sem"):
        (root / folder).mkdir(parents=True, exist_ok=True)
    write_synthetic_model(root / MODEL_FILE, seed=seed)
    voices = {s: SyntheticSpeaker.make(i, len(speakers)) for i, s in enumerate(speakers)}
    rows_out: list[list[str]] = []
    number = 0
    for kind, count in clips.items():
        for _ in range(count):
            speaker = speakers[number % len(speakers)]
            start = _STARTS[(number // len(speakers)) % len(_STARTS)] + number // (
                len(speakers) * len(_STARTS)
            )
            stem = f"{speaker}_{_NAMES[(speaker - 1) % len(_NAMES)]}_0_{start}_{start}"
            rng = np.random.default_rng(seed * 100003 + number)
            audio, rows, onsets = _speech(seconds, voices[speaker], rng, SAMPLE_RATE)
            poses, trans, expressions = _poses(audio, onsets, seconds, voices[speaker], rng)
            betas = np.zeros(300)
            betas[:10] = np.random.default_rng(speaker).normal(scale=0.5, size=10)
            write_smplx_npz(
                SmplxMotion(poses, trans, FPS, betas, expressions),
                root / "smplxflame_30" / f"{stem}.npz",
            )
            _write_wav(root / "wave16k" / f"{stem}.wav", audio, SAMPLE_RATE)
            with atomic_path(root / "textgrid" / f"{stem}.TextGrid") as tmp:
                tmp.write_text(_textgrid(rows, seconds), encoding="utf-8")
            with atomic_path(root / "sem" / f"{stem}.txt") as tmp:
                tmp.write_text(_semantic(rows, rng), encoding="utf-8")
            rows_out.append([stem, kind])
            number += 1
    text = io.StringIO()
    csv.writer(text, lineterminator="\n").writerows([["id", "type"], *rows_out])
    with atomic_path(root / "train_test_split.csv") as tmp:
        tmp.write_text(text.getvalue(), encoding="utf-8")
    return root
