"""The ``Attention`` contract: one decoder step of attention, its state passed explicitly."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, NamedTuple

from torch import Tensor, nn

from cospeech.models.tacotron2.attention.run import AttentionRun, StepwiseRun
from cospeech.parts import Part
from cospeech.registry import Registry

__all__ = ["ATTENTIONS", "Attention", "AttentionState"]


class AttentionState(NamedTuple):
    """What one decoder step passes to the next.

    Attributes:
        weights: ``(B, T_in)`` the previous step's attention weights.
        cumulative: ``(B, T_in)`` their running sum.
        extra: A variant's own state (e.g. forward attention's transition probability), or None.
    """

    weights: Tensor
    cumulative: Tensor
    extra: Tensor | None = None


class Attention(Part, nn.Module, ABC):
    """Attention over encoder memory for one decoder step.

    Parameters are the only tensors kept on the module: the state goes in and out of
    :meth:`forward`. Call :meth:`process_memory` once per sequence and :meth:`init_state` once,
    then :meth:`forward` at every step (or, for inference, :meth:`inference_run` once). Weights
    sum to 1 over the positions a variant allows and are 0 elsewhere (always 0 on padding); an
    item of a padded batch gets what it gets alone.
    """

    def process_memory(self, memory: Tensor) -> Any:
        """``(B, T_in, D)`` -> whatever :meth:`forward` reads as ``processed_memory``.

        Usually a tensor; a variant may return its own per-sequence object.
        """
        return memory

    def init_state(self, memory: Tensor, lengths: Tensor) -> AttentionState:
        """The state before the first step (zero weights)."""
        zeros = memory.new_zeros(memory.shape[:2])
        return AttentionState(zeros, zeros)

    def inference_run(self, memory: Tensor, lengths: Tensor) -> AttentionRun:
        """This attention over one sequence as free-running inference steps it (no autograd).

        The default calls :meth:`forward` step by step; a variant may override it with a run
        that writes into buffers allocated once. It must give :meth:`forward`'s results.

        Args:
            memory: ``(B, T_in, D)`` encoder outputs.
            lengths: ``(B,)`` valid frames.
        """
        return StepwiseRun(self, memory, lengths)

    @abstractmethod
    def forward(
        self,
        query: Tensor,
        memory: Tensor,
        processed_memory: Any,
        state: AttentionState,
        step: int,
        lengths: Tensor,
    ) -> tuple[Tensor, Tensor, AttentionState]:
        """One step.

        Args:
            query: ``(B, Q)`` the attention RNN's output.
            memory: ``(B, T_in, D)`` encoder outputs.
            processed_memory: From :meth:`process_memory`.
            state: From :meth:`init_state` or the previous step.
            step: Zero-based decoder step.
            lengths: ``(B,)`` valid encoder frames per item.

        Returns:
            ``(context (B, D), weights (B, T_in), new state)``.
        """


ATTENTIONS: Registry[Attention] = Registry("attention", Attention)
