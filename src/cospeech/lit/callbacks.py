"""Lightning callbacks."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import lightning
from lightning.pytorch.callbacks import BasePredictionWriter
from torch import Tensor

from cospeech.bundle import bundle_representation
from cospeech.errors import ConfigError
from cospeech.generate import decode_output

__all__ = ["BVHWriter"]


class BVHWriter(BasePredictionWriter):
    """Writes ``cospeech predict`` output as ``<output_dir>/<clip>.bvh`` (atomically).

    Needs a module with an inference bundle (trained on a GestureDataModule); add it with
    ``--trainer.callbacks+=cospeech.lit.BVHWriter --trainer.callbacks.output_dir DIR``.

    Args:
        output_dir: Destination folder (created).
        smoothing: Savitzky-Golay ``(window, order)``, or None (the preset: 9, 3).
    """

    def __init__(self, output_dir: str, smoothing: tuple[int, int] | None = (9, 3)) -> None:
        super().__init__(write_interval="batch")
        self.output_dir = Path(output_dir)
        self.smoothing = smoothing

    def write_on_batch_end(
        self,
        trainer: lightning.Trainer,
        pl_module: lightning.LightningModule,
        prediction: Any,
        batch_indices: Sequence[int] | None,
        batch: Any,
        batch_idx: int,
        dataloader_idx: int = 0,
    ) -> None:
        """Decodes each clip of the batch with the module's representation and writes it."""
        bundle = getattr(pl_module, "bundle", None)
        if bundle is None:
            raise ConfigError("BVHWriter needs a model trained on a GestureDataModule")
        representation = bundle_representation(bundle)
        self.output_dir.mkdir(parents=True, exist_ok=True)
        values: list[Tensor] = prediction
        for name, clip in zip(batch.names, values, strict=True):
            motion = decode_output(
                clip.float().cpu().numpy(), representation, self.smoothing, bundle["fps"]
            )
            motion.to_bvh(self.output_dir / f"{name}.bvh")
