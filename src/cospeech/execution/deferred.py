"""Training-time ``nn.LSTMCell`` runs whose weight gradients are one product per sequence.

Autograd through ``nn.LSTMCell`` computes, at every step of the backward pass, the weight
gradient ``g_t^T x_t`` (a full ``4H x K`` matrix from ``B`` rows) and adds it to the running
sum: at the preset's size (4096 x 2560 and 4096 x 2560 per cell) that writes and re-reads about
40 MB per cell and step, three times the traffic of the step's own product, and it dominated the
seed's CPU training profile. Here the step multiplies by a detached copy of the weights, keeps
its input ``x_t``, and adds a zero "sink" slice whose gradient is ``g_t``; the sink's backward then
computes ``sum_t g_t^T x_t = G^T X`` once, a single large (compute-bound) product. The gradients
are autograd's up to the order of floating-point summation (``tests/execution/test_deferred.py``).

The first input block can also be projected outside the step loop (:meth:`project`): the
decoder's teacher-forced prenet frames are known before the loop, so their share of the
attention cell's gates is one product for all frames, with ordinary autograd.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from cospeech.execution.fused import concatenated, lstm_gates
from cospeech.execution.product import FixedProduct

__all__ = ["DeferredLSTMCell", "DeferredRows"]


class _WeightGradientSink(torch.autograd.Function):
    """Zeros ``(T, B, 4H)`` whose backward turns their gradient into the cell's parameter grads."""

    @staticmethod
    def forward(
        ctx: Any,
        weight_ih: Tensor,
        weight_hh: Tensor,
        bias_ih: Tensor | None,
        bias_hh: Tensor | None,
        inputs: list[Tensor],
        projected: int,
        steps: int,
        batch: int,
    ) -> Tensor:
        ctx.inputs = inputs  # filled by the steps, complete by the time backward runs
        ctx.projected = projected
        ctx.has_bias = bias_ih is not None
        # Never read: a broadcast zero, not 4 * H * B * T of them.
        return weight_hh.new_zeros(()).expand(steps, batch, weight_hh.shape[0])

    @staticmethod
    def backward(ctx: Any, grad: Tensor) -> tuple[Tensor | None, ...]:
        x = torch.cat(ctx.inputs, 0)  # (steps run * B, K), in the steps' compute dtype
        g = grad.reshape(-1, grad.shape[-1])[: x.shape[0]]  # (steps run * B, 4H)
        # (4H, K): the whole sequence's sum of per-step outer products, in the steps' dtype
        # (bfloat16 under autocast, as autocast would run it), returned in the weights'.
        weight = (g.to(x.dtype).t() @ x).to(grad.dtype)
        hidden = weight.shape[0] // 4
        grad_ih = weight[:, :-hidden]
        if ctx.projected:
            # The projected columns' gradient comes through project()'s own autograd.
            grad_ih = F.pad(grad_ih, (ctx.projected, 0))
        grad_bias = g.sum(0) if ctx.has_bias else None
        return grad_ih, weight[:, -hidden:], grad_bias, grad_bias, None, None, None, None


class _FixedWeightProduct(torch.autograd.Function):
    """``x W^T + b`` for a detached ``W``; the output's gradient flows to ``x`` and to ``sink``.

    ``sink`` (a zero slice of the weight-gradient sink) is not read: it only routes the gates'
    gradient to :class:`_WeightGradientSink`. Both products are :class:`FixedProduct` objects laid
    out for a few rows, faster than autograd's ``x W^T`` (``benchmarks/bench_product.py``).
    """

    @staticmethod
    def forward(
        ctx: Any, x: Tensor, sink: Tensor, product: FixedProduct, backward: FixedProduct
    ) -> Tensor:
        ctx.backward = backward  # x -> x W: constants, not autograd inputs
        # Row-major like nn.LSTMCell's: dropout masks downstream fill in memory order.
        return product(x).contiguous()

    @staticmethod
    def backward(ctx: Any, grad: Tensor) -> tuple[Tensor | None, ...]:
        return ctx.backward(grad), grad, None, None


class DeferredLSTMCell:
    """One sequence's run of an ``nn.LSTMCell`` with its weight gradients deferred (autograd).

    Build one per forward pass (it copies the cell's current weights) and call it once per step,
    at most ``steps`` times. The result and every gradient equal running the cell itself.

    Args:
        cell: The cell whose parameters receive the gradients.
        steps: Steps the sequence will run.
        batch: Rows per step.
        projected: Width of the first input block given to :meth:`project` instead (0: none;
            the whole input: each step multiplies only its hidden state).
    """

    def __init__(self, cell: nn.LSTMCell, steps: int, batch: int, projected: int = 0) -> None:
        if not 0 <= projected <= cell.input_size:
            raise ValueError(f"projected must be in [0, {cell.input_size}], got {projected}")
        self.cell = cell
        self.projected = projected
        self._inputs: list[Tensor] = []
        device = cell.weight_hh.device.type
        # Under autocast the steps compute in its dtype, as nn.LSTMCell's products would: the
        # weights are cast once per sequence here, not per step.
        dtype = cell.weight_hh.dtype
        if torch.is_autocast_enabled(device):
            dtype = torch.get_autocast_dtype(device)
        weight, bias = concatenated(cell, projected)  # (4H, K), (4H,)
        weight = weight.to(dtype)
        # In fp32 the fastest layout for the batch's rows (oneDNN's packed weights on most
        # CPUs, packed once per pass; benchmarks/RESULTS.md, "Measurements behind the code").
        # Under autocast weights-first, the layout its timings were measured with.
        kind = None if dtype == torch.float32 else "left"
        self._product = FixedProduct.of(weight, bias.to(dtype), batch, kind)
        self._backward = FixedProduct.of(weight.t(), None, batch, kind)
        sink = _WeightGradientSink.apply(  # type: ignore[no-untyped-call]
            cell.weight_ih,
            cell.weight_hh,
            cell.bias_ih if cell.bias else None,
            cell.bias_hh if cell.bias else None,
            self._inputs,
            projected,
            steps,
            batch,
        )
        # unbind: its backward stacks the slices' gradients once (indexing would zero-fill a
        # (T, B, 4H) tensor per step).
        self._sinks: Iterator[Tensor] = iter(sink.unbind(0))

    def project(self, first: Tensor) -> Tensor:
        """``(..., projected)`` -> ``(..., 4H)``: the first input block's share of the gates."""
        if not self.projected:
            return first
        return F.linear(first, self.cell.weight_ih[:, : self.projected])

    def __call__(
        self, inputs: Sequence[Tensor], state: tuple[Tensor, Tensor]
    ) -> tuple[Tensor, Tensor]:
        """``cell(torch.cat(inputs, -1), state)``, ``inputs[0]`` from :meth:`project` if projected.

        Args:
            inputs: Tensors ``(B, *)`` whose concatenation is the cell's input.
            state: ``(h, c)``, each ``(B, hidden_size)``.
        """
        sink = next(self._sinks, None)
        if sink is None:
            raise RuntimeError("DeferredLSTMCell called more times than its steps")
        h, c = state
        rest = inputs[1:] if self.projected else inputs
        x = torch.cat([*rest, h], -1) if rest else h  # h alone: no copy
        self._inputs.append(x.detach().to(self._product.weight.dtype))
        gates = _FixedWeightProduct.apply(  # type: ignore[no-untyped-call]
            x, sink, self._product, self._backward
        )
        if self.projected:
            gates = gates + inputs[0]
        return lstm_gates(gates, c)


class _RowsSink(torch.autograd.Function):
    """A 0-d token standing for ``source``; its backward hands over the accumulated gradient."""

    @staticmethod
    def forward(ctx: Any, source: Tensor, accumulator: list[Tensor]) -> Tensor:
        ctx.accumulator = accumulator
        ctx.shape = source.shape
        return source.new_zeros(())

    @staticmethod
    def backward(ctx: Any, grad: Tensor) -> tuple[Tensor | None, ...]:
        # Runs after every step's backward: each took the token as an input.
        total = ctx.accumulator.pop() if ctx.accumulator else grad.new_zeros(ctx.shape)
        return total, None


def _accumulator(accumulator: list[Tensor], like: Tensor, shape: torch.Size) -> Tensor:
    """The shared ``(B, T, F)`` gradient buffer, zeroed by the first step's backward."""
    if not accumulator:
        accumulator.append(like.new_zeros(shape))
    return accumulator[0]


class _RowsStep(torch.autograd.Function):
    """Rows of the ``(B * T, F)`` flattened source, their gradient added into the accumulator."""

    @staticmethod
    def forward(
        ctx: Any,
        flat: Tensor,
        token: Tensor,
        rows: Tensor,
        accumulator: list[Tensor],
        shape: torch.Size,
    ) -> Tensor:
        ctx.save_for_backward(rows)
        ctx.accumulator = accumulator
        ctx.shape = shape
        return flat.index_select(0, rows)

    @staticmethod
    def backward(ctx: Any, grad: Tensor) -> tuple[Tensor | None, ...]:
        (rows,) = ctx.saved_tensors
        total = _accumulator(ctx.accumulator, grad, ctx.shape)
        total.view(-1, total.shape[-1]).index_add_(0, rows, grad)
        return None, grad.new_zeros(()), None, None, None


class _FramesStep(torch.autograd.Function):
    """``source[:, start : start + width]`` (a view), its gradient added into the accumulator."""

    @staticmethod
    def forward(
        ctx: Any, source: Tensor, token: Tensor, start: int, width: int, accumulator: list[Tensor]
    ) -> Tensor:
        ctx.window = (start, width)
        ctx.accumulator = accumulator
        ctx.shape = source.shape
        return source.narrow(1, start, width)

    @staticmethod
    def backward(ctx: Any, grad: Tensor) -> tuple[Tensor | None, ...]:
        start, width = ctx.window
        _accumulator(ctx.accumulator, grad, ctx.shape).narrow(1, start, width).add_(grad)
        return None, grad.new_zeros(()), None, None, None


class DeferredRows:
    """Parts of one ``(B, T, F)`` tensor taken at every step, their gradients summed in one buffer.

    Autograd's ``index_select`` or slice backward zero-fills a gradient the size of the whole
    source at every step and adds it to the running sum: for the attention window over a
    300-frame batch of 16, that was a third of a training step's time, growing with the square
    of the length. Here each step's backward adds its part into one buffer, which the source
    receives once. Without autograd they are a plain ``index_select`` and a view.

    Args:
        source: ``(B, T, F)``.
    """

    def __init__(self, source: Tensor) -> None:
        self.source = source
        self._detached = source.detach()
        self._flat = self._detached.reshape(-1, source.shape[-1])  # a view, made once
        self._accumulator: list[Tensor] = []
        self._token: Tensor | None = None
        if torch.is_grad_enabled() and source.requires_grad:
            self._token = _RowsSink.apply(  # type: ignore[no-untyped-call]
                source, self._accumulator
            )

    def __call__(self, rows: Tensor) -> Tensor:
        """``(R,)`` rows of the source flattened to ``(B * T, F)`` -> ``(R, F)``."""
        if self._token is None:
            return self._flat.index_select(0, rows)
        return _RowsStep.apply(  # type: ignore[no-untyped-call]
            self._flat, self._token, rows, self._accumulator, self.source.shape
        )

    def frames(self, start: int, width: int) -> Tensor:
        """``source[:, start : start + width]``: ``(B, width, F)``, a view of the source."""
        if self._token is None:
            return self._detached.narrow(1, start, width)
        return _FramesStep.apply(  # type: ignore[no-untyped-call]
            self._detached, self._token, start, width, self._accumulator
        )
