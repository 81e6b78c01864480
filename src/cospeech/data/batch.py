"""``GestureBatch`` and its collation: padded batches of clips (no Lightning needed)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch
from numpy.typing import NDArray

__all__ = ["GestureBatch", "collate_clips"]


@dataclass
class GestureBatch:
    """A padded batch, channels-last.

    Args:
        features: ``(B, T, D)`` normalised input features, zero past each length.
        motion: ``(B, T, C)`` target motion, zero past each length, or None.
        lengths: ``(B,)`` valid frames per item.
        names: Clip names.
    """

    features: torch.Tensor
    motion: torch.Tensor | None
    lengths: torch.Tensor
    names: list[str]

    def to(self, device: torch.device | str) -> GestureBatch:
        """The batch on ``device``."""
        return GestureBatch(
            self.features.to(device),
            None if self.motion is None else self.motion.to(device),
            self.lengths.to(device),
            self.names,
        )


def collate_clips(
    items: Sequence[tuple[str, NDArray[np.float32], NDArray[np.float32] | None]],
) -> GestureBatch:
    """Pads ``(name, features, motion)`` items to the longest."""
    lengths = torch.tensor([len(f) for _, f, _ in items], dtype=torch.long)
    t = int(lengths.max())
    features = torch.zeros(len(items), t, items[0][1].shape[1])
    has_motion = all(m is not None for _, _, m in items)
    motion = torch.zeros(len(items), t, items[0][2].shape[1]) if has_motion else None  # type: ignore[union-attr]
    for i, (_, f, m) in enumerate(items):
        features[i, : len(f)] = torch.from_numpy(f)
        if motion is not None and m is not None:
            motion[i, : len(m)] = torch.from_numpy(m)
    return GestureBatch(features, motion, lengths, [n for n, _, _ in items])
