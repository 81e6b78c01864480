"""Dropout with ``F.dropout``'s masks, drawn faster where PyTorch's CPU generator allows it.

On CPUs where PyTorch draws ``bernoulli_(keep)`` with its own generator (not MKL's, which it uses on
Intel CPUs), each element takes one 53-bit uniform ``u`` and is kept where ``u < keep``: exactly
what ``uniform_`` on a float64 tensor of the same layout draws, compared with ``keep``.
``bernoulli_`` branches on that comparison per element, and at ``keep = 0.5`` half the branches
miss, which makes it about twice as slow as the uniform draw and its comparison
(``benchmarks/bench_dropout.py``; the draw is serial either way). A training step at the preset's
size draws some 25 M elements at ``keep = 0.5`` (the prenets' and convolutions' dropout). Whether
the two draws agree is probed once per device and dtype (the masks, and the generator's state after
them); where they do not, off the CPU, for small tensors (the uniform way costs more a call) and
near 0 or 1 (few branches miss), the masks come from ``bernoulli_``. Either way masks, outputs and
gradients are ``F.dropout``'s bit for bit (``tests/execution/test_dropout.py``).
"""

from __future__ import annotations

from functools import cache

import torch
import torch.nn.functional as F
from torch import Tensor

__all__ = ["dropout", "dropout_noise", "keep_mask", "uniform_draws_bernoulli"]

# Where bernoulli_ is as fast: small tensors, and keep probabilities near 0 or 1
# (benchmarks/RESULTS.md, "Measurements behind the code").
_FEW = 4096
_UNPREDICTABLE = 0.25


@cache
def uniform_draws_bernoulli(device_type: str, dtype: torch.dtype) -> bool:
    """Whether float64 ``uniform_ < p`` draws ``bernoulli_(p)``'s masks (probed once).

    Args:
        device_type: ``"cpu"`` or another (never probed: False).
        dtype: The masks' dtype.
    """
    if device_type != "cpu":
        return False
    # Longer than PyTorch's parallel grain (800 elements), two rows: any chunked draw shows.
    shape, keep = (2, 2051), 0.7
    generator = torch.Generator().manual_seed(20221107)
    drawn = torch.empty(shape, dtype=dtype).bernoulli_(keep, generator=generator)
    after = torch.rand(4, generator=generator)
    generator.manual_seed(20221107)
    uniform = torch.empty(shape, dtype=torch.float64).uniform_(generator=generator)
    return torch.equal(drawn, uniform.lt(keep).to(dtype)) and torch.equal(
        after, torch.rand(4, generator=generator)
    )


def keep_mask(like: Tensor, keep: float, generator: torch.Generator | None = None) -> Tensor:
    """``torch.empty_like(like).bernoulli_(keep, generator=generator)``: 1 kept, 0 dropped.

    The same mask, drawn from the same generator state in the same (memory) order, and the
    generator left where ``bernoulli_`` leaves it.

    Args:
        like: The tensor whose shape, layout, dtype and device the mask takes.
        keep: Probability of a 1.
        generator: Random source (None: the device's default).
    """
    if (
        like.numel() < _FEW
        or not _UNPREDICTABLE <= keep <= 1.0 - _UNPREDICTABLE
        or not uniform_draws_bernoulli(like.device.type, like.dtype)
    ):
        return torch.empty_like(like).bernoulli_(keep, generator=generator)
    # empty_like keeps the layout, so the draw walks memory in bernoulli_'s order.
    uniform = torch.empty_like(like, dtype=torch.float64).uniform_(generator=generator)
    return uniform.lt_(keep).to(like.dtype)


def dropout(x: Tensor, p: float, training: bool = True) -> Tensor:
    """``F.dropout(x, p, training)``, bit for bit, its mask drawn by :func:`keep_mask`.

    Args:
        x: Any shape.
        p: Probability of an element being zeroed.
        training: Apply it (False: ``x`` itself).
    """
    if not training or not 0.0 < p < 1.0 or x.device.type != "cpu":
        return F.dropout(x, p, training)  # on GPUs a fused kernel, with masks of its own
    # F.dropout's CPU arithmetic: the mask scaled in place, then one product (its backward too).
    return x * _cpu_noise(x, p)


def dropout_noise(like: Tensor, p: float, training: bool = True) -> Tensor | None:
    """What ``F.dropout`` multiplies a tensor like ``like`` by, drawn now (None: nothing).

    ``x * dropout_noise(x, p)`` is ``F.dropout(x, p)`` bit for bit, with the same random
    numbers drawn, so a caller can draw a later dropout's mask in an earlier one's order.

    Args:
        like: A tensor of the shape, layout, dtype and device of the one to drop out.
        p: Probability of an element being zeroed.
        training: Apply it (False: None).

    Raises:
        ValueError: ``p`` outside ``[0, 1]``.
    """
    if not 0.0 <= p <= 1.0:
        raise ValueError(f"dropout probability has to be between 0 and 1, but got {p}")
    if not training or p == 0.0:
        return None
    if p == 1.0:
        return torch.zeros_like(like)
    if like.device.type != "cpu":  # the fused kernel's own masks, on ones: its scale
        return F.dropout(torch.ones_like(like), p, True)
    return _cpu_noise(like, p)


def _cpu_noise(like: Tensor, p: float) -> Tensor:
    """F.dropout's CPU noise: the keep mask divided in place by the keep probability."""
    return keep_mask(like, 1.0 - p).div_(1.0 - p)
