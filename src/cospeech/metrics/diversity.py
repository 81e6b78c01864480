"""Diversity of a set of motions, and per-joint error against paired natural motion.

Diversity cuts every sequence into non-overlapping windows and averages a distance over all
pairs of windows: the mean absolute difference per coordinate (L1 diversity, as in
Audio2Gestures) and the Euclidean distance of the flattened windows (average pairwise distance,
APD). A model that collapses to one gesture scores low on both, whatever its error.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.distance import pdist

from cospeech.metrics.fgd import motion_windows

__all__ = ["average_pairwise_distance", "joint_mae", "l1_diversity"]


def _pairwise_mean(
    sequences: Sequence[NDArray[np.floating]], window: int, p: float, max_windows: int, seed: int
) -> tuple[float, int]:
    w = motion_windows(sequences, window, window)
    if len(w) < 2:  # clips shorter than two windows in all: no pairs
        return float("nan"), len(w)
    w = w.reshape(len(w), -1)
    if len(w) > max_windows:  # all pairs grow with the square; a fixed random subset bounds it
        w = w[np.random.default_rng(seed).choice(len(w), max_windows, replace=False)]
    # scipy's pdist: each pair once, in C, single-threaded (no thread pool to share).
    d = pdist(np.ascontiguousarray(w, np.float64), "cityblock" if p == 1 else "euclidean")
    return float(d.mean()), len(w)


def l1_diversity(
    sequences: Sequence[NDArray[np.floating]],
    window: int = 30,
    max_windows: int = 2000,
    seed: int = 0,
) -> float:
    """Mean absolute coordinate difference between two windows, over all pairs of windows.

    Args:
        sequences: Each ``(F, J, 3)`` global joint positions.
        window: Frames per window (non-overlapping).
        max_windows: Use a random subset of this many windows when there are more.
        seed: Seed of that subset.
    """
    total, _ = _pairwise_mean(sequences, window, 1.0, max_windows, seed)
    dims = window * int(np.asarray(sequences[0]).shape[1]) * 3
    return total / dims


def average_pairwise_distance(
    sequences: Sequence[NDArray[np.floating]],
    window: int = 30,
    max_windows: int = 2000,
    seed: int = 0,
) -> float:
    """Mean Euclidean distance between two flattened windows, over all pairs (APD)."""
    return _pairwise_mean(sequences, window, 2.0, max_windows, seed)[0]


def joint_mae(
    generated: NDArray[np.floating], natural: NDArray[np.floating]
) -> NDArray[np.float64]:
    """``(J,)`` mean absolute position error per joint over frames and coordinates.

    The two sequences are cut to the shorter one (generated and natural length may differ by a
    frame from the frame rule).
    """
    g, n = np.asarray(generated, np.float64), np.asarray(natural, np.float64)
    if g.shape[1:] != n.shape[1:]:
        raise ValueError(f"sequences differ in joints: {g.shape} vs {n.shape}")
    t = min(len(g), len(n))
    return np.asarray(np.abs(g[:t] - n[:t]).mean(axis=(0, 2)), dtype=np.float64)
