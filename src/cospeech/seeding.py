"""Training randomness keyed by (seed, batch number), so a resumed run repeats the original.

Lightning restores weights, optimiser and loop counters from a checkpoint, but not the random
streams: crops and dropout masks after a resume would differ from the uninterrupted run's. So
cospeech draws them from keys, not from one running stream: the crops of global batch ``b`` come
from a generator seeded with ``(seed, b, rank, "crops")``, and the global torch generator is
reseeded with ``(seed, b, rank, "step")`` before batch ``b`` (dropout, scheduled sampling).
Whatever was saved when, a run resumed at batch ``b`` draws what the original drew there.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable, Iterator
from typing import Any

import torch
from torch.utils.data import DistributedSampler

__all__ = ["KeyedCropSampler", "base_seed", "global_batch", "keyed_seed"]


def base_seed() -> int:
    """The run's seed: ``seed_everything``'s (``PL_GLOBAL_SEED``), else 0."""
    try:
        return int(os.environ.get("PL_GLOBAL_SEED", "0"))
    except ValueError:
        return 0


def global_batch(trainer: Any, batch_index: int = 0) -> int:
    """The global number of a training batch: optimiser steps x accumulation + position in it.

    ``trainer`` is a Lightning ``Trainer`` (None outside training: 0); ``batch_index`` is the
    batch's index in its epoch (0 for the first batch of the next step).
    """
    if trainer is None:
        return 0
    accumulate = int(trainer.accumulate_grad_batches)
    return int(trainer.global_step) * accumulate + batch_index % accumulate


def keyed_seed(*key: int | str) -> int:
    """A 63-bit seed from a key: distinct keys give unrelated seeds (a hash, not a sum)."""
    digest = hashlib.blake2b(repr(key).encode(), digest_size=8).digest()
    return int.from_bytes(digest, "little") >> 1


class KeyedCropSampler(DistributedSampler):  # type: ignore[type-arg]
    """Indices of ``batches`` batches of crops, each batch drawn from its own keyed generator.

    A :class:`~torch.utils.data.DistributedSampler` so that Lightning keeps it under DDP (it
    replaces other samplers): each process draws its own crops (the rank is in the key).

    Args:
        n_items: Crop positions to draw from (with replacement).
        batch_size: Crops per batch.
        batches: Batches per epoch.
        start: Returns the global number of the first batch of the next iteration (the
            trainer's step count); 0 when not training.
        seed: The run's seed.
        rank: This process's rank; ``world`` processes in all.
        world: Number of processes.
    """

    def __init__(
        self,
        n_items: int,
        batch_size: int,
        batches: int,
        start: Callable[[], int],
        seed: int = 0,
        rank: int = 0,
        world: int = 1,
    ) -> None:
        # Not DistributedSampler.__init__: it wants a dataset and an initialised process group.
        self.n_items, self.batch_size, self.batches = n_items, batch_size, batches
        self.start, self.seed, self.rank, self.num_replicas = start, seed, rank, world
        self.epoch = 0

    def __len__(self) -> int:
        return self.batches * self.batch_size

    def __iter__(self) -> Iterator[int]:
        first = self.start()
        for b in range(first, first + self.batches):
            g = torch.Generator().manual_seed(keyed_seed(self.seed, b, self.rank, "crops"))
            yield from torch.randint(self.n_items, (self.batch_size,), generator=g).tolist()
