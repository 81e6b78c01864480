"""The locality attention's per-sequence memory: its window rows and index tables.

A decoder step of :class:`~cospeech.models.tacotron2.attention.LocalityConstrainedAttention`
needs the encoder rows of its window and, around them, the previous weights (for the location
features). Which rows those are depends only on the step and the lengths, so the indices are
computed here for a block of steps at a time in one vectorised call, not in some twenty small
operations per step: at batch one a step's attention is otherwise bound by those operations,
not by its arithmetic. While every item's window starts at the same frame (always, for items
of one length) a step reads its window as a slice instead, a view: no rows copied.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple, Protocol

import torch
import torch.nn.functional as F
from torch import Tensor

__all__ = [
    "StepSlice",
    "StepWindow",
    "WindowSource",
    "WindowedMemory",
    "step_windows",
    "window_bounds",
]


class StepWindow(NamedTuple):
    """Where one step attends, for every item of the batch.

    Attributes:
        rows: ``(B * width,)`` rows of the flattened ``(B * T_in, *)`` memory, item by item.
        frames: ``(B, width)`` the window's frames (clamped to the sequence; see ``blocked``).
        blocked: ``(B, width)`` 0 on the allowed frames, -inf past each item's window end,
            added to the energies.
        halo: ``(B, width + 2 * halo)`` the frames the location convolution reads.
        inside: ``(B, 1, width + 2 * halo)`` 1 where those frames exist, 0 beyond the edges.
    """

    rows: Tensor
    frames: Tensor
    blocked: Tensor
    halo: Tensor
    inside: Tensor

    def around(self, weights: Tensor, cumulative: Tensor) -> Tensor:
        """``(B, 2, width + 2 * halo)`` both ``(B, T_in)`` around the window, 0 beyond the edges."""
        return torch.stack([weights.gather(1, self.halo), cumulative.gather(1, self.halo)], 1) * (
            self.inside
        )

    def read(self, source: WindowSource) -> Tensor:
        """``(B, width, F)``: the window's frames of ``source``."""
        # index_select on the flattened batch: several times faster than a gather with an
        # index expanded over the feature dimension (benchmarks/RESULTS.md, "Measurements
        # behind the code").
        return source(self.rows).view(*self.frames.shape, -1)

    def spread(self, window_weights: Tensor, max_len: int) -> Tensor:
        """``(B, width)`` -> ``(B, T_in)``, zero outside the window."""
        full = window_weights.new_zeros(window_weights.shape[0], max_len)
        return full.scatter_add(1, self.frames, window_weights)


def window_bounds(
    steps: Tensor, lengths: Tensor, window: int, ahead: int | None = None
) -> tuple[Tensor, Tensor]:
    """``(first, last)`` allowed frame of each step ``(S,)`` and item ``(B,)``: ``(S, B)`` each.

    Step ``t`` of an item of ``L`` frames attends to ``[min(max(t - W, 0), L - 1),
    max(min(t + A, L - 1), first)]`` (the seed's window, ``A = W``: past the end it shrinks onto
    the last frames). ``ahead`` is ``A`` (default ``W``).
    """
    ahead = window if ahead is None else ahead
    last_valid = (lengths - 1)[None, :]  # (1, B)
    steps = steps[:, None]
    first = torch.minimum((steps - window).clamp(min=0), last_valid)
    return first, torch.maximum(torch.minimum(steps + ahead, last_valid), first)


def step_windows(
    steps: Tensor,
    lengths: Tensor,
    window: int,
    halo: int,
    max_len: int,
    dtype: torch.dtype,
    ahead: int | None = None,
) -> StepWindow:
    """The windows (:func:`window_bounds`) of ``steps`` ``(S,)``, each field ``(S, B, ...)``."""
    ahead = window if ahead is None else ahead
    first, last = window_bounds(steps, lengths, window, ahead)
    width = window + ahead + 1
    positions = first[..., None] + torch.arange(width, device=lengths.device)  # (S, B, width)
    index = positions.clamp(max=max_len - 1)
    offsets = torch.arange(len(lengths), device=lengths.device)[:, None] * max_len
    blocked = torch.zeros(positions.shape, dtype=dtype, device=lengths.device)
    blocked.masked_fill_(positions > last[..., None], -torch.inf)
    around = first[..., None] - halo + torch.arange(width + 2 * halo, device=lengths.device)
    inside = ((around >= 0) & (around < max_len)).to(dtype)[:, :, None, :]
    return StepWindow(
        (index + offsets).flatten(1), index, blocked, around.clamp(0, max_len - 1), inside
    )


class StepSlice(NamedTuple):
    """A step whose window starts at the same frame for every item: a slice of the memory.

    Attributes:
        start: The window's first frame (``max(t - W, 0)`` for every item).
        width: Its frames, ``min(W + A + 1, T_in - start)``.
        blocked: ``(B, width)`` 0 on the allowed frames, -inf past each item's window end.
        halo: Frames the location kernel reaches each side.
    """

    start: int
    width: int
    blocked: Tensor
    halo: int

    def around(self, weights: Tensor, cumulative: Tensor) -> Tensor:
        """``(B, 2, width + 2 * halo)`` both ``(B, T_in)`` around the window, 0 beyond the edges."""
        lo, hi = self.start - self.halo, self.start + self.width + self.halo
        around = torch.stack([weights[:, max(lo, 0) : hi], cumulative[:, max(lo, 0) : hi]], 1)
        if lo < 0 or hi > weights.shape[1]:
            around = F.pad(around, (max(-lo, 0), max(hi - weights.shape[1], 0)))
        return around

    def read(self, source: WindowSource) -> Tensor:
        """``(B, width, F)``: the window's frames of ``source``, a view."""
        return source.frames(self.start, self.width)

    def spread(self, window_weights: Tensor, max_len: int) -> Tensor:
        """``(B, width)`` -> ``(B, T_in)``, zero outside the window."""
        return F.pad(window_weights, (self.start, max_len - self.start - self.width))


class WindowSource(Protocol):
    """Per-frame rows of a ``(B, T_in, F)`` tensor, as a step's window reads them."""

    def __call__(self, rows: Tensor) -> Tensor:
        """``(R,)`` rows of the tensor flattened to ``(B * T_in, F)`` -> ``(R, F)``."""
        ...

    def frames(self, start: int, width: int) -> Tensor:
        """``(B, width, F)``: frames ``start`` to ``start + width - 1`` of every item."""
        ...


@dataclass
class WindowedMemory:
    """One sequence's memory as the locality attention reads it.

    Args:
        keys: The processed memory ``(B, T_in, A)`` (a
            :class:`~cospeech.execution.deferred.DeferredRows`, or any :class:`WindowSource`).
        values: The memory ``(B, T_in, D)``, likewise.
        kernel: ``(2 * kernel_size, A)`` the location convolution and its dense layer as one
            matrix over a frame's patch of previous and cumulative weights.
        window: ``W``, frames behind the step.
        halo: Frames the location kernel reaches each side.
        block: Steps whose windows are computed together (bounds the tables' memory: a block
            holds about ``block * B * (5 (W + A) + 4 halo + 5)`` numbers).
        ahead: ``A``, frames ahead of the step (None: ``W``, the symmetric window).
    """

    keys: WindowSource
    values: WindowSource
    kernel: Tensor
    window: int
    halo: int
    block: int = 256
    ahead: int | None = None
    _key: tuple[Tensor, int] | None = field(default=None, repr=False)
    _windows: StepWindow | None = field(default=None, repr=False)
    _shortest: int = field(default=0, repr=False)

    def at(
        self, step: int, lengths: Tensor, max_len: int, dtype: torch.dtype
    ) -> StepWindow | StepSlice:
        """Step ``step``'s window (``blocked`` and ``inside`` in ``dtype``).

        A :class:`StepSlice` while every item's window starts at ``max(step - W, 0)`` (up to
        ``W`` steps past the shortest item's end: always, for items of one length), else a
        :class:`StepWindow` of indices. The tables are computed with the next ``block - 1``
        steps' when not already: decoders run the steps in order.
        """
        start = step - step % self.block
        sequence = self._key is None or self._key[0] is not lengths
        if sequence:
            self._shortest = int(lengths.min())  # one host sync per sequence
        if sequence or self._key is None or self._key[1] != start:
            steps = torch.arange(start, start + self.block, device=lengths.device)
            self._windows = step_windows(
                steps, lengths, self.window, self.halo, max_len, dtype, self.ahead
            )
            self._key = (lengths, start)
        assert self._windows is not None
        if step <= self._shortest - 1 + self.window:
            first = max(step - self.window, 0)
            ahead = self.window if self.ahead is None else self.ahead
            width = min(self.window + ahead + 1, max_len - first)
            blocked = self._windows.blocked[step - start, :, :width]
            return StepSlice(first, width, blocked, self.halo)
        return StepWindow(*(table[step - start] for table in self._windows))
