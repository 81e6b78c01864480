"""Masks of padded batches, shared by every family."""

from __future__ import annotations

import torch
from torch import Tensor

__all__ = ["length_mask"]


def length_mask(lengths: Tensor, max_len: int) -> Tensor:
    """``(B, max_len)`` True on valid positions.

    Args:
        lengths: ``(B,)`` each item's valid length.
        max_len: The padded length.
    """
    return torch.arange(max_len, device=lengths.device)[None, :] < lengths[:, None]
