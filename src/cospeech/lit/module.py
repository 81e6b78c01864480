"""``GestureModule``: the Lightning side of training (the network itself stays pure torch)."""

from __future__ import annotations

import warnings
from collections.abc import Iterable
from typing import Any

import lightning
import torch
from torch import Tensor, nn

from cospeech.bundle import BUNDLE_KEY
from cospeech.data.batch import GestureBatch
from cospeech.errors import ConfigError, TrainingError
from cospeech.losses import LossTerm, WeightedSum
from cospeech.models import GestureNetwork, GestureOutput, build_network
from cospeech.options import check_range
from cospeech.parts import part_spec
from cospeech.seeding import base_seed, global_batch, keyed_seed

__all__ = ["GestureModule", "adam"]


class GestureModule(lightning.LightningModule):
    """Trains a network of any family (:class:`~cospeech.models.GestureNetwork`).

    Every argument is plain data, saved as hyper-parameters, so a checkpoint rebuilds the module.
    When fitted with a :class:`~cospeech.data.GestureDataModule`, the module also takes the
    data's inference bundle (feature pipeline spec and statistics, word vectors or their
    reference, representation and skeleton) and saves it in every checkpoint, so that
    :class:`~cospeech.Generator` needs the checkpoint alone.

    Args:
        network: The network: a :class:`~cospeech.models.GestureNetwork` of any family
            (``tacotron2``, ``flow``, or your own), or its ``{class_path, init_args}`` spec;
            default the preset's Tacotron2.
        loss: Named :class:`~cospeech.losses.LossTerm` objects or specs of the ``WeightedSum``;
            default the family's (:meth:`~cospeech.models.GestureNetwork.default_loss`: for
            Tacotron2 the preset's eqs. 6-8) with ``root_channels`` root-translation channels.
        root_channels: Root translation channels at the end of the motion (3 full body, 0 upper
            body), for the default loss.
        lr: Adam learning rate (1e-4).
        weight_decay: Adam weight decay (1e-6).
        teacher_forcing: Probability of feeding the target frame (1: always, as the seed);
            autoregressive families only (others refuse anything but 1).
        nonfinite: What a non-finite training loss does: ``"raise"`` stops training with a
            :class:`~cospeech.errors.TrainingError` naming the step and the batch's clips,
            before the weights are touched; ``"skip"`` leaves the batch out with a warning.
        normalize_motion: Train on motion z-scored with the training set's per-channel mean and
            std (taken from the DataModule at fit time and stored in the checkpoint); outputs
            are mapped back. The seed, and so the preset, train on the raw exp-maps (False);
            small models learn much faster normalised.
        smoothing: Savitzky-Golay ``(window, order)`` that generation applies to the output
            (the preset: 9, 3), or None; stored in the checkpoint, where
            :meth:`~cospeech.Generator.from_checkpoint` takes it from.
    """

    motion_mean: Tensor
    motion_std: Tensor
    has_motion_stats: Tensor

    def __init__(
        self,
        # Typed with the parts' classes for LightningCLI; specs are taken too (checkpoints).
        network: GestureNetwork | None = None,
        loss: dict[str, LossTerm] | None = None,
        root_channels: int = 3,
        lr: float = 1e-4,
        weight_decay: float = 1e-6,
        teacher_forcing: float = 1.0,
        normalize_motion: bool = False,
        nonfinite: str = "raise",
        smoothing: tuple[int, int] | None = (9, 3),
    ) -> None:
        super().__init__()
        check_range("model.lr", lr, 0, 10, low_open=True)
        check_range("model.weight_decay", weight_decay, 0, 10)
        check_range("model.teacher_forcing", teacher_forcing, 0, 1)
        check_range("model.root_channels", root_channels, 0, 1000, whole=True)
        if nonfinite not in ("raise", "skip"):
            raise ConfigError(f"model.nonfinite: expected 'raise' or 'skip', got {nonfinite!r}")
        if smoothing is not None:
            window, order = smoothing
            if window % 2 == 0 or not 0 <= order < window:
                raise ConfigError(
                    f"model.smoothing: expected [odd window, order below it], got {list(smoothing)}"
                )
            smoothing = (int(window), int(order))
        self.nonfinite = nonfinite
        given: Any = network
        self.model: GestureNetwork = (
            given if isinstance(given, GestureNetwork) else build_network(given)
        )
        out_dim = self.model.out_dim
        self.normalize_motion = normalize_motion
        self.register_buffer("motion_mean", torch.zeros(out_dim))
        self.register_buffer("motion_std", torch.ones(out_dim))
        self.register_buffer("has_motion_stats", torch.tensor(False))
        self.loss = (
            WeightedSum(loss) if loss is not None else self.model.default_loss(root_channels)
        )
        # The parts as their specs, so a checkpoint holds plain data and rebuilds the module
        # (LightningCLI would otherwise save its own config, and a Python caller the objects).
        terms = self.loss.terms.items()
        loss_specs = {n: part_spec(t) for n, t in terms if isinstance(t, LossTerm)}
        self.save_hyperparameters(
            {
                "network": part_spec(self.model),
                "loss": None if loss is None else loss_specs,
                "root_channels": root_channels,
                "lr": lr,
                "weight_decay": weight_decay,
                "teacher_forcing": teacher_forcing,
                "normalize_motion": normalize_motion,
                "nonfinite": nonfinite,
                "smoothing": None if smoothing is None else list(smoothing),
            }
        )
        self.lr, self.weight_decay, self.teacher_forcing = lr, weight_decay, teacher_forcing
        # Plain data (no tensors but the embedded word vectors), saved in every checkpoint.
        self.bundle: dict[str, Any] | None = None
        self.recipe: str | None = None

    def setup(self, stage: str) -> None:
        """Checks the data fits the network; takes the bundle and motion statistics from it."""
        datamodule = getattr(self.trainer, "datamodule", None)
        if datamodule is not None and hasattr(datamodule, "inference_bundle"):
            datamodule.setup(stage)
            self._check_dims(datamodule)
            if stage == "fit" or self.bundle is None:
                self.bundle = datamodule.inference_bundle()
        if self.normalize_motion and not bool(self.has_motion_stats) and stage == "fit":
            if datamodule is None or not hasattr(datamodule, "motion_stats"):
                raise ConfigError(
                    "normalize_motion needs a GestureDataModule to take statistics from"
                )
            mean, std = datamodule.motion_stats()
            self.motion_mean.copy_(torch.as_tensor(mean))
            self.motion_std.copy_(torch.as_tensor(std))
            self.has_motion_stats.fill_(True)

    def _check_dims(self, datamodule: Any) -> None:
        expected = {"in_dim": datamodule.feature_dim}
        if datamodule.has_motion:
            expected["out_dim"] = datamodule.motion_dim
        actual = {"in_dim": self.model.in_dim, "out_dim": self.model.out_dim}
        for name, value in expected.items():
            if actual[name] != value:
                raise ConfigError(
                    f"model.network.{name} is {actual[name]} but the data has {value} "
                    f"{'feature' if name == 'in_dim' else 'motion'} channels "
                    f"(cache {datamodule.cache}); set model.network.init_args.{name}: {value} "
                    f"(option --model.network.{name} {value})"
                )

    def on_save_checkpoint(self, checkpoint: dict[str, Any]) -> None:
        """Adds the inference bundle and the recipe, so the checkpoint generates on its own."""
        if self.bundle is not None:
            checkpoint[BUNDLE_KEY] = {**self.bundle, "recipe": self.recipe}

    def on_load_checkpoint(self, checkpoint: dict[str, Any]) -> None:  # noqa: D102
        bundle = checkpoint.get(BUNDLE_KEY)
        if bundle is not None:
            self.bundle = {k: v for k, v in bundle.items() if k != "recipe"}
            self.recipe = bundle.get("recipe")

    def to_model_space(self, motion: Tensor) -> Tensor:
        """Motion -> what the network predicts (z-scored when ``normalize_motion``)."""
        return (motion - self.motion_mean) / self.motion_std if self.normalize_motion else motion

    def from_model_space(self, values: Tensor) -> Tensor:
        """Inverse of :meth:`to_model_space`."""
        return values * self.motion_std + self.motion_mean if self.normalize_motion else values

    def _loss(self, batch: GestureBatch, stage: str) -> tuple[Tensor, GestureOutput]:
        if batch.motion is None:
            raise ValueError(f"{stage} batches need motion targets")
        target = self.to_model_space(batch.motion)
        output = self.model(batch.features, batch.lengths, target, self.teacher_forcing)
        total, parts = self.loss(output, target, batch.lengths)
        size = len(batch.lengths)
        sync = stage != "train"  # epoch-level values are averaged over processes under DDP
        self.log(f"{stage}/loss", total, prog_bar=True, batch_size=size, sync_dist=sync)
        for name, value in parts.items():
            self.log(f"{stage}/{name}", value, batch_size=size, sync_dist=sync)
        return total, output

    def on_train_batch_start(self, batch: GestureBatch, batch_index: int) -> None:
        """Reseeds the global generator for this batch (dropout, scheduled sampling).

        Keyed by the global batch number, so a run resumed from any checkpoint draws what the
        uninterrupted run drew (see :mod:`cospeech.seeding`).
        """
        number = global_batch(self.trainer, batch_index)
        torch.manual_seed(keyed_seed(base_seed(), number, self.global_rank, "step"))

    def training_step(self, batch: GestureBatch, batch_index: int) -> Tensor | None:
        """The loss of a batch; a non-finite one raises or skips (see ``nonfinite``)."""
        loss = self._loss(batch, "train")[0]
        if bool(torch.isfinite(loss)):
            return loss
        clips = ", ".join(batch.names[:4]) + (" ..." if len(batch.names) > 4 else "")
        message = (
            f"non-finite training loss ({float(loss)}) at step {self.global_step}, batch "
            f"{batch_index} (clips {clips})"
        )
        if self.nonfinite == "skip":
            warnings.warn(f"{message}; batch skipped", stacklevel=2)
            return None  # Lightning then skips the backward pass and the optimizer step
        raise TrainingError(
            f"{message}; the weights were not updated with it. Check those clips' features, "
            "lower model.lr, or set model.nonfinite: skip to leave such batches out"
        )

    def validation_step(self, batch: GestureBatch, batch_index: int) -> Tensor:
        """Teacher-forced loss; the first batch's first alignment is logged as an image."""
        loss, output = self._loss(batch, "val")
        if batch_index == 0 and output.alignments is not None:
            n = int(batch.lengths[0])
            self.log_alignment(output.alignments[0, :n, :n])
        return loss

    def log_alignment(self, alignment: Tensor) -> None:
        """Logs ``(T_out, T_in)`` attention weights as an image (decoder steps down the rows).

        Uses the logger's image call where it has one (TensorBoard's ``add_image``, Weights &
        Biases' ``log_image``); other loggers are left alone.
        """
        image = (alignment / alignment.max().clamp_min(1e-12)).detach().float().cpu()
        for logger in self.loggers:
            add_image = getattr(getattr(logger, "experiment", None), "add_image", None)
            if add_image is not None:
                add_image("val/alignment", image[None], self.global_step)
            elif hasattr(logger, "log_image"):
                logger.log_image(key="val/alignment", images=[image.numpy()], step=self.global_step)

    def predict_step(self, batch: GestureBatch, batch_index: int) -> list[Tensor]:
        """Free-running motion of each clip, ``(its frames, C)``."""
        output = self.model.generate(batch.features, batch.lengths, keep_alignments=False)
        motion = self.from_model_space(output.postnet)
        return [motion[i, :n] for i, n in enumerate(batch.lengths.tolist())]

    def configure_optimizers(self) -> torch.optim.Optimizer:  # noqa: D102
        trainer = self._trainer
        mixed = trainer is not None and str(trainer.precision).endswith("-mixed")
        return adam(self.parameters(), self.lr, self.weight_decay, mixed)


def adam(
    parameters: Iterable[nn.Parameter], lr: float, weight_decay: float, mixed: bool = False
) -> torch.optim.Adam:
    """The training's Adam, fused (one kernel over all the parameters) where it can be.

    Fused, a step over the preset's 28.6 M parameters is one kernel instead of a loop over its
    tensors, several times faster on CPU. Not under mixed precision (``mixed``): a fused Adam
    unscales the gradients inside its step, and Lightning's gradient clipping must unscale them
    before it. torch has a fused Adam for CPU tensors from 2.4 (for CUDA from 2.0); before, CPU
    training takes the loop-over-tensors one.
    """
    parameters = list(parameters)
    devices = ("cpu", "cuda") if torch.__version__ >= "2.4" else ("cuda",)
    fused = not mixed and all(
        p.is_floating_point() and p.device.type in devices for p in parameters
    )
    return torch.optim.Adam(parameters, lr=lr, weight_decay=weight_decay, fused=fused)
