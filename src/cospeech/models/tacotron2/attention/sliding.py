"""The locality attention at inference: its window slid along buffers allocated once.

:class:`~cospeech.models.tacotron2.attention.LocalityConstrainedAttention`'s ``forward`` builds
every step's tensors anew, as autograd needs. Without autograd a step can write into buffers made
once per sequence instead: the previous and cumulative weights live in one zero-margined buffer, so
the location kernel's surroundings of the window are a view (no gather, no padding), and only the
window's frames of them change per step. At batch one that halves the attention's share of a step,
which is bound by its small operations' overhead, not their arithmetic. The results are
``forward``'s (``tests/models/test_free_run.py``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch
from torch import Tensor

from cospeech.execution.deferred import DeferredRows
from cospeech.models.tacotron2.attention.base import AttentionState
from cospeech.models.tacotron2.attention.window import WindowedMemory

if TYPE_CHECKING:
    from cospeech.models.tacotron2.attention.location import LocalityConstrainedAttention

__all__ = ["SlidingWindowRun"]


class SlidingWindowRun:
    """One sequence of the locality attention's steps.

    While every item's window starts at the same frame (up to ``W`` steps past the shortest
    item's end; always, for items of one length) a step reads its window as slices of the
    buffers. Past that, each item's window is its own: those steps call the attention's
    ``forward`` on the same state.

    Args:
        attention: The attention.
        memory: ``(B, T_in, D)`` encoder outputs.
        lengths: ``(B,)`` valid frames.
    """

    def __init__(
        self, attention: LocalityConstrainedAttention, memory: Tensor, lengths: Tensor
    ) -> None:
        batch, max_len, _ = memory.shape
        self.attention, self.memory, self.lengths = attention, memory, lengths
        self.window, self.ahead, halo = attention.window, attention.ahead, attention.halo
        self.max_len, self.width, self.taps = max_len, self.window + self.ahead + 1, 2 * halo + 1
        width, taps = self.width, self.taps
        self.keys = attention.memory(memory)  # (B, T_in, A)
        kernel = attention.location_kernel()
        self.kernel = kernel.expand(batch, *kernel.shape)
        self.query_weight = attention.query.weight.t()
        self.v = attention.v.weight[0]
        # Previous (channel 0) and cumulative (1) weights; frame j at column halo + j, the
        # margins stay zero: the location kernel's view beyond the sequence.
        self.location = memory.new_zeros(batch, 2, max_len + 2 * halo)
        self.weights = self.location[:, 0, halo : halo + max_len]
        self.cumulative = self.location[:, 1, halo : halo + max_len]
        patches = memory.new_empty(batch, width, 2, taps)
        # Written through the (B, 2, width, taps) view, read as (B, width, 2 * taps).
        self.patches = (patches.permute(0, 2, 1, 3), patches.view(batch, width, 2 * taps))
        self.hidden = memory.new_empty(batch, width, self.keys.shape[-1])
        self.energies = memory.new_empty(batch, width)
        self.window_weights = memory.new_empty(batch, width)
        self.query = memory.new_empty(batch, self.keys.shape[-1])
        self.query_row = self.query[:, None]  # (B, 1, A), added to every window frame
        self.context = memory.new_empty(batch, memory.shape[2])
        self.shortest = int(lengths.min())  # one host sync per sequence, none per step
        self.uniform = self.shortest == max_len
        self.last_valid = (lengths - 1)[:, None]
        self.positions = torch.arange(width, device=memory.device)
        self.previous: tuple[int, int] | None = None  # where the previous weights are nonzero
        self.gathered: WindowedMemory | None = None
        self._buffers: dict[int, tuple[Tensor, ...]] = {}

    def __call__(  # noqa: D102
        self, query: Tensor, step: int, context: Tensor, alignment: Tensor | None
    ) -> None:
        if step > self.shortest - 1 + self.window:
            self.each_own(query, step, context, alignment)
            return
        first = max(step - self.window, 0)
        width = min(self.width, self.max_len - first)
        into, patches, hidden, energies, weights = self.buffers(width)
        around = self.location[:, :, first : first + width + self.taps - 1]
        into.copy_(around.unfold(2, self.taps, 1))
        torch.mm(query, self.query_weight, out=self.query)
        torch.baddbmm(self.keys[:, first : first + width], patches, self.kernel, out=hidden)
        hidden.add_(self.query_row).tanh_()
        torch.matmul(hidden, self.v, out=energies)
        # Frames past the window's end (early steps) or past an item's last frame get no weight.
        end = step + self.ahead - first
        if end < width - 1:
            energies[:, end + 1 :] = -torch.inf
        if not self.uniform and first + width > self.shortest:
            beyond = (self.positions[:width] + first) > self.last_valid
            energies.masked_fill_(beyond, -torch.inf)
        torch.softmax(energies, 1, out=weights)
        values = self.memory[:, first : first + width]
        if context.is_contiguous():
            torch.bmm(weights[:, None], values, out=context[:, None])
        else:  # into a strided row bmm loops over the batch (slower: a copy is cheaper)
            context.copy_(torch.bmm(weights[:, None], values, out=self.context[:, None])[:, 0])
        if self.previous is not None:
            self.weights[:, self.previous[0] : self.previous[0] + self.previous[1]] = 0
        self.weights[:, first : first + width] = weights
        self.cumulative[:, first : first + width] += weights
        self.previous = (first, width)
        if alignment is not None:
            alignment[:, first : first + width] = weights

    def attend(self, values: Tensor, out: Tensor) -> None:
        """``out`` ``(B, N)``: the last step's weights applied to ``values`` ``(B, T_in, N)``."""
        if self.previous is None:  # every item's own window: the full-length weights
            torch.bmm(self.weights[:, None], values, out=out[:, None])
            return
        first, width = self.previous
        weights = self.buffers(width)[-1]
        torch.bmm(weights[:, None], values[:, first : first + width], out=out[:, None])

    def buffers(self, width: int) -> tuple[Tensor, ...]:
        """The step buffers' first ``width`` window frames (narrower only near the end)."""
        if width not in self._buffers:
            self._buffers[width] = (
                self.patches[0][:, :, :width],
                self.patches[1][:, :width],
                self.hidden[:, :width],
                self.energies[:, :width],
                self.window_weights[:, :width],
            )
        return self._buffers[width]

    def each_own(self, query: Tensor, step: int, context: Tensor, alignment: Tensor | None) -> None:
        """A step where the items' windows start at different frames: ``forward``'s."""
        if self.gathered is None:
            self.gathered = self.attention.windowed(
                DeferredRows(self.keys), DeferredRows(self.memory)
            )
        values, weights, state = self.attention(
            query,
            self.memory,
            self.gathered,
            AttentionState(self.weights, self.cumulative),
            step,
            self.lengths,
        )
        context.copy_(values)
        self.weights.copy_(weights)
        self.cumulative.copy_(state.cumulative)
        self.previous = None  # every weight written
        if alignment is not None:
            alignment.copy_(weights)
