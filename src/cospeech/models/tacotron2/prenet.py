"""The Tacotron2 prenet, and how the decoder's free run steps it into buffers of its own.

At batch one a step's prenet is two small products whose weights are out of the cores' caches
by then (the cells stream 55 MB a step); the module's call also allocates every layer's output.
:meth:`Prenet.inference_run` writes each layer into a buffer allocated once per sequence, the
last into the row the attention cell reads (:mod:`cospeech.models.tacotron2.free_run`).
"""

from __future__ import annotations

import itertools
from typing import Protocol

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from cospeech.execution.dropout import keep_mask
from cospeech.execution.product import LinearRun, linear_run

__all__ = ["Prenet", "PrenetRun"]


class PrenetRun(Protocol):
    """A prenet as one sequence's steps run it."""

    def __call__(
        self, x: Tensor, out: Tensor, dropout: bool, generator: torch.Generator | None
    ) -> None:
        """``out`` ``(B, sizes[-1])`` = the prenet of ``x`` ``(B, in_dim)``.

        Args:
            x: The previous output frame.
            out: Where the result goes.
            dropout: Apply the dropout.
            generator: Its random source.
        """
        ...


class Prenet(nn.Module):
    """Linear layers without bias, each followed by ReLU and dropout.

    Whether the dropout is applied is the caller's choice per call: the seed applies it always,
    at inference too, which is what makes its output vary from run to run.

    Args:
        in_dim: Input size.
        sizes: Output size of each layer.
        p: Dropout probability (0.5).
    """

    def __init__(self, in_dim: int, sizes: list[int], p: float = 0.5) -> None:
        super().__init__()
        dims = [in_dim, *sizes]
        self.layers = nn.ModuleList(
            nn.Linear(a, b, bias=False) for a, b in itertools.pairwise(dims)
        )
        self.p = p

    def forward(self, x: Tensor, dropout: bool, generator: torch.Generator | None = None) -> Tensor:
        """``(..., in_dim)`` -> ``(..., sizes[-1])``."""
        for layer in self.layers:
            x = F.relu(layer(x))
            if dropout and self.p > 0:
                keep = keep_mask(x, 1 - self.p, generator)
                x = x * keep / (1 - self.p)
        return x

    def inference_run(self, rows: int, like: Tensor) -> PrenetRun:
        """Its steps for a sequence of ``rows`` rows (``like``: a tensor of their dtype and device).

        A subclass with a ``forward`` of its own, or layers other than ``nn.Linear`` (int8
        ones), are called as they are.
        """
        layers = [layer for layer in self.layers if isinstance(layer, nn.Linear)]
        if type(self).forward is not Prenet.forward or len(layers) < len(self.layers):
            return _ModulePrenet(self)
        return _BufferedPrenet(layers, self.p, rows, like)


class _ModulePrenet:
    """Any prenet module: called, its output copied."""

    def __init__(self, prenet: nn.Module) -> None:
        self.prenet = prenet

    def __call__(
        self, x: Tensor, out: Tensor, dropout: bool, generator: torch.Generator | None
    ) -> None:
        out.copy_(self.prenet(x, dropout, generator))


class _BufferedPrenet:
    """:meth:`Prenet.forward`'s operations, each layer written into its own buffer.

    The same dropout masks, drawn in the same order; products as
    :func:`~cospeech.execution.product.linear_run` runs them (equal to ``F.linear`` to rounding).
    """

    def __init__(self, layers: list[nn.Linear], p: float, rows: int, like: Tensor) -> None:
        self.layers: list[LinearRun] = [linear_run(layer, rows) for layer in layers]
        self.hidden = [like.new_empty(rows, layer.out_features) for layer in layers[:-1]]
        self.p = p

    def __call__(
        self, x: Tensor, out: Tensor, dropout: bool, generator: torch.Generator | None
    ) -> None:
        for layer, into in zip(self.layers, [*self.hidden, out], strict=True):
            x = torch.relu_(layer(x, into))
            if dropout and self.p > 0:
                keep = keep_mask(x, 1 - self.p, generator)
                x.mul_(keep).div_(1 - self.p)
