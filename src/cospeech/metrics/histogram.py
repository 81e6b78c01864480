"""Speed histograms and the Hellinger distance between them.

A set of sequences gives one normalised histogram of joint speeds per joint; the distance of two
sets is the Hellinger distance of their histograms, averaged over joints. Speeds above the last
edge fall in the last bin, so every frame counts and the histograms stay comparable.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from cospeech.metrics.kinematic import derivative_norms

__all__ = ["hellinger_distance", "speed_histograms"]


def speed_histograms(
    sequences: Sequence[NDArray[np.floating]],
    fps: float = 30.0,
    bin_width: float = 2.5,
    max_speed: float = 250.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Normalised per-joint histograms of speed over a set of sequences.

    Args:
        sequences: Each ``(F, J, 3)`` global joint positions, the same joints in each.
        fps: Frame rate.
        bin_width: Width of a bin, units/s (centimetres per second for GENEA data).
        max_speed: Upper edge of the last bin; faster frames are counted in it.

    Returns:
        ``(histograms (J, n_bins), edges (n_bins + 1,))``; each row sums to 1.
    """
    if not sequences:
        raise ValueError("speed_histograms needs at least one sequence")
    edges = np.arange(0.0, max_speed + bin_width / 2, bin_width)
    speeds = np.concatenate([derivative_norms(s, 1, fps) for s in sequences])  # (N, J)
    bins = np.clip(np.searchsorted(edges, speeds, side="right") - 1, 0, len(edges) - 2)
    n_joints = speeds.shape[1]
    counts = np.zeros((n_joints, len(edges) - 1))
    for j in range(n_joints):
        counts[j] = np.bincount(bins[:, j], minlength=len(edges) - 1)
    return counts / counts.sum(axis=1, keepdims=True), edges


def hellinger_distance(p: NDArray[np.floating], q: NDArray[np.floating]) -> NDArray[np.float64]:
    """Hellinger distance between distributions along the last axis, in [0, 1].

    Written as ``||sqrt(p) - sqrt(q)|| / sqrt(2)`` rather than ``sqrt(1 - sum(sqrt(p q)))``:
    identical histograms then give exactly 0 instead of the square root of a rounding error.
    """
    p = np.asarray(p, dtype=np.float64)
    q = np.asarray(q, dtype=np.float64)
    if p.shape != q.shape:
        raise ValueError(f"histograms differ in shape: {p.shape} vs {q.shape}")
    d = np.linalg.norm(np.sqrt(p) - np.sqrt(q), axis=-1) / np.sqrt(2.0)
    return np.asarray(d, dtype=np.float64)
