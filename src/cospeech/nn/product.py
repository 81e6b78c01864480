"""``x W^T + b`` for a fixed ``W``, laid out once for the number of rows each call brings.

The decoder's cells multiply a few rows (the batch) by a large weight at every step, thousands
of times per sequence with the same weight. The fastest CPU kernel depends on the row count
(measured on 2 cores, 16 x 2560 by 2560 x 4096, fp32; ``benchmarks/RESULTS.md``):

- one row: MKL's matrix-vector product on the transposed weight (bound by reading it);
- several rows on a CPU with oneDNN: its linear on a weight packed once into its blocked
  layout, 1.2-1.3x faster than MKL's best layout at 16 to 40 rows, with the same fp32
  arithmetic. PyTorch exposes that kernel only as the ``torch.ops.mkldnn`` operators its
  compiler uses, not as a public function, hence the probe below and the fallback;
- otherwise (GPUs, or no oneDNN): the weights as the left operand, ``(W x^T)^T``, MKL's faster
  layout for a few rows on the CPU and as good as any on a GPU.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import torch
from torch import Tensor

__all__ = ["KINDS", "FixedProduct", "onednn_available"]

KINDS = ("transposed", "left", "onednn")


@cache
def onednn_available() -> bool:
    """Whether oneDNN's packed linear runs here (probed once on a small product)."""
    if not torch.backends.mkldnn.is_available():  # type: ignore[no-untyped-call]
        return False
    try:
        weight, x = torch.ones(8, 4), torch.ones(2, 4)
        packed = torch.ops.mkldnn._reorder_linear_weight(weight, 2)
        out = torch.ops.mkldnn._linear_pointwise(x, packed, None, "none", [], "")
    except (AttributeError, RuntimeError):
        return False
    return bool(torch.equal(out, torch.full((2, 8), 4.0)))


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
            if not onednn_available():
                raise ValueError("oneDNN's packed linear is not available on this machine")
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
            return "transposed"
        if weight.dtype in (torch.float32, torch.bfloat16) and onednn_available():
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
