"""Lightning callbacks."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import lightning
from lightning.pytorch.callbacks import BasePredictionWriter, ModelCheckpoint
from lightning.pytorch.utilities.exceptions import SIGTERMException
from torch import Tensor

from cospeech.bundle import bundle_representation
from cospeech.errors import ConfigError
from cospeech.inference import decode_output

__all__ = ["BVHWriter", "LastCheckpoint"]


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


class LastCheckpoint(lightning.Callback):
    """Saves the final weights as ``last.ckpt`` when ``fit`` ends or is stopped (Ctrl-C, SIGTERM).

    Lightning's :class:`~lightning.pytorch.callbacks.ModelCheckpoint` writes ``last.ckpt`` only
    when it saves anything else (after a validation or every n steps), so a run whose last step
    falls between two saves left older weights under that name. This writes it again at the
    last step, with each checkpoint callback that keeps a last checkpoint (the first checkpoint
    callback when none does). ``cospeech fit`` adds it to every run.
    """

    def on_train_end(
        self, trainer: lightning.Trainer, pl_module: lightning.LightningModule
    ) -> None:
        """Saves ``last.ckpt`` at the final step unless it was saved there already."""
        self.save(trainer)

    def on_exception(
        self,
        trainer: lightning.Trainer,
        pl_module: lightning.LightningModule,
        exception: BaseException,
    ) -> None:
        """On Ctrl-C or SIGTERM, saves the weights reached and says where, in one line.

        A crash saves nothing: its weights may be broken. Lightning raises ``SIGTERMException``
        after a whole step, so the step's weights are consistent; Ctrl-C may land within one.
        """
        if isinstance(exception, (KeyboardInterrupt, SIGTERMException)):
            for path in self.save(trainer):
                if trainer.is_global_zero:
                    print(f"saved step {trainer.global_step}: {path}", file=sys.stderr)

    @staticmethod
    def save(trainer: lightning.Trainer) -> list[str]:
        """Writes each keeping callback's ``last.ckpt`` at ``trainer.global_step``; their paths."""
        callbacks = [c for c in trainer.checkpoint_callbacks if isinstance(c, ModelCheckpoint)]
        paths = []
        for callback in [c for c in callbacks if c.save_last] or callbacks[:1]:
            callback.save_last = callback.save_last or True
            # Lightning saves last.ckpt with anything it saves, so a save at this step was one.
            if not (
                callback._last_global_step_saved == trainer.global_step and callback.last_model_path
            ):
                callback._save_last_checkpoint(trainer, callback._monitor_candidates(trainer))
            if callback.last_model_path:
                paths.append(callback.last_model_path)
        return paths
