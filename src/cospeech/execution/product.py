"""``x W^T + b`` for a fixed ``W``, laid out once for the number of rows each call brings.

The decoder's cells multiply a few rows (the batch) by a large weight at every step, thousands
of times per sequence with the same weight. The fastest CPU kernel depends on the row count
(``benchmarks/bench_product.py``; the timings in ``benchmarks/RESULTS.md``):

- one row, on an Intel CPU: MKL's matrix-vector product on the transposed weight (bound by
  reading it); on other CPUs MKL runs slower kernels, and oneDNN's packed weight is faster;
- several rows on a CPU with oneDNN: its linear on a weight packed once into its blocked layout,
  faster than MKL's best layout at 16 to 40 rows, with the same fp32 arithmetic. PyTorch exposes
  that kernel only as the ``torch.ops.mkldnn`` operators its compiler uses, not as a public
  function, hence the probe below and the fallback;
- otherwise (GPUs, or no oneDNN): the weights as the left operand, ``(W x^T)^T``, MKL's faster
  layout for a few rows on the CPU and as good as any on a GPU.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Protocol

import torch
from torch import Tensor, nn

__all__ = ["KINDS", "FixedProduct", "LinearRun", "intel_cpu", "linear_run", "onednn_available"]

KINDS = ("transposed", "left", "onednn")

# Below this many weights oneDNN's fixed cost outweighs its kernel (benchmarks/RESULTS.md,
# "Measurements behind the code").
_SMALL = 1 << 20


@cache
def onednn_available(dtype: torch.dtype = torch.float32) -> bool:
    """Whether oneDNN's packed linear runs here in ``dtype`` (probed once on a small product).

    Per dtype: its bfloat16 kernels need AVX-512 or AVX-NE-CONVERT, which an AVX2-only CPU
    (this project's AMD EPYC machine) lacks while its fp32 ones run.
    """
    if not torch.backends.mkldnn.is_available():  # type: ignore[no-untyped-call]
        return False
    try:
        weight, x = torch.ones(8, 4, dtype=dtype), torch.ones(2, 4, dtype=dtype)
        packed = torch.ops.mkldnn._reorder_linear_weight(weight, 2)
        out = torch.ops.mkldnn._linear_pointwise(x, packed, None, "none", [], "")
    except (AttributeError, RuntimeError):
        return False
    return bool(torch.equal(out, torch.full((2, 8), 4.0, dtype=dtype)))


@cache
def intel_cpu(cpuinfo: Path = Path("/proc/cpuinfo")) -> bool:
    """Whether this is an Intel CPU, whose MKL kernels are its fastest at one row.

    Read from ``cpuinfo``'s ``vendor_id``; where it cannot be read, assumed (MKL's layout,
    the pick before the vendor was looked at).
    """
    try:
        with cpuinfo.open() as lines:
            for line in lines:
                if line.startswith("vendor_id"):
                    return "GenuineIntel" in line
    except OSError:
        pass
    return True


@dataclass(frozen=True)
class FixedProduct:
    """``x -> x W^T + b`` with ``W`` ``(N, K)`` stored the way the row count runs fastest.

    Build with :meth:`of`. It holds the weight without autograd, a view of it where the layout
    needs no copy: pass a copy if the weight will change. Any row count works with any layout.

    Args:
        weight: ``W`` in the layout ``kind`` names.
        bias: ``b`` ``(N,)``, ``(N, 1)`` for ``"left"``, or None.
        kind: ``"transposed"`` (``W^T`` ``(K, N)``), ``"left"`` (``W`` ``(N, K)``, weights
            first) or ``"onednn"`` (packed).
        out_features: ``N``.
    """

    weight: Tensor
    bias: Tensor | None
    kind: str
    out_features: int

    @classmethod
    @torch.no_grad()
    def of(
        cls, weight: Tensor, bias: Tensor | None, rows: int, kind: str | None = None
    ) -> FixedProduct:
        """``weight`` ``(N, K)`` and ``bias`` ``(N,)`` laid out for calls of ``rows`` rows.

        ``kind`` forces a layout (None: the fastest here, see the module's notes).

        Raises:
            ValueError: For an unknown ``kind``, or ``"onednn"`` where oneDNN does not run.
        """
        weight = weight.detach()
        bias = None if bias is None else bias.detach()
        if kind is None:
            kind = cls.fastest(weight, rows)
        if kind == "transposed":
            return cls(weight.t().contiguous(), bias, kind, weight.shape[0])
        if kind == "onednn":
            if not onednn_available(weight.dtype):
                raise ValueError(f"oneDNN's packed linear does not run in {weight.dtype} here")
            packed = torch.ops.mkldnn._reorder_linear_weight(weight.contiguous(), rows)
            return cls(packed, bias, kind, weight.shape[0])
        if kind == "left":
            column = None if bias is None else bias[:, None].contiguous()
            return cls(weight.contiguous(), column, kind, weight.shape[0])
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")

    @staticmethod
    def fastest(weight: Tensor, rows: int) -> str:
        """The layout :meth:`of` picks for ``weight`` and ``rows``."""
        if weight.device.type != "cpu":
            return "left"
        if rows == 1:
            if weight.dtype == torch.float32 and not intel_cpu() and onednn_available():
                return "onednn"
            return "transposed"
        if weight.dtype in (torch.float32, torch.bfloat16) and onednn_available(weight.dtype):
            return "onednn"
        return "left"

    def __call__(self, x: Tensor, out: Tensor | None = None) -> Tensor:
        """``(M, K)`` -> ``(M, N)``, in the weight's dtype.

        ``out`` ``(M, N)``: where to write it (returned); the ``"transposed"`` layout writes
        there directly, the others copy.
        """
        x = x.to(self.weight.dtype)
        if self.kind == "transposed" and out is not None:
            if self.bias is None:
                return torch.mm(x, self.weight, out=out)
            return torch.addmm(self.bias, x, self.weight, out=out)
        if self.kind == "onednn":
            y = torch.ops.mkldnn._linear_pointwise(x, self.weight, self.bias, "none", [], "")
        elif self.kind == "transposed":
            y = x @ self.weight if self.bias is None else torch.addmm(self.bias, x, self.weight)
        elif self.bias is None:
            y = (self.weight @ x.t()).t()
        else:
            y = torch.addmm(self.bias, self.weight, x.t()).t()
        return y if out is None else out.copy_(y)


class LinearRun(Protocol):
    """A linear layer as a sequence's steps call it: its output written into a given buffer."""

    def __call__(self, x: Tensor, out: Tensor) -> Tensor:
        """``out`` ``(M, N)`` = the layer applied to ``x`` ``(M, K)``; returns ``out``."""
        ...


class _ModuleRun:
    """Any layer: called, its output copied."""

    def __init__(self, layer: nn.Module) -> None:
        self.layer = layer

    def __call__(self, x: Tensor, out: Tensor) -> Tensor:
        return out.copy_(self.layer(x))


def linear_run(layer: nn.Module, rows: int) -> LinearRun:
    """How a sequence's steps run ``layer`` on ``rows`` rows, into their own buffers.

    A float ``nn.Linear`` becomes a :class:`FixedProduct` (on the CPU a small one, under a
    million weights, transposed at any row count: it writes straight into the buffer, and
    oneDNN's fixed cost outweighs its kernel there); any other layer (an int8 one, a subclass)
    is called as it is. For the decoder's small layers at batch one, the prenet's two and the
    projection, that takes a little off every step (their weights are out of the cores' caches
    by then, after the cells').
    """
    if type(layer) is not nn.Linear or not layer.weight.is_floating_point():
        return _ModuleRun(layer)
    weight = layer.weight
    small = weight.device.type == "cpu" and weight.numel() < _SMALL
    return FixedProduct.of(weight, layer.bias, rows, "transposed" if small else None)
