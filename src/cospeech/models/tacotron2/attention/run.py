"""How free-running inference runs an attention: one object per sequence, stepping in place.

:meth:`~cospeech.models.tacotron2.attention.Attention.inference_run` builds it once per sequence;
the decoder's free run (:mod:`cospeech.models.tacotron2.free_run`) then calls it at every step with
the query and the buffers the step writes into. The default, :class:`StepwiseRun`, calls the
attention's ``forward`` and keeps its state; a variant may return a run of its own that keeps its
state in buffers allocated once (the locality attention's
:class:`~cospeech.models.tacotron2.attention.sliding.SlidingWindowRun`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol, runtime_checkable

from torch import Tensor

if TYPE_CHECKING:
    from cospeech.models.tacotron2.attention.base import Attention

__all__ = ["AttentionRun", "StepwiseRun", "WeightedRun"]


class AttentionRun(Protocol):
    """One sequence's attention as free-running inference steps it."""

    def __call__(self, query: Tensor, step: int, context: Tensor, alignment: Tensor | None) -> None:
        """Step ``step`` (steps come in order from 0).

        Args:
            query: ``(B, Q)`` the attention RNN's output.
            step: Zero-based decoder step.
            context: ``(B, D)`` where the step's context goes.
            alignment: ``(B, T_in)`` zeros where the step's weights go, or None.
        """
        ...


@runtime_checkable
class WeightedRun(AttentionRun, Protocol):
    """A run that can apply its last step's weights to other per-frame values cheaply.

    The decoder's free run then takes the cells' share of the context from their projection of
    the memory (:class:`~cospeech.execution.context_split.ContextSplit`).
    """

    def attend(self, values: Tensor, out: Tensor) -> None:
        """``out`` ``(B, N)`` = the last step's weights applied to ``values`` ``(B, T_in, N)``."""
        ...


class StepwiseRun:
    """Any attention, one ``forward`` call per step.

    Args:
        attention: The attention.
        memory: ``(B, T_in, D)`` encoder outputs.
        lengths: ``(B,)`` valid frames.
    """

    def __init__(self, attention: Attention, memory: Tensor, lengths: Tensor) -> None:
        self.attention, self.memory, self.lengths = attention, memory, lengths
        self.processed = attention.process_memory(memory)
        self.state = attention.init_state(memory, lengths)

    def __call__(  # noqa: D102
        self, query: Tensor, step: int, context: Tensor, alignment: Tensor | None
    ) -> None:
        values, weights, self.state = self.attention(
            query, self.memory, self.processed, self.state, step, self.lengths
        )
        context.copy_(values)
        if alignment is not None:
            alignment.copy_(weights)
