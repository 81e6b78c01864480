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
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import torch
from torch import Tensor, nn

from cospeech.execution.context_split import FusedContextSplit
from cospeech.execution.gates import GateBuffer
from cospeech.execution.product import FixedProduct

__all__ = [
    "CellRun",
    "Fusable",
    "FusedLSTMCell",
    "InferenceCell",
    "concatenated",
    "fused_run",
    "ifog",
    "ifog_gates",
    "lstm_gates",
]


class CellRun(Protocol):
    """How the decoder runs an LSTM cell over one sequence.

    :class:`FusedLSTMCell` at inference, ``cospeech.execution.deferred.DeferredLSTMCell`` in
    training.
    """

    def project(self, first: Tensor) -> Tensor:
        """The first input block as :meth:`__call__` takes it (possibly already multiplied)."""
        ...

    def __call__(
        self, inputs: Sequence[Tensor], state: tuple[Tensor, Tensor]
    ) -> tuple[Tensor, Tensor]:
        """``(h, c)`` after one step on the concatenated ``inputs``."""
        ...


class InferenceCell(CellRun, Protocol):
    """A :class:`CellRun` that can also step in place, into buffers allocated once per sequence.

    A decoder's free run (Tacotron2's: :mod:`cospeech.models.tacotron2.free_run`) uses
    :meth:`advance`: at batch one a step's small operations cost as much as their arithmetic,
    and allocating and viewing their results is a good part of that.
    """

    def advance(self, x: Tensor, c: Tensor, h: Tensor, gates: GateBuffer) -> None:
        """One step: ``c`` updated in place, the new hidden state written into ``h``.

        Args:
            x: ``(B, K)`` the concatenated input and previous hidden state (``h`` may be a
                view of its last columns: ``x`` is read before ``h`` is written).
            c: ``(B, H)`` the cell state.
            h: ``(B, H)`` where the new hidden state goes.
            gates: The sequence's gate buffer for this cell.
        """
        ...


def lstm_gates(gates: Tensor, c: Tensor) -> tuple[Tensor, Tensor]:
    """``(h, c)`` from an LSTM cell's pre-activation ``gates`` ``(B, 4H)`` (nn.LSTMCell's order)."""
    i, f, g, o = gates.chunk(4, -1)
    c = torch.sigmoid(f) * c + torch.sigmoid(i) * torch.tanh(g)
    return torch.sigmoid(o) * torch.tanh(c), c


_IFOG = (0, 1, 3, 2)  # nn.LSTMCell's gate blocks i, f, g, o, taken as i, f, o, g


def ifog(rows: Tensor) -> Tensor:
    """nn.LSTMCell's gate blocks ``[i, f, g, o]`` (along dim 0) reordered as ``[i, f, o, g]``.

    With the three sigmoid gates side by side, one ``sigmoid`` and one ``tanh`` cover all four
    (:func:`ifog_gates`): at batch one, each small operation costs about as much as its
    arithmetic.
    """
    blocks = rows.chunk(4, 0)
    return torch.cat([blocks[k] for k in _IFOG], 0)


def ifog_gates(gates: Tensor, c: Tensor) -> tuple[Tensor, Tensor]:
    """``(h, c)`` from pre-activation ``gates`` ``(B, 4H)`` in :func:`ifog` order."""
    hidden = c.shape[-1]
    i, f, o = torch.sigmoid(gates[:, : 3 * hidden]).chunk(3, 1)
    c = torch.addcmul(f * c, i, torch.tanh(gates[:, 3 * hidden :]))
    return o * torch.tanh(c), c


def concatenated(cell: nn.LSTMCell, first_input: int = 0) -> tuple[Tensor, Tensor]:
    """``([W_ih | W_hh] (4H, K), b_ih + b_hh (4H,))`` of a cell, a copy without autograd.

    ``first_input`` leaves out the input columns before it.
    """
    with torch.no_grad():
        weight = torch.cat([cell.weight_ih[:, first_input:], cell.weight_hh], 1)
    return weight, concatenated_bias(cell)


def concatenated_bias(cell: nn.LSTMCell) -> Tensor:
    """``b_ih + b_hh`` ``(4H,)`` of a cell (zeros without bias), a copy without autograd."""
    with torch.no_grad():
        if cell.bias:
            return cell.bias_ih + cell.bias_hh
        return cell.weight_hh.new_zeros(cell.weight_hh.shape[0])


def transposed_ifog(cell: nn.LSTMCell) -> tuple[Tensor, Tensor]:
    """``[W_ih | W_hh]`` in :func:`ifog` order, transposed ``(K, 4H)``, and its bias ``(4H,)``.

    A copy without autograd, written gate block by gate block: one copy of the weights where
    concatenating, reordering and transposing made three (each block's transpose made
    contiguous first, torch's blocked 2-D transpose: half the time, which a generation call
    without prebuilt cells pays per cell).
    """
    hidden, inputs = cell.hidden_size, cell.input_size
    with torch.no_grad():
        weight = cell.weight_hh.new_empty(inputs + hidden, 4 * hidden)
        for to, source in enumerate(_IFOG):
            rows, columns = (
                slice(source * hidden, (source + 1) * hidden),
                slice(to * hidden, (to + 1) * hidden),
            )
            weight[:inputs, columns] = cell.weight_ih[rows].t().contiguous()
            weight[inputs:, columns] = cell.weight_hh[rows].t().contiguous()
        bias = ifog(concatenated_bias(cell))
    return weight, bias


@dataclass(frozen=True)
class FusedLSTMCell:
    """The weights of an ``nn.LSTMCell`` laid out for one product per step (no autograd).

    ``[W_ih | W_hh]`` with its gate rows in :func:`ifog` order, stored the way the batch size
    it is built for multiplies fastest (:class:`~cospeech.execution.product.FixedProduct`: for one
    row on an Intel CPU, a matrix-vector product reading the transposed weight; otherwise
    oneDNN's packed weight). Any batch
    size works; only the transposed layout splits the context out (:meth:`split_context`).

    Args:
        product: ``x -> x [W_ih | W_hh]^T + b_ih + b_hh``.
    """

    product: FixedProduct
    _splits: dict[tuple[int, int], FusedContextSplit] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    @classmethod
    def of(cls, cell: nn.LSTMCell, batch_size: int = 1, kind: str | None = None) -> FusedLSTMCell:
        """Fuses ``cell``'s current parameters (a copy: rebuild after training steps).

        ``kind`` forces the product's layout (:class:`~cospeech.execution.product.FixedProduct`;
        None: the fastest here for ``batch_size`` rows).
        """
        kind = kind or FixedProduct.fastest(cell.weight_hh, batch_size)
        if kind == "transposed":
            transposed, bias = transposed_ifog(cell)  # of() keeps it: already contiguous
            return cls(FixedProduct.of(transposed.t(), bias, batch_size, "transposed"))
        weight, bias = concatenated(cell)
        return cls(FixedProduct.of(ifog(weight), ifog(bias), batch_size, kind))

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
        return ifog_gates(self.product(torch.cat([*inputs, h], -1)), c)

    def split_context(self, start: int, stop: int) -> FusedContextSplit | None:
        """Input columns ``start:stop`` taken out (:mod:`cospeech.execution.context_split`).

        Only the transposed layout (one row, on an Intel CPU) splits. Built once per column
        range and kept (the other rows are copied side by side: 55 MB for the preset's two
        cells, besides the 71 MB of the fused weights), so cells built once, as ``Generator``
        keeps them, copy them once.
        """
        if self.product.kind != "transposed":
            return None
        if (start, stop) not in self._splits:
            weight, bias = self.product.weight, self.product.bias
            if bias is None:
                bias = weight.new_zeros(weight.shape[1])
            self._splits[start, stop] = FusedContextSplit.of(weight, bias, start, stop)
        return self._splits[start, stop]

    def advance(self, x: Tensor, c: Tensor, h: Tensor, gates: GateBuffer) -> None:
        """One step in place (:meth:`InferenceCell.advance`)."""
        if self.product.kind == "transposed":  # the one layout that writes into a buffer
            self.product(x, out=gates.all)
            gates.finish(c, h)
        else:
            gates.finish(c, h, self.product(x))


@runtime_checkable
class Fusable(Protocol):
    """A cell module that runs its own way at inference (e.g. an int8 cell)."""

    def fused(self, batch_size: int) -> InferenceCell:
        """Its run for a sequence of ``batch_size`` rows."""
        ...


def fused_run(cell: nn.Module, batch_size: int = 1) -> InferenceCell | None:
    """How inference runs ``cell``: fused if it is a float ``nn.LSTMCell`` or :class:`Fusable`.

    None for any other cell: the decoder then calls the module itself.
    """
    if type(cell) is nn.LSTMCell and cell.weight_hh.is_floating_point():
        return FusedLSTMCell.of(cell, batch_size)
    return cell.fused(batch_size) if isinstance(cell, Fusable) else None
