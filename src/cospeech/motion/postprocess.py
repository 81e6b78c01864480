"""Post-processing of predicted motion: Savitzky-Golay smoothing and fitted joint limits."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.signal import savgol_filter

from cospeech.errors import MotionError

__all__ = ["JointLimits", "savgol_smooth"]

Array = NDArray[np.float64]


def savgol_smooth(values: NDArray[Any], window: int = 9, order: int = 3, axis: int = 0) -> Array:
    """Savitzky-Golay smoothing along time (the preset: window 9, order 3, as the seed).

    Sequences shorter than ``window`` use the longest odd window that fits (and still exceeds
    ``order``); shorter still, they are returned unchanged.

    Args:
        values: ``(T, D)`` (or any shape with time on ``axis``).
        window: Odd window length in frames.
        order: Polynomial order, below ``window``.
        axis: The time axis.
    """
    if window % 2 == 0 or order >= window or order < 0:
        raise MotionError(
            f"Savitzky-Golay needs an odd window above the order, got {window} and {order}"
        )
    values = np.asarray(values, dtype=np.float64)
    n = values.shape[axis]
    if n < window:
        window = n if n % 2 else n - 1
    if window <= order:
        return np.array(values, dtype=np.float64)
    return np.asarray(savgol_filter(values, window, order, axis=axis, mode="interp"))


@dataclass
class JointLimits:
    """Per-column bounds fitted from training data, replacing hand-written clamps.

    Args:
        lower: ``(D,)`` lower bound per column.
        upper: ``(D,)`` upper bound per column.
    """

    lower: Array
    upper: Array

    def __post_init__(self) -> None:
        self.lower = np.asarray(self.lower, dtype=np.float64)
        self.upper = np.asarray(self.upper, dtype=np.float64)
        if self.lower.shape != self.upper.shape or self.lower.ndim != 1:
            raise MotionError(
                f"limits must be two (D,) arrays, got {self.lower.shape} and {self.upper.shape}"
            )
        if np.any(self.lower > self.upper):
            raise MotionError("every lower limit must be at most its upper limit")

    @classmethod
    def fit(
        cls, values: NDArray[Any] | list[NDArray[Any]], percentile: float = 0.5, margin: float = 0.0
    ) -> JointLimits:
        """Limits at the ``percentile`` and ``100 - percentile`` of the data, widened by ``margin``.

        Args:
            values: ``(N, D)`` training frames, or a list of ``(T_i, D)`` clips.
            percentile: Tail to cut on each side, in percent (0 keeps the observed min/max).
            margin: Fraction of each column's range added on both sides.
        """
        data = np.concatenate(values) if isinstance(values, list) else np.asarray(values)
        if data.ndim != 2 or len(data) == 0:
            raise MotionError(f"fit needs (N, D) frames with N > 0, got {data.shape}")
        if not 0 <= percentile < 50:
            raise MotionError(f"percentile must be in [0, 50), got {percentile}")
        lower, upper = np.percentile(data, [percentile, 100 - percentile], axis=0)
        pad = margin * (upper - lower)
        return cls(lower - pad, upper + pad)

    def __call__(self, values: NDArray[Any]) -> Array:
        """``(T, D)`` values clipped into the limits."""
        values = np.asarray(values, dtype=np.float64)
        if values.shape[-1] != self.lower.shape[0]:
            raise MotionError(f"expected {self.lower.shape[0]} columns, got {values.shape[-1]}")
        return np.asarray(np.clip(values, self.lower, self.upper), dtype=np.float64)

    def to_dict(self) -> dict[str, list[float]]:
        """Plain lists (checkpoint-safe)."""
        return {"lower": self.lower.tolist(), "upper": self.upper.tolist()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> JointLimits:
        """Inverse of :meth:`to_dict`."""
        return cls(np.asarray(data["lower"]), np.asarray(data["upper"]))
