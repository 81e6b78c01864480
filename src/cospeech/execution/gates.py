"""An LSTM cell's gates stepped in place, in a buffer allocated once per sequence."""

from __future__ import annotations

import torch
from torch import Tensor

__all__ = ["GateBuffer"]


class GateBuffer:
    """An LSTM cell's pre-activation gates ``(B, 4H)``, with their views.

    Gates in :func:`~cospeech.execution.fused.ifog` order. Allocated once per sequence, so a step's
    gate arithmetic makes no tensors: the same operations as
    :func:`~cospeech.execution.fused.ifog_gates` (bitwise the same results), written in place.

    Args:
        batch: ``B``; hidden: ``H``; like: a tensor of the dtype and device to use.
    """

    def __init__(self, batch: int, hidden: int, like: Tensor) -> None:
        self.all = like.new_empty(batch, 4 * hidden)
        self.views = self.split(self.all)
        self.scratch = like.new_empty(batch, hidden)

    @staticmethod
    def split(gates: Tensor) -> tuple[Tensor, Tensor, Tensor, Tensor, Tensor]:
        """``(sigmoid gates, i, f, o, g)``: views of ``(B, 4H)`` gates in ``i, f, o, g`` order."""
        hidden = gates.shape[1] // 4
        sigmoid = gates[:, : 3 * hidden]
        i, f, o = sigmoid.chunk(3, 1)
        return sigmoid, i, f, o, gates[:, 3 * hidden :]

    def finish(self, c: Tensor, h: Tensor, gates: Tensor | None = None) -> None:
        """``c`` updated in place and the new h written into ``h``, from the pre-activations.

        Args:
            c: ``(B, H)`` the cell state.
            h: ``(B, H)`` where the new hidden state goes.
            gates: ``(B, 4H)`` pre-activations (overwritten), or None for those in :attr:`all`.
                A product that cannot write into :attr:`all` hands its own output here rather
                than copying it (a copy a step adds up over thousands of steps).
        """
        sigmoid, i, f, o, g = self.views if gates is None else self.split(gates)
        torch.sigmoid(sigmoid, out=sigmoid)
        torch.tanh(g, out=g)
        c.mul_(f).addcmul_(i, g)
        torch.tanh(c, out=self.scratch)
        torch.mul(o, self.scratch, out=h)
