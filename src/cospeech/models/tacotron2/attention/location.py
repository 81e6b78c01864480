"""Additive attention: content-based, location-sensitive (Tacotron2) and locality-constrained."""

from __future__ import annotations

from typing import Any

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from cospeech.execution.deferred import DeferredRows
from cospeech.models.tacotron2.attention.base import ATTENTIONS, Attention, AttentionState
from cospeech.models.tacotron2.attention.sliding import SlidingWindowRun
from cospeech.models.tacotron2.attention.window import WindowedMemory, WindowSource, window_bounds
from cospeech.nn.masks import length_mask

__all__ = [
    "ContentAttention",
    "LocalityConstrainedAttention",
    "LocationSensitiveAttention",
]


@ATTENTIONS.register("content")
class ContentAttention(Attention):
    """Bahdanau's additive attention: ``v . tanh(W q + V m)`` over all valid frames.

    Args:
        query_dim: Size of the query (the attention RNN's output).
        memory_dim: Size of the encoder outputs.
        attention_dim: Size of the hidden layer (128 in the preset).
    """

    @classmethod
    def example_args(cls) -> dict[str, Any]:  # noqa: D102
        return {"attention_dim": 8}

    def __init__(self, query_dim: int, memory_dim: int, attention_dim: int = 128) -> None:
        super().__init__()
        self.query = nn.Linear(query_dim, attention_dim, bias=False)
        self.memory = nn.Linear(memory_dim, attention_dim, bias=False)
        self.v = nn.Linear(attention_dim, 1, bias=False)

    # Any, not Tensor: a subclass may process the memory into its own per-sequence object.
    def process_memory(self, memory: Tensor) -> Any:  # noqa: D102
        return self.memory(memory)

    def location_term(self, state: AttentionState) -> Tensor | float:
        """``(B, T_in, A)`` added inside the tanh (none for pure content attention)."""
        return 0.0

    def allowed(self, lengths: Tensor, step: int, max_len: int) -> Tensor:
        """``(B, T_in)`` True where attention may go: the valid frames."""
        return length_mask(lengths, max_len)

    def forward(  # noqa: D102
        self,
        query: Tensor,
        memory: Tensor,
        processed_memory: Any,
        state: AttentionState,
        step: int,
        lengths: Tensor,
    ) -> tuple[Tensor, Tensor, AttentionState]:
        hidden = self.query(query)[:, None, :] + self.location_term(state) + processed_memory
        energies = self.v(torch.tanh(hidden)).squeeze(-1)
        energies = energies.masked_fill(~self.allowed(lengths, step, memory.shape[1]), -torch.inf)
        weights = F.softmax(energies, dim=1)
        context = torch.bmm(weights[:, None, :], memory).squeeze(1)
        return context, weights, AttentionState(weights, state.cumulative + weights)


@ATTENTIONS.register("location_sensitive")
class LocationSensitiveAttention(ContentAttention):
    """Tacotron2's attention: content plus convolved previous and cumulative weights.

    Args:
        query_dim: Size of the query.
        memory_dim: Size of the encoder outputs.
        attention_dim: Hidden size (128 in the preset).
        n_filters: Location convolution filters (32).
        kernel_size: Location convolution width (31).
    """

    @classmethod
    def example_args(cls) -> dict[str, Any]:  # noqa: D102
        return {**super().example_args(), "n_filters": 4, "kernel_size": 7}

    def __init__(
        self,
        query_dim: int,
        memory_dim: int,
        attention_dim: int = 128,
        n_filters: int = 32,
        kernel_size: int = 31,
    ) -> None:
        super().__init__(query_dim, memory_dim, attention_dim)
        if kernel_size % 2 != 1:
            raise ValueError(f"the location kernel must have an odd size, got {kernel_size}")
        self.halo = kernel_size // 2
        self.location_conv = nn.Conv1d(2, n_filters, kernel_size, padding=self.halo, bias=False)
        self.location_dense = nn.Linear(n_filters, attention_dim, bias=False)

    def location_term(self, state: AttentionState) -> Tensor:  # noqa: D102
        stacked = torch.stack([state.weights, state.cumulative], dim=1)  # (B, 2, T_in)
        return self.location_dense(self.location_conv(stacked).transpose(1, 2))


@ATTENTIONS.register("locality_constrained")
class LocalityConstrainedAttention(LocationSensitiveAttention):
    """Location-sensitive attention restricted to encoder frames ``[t - W, t + W]`` (the preset).

    The window of decoder step ``t`` is ``[min(max(t - W, 0), L - 1), min(t + W, L - 1)]`` for an
    item of ``L`` valid frames, as the seed computes it: past the end it shrinks onto the last
    frames. Energies, the location convolution (with its halo, zero outside the sequence) and the
    context are computed on the window only, so a step costs O(W), not O(T_in).

    Args:
        query_dim: Size of the query.
        memory_dim: Size of the encoder outputs.
        attention_dim: Hidden size (128).
        n_filters: Location filters (32).
        kernel_size: Location kernel (31).
        window: ``W``, frames each side (30 in the preset).
    """

    @classmethod
    def example_args(cls) -> dict[str, Any]:  # noqa: D102
        return {**super().example_args(), "window": 5}

    def __init__(
        self,
        query_dim: int,
        memory_dim: int,
        attention_dim: int = 128,
        n_filters: int = 32,
        kernel_size: int = 31,
        window: int = 30,
    ) -> None:
        super().__init__(query_dim, memory_dim, attention_dim, n_filters, kernel_size)
        self.window = window

    @property
    def ahead(self) -> int:
        """Encoder frames the window reaches past the step (``W``: symmetric)."""
        return self.window

    def process_memory(self, memory: Tensor) -> WindowedMemory:
        """The processed memory and the memory, which each step reads its window of.

        In training their gradients are summed in one buffer each
        (:class:`~cospeech.execution.deferred.DeferredRows`), not one source-sized gradient per
        step.
        The windows' indices are computed for many steps at once
        (:class:`~cospeech.models.tacotron2.attention.window.WindowedMemory`).
        """
        return self.windowed(DeferredRows(self.memory(memory)), DeferredRows(memory))

    def windowed(self, keys: WindowSource, values: WindowSource) -> WindowedMemory:
        """A sequence's :class:`WindowedMemory` over its ``keys`` and ``values`` sources."""
        return WindowedMemory(
            keys, values, self.location_kernel(), self.window, self.halo, ahead=self.ahead
        )

    def inference_run(self, memory: Tensor, lengths: Tensor) -> SlidingWindowRun:
        """The window slid along buffers allocated once per sequence (no autograd)."""
        return SlidingWindowRun(self, memory, lengths)

    def location_kernel(self) -> Tensor:
        """``(2 * kernel_size, A)``: the location convolution then its dense layer, one matrix.

        Row ``c * kernel_size + k`` maps tap ``k`` of channel ``c`` (previous, cumulative
        weights). Both layers are linear, so the window's location features are one product of
        its patches with this (the same numbers up to rounding; no 32-channel intermediate).
        """
        conv = self.location_conv.weight  # (F, 2, K)
        kernel = torch.einsum("af,fck->cka", self.location_dense.weight, conv)
        return kernel.reshape(-1, kernel.shape[-1])

    def bounds(self, lengths: Tensor, step: int) -> tuple[Tensor, Tensor]:
        """``(first, last)`` allowed encoder frame of every item, ``(B,)`` each."""
        first, last = window_bounds(lengths.new_tensor([step]), lengths, self.window, self.ahead)
        return first[0], last[0]

    def allowed(self, lengths: Tensor, step: int, max_len: int) -> Tensor:  # noqa: D102
        # The masked full-length form of the window (what the seed computes); forward() slices.
        first, last = self.bounds(lengths, step)
        positions = torch.arange(max_len, device=lengths.device)[None, :]
        return (positions >= first[:, None]) & (positions <= last[:, None])

    def forward(  # noqa: D102
        self,
        query: Tensor,
        memory: Tensor,
        processed_memory: WindowedMemory,
        state: AttentionState,
        step: int,
        lengths: Tensor,
    ) -> tuple[Tensor, Tensor, AttentionState]:
        batch, max_len = state.weights.shape
        at = processed_memory.at(step, lengths, max_len, state.weights.dtype)
        keys, values = at.read(processed_memory.keys), at.read(processed_memory.values)
        # Each window frame's patch of previous and cumulative weights: (B, width, 2 * K).
        patches = at.around(state.weights, state.cumulative).unfold(2, 2 * self.halo + 1, 1)
        patches = patches.transpose(1, 2).reshape(*keys.shape[:2], -1)
        kernel = processed_memory.kernel
        hidden = torch.baddbmm(keys, patches, kernel.expand(batch, *kernel.shape))
        hidden = hidden + self.query(query)[:, None, :]
        # Every window holds at least one allowed frame, so the blocked ones get exactly 0.
        energies = torch.matmul(torch.tanh(hidden), self.v.weight[0]) + at.blocked
        window_weights = F.softmax(energies, dim=1)
        context = torch.bmm(window_weights[:, None, :], values).squeeze(1)
        weights = at.spread(window_weights, max_len)
        return context, weights, AttentionState(weights, state.cumulative + weights)


@ATTENTIONS.register("locality_lookahead")
class LookaheadLocalityAttention(LocalityConstrainedAttention):
    """:class:`LocalityConstrainedAttention` over ``[t - W, t + A]``: a bounded look-ahead.

    Step ``t`` reads no encoder frame past ``t + A``, so a streaming decoder can take it as soon
    as the encoder has given that frame (the ``realtime`` recipe: ``A`` = 1). At ``A = W`` it is
    the preset's window.

    Args:
        query_dim: Size of the query.
        memory_dim: Size of the encoder outputs.
        attention_dim: Hidden size.
        n_filters: Location filters.
        kernel_size: Location kernel.
        window: ``W``, frames behind the step.
        lookahead: ``A``, frames ahead of it (0: none).
    """

    @classmethod
    def example_args(cls) -> dict[str, Any]:
        return {**super().example_args(), "lookahead": 2}

    def __init__(
        self,
        query_dim: int,
        memory_dim: int,
        attention_dim: int = 128,
        n_filters: int = 32,
        kernel_size: int = 31,
        window: int = 30,
        lookahead: int = 1,
    ) -> None:
        super().__init__(query_dim, memory_dim, attention_dim, n_filters, kernel_size, window)
        if isinstance(lookahead, bool) or not isinstance(lookahead, int) or lookahead < 0:
            raise ValueError(f"lookahead must be a whole number of frames >= 0, got {lookahead!r}")
        self.lookahead = lookahead

    @property
    def ahead(self) -> int:
        return self.lookahead
