"""Post-processing of predicted motion: Savitzky-Golay smoothing and fitted joint limits."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.signal import savgol_filter

from cospeech.errors import MotionError

__all__ = ["JointLimits", "SavgolStream", "savgol_smooth"]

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


class SavgolStream:
    """:func:`savgol_smooth` of frames fed as they come: frame ``t`` waits for ``t + window // 2``.

    Inside the sequence a smoothed frame is the filter's weighted sum of the ``window`` frames
    around it; within ``window // 2`` of either end it is the polynomial fitted to the first
    (last) ``window`` frames, as ``mode="interp"`` computes them. Both are decided once the
    frames they read are in (the last ones at :meth:`finish`), so the stream gives the whole
    sequence's smoothing.

    Args:
        window: Odd window length in frames.
        order: Polynomial order, below ``window``.
    """

    def __init__(self, window: int = 9, order: int = 3) -> None:
        savgol_smooth(np.zeros((0, 1)), window, order)  # the same checks
        self.window, self.order, self.half = window, order, window // 2
        self.held: Array | None = None  # the frames the next outputs read
        self.start = 0  # index of held[0]
        self.received = 0
        self.done = 0  # frames given

    def push(self, values: NDArray[Any]) -> Array:
        """``(n, D)`` new frames -> ``(m, D)`` smoothed frames now decided."""
        values = np.asarray(values, dtype=np.float64)
        self.held = values if self.held is None else np.concatenate([self.held, values])
        self.received += len(values)
        if self.received < self.window:
            return self.held[:0]
        return self._give(self.received - self.half, final=False)

    def finish(self) -> Array:
        """The frames left, smoothed as the whole sequence's last ones."""
        if self.held is None:
            return np.zeros((0, 0))
        if self.received < self.window:  # never enough for the window: the short rule
            return savgol_smooth(self.held, self.window, self.order)[self.done :]
        return self._give(self.received, final=True)

    def _give(self, until: int, final: bool) -> Array:
        assert self.held is not None
        if until <= self.done:
            return self.held[:0]
        # From window - 1 frames before the first wanted: interior outputs are exact, and an
        # end of the buffer that is the sequence's end is fitted as the whole's.
        lo = max(self.done - (self.window - 1), self.start)
        buffer = self.held[lo - self.start :]
        smoothed = savgol_filter(buffer, self.window, self.order, axis=0, mode="interp")
        out = np.asarray(smoothed[self.done - lo : until - lo])
        self.done = until
        if not final:
            keep = max(self.done - (self.window - 1), 0)
            self.held = self.held[keep - self.start :]
            self.start = keep
        return out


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
