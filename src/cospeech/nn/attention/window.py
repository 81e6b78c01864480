"""The locality attention's per-sequence memory: its window rows and index tables.

A decoder step of :class:`~cospeech.nn.attention.LocalityConstrainedAttention` needs the
encoder rows of its window and, around them, the previous weights (for the location
features). Which rows those are depends only on the step and the lengths, so the indices are
computed here for a block of steps at a time in one vectorised call, not in some twenty small
operations per step: at batch one a step's attention is otherwise bound by those operations,
not by its arithmetic.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import NamedTuple

import torch
from torch import Tensor

__all__ = ["StepWindow", "WindowedMemory", "step_windows", "window_bounds"]


class StepWindow(NamedTuple):
    """Where one step attends, for every item of the batch.

    Args:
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


def window_bounds(steps: Tensor, lengths: Tensor, window: int) -> tuple[Tensor, Tensor]:
    """``(first, last)`` allowed frame of each step ``(S,)`` and item ``(B,)``: ``(S, B)`` each.

    Step ``t`` of an item of ``L`` frames attends to ``[min(max(t - W, 0), L - 1),
    min(t + W, L - 1)]`` (the seed's window: past the end it shrinks onto the last frames).
    """
    last_valid = (lengths - 1)[None, :]  # (1, B)
    steps = steps[:, None]
    first = torch.minimum((steps - window).clamp(min=0), last_valid)
    return first, torch.maximum(torch.minimum(steps + window, last_valid), first)


def step_windows(
    steps: Tensor, lengths: Tensor, window: int, halo: int, max_len: int, dtype: torch.dtype
) -> StepWindow:
    """The windows (:func:`window_bounds`) of ``steps`` ``(S,)``, each field ``(S, B, ...)``."""
    first, last = window_bounds(steps, lengths, window)
    width = 2 * window + 1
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


@dataclass
class WindowedMemory:
    """One sequence's memory as the locality attention reads it.

    Args:
        rows: ``(R,)`` row indices -> ``(R, A + D)`` rows of ``[keys | memory]`` flattened
            over the batch (a :class:`~cospeech.nn.deferred.DeferredRows`, or any callable).
        window: ``W``, frames each side.
        halo: Frames the location kernel reaches each side.
        block: Steps whose windows are computed together (bounds the tables' memory: a block
            holds ``block * B * (10 W + 4 halo + 5)`` numbers).
    """

    rows: Callable[[Tensor], Tensor]
    window: int
    halo: int
    block: int = 256
    _key: tuple[Tensor, int] | None = field(default=None, repr=False)
    _windows: StepWindow | None = field(default=None, repr=False)

    def at(self, step: int, lengths: Tensor, max_len: int, dtype: torch.dtype) -> StepWindow:
        """Step ``step``'s window (``blocked`` and ``inside`` in ``dtype``).

        Computed with the next ``block - 1`` steps' when not already: decoders run the steps
        in order.
        """
        start = step - step % self.block
        if self._key is None or self._key[0] is not lengths or self._key[1] != start:
            steps = torch.arange(start, start + self.block, device=lengths.device)
            self._windows = step_windows(steps, lengths, self.window, self.halo, max_len, dtype)
            self._key = (lengths, start)
        assert self._windows is not None
        return StepWindow(*(table[step - start] for table in self._windows))
