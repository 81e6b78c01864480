"""Inference cells whose context columns are applied to the memory once, not per step.

The decoder's cells read the attention context ``c_t = sum_j w_tj m_j`` (512 columns of each
cell's weights, 8 MB apiece in fp32 at the preset's size). Their share of the gates is linear in
it: ``W_c c_t + b = sum_j w_tj (W_c m_j + b)`` (the weights sum to one), so with the memory's
projection ``W_c m_j + b`` computed for every frame once per sequence, a step applies its
attention weights to the projected rows of its window (61 rows) instead of reading ``W_c``.
At batch one, where a step is bound by reading the cells' weights, that is a fifth less to read (the
timings: ``benchmarks/RESULTS.md``, "Measurements behind the code"). With many rows per step the
product is bound by arithmetic instead and the projection would cost more than it saves, so
only cells laid out for one row split (:meth:`Splittable.split_context`). The projections
hold ``T_in x 8H`` numbers per item (0.6 GB in fp32 for a 10-minute clip at the preset's size).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import torch
from torch import Tensor

from cospeech.execution.gates import GateBuffer

__all__ = ["ContextSplit", "FusedContextSplit", "Splittable"]


class ContextSplit(Protocol):
    """A cell over an input ``[before | context | after]`` with the context taken out.

    Steps take ``[before | after]`` side by side; the context's share of the gates (the bias
    included) comes from the memory's projection (:func:`projected` of :attr:`bias` and
    :attr:`context`), weighted by the attention, in the gate buffer.
    """

    bias: Tensor
    """``(4H,)``: the share of a zero context (the first step's)."""

    context: Tensor
    """``(D, 4H)``: the context's columns of the weight, transposed, in float."""

    def advance(self, x: Tensor, c: Tensor, h: Tensor, gates: GateBuffer) -> None:
        """One step, the context's share already in ``gates.all``.

        Args:
            x: ``(B, K1 + K2)`` the inputs before and after the context (the previous hidden
                state last; ``h`` may be a view of it: it is read first).
            c: ``(B, H)`` the cell state, updated in place.
            h: ``(B, H)`` where the new hidden state goes.
            gates: The cell's gate buffer.
        """
        ...


@runtime_checkable
class Splittable(Protocol):
    """An inference cell that can take a context block out of its input."""

    def split_context(self, start: int, stop: int) -> ContextSplit | None:
        """Input columns ``start:stop`` as the context, or None where splitting does not pay."""
        ...


def projected(bias: Tensor, memory: Tensor, context: Tensor) -> Tensor:
    """``memory @ context + bias``: ``(B, T_in, D)`` by ``(D, 4H)`` -> ``(B, T_in, 4H)``.

    Each frame's share of a split cell's gates (:attr:`ContextSplit.context`, ``bias``).
    """
    flat = torch.addmm(bias, memory.reshape(-1, memory.shape[-1]), context)
    return flat.view(*memory.shape[:2], -1)


@dataclass(frozen=True)
class FusedContextSplit:
    """A fused fp32 cell's transposed weight without its context rows.

    Args:
        rest: ``(K1 + K2, 4H)`` the rows of the inputs before and after the context, side by
            side: a copy, so that a step is one product; the two row blocks around the context
            as views took two (slower at batch one).
        context: ``(D, 4H)`` the context's rows.
        bias: ``(4H,)``.
    """

    rest: Tensor
    context: Tensor
    bias: Tensor

    @classmethod
    def of(cls, weight: Tensor, bias: Tensor, start: int, stop: int) -> FusedContextSplit:
        """From a transposed weight ``(K, 4H)``: its rows ``start:stop`` are the context's."""
        rest = torch.cat([weight[:start], weight[stop:]])
        return cls(rest, weight[start:stop], bias)

    def advance(self, x: Tensor, c: Tensor, h: Tensor, gates: GateBuffer) -> None:  # noqa: D102
        gates.all.addmm_(x, self.rest)
        gates.finish(c, h)
