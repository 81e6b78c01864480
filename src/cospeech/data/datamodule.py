"""``GestureDataModule``: batches of cached clips for training, validation and generation."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import Any

import lightning
import numpy as np
import torch
from numpy.typing import NDArray
from torch.utils.data import DataLoader, Dataset

from cospeech.data.cache import feature_stats, load_manifest
from cospeech.errors import ConfigError

__all__ = ["CachedClip", "GestureBatch", "GestureDataModule", "collate_clips"]


@dataclass
class CachedClip:
    """One clip from the cache: normalised features, motion (or None), name, speaker."""

    name: str
    split: str
    features: NDArray[np.float32]
    motion: NDArray[np.float32] | None
    speaker: int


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


class _Crops(Dataset[tuple[str, NDArray[np.float32], NDArray[np.float32] | None]]):
    """Random fixed-length crops; a clip is drawn with probability proportional to its length.

    Randomness comes from torch's generator, so ``seed_everything`` and Lightning's worker
    seeding make epochs reproducible.
    """

    def __init__(self, clips: list[CachedClip], crop: int, length: int) -> None:
        self.clips = [c for c in clips if c.motion is not None]
        if not self.clips:
            raise ConfigError("no training clips with motion in the cache")
        frames = torch.tensor([len(c.features) for c in self.clips], dtype=torch.float64)
        self.weights = frames / frames.sum()
        self.crop = crop
        self.length = length

    def __len__(self) -> int:
        return self.length

    def __getitem__(
        self, index: int
    ) -> tuple[str, NDArray[np.float32], NDArray[np.float32] | None]:
        clip = self.clips[int(torch.multinomial(self.weights, 1))]
        n = len(clip.features)
        start = int(torch.randint(0, max(n - self.crop, 0) + 1, ()))
        end = start + min(self.crop, n)
        assert clip.motion is not None
        return clip.name, clip.features[start:end], clip.motion[start:end]


class _Whole(Dataset[tuple[str, NDArray[np.float32], NDArray[np.float32] | None]]):
    def __init__(self, clips: list[CachedClip]) -> None:
        self.clips = clips

    def __len__(self) -> int:
        return len(self.clips)

    def __getitem__(
        self, index: int
    ) -> tuple[str, NDArray[np.float32], NDArray[np.float32] | None]:
        c = self.clips[index]
        return c.name, c.features, c.motion


class GestureDataModule(lightning.LightningDataModule):
    """Train/val/test data from a ``cospeech preprocess`` cache.

    Args:
        cache: The cache folder.
        batch_size: Training batch size (64 in the preset).
        crop_frames: Training crop length (300 frames in the preset).
        train_splits: Splits trained on (the preset: all of ``trn`` and ``val``, as the seed).
        val_splits: Splits validated on, as whole clips.
        test_splits: Splits for ``test``/``predict``, as whole clips.
        crops_per_epoch: Training crops per epoch (default: enough to cover the training frames
            once).
        eval_batch_size: Batch size of whole-clip loaders.
        num_workers: DataLoader worker processes.
        normalize: Apply the cache's training-set feature statistics.
    """

    def __init__(
        self,
        cache: str | PathLike[str],
        batch_size: int = 64,
        crop_frames: int = 300,
        train_splits: Sequence[str] = ("trn", "val"),
        val_splits: Sequence[str] = ("val",),
        test_splits: Sequence[str] = ("tst",),
        crops_per_epoch: int | None = None,
        eval_batch_size: int = 8,
        num_workers: int = 0,
        normalize: bool = True,
    ) -> None:
        super().__init__()
        self.save_hyperparameters()
        self.cache = Path(cache)
        self.batch_size = batch_size
        self.crop_frames = crop_frames
        self.train_splits, self.val_splits, self.test_splits = (
            list(train_splits),
            list(val_splits),
            list(test_splits),
        )
        self.crops_per_epoch = crops_per_epoch
        self.eval_batch_size = eval_batch_size
        self.num_workers = num_workers
        self.normalize = normalize
        self.manifest: dict[str, Any] = {}
        self.clips: dict[str, list[CachedClip]] = {}

    def setup(self, stage: str | None = None) -> None:
        """Reads the manifest and loads the clips of every split named in the arguments."""
        if self.clips:
            return
        self.manifest = load_manifest(self.cache)
        stats = feature_stats(self.manifest) if self.normalize else None
        for split in {*self.train_splits, *self.val_splits, *self.test_splits}:
            loaded = []
            for entry in self.manifest["clips"].get(split, []):
                with np.load(
                    self.cache / split / f"{entry['name']}.npz", allow_pickle=False
                ) as data:
                    features = data["features"]
                    motion = data.get("motion")
                if stats is not None:
                    features = stats.normalize(features)
                loaded.append(CachedClip(entry["name"], split, features, motion, entry["speaker"]))
            self.clips[split] = loaded

    @property
    def feature_dim(self) -> int:
        """Input channels ``D``."""
        return len(self.manifest["feature_names"])

    @property
    def motion_dim(self) -> int:
        """Motion channels ``C``."""
        representation = self.manifest.get("representation")
        if representation is None:
            raise ConfigError(f"{self.cache}: the cache has no motion")
        return len(representation["channels"])

    def motion_stats(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Per-channel mean and std (+ 1e-5) of the training clips' motion."""
        motions = [c.motion for c in self._split_clips(self.train_splits) if c.motion is not None]
        if not motions:
            raise ConfigError(f"{self.cache}: no training motion for motion statistics")
        data = np.concatenate(motions).astype(np.float64)
        return data.mean(axis=0), data.std(axis=0) + 1e-5

    def _split_clips(self, splits: Sequence[str]) -> list[CachedClip]:
        return [c for s in splits for c in self.clips.get(s, [])]

    def train_dataloader(self) -> DataLoader[Any]:  # noqa: D102
        clips = self._split_clips(self.train_splits)
        frames = sum(len(c.features) for c in clips)
        length = self.crops_per_epoch or max(1, frames // self.crop_frames)
        return DataLoader(
            _Crops(clips, self.crop_frames, length),
            batch_size=self.batch_size,
            collate_fn=collate_clips,
            num_workers=self.num_workers,
            persistent_workers=self.num_workers > 0,
        )

    def _whole(self, splits: Sequence[str]) -> DataLoader[Any]:
        return DataLoader(
            _Whole(self._split_clips(splits)),
            batch_size=self.eval_batch_size,
            collate_fn=collate_clips,
            num_workers=self.num_workers,
        )

    def val_dataloader(self) -> DataLoader[Any]:  # noqa: D102
        return self._whole(self.val_splits)

    def test_dataloader(self) -> DataLoader[Any]:  # noqa: D102
        return self._whole(self.test_splits)

    def predict_dataloader(self) -> DataLoader[Any]:  # noqa: D102
        return self._whole(self.test_splits)
