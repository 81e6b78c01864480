"""Beat consistency: how well motion beats (speed minima) follow the speech's onsets.

For each audio onset ``a``, ``exp(-d(a)^2 / (2 sigma^2))`` with ``d(a)`` the distance to the
nearest motion beat; the score is their mean (the beat-consistency score of Liu et al.'s BEAT,
after Li et al.'s beat alignment), in [0, 1], with ``sigma = 0.3`` s.
"""

from __future__ import annotations

from os import PathLike

import numpy as np
from numpy.typing import NDArray

from cospeech.metrics.kinematic import derivative_norms

__all__ = ["audio_onsets", "beat_consistency", "motion_beats"]


def audio_onsets(
    audio: str | PathLike[str] | NDArray[np.floating], sample_rate: int | None = None
) -> NDArray[np.float64]:
    """Onset times of speech, seconds (librosa's spectral-flux onset detector).

    Args:
        audio: A sound file, or mono samples with ``sample_rate``.
        sample_rate: Required with samples.
    """
    import librosa

    if isinstance(audio, np.ndarray):
        if sample_rate is None:
            raise ValueError("audio_onsets: give sample_rate with raw samples")
        y, sr = np.asarray(audio, np.float32), int(sample_rate)
    else:
        from cospeech.data.clip import load_audio

        y, sr = load_audio(audio, sample_rate=None)
    return np.asarray(librosa.onset.onset_detect(y=y, sr=sr, units="time"), dtype=np.float64)


def motion_beats(
    positions: NDArray[np.floating], fps: float = 30.0, min_drop: float = 0.0
) -> NDArray[np.float64]:
    """Times (s) of the local minima of the joints' mean speed: where a movement ends or turns.

    Args:
        positions: ``(F, J, 3)`` global joint positions.
        fps: Frame rate.
        min_drop: Keep only minima at least this much slower (units/s) than the higher of the
            two neighbouring maxima, to ignore jitter in still phases.
    """
    speed = derivative_norms(positions, 1, fps).mean(axis=1)  # (F - 1,), between frames i, i+1
    inner = np.flatnonzero((speed[1:-1] < speed[:-2]) & (speed[1:-1] <= speed[2:])) + 1
    if min_drop > 0 and len(inner):
        keep = []
        for i in inner:
            left, right = speed[: i + 1].max(), speed[i:].max()
            keep.append(min(left, right) - speed[i] >= min_drop)
        inner = inner[np.asarray(keep, bool)]
    return np.asarray((inner + 0.5) / fps, dtype=np.float64)


def beat_consistency(
    audio_beats: NDArray[np.floating], motion_beats: NDArray[np.floating], sigma: float = 0.3
) -> float:
    """Beat consistency of motion beats with audio beats (both in seconds).

    The mean over audio beats of ``exp(-d^2 / (2 sigma^2))``, ``d`` the distance to the nearest
    motion beat; ``nan`` without audio beats, 0 without motion beats.
    """
    a = np.asarray(audio_beats, np.float64)
    m = np.asarray(motion_beats, np.float64)
    if a.size == 0:
        return float("nan")
    if m.size == 0:
        return 0.0
    d = np.abs(a[:, None] - m[None, :]).min(axis=1)
    return float(np.exp(-(d**2) / (2 * sigma**2)).mean())
