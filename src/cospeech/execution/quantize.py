"""Int8 dynamic quantisation of a model for CPU generation.

Generation at batch one is bound by reading the decoder cells' weights every step (71 MB in
fp32 at the preset's size); int8 weights are a quarter of that. Each ``nn.LSTMCell`` becomes an
:class:`Int8LSTMCell`: ``[W_ih | W_hh]`` in one int8 matrix with one scale per gate row, one
dynamically quantised product per step (PyTorch's own int8 ``LSTMCell`` runs two, each with
its own quantisation of the input, and one scale for the whole matrix); at batch one the
decoder's free run takes the context's columns out of it (:meth:`Int8LSTMCell.split_context`,
:mod:`cospeech.execution.context_split`), their share computed in float. The decoder's other
``nn.Linear`` layers with at least :data:`MIN_WEIGHTS` weights go through
``torch.ao.quantization.quantize_dynamic`` (weights int8, activations quantised on the fly);
smaller ones (the preset's prenet and projection) stay float, as do the encoder, which runs once
per clip, and the attention. Outputs differ from fp32 by the quantisation error;
``benchmarks/bench_generate.py`` reports it.
"""

from __future__ import annotations

import copy
import warnings
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import TypeVar

import torch
from torch import Tensor, nn
from torch.ao.nn.quantized import dynamic as nnqd

from cospeech.execution.fused import InferenceCell, concatenated, ifog, ifog_gates
from cospeech.execution.gates import GateBuffer

__all__ = ["MIN_WEIGHTS", "QUANTIZATIONS", "Int8LSTMCell", "Int8Linear", "quantize"]

QUANTIZATIONS = ("int8",)

MIN_WEIGHTS = 1 << 19
"""Fewest weights of a linear layer that ``quantize`` makes int8.

Quantising the input and calling the int8 kernel cost a fixed time per call, more than a
small fp32 product takes; from about this size int8 is faster (the timings:
``benchmarks/RESULTS.md``, "Measurements behind the code"). The preset's prenet and projection
are smaller, and stay fp32.
"""

M = TypeVar("M", bound=nn.Module)


@contextmanager
def _quiet() -> Iterator[None]:
    # torch's quantized tensors and torch.ao.quantization announce their move to torchao;
    # the API still works.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        warnings.simplefilter("ignore", UserWarning)
        yield


_linear_dynamic = torch.ops.quantized.linear_dynamic.default


class Int8Linear(nnqd.Linear):
    """``torch.ao``'s dynamically quantised linear layer, its kernel called directly.

    The parent's ``forward`` resolves the ``quantized::linear_dynamic`` overload in Python and
    converts the result with ``.to`` at every call: at batch one most of a small layer's time,
    thousands of calls a clip. This calls the resolved overload: the same
    kernel with the same arguments, so the same outputs bit for bit. Inputs other than fp32,
    and the parent's other configurations, take the parent's path.
    """

    def __init__(
        self,
        in_features: int,
        out_features: int,
        bias_: bool = True,
        dtype: torch.dtype = torch.qint8,
    ) -> None:
        super().__init__(  # type: ignore[no-untyped-call]
            in_features, out_features, bias_=bias_, dtype=dtype
        )

    def forward(self, x: Tensor) -> Tensor:
        """``(*, in_features)`` -> ``(*, out_features)``, as the parent's."""
        packed = self._packed_params
        if x.dtype != torch.float32 or packed.dtype != torch.qint8 or (self.version or 0) < 4:
            return super().forward(x)  # type: ignore[no-untyped-call]
        return _linear_dynamic(x, packed._packed_params, True)


class Int8LSTMCell(nn.Module):
    """An ``nn.LSTMCell`` for inference with int8 weights: one quantised product per step.

    Same call as ``nn.LSTMCell``; its own gate layout (:func:`~cospeech.execution.fused.ifog`).
    As a :class:`~cospeech.execution.fused.Fusable` cell the decoder runs it without concatenating
    its inputs twice.

    Args:
        cell: The float cell (its current weights are copied).
    """

    def __init__(self, cell: nn.LSTMCell) -> None:
        super().__init__()
        self.input_size = cell.input_size
        self.hidden_size = cell.hidden_size
        weight, bias = concatenated(cell)
        weight, bias = ifog(weight).float(), ifog(bias).float()
        # Symmetric, one scale per output row: the gates' rows differ in range.
        scales = (weight.abs().amax(1) / 127).clamp(min=1e-12).double()
        zeros = torch.zeros(len(scales), dtype=torch.long)
        with _quiet():
            qweight = torch.quantize_per_channel(weight, scales, zeros, 0, torch.qint8)
            self.gates = Int8Linear(weight.shape[1], weight.shape[0], dtype=torch.qint8)
            self.gates.set_weight_bias(qweight, bias)
        self._splits: dict[tuple[int, int], _Int8ContextSplit] = {}

    def forward(
        self, input: Tensor, hx: tuple[Tensor, Tensor] | None = None
    ) -> tuple[Tensor, Tensor]:
        """``(B, input_size)``, ``(h, c)`` -> ``(h, c)``, as ``nn.LSTMCell``."""
        if hx is None:
            zeros = input.new_zeros(input.shape[0], self.hidden_size)
            hx = (zeros, zeros)
        return self.step((input,), hx)

    def step(self, inputs: Sequence[Tensor], state: tuple[Tensor, Tensor]) -> tuple[Tensor, Tensor]:
        """One step on the concatenated ``inputs`` (the :class:`CellRun` call)."""
        h, c = state
        return ifog_gates(self.gates(torch.cat([*inputs, h], -1)), c)

    def split_context(self, start: int, stop: int) -> _Int8ContextSplit:
        """Its weight without input columns ``start:stop`` (:mod:`~.context_split`).

        Built once per column range and kept (repacking the weight is slow at the preset's
        size): the int8 weights never change.
        """
        if (start, stop) not in self._splits:
            self._splits[start, stop] = _Int8ContextSplit(self.gates, start, stop)
        return self._splits[start, stop]

    def fused(self, batch_size: int) -> InferenceCell:
        """Itself, run step by step (any batch size)."""
        return _Int8Run(self, batch_size)


class _Int8Run:
    """:class:`Int8LSTMCell` as a :class:`~cospeech.execution.fused.InferenceCell`."""

    def __init__(self, cell: Int8LSTMCell, batch_size: int) -> None:
        self.cell = cell
        self.batch_size = batch_size

    def split_context(self, start: int, stop: int) -> _Int8ContextSplit | None:
        """Input columns ``start:stop`` taken out, for one row (as fp32's fused cells do)."""
        return self.cell.split_context(start, stop) if self.batch_size == 1 else None

    def project(self, first: Tensor) -> Tensor:
        return first

    def __call__(
        self, inputs: Sequence[Tensor], state: tuple[Tensor, Tensor]
    ) -> tuple[Tensor, Tensor]:
        return self.cell.step(inputs, state)

    def advance(self, x: Tensor, c: Tensor, h: Tensor, gates: GateBuffer) -> None:
        gates.finish(c, h, self.cell.gates(x))  # the quantised product makes its own output


class _Int8ContextSplit:
    """An int8 cell's weight without its context columns (:mod:`cospeech.execution.context_split`).

    The rest stays int8 (the same integers and row scales); the context's columns, dequantised,
    project the memory in float.
    """

    def __init__(self, gates: Int8Linear, start: int, stop: int) -> None:
        with _quiet():
            qweight, bias = gates._weight_bias()  # type: ignore[no-untyped-call]
            ints = qweight.int_repr()
            scales, zeros = qweight.q_per_channel_scales(), qweight.q_per_channel_zero_points()
            rest = torch.cat([ints[:, :start], ints[:, stop:]], 1)
            self.rest = Int8Linear(rest.shape[1], rest.shape[0], bias_=False, dtype=torch.qint8)
            self.rest.set_weight_bias(
                torch._make_per_channel_quantized_tensor(rest, scales, zeros, 0), None
            )
        self.context = (ints[:, start:stop].float() * scales[:, None].float()).t().contiguous()
        self.bias = bias if bias is not None else self.context.new_zeros(self.context.shape[1])

    def advance(self, x: Tensor, c: Tensor, h: Tensor, gates: GateBuffer) -> None:
        gates.all.add_(self.rest(x))
        gates.finish(c, h)


def quantize(model: M, mode: str = "int8", min_weights: int = MIN_WEIGHTS) -> M:
    """A copy of ``model`` for CPU inference with int8 weights in its cells and linear layers.

    Args:
        model: A float model (left unchanged).
        mode: ``"int8"`` (the only mode so far).
        min_weights: Linear layers with fewer weights stay float (:data:`MIN_WEIGHTS`: where
            int8 stops paying at batch one); every ``nn.LSTMCell`` becomes int8.

    Raises:
        ValueError: For an unknown mode.
    """
    if mode not in QUANTIZATIONS:
        raise ValueError(f"quantization must be one of {QUANTIZATIONS}, got {mode!r}")
    model = copy.deepcopy(model).eval().cpu()
    cells = [
        (parent, name, child)
        for parent in model.modules()
        for name, child in parent.named_children()
        if type(child) is nn.LSTMCell
    ]
    for parent, name, child in cells:
        setattr(parent, name, Int8LSTMCell(child))
    # The encoder runs once per clip and the attention's layers are small: both stay float.
    skip: set[int] = set()
    for part in ("encoder", "attention"):
        for owner in (model, getattr(model, "decoder", None)):
            module = getattr(owner, part, None)
            if isinstance(module, nn.Module):
                skip |= {id(m) for m in module.modules()}
    targets = {
        name
        for name, module in model.named_modules()
        if type(module) is nn.Linear
        and id(module) not in skip
        and module.weight.numel() >= min_weights
    }
    with _quiet():
        return torch.ao.quantization.quantize_dynamic(  # type: ignore[no-untyped-call]
            model, targets, dtype=torch.qint8, mapping={nn.Linear: Int8Linear}
        )
