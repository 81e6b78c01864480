"""``InferenceCheckpoint``: a checkpoint of ``cospeech fit`` read once, every field checked.

Everything that runs a trained model starts here: :class:`~cospeech.generate.Generator` (and
through it the stream), ``cospeech export`` and, through the bundle the export writes,
:class:`~cospeech.onnx.OnnxGenerator`. It holds plain data (the network's spec and weights, the
inference bundle, the motion statistics, the smoothing and the rates) and builds the parts on
request: :meth:`~InferenceCheckpoint.build_network` and :meth:`~InferenceCheckpoint.codec`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import torch

from cospeech.bundle import BUNDLE_KEY, MALFORMED, malformed
from cospeech.checkpoint import load_checkpoint
from cospeech.data.clip import FPS, SAMPLE_RATE, check_model_rate
from cospeech.errors import CheckpointError, CospeechError
from cospeech.inference.codec import MotionCodec
from cospeech.inference.inputs import Path_
from cospeech.models import GestureNetwork, build_network
from cospeech.plugins import load_entry_points
from cospeech.registry import registered_only

__all__ = ["InferenceCheckpoint"]

#: The smoothing of a checkpoint whose hyper-parameters name none (the preset's: the seed's).
DEFAULT_SMOOTHING = (9, 3)
#: ``smoothing="model"``: the checkpoint's own (the recipe's ``model.smoothing``).
MODEL = "model"


@dataclass(frozen=True)
class InferenceCheckpoint:
    """What a checkpoint holds for inference.

    Args:
        source: Where it was read from, for messages.
        network: The network's spec (``hyper_parameters.network``).
        state: The network's weights (``state_dict`` without the ``model.`` prefix).
        bundle: The inference bundle (:mod:`cospeech.bundle`).
        hparams: The module's hyper-parameters.
        sample_rate: Audio rate the features were computed at.
        fps: The model's frame rate.
        smoothing: The recipe's Savitzky-Golay ``(window, order)``, or None.
        motion_stats: ``(mean, std)`` of the motion for models trained with
            ``normalize_motion`` (checked by :meth:`codec`), or None.
    """

    source: str
    network: dict[str, Any]
    state: dict[str, torch.Tensor]
    bundle: dict[str, Any]
    hparams: dict[str, Any] = field(default_factory=dict)
    sample_rate: int = SAMPLE_RATE
    fps: float = FPS
    smoothing: tuple[int, int] | None = DEFAULT_SMOOTHING
    motion_stats: tuple[Any, Any] | None = None

    @classmethod
    def read(cls, path: Path_) -> InferenceCheckpoint:
        """Reads a ``.ckpt`` file of :class:`~cospeech.lit.GestureModule` (safely, once).

        Installed packages' parts are registered first (the checkpoint may name them).

        Raises:
            UsageError: If ``path`` is a URL.
            CheckpointError: The file is unreadable, lacks the bundle (not trained with a
                GestureDataModule), or a field is of the wrong kind.
        """
        load_entry_points()
        source = str(path)
        contents = load_checkpoint(path)
        try:
            return cls.from_contents(contents, source)
        except CospeechError:
            raise
        except MALFORMED as exc:  # the last net: any field of a kind nothing here expects
            raise malformed(source, exc) from exc

    @classmethod
    def from_contents(cls, contents: dict[str, Any], source: str) -> InferenceCheckpoint:
        """The checkpoint of a loaded checkpoint dictionary (see :meth:`read`)."""
        bundle = contents.get(BUNDLE_KEY)
        if not isinstance(bundle, dict):
            raise CheckpointError(
                "the checkpoint has no cospeech bundle (features, statistics, representation); "
                "it was not trained with a GestureDataModule",
                source,
            )
        hparams = contents.get("hyper_parameters") or {}
        state = contents["state_dict"]
        if not isinstance(hparams, dict) or not isinstance(hparams.get("network") or {}, dict):
            raise CheckpointError("hyper_parameters.network: expected a mapping", source)
        if not isinstance(state, dict) or not all(isinstance(k, str) for k in state):
            raise CheckpointError("state_dict: expected a mapping of parameter names", source)
        rate = bundle.get("sample_rate", SAMPLE_RATE)
        if not isinstance(rate, int) or isinstance(rate, bool) or not 8000 <= rate <= 192_000:
            raise CheckpointError(
                f"sample_rate: expected an audio rate in Hz, got {rate!r}", source
            )
        try:
            fps = check_model_rate(bundle.get("fps", FPS), rate, "fps")
        except CospeechError as exc:
            raise CheckpointError(str(exc), source) from exc
        motion_stats = None
        if hparams.get("normalize_motion"):
            motion_stats = (state.get("motion_mean"), state.get("motion_std"))
        return cls(
            source=source,
            network=hparams.get("network") or {},
            state={k.removeprefix("model."): v for k, v in state.items() if k.startswith("model.")},
            bundle=bundle,
            hparams=hparams,
            sample_rate=rate,
            fps=fps,
            smoothing=_smoothing(hparams.get("smoothing", DEFAULT_SMOOTHING), source),
            motion_stats=motion_stats,
        )

    def build_network(self) -> GestureNetwork:
        """The network of its spec (registered parts only) with its weights, in eval mode.

        Raises:
            CheckpointError: The spec names no registered family, or the weights do not fit.
        """
        try:
            with registered_only():
                model = build_network(self.network, "hyper_parameters.network")
            model.load_state_dict(self.state)
        except (CospeechError, *MALFORMED) as exc:
            raise CheckpointError(f"cannot rebuild the network: {exc}", self.source) from exc
        return model.eval()

    def codec(
        self,
        word_vectors: Path_ | None = None,
        smoothing: tuple[int, int] | str | None = MODEL,
        output_fps: float | None = None,
    ) -> MotionCodec:
        """The checkpoint's :class:`~cospeech.inference.MotionCodec`.

        Args:
            word_vectors: A ``.vec``/``.bin`` file for the transcript features, when the
                checkpoint only refers to one (large vocabularies are not embedded).
            smoothing: ``"model"`` for the checkpoint's, a ``(window, order)``, or None.
            output_fps: The rate of the motion the codec returns (None: the model's).

        Raises:
            CheckpointError: A field of the bundle is missing or of the wrong kind.
        """
        try:
            return MotionCodec.from_bundle(
                self.bundle,
                self.motion_stats,
                word_vectors,
                self.source,
                smoothing=self.smoothing if smoothing == MODEL else smoothing,
                sample_rate=self.sample_rate,
                fps=self.fps,
                output_fps=output_fps,
            )
        except CospeechError:
            raise
        except MALFORMED as exc:
            raise malformed(self.source, exc) from exc


def _smoothing(value: Any, source: str) -> tuple[int, int] | None:
    """A checkpoint's ``smoothing`` hyper-parameter, checked."""
    if value is None:
        return None
    if (
        isinstance(value, list | tuple)
        and len(value) == 2
        and all(isinstance(v, int) and not isinstance(v, bool) for v in value)
    ):
        return int(value[0]), int(value[1])
    raise CheckpointError(
        f"hyper_parameters.smoothing: expected [window, order] or None, got {value!r}", source
    )
