"""Inference-time fusion of an ``nn.LSTMCell``: one matrix product per step.

``nn.LSTMCell`` on the CPU multiplies the input and the hidden state by two weight matrices and
adds two biases; at batch sizes of one to a few, each product is a memory-bound matrix-vector
product with its own overhead. Concatenating ``[W_ih | W_hh]`` once per generation call, stored
transposed so the product reads it row by row, makes the step one ``addmm`` and the gate
arithmetic; measured on a 2-core CPU this halves a 1024-unit cell's time (see
``benchmarks/bench_decoder.py``). The result equals ``nn.LSTMCell``'s up to the order of
floating-point summation.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import torch
from torch import Tensor, nn

__all__ = ["FusedLSTMCell"]


@dataclass(frozen=True)
class FusedLSTMCell:
    """The weights of an ``nn.LSTMCell`` laid out for one product per step (no autograd).

    Args:
        weight: ``(input_size + hidden_size, 4 * hidden_size)``, ``[W_ih | W_hh]`` transposed.
        bias: ``(4 * hidden_size,)``, ``b_ih + b_hh``.
    """

    weight: Tensor
    bias: Tensor

    @classmethod
    @torch.no_grad()
    def of(cls, cell: nn.LSTMCell) -> FusedLSTMCell:
        """Fuses ``cell``'s current parameters (a copy: rebuild after training steps)."""
        weight = torch.cat([cell.weight_ih, cell.weight_hh], 1).t().contiguous()
        bias = cell.bias_ih + cell.bias_hh if cell.bias else weight.new_zeros(weight.shape[1])
        return cls(weight, bias)

    def __call__(
        self, inputs: Sequence[Tensor], state: tuple[Tensor, Tensor]
    ) -> tuple[Tensor, Tensor]:
        """``nn.LSTMCell(torch.cat(inputs, -1), state)``.

        Args:
            inputs: Tensors ``(B, *)`` whose concatenation is the cell's input.
            state: ``(h, c)``, each ``(B, hidden_size)``.
        """
        h, c = state
        gates = torch.addmm(self.bias, torch.cat([*inputs, h], -1), self.weight)
        i, f, g, o = gates.chunk(4, -1)  # nn.LSTMCell's gate order
        c = torch.sigmoid(f) * c + torch.sigmoid(i) * torch.tanh(g)
        return torch.sigmoid(o) * torch.tanh(c), c
