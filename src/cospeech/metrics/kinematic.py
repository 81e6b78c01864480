"""Average jerk and acceleration, as GENEA's numerical evaluation defines them.

Per sequence: the ``n``-th forward difference of the positions along time, times ``fps**n``; its
Euclidean norm per joint and frame; the mean over frames, then over joints. Over a set: the mean
and the population standard deviation of the per-sequence values (the paper's Table 3).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "average_acceleration",
    "average_jerk",
    "derivative_norms",
    "mean_std",
]


def derivative_norms(
    positions: NDArray[np.floating], order: int, fps: float
) -> NDArray[np.float64]:
    """``(F - order, J)`` norm of the ``order``-th finite-difference derivative per joint.

    Args:
        positions: ``(F, J, 3)`` global joint positions.
        order: 1 speed, 2 acceleration, 3 jerk.
        fps: Frame rate, so the result is in units per second**order.
    """
    p = np.asarray(positions, dtype=np.float64)
    if p.ndim != 3 or p.shape[-1] != 3:
        raise ValueError(f"positions must be (frames, joints, 3), got {p.shape}")
    if p.shape[0] <= order:
        raise ValueError(f"{p.shape[0]} frames are too few for a derivative of order {order}")
    d = np.diff(p, n=order, axis=0) * fps**order
    return np.asarray(np.linalg.norm(d, axis=-1), dtype=np.float64)


def average_jerk(positions: NDArray[np.floating], fps: float = 30.0) -> float:
    """Mean jerk of one sequence (units/s^3): mean over frames, then over joints."""
    return float(derivative_norms(positions, 3, fps).mean(axis=0).mean())


def average_acceleration(positions: NDArray[np.floating], fps: float = 30.0) -> float:
    """Mean acceleration of one sequence (units/s^2): mean over frames, then over joints."""
    return float(derivative_norms(positions, 2, fps).mean(axis=0).mean())


def mean_std(values: Iterable[float]) -> tuple[float, float]:
    """Mean and population standard deviation (``numpy.std``'s default, GENEA's convention)."""
    v = np.asarray(list(values), dtype=np.float64)
    if v.size == 0:
        return float("nan"), float("nan")
    return float(v.mean()), float(v.std())
