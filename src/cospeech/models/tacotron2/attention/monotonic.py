"""Monotonic attention: forward attention with a transition agent, and stepwise monotonic."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from cospeech.models.tacotron2.attention.base import ATTENTIONS, AttentionState
from cospeech.models.tacotron2.attention.location import (
    ContentAttention,
    LocationSensitiveAttention,
)
from cospeech.nn.masks import length_mask

__all__ = ["ForwardAttention", "StepwiseMonotonicAttention"]


def _first_frame(memory: Tensor) -> Tensor:
    weights = memory.new_zeros(memory.shape[:2])
    weights[:, 0] = 1.0
    return weights


def _shift(weights: Tensor) -> Tensor:
    """Each frame's weight moved one frame later (the first gets 0)."""
    return F.pad(weights[:, :-1], (1, 0))


@ATTENTIONS.register("forward")
class ForwardAttention(LocationSensitiveAttention):
    """Forward attention with a transition agent (Zhang, Ling & Dai, 2018).

    The alignment can only stay or advance by one frame per step:
    ``a_t(n) ~ (u a_{t-1}(n) + (1 - u) a_{t-1}(n - 1)) * y_t(n)``, where ``y_t`` is the
    location-sensitive attention's distribution and ``1 - u`` the transition agent's "move"
    probability, predicted from the query and the context (a state carried to the next step).
    It starts on the first frame.

    Args:
        query_dim: Size of the query; memory_dim: of the encoder outputs.
        attention_dim: Hidden size (128); n_filters: location filters (32); kernel_size: (31).
    """

    def __init__(
        self,
        query_dim: int,
        memory_dim: int,
        attention_dim: int = 128,
        n_filters: int = 32,
        kernel_size: int = 31,
    ) -> None:
        super().__init__(query_dim, memory_dim, attention_dim, n_filters, kernel_size)
        self.transition = nn.Linear(query_dim + memory_dim, 1)

    def init_state(self, memory: Tensor, lengths: Tensor) -> AttentionState:  # noqa: D102
        first = _first_frame(memory)
        return AttentionState(first, first, memory.new_full((memory.shape[0], 1), 0.5))

    def forward(  # noqa: D102
        self,
        query: Tensor,
        memory: Tensor,
        processed_memory: Tensor,
        state: AttentionState,
        step: int,
        lengths: Tensor,
    ) -> tuple[Tensor, Tensor, AttentionState]:
        _, distribution, _ = super().forward(query, memory, processed_memory, state, step, lengths)
        stay = state.extra if state.extra is not None else torch.full_like(distribution[:, :1], 0.5)
        prior = stay * state.weights + (1 - stay) * _shift(state.weights)
        weights = prior * distribution * length_mask(lengths, memory.shape[1])
        total = weights.sum(dim=1, keepdim=True)
        # If the product underflows, fall back on the prior alone rather than divide by zero.
        weights = torch.where(
            total > 1e-30, weights / total.clamp_min(1e-30), prior / prior.sum(1, keepdim=True)
        )
        context = torch.bmm(weights[:, None, :], memory).squeeze(1)
        stay_next = torch.sigmoid(self.transition(torch.cat([query, context], -1)))
        return context, weights, AttentionState(weights, state.cumulative + weights, stay_next)


@ATTENTIONS.register("stepwise_monotonic")
class StepwiseMonotonicAttention(ContentAttention):
    """Stepwise monotonic attention (He, Deng & He, 2019).

    At each step the alignment stays on its frame with probability ``p = sigmoid(energy)`` or
    moves to the next. Training uses the expected (soft) alignment
    ``a_t(n) = a_{t-1}(n) p(n) + a_{t-1}(n - 1) (1 - p(n - 1))``; evaluation moves a hard
    alignment when ``p < 0.5``. The last valid frame always stays.

    Args:
        query_dim: Size of the query; memory_dim: of the encoder outputs.
        attention_dim: Hidden size of the energy (128).
        noise_std: Gaussian noise on the energies in training, which the paper uses to push the
            probabilities towards 0 or 1 (0: off).
        initial_bias: Initial energy offset (negative: moving is likelier at first).
    """

    def __init__(
        self,
        query_dim: int,
        memory_dim: int,
        attention_dim: int = 128,
        noise_std: float = 0.0,
        initial_bias: float = -1.0,
    ) -> None:
        super().__init__(query_dim, memory_dim, attention_dim)
        self.bias = nn.Parameter(torch.tensor(float(initial_bias)))
        self.noise_std = noise_std

    def init_state(self, memory: Tensor, lengths: Tensor) -> AttentionState:  # noqa: D102
        first = _first_frame(memory)
        return AttentionState(first, first)

    def forward(  # noqa: D102
        self,
        query: Tensor,
        memory: Tensor,
        processed_memory: Tensor,
        state: AttentionState,
        step: int,
        lengths: Tensor,
    ) -> tuple[Tensor, Tensor, AttentionState]:
        energy = (
            self.v(torch.tanh(self.query(query)[:, None, :] + processed_memory)).squeeze(-1)
            + self.bias
        )
        if self.training and self.noise_std > 0:
            energy = energy + self.noise_std * torch.randn_like(energy)
        stay = torch.sigmoid(energy)
        positions = torch.arange(memory.shape[1], device=memory.device)[None, :]
        last = (lengths - 1)[:, None]
        stay = torch.where(positions >= last, torch.ones_like(stay), stay)  # the end holds
        valid = positions <= last
        if self.training:
            weights = (state.weights * stay + _shift(state.weights * (1 - stay))) * valid
        else:
            current = state.weights.argmax(dim=1, keepdim=True)
            move = (stay.gather(1, current) < 0.5) & (current < last)
            weights = F.one_hot((current + move.long()).squeeze(1), memory.shape[1]).to(
                memory.dtype
            )
        context = torch.bmm(weights[:, None, :], memory).squeeze(1)
        return context, weights, AttentionState(weights, state.cumulative + weights)
