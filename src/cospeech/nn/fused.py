"""Inference-time fusion of an ``nn.LSTMCell``: one matrix product per step.

``nn.LSTMCell`` on the CPU multiplies the input and the hidden state by two weight matrices and
adds two biases; at batch sizes of one to a few, each product is a memory-bound matrix-vector
product with its own overhead. Concatenating ``[W_ih | W_hh]`` once per generation call, laid
out for the batch size, makes the step one ``addmm`` and the gate arithmetic (see
``benchmarks/bench_decoder.py`` and ``bench_generate.py``). The result equals
``nn.LSTMCell``'s up to the order of floating-point summation.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import torch
from torch import Tensor, nn

__all__ = ["CellRun", "FusedLSTMCell", "concatenated", "lstm_gates"]


class CellRun(Protocol):
    """How the decoder runs an LSTM cell over one sequence.

    :class:`FusedLSTMCell` at inference, ``cospeech.nn.deferred.DeferredLSTMCell`` in training.
    """

    def project(self, first: Tensor) -> Tensor:
        """The first input block as :meth:`__call__` takes it (possibly already multiplied)."""
        ...

    def __call__(
        self, inputs: Sequence[Tensor], state: tuple[Tensor, Tensor]
    ) -> tuple[Tensor, Tensor]:
        """``(h, c)`` after one step on the concatenated ``inputs``."""
        ...


def lstm_gates(gates: Tensor, c: Tensor) -> tuple[Tensor, Tensor]:
    """``(h, c)`` from an LSTM cell's pre-activation ``gates`` ``(B, 4H)`` (nn.LSTMCell's order)."""
    i, f, g, o = gates.chunk(4, -1)
    c = torch.sigmoid(f) * c + torch.sigmoid(i) * torch.tanh(g)
    return torch.sigmoid(o) * torch.tanh(c), c


def concatenated(cell: nn.LSTMCell, first_input: int = 0) -> tuple[Tensor, Tensor]:
    """``([W_ih | W_hh] (4H, K), b_ih + b_hh (4H,))`` of a cell, a copy without autograd.

    ``first_input`` leaves out the input columns before it.
    """
    with torch.no_grad():
        weight = torch.cat([cell.weight_ih[:, first_input:], cell.weight_hh], 1)
        bias = cell.bias_ih + cell.bias_hh if cell.bias else weight.new_zeros(weight.shape[0])
    return weight, bias


@dataclass(frozen=True)
class FusedLSTMCell:
    """The weights of an ``nn.LSTMCell`` laid out for one product per step (no autograd).

    The layout depends on the batch size it is built for, as MKL's products are fastest that
    way on the CPU (measured, 2 cores, 2560 x 4096): for one row, a matrix-vector product reading
    ``[W_ih | W_hh]`` transposed (1.6 ms vs 2.2 ms untransposed); for several rows, the weights
    as the left operand, ``gates^T = W x^T`` (4 rows: 2.7 ms vs 5.4 ms for ``x W^T``; 40 rows:
    6.6 ms vs 9.7 ms). Any batch size works with either layout.

    Args:
        weight: ``[W_ih | W_hh]``: ``(input + hidden, 4 * hidden)`` when ``rows`` is False (one
            row per call), else ``(4 * hidden, input + hidden)``.
        bias: ``b_ih + b_hh``: ``(4 * hidden,)``, or ``(4 * hidden, 1)`` when ``rows``.
        rows: Whether the product runs weights-first (several rows per call).
    """

    weight: Tensor
    bias: Tensor
    rows: bool = False

    @classmethod
    @torch.no_grad()
    def of(cls, cell: nn.LSTMCell, batch_size: int = 1) -> FusedLSTMCell:
        """Fuses ``cell``'s current parameters (a copy: rebuild after training steps)."""
        weight, bias = concatenated(cell)
        if batch_size > 1:
            return cls(weight.contiguous(), bias[:, None].contiguous(), rows=True)
        return cls(weight.t().contiguous(), bias)

    def project(self, first: Tensor) -> Tensor:
        """The first input block as it is: the fused product takes the raw inputs."""
        return first

    def __call__(
        self, inputs: Sequence[Tensor], state: tuple[Tensor, Tensor]
    ) -> tuple[Tensor, Tensor]:
        """``nn.LSTMCell(torch.cat(inputs, -1), state)``.

        Args:
            inputs: Tensors ``(B, *)`` whose concatenation is the cell's input.
            state: ``(h, c)``, each ``(B, hidden_size)``.
        """
        h, c = state
        x = torch.cat([*inputs, h], -1)
        if self.rows:
            gates = torch.addmm(self.bias, self.weight, x.t()).t()
        else:
            gates = torch.addmm(self.bias, x, self.weight)
        return lstm_gates(gates, c)
