"""``OnnxGenerator``: motion for speech from the files ``cospeech export --format onnx`` writes.

The network runs in ONNX Runtime, not PyTorch: the encoder once per clip, the decoder step once
per frame on the attention window this loop cuts out of the memory (the rule in
``cospeech.json``), the postnet once. The features, the statistics and the representation come
from the same files, through cospeech's own pipeline.
"""

from __future__ import annotations

import json
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cospeech.data.clip import Clip
from cospeech.errors import CheckpointError, ConfigError
from cospeech.inference import CodecBackend, GenerationInput, MotionCodec
from cospeech.motion import Motion

__all__ = ["OnnxGenerator"]

Path_ = str | PathLike[str]


class OnnxGenerator(CodecBackend):
    """Generates motion with an exported Tacotron2-family model in ONNX Runtime.

    Args:
        folder: What ``cospeech export --format onnx -o FOLDER`` wrote.
        prenet_dropout: None for the model's default (the preset's: on, as the seed); False
            for deterministic output (equal to :class:`~cospeech.generate.Generator` with
            ``prenet_dropout=False``, to rounding).
        seed: Seed of the dropout masks (NumPy's generator: not PyTorch's masks).
        smoothing: Savitzky-Golay ``(window, order)``, None, or ``"model"`` for the model's.
        threads: ONNX Runtime's intra-op threads (default: its own choice).

    Raises:
        ConfigError: The ``[onnx]`` extra is not installed.
        CheckpointError: The folder is not an export of this version.
    """

    def __init__(
        self,
        folder: Path_,
        prenet_dropout: bool | None = None,
        seed: int | None = 0,
        smoothing: tuple[int, int] | str | None = "model",
        threads: int | None = None,
    ) -> None:
        try:
            import onnxruntime
        except ImportError:
            raise ConfigError(
                "OnnxGenerator needs ONNX Runtime: pip install 'cospeech[onnx]'"
            ) from None
        from cospeech.onnx.export import FORMAT, VERSION

        self.folder = Path(folder)
        meta_path = self.folder / "cospeech.json"
        try:
            meta = json.loads(meta_path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise CheckpointError(f"not a cospeech ONNX export: {exc}", meta_path) from exc
        if not isinstance(meta, dict) or meta.get("format") != FORMAT:
            raise CheckpointError(f"format: expected {FORMAT!r}", meta_path)
        if meta.get("version") != VERSION:
            raise CheckpointError(
                f"version {meta.get('version')!r}: this cospeech reads version {VERSION}", meta_path
            )
        # Another family's graphs (GestureNetwork.onnx_graphs) export, but run elsewhere.
        lacking = [key for key in ("window", "states", "prenet") if key not in meta]
        if lacking:
            raise CheckpointError(
                f"the {meta.get('family')!r} family's export is not the Tacotron2 decoder-step "
                f"form this runtime runs (no {lacking[0]!r})",
                meta_path,
            )
        self.meta = meta
        for name in ("encoder.onnx", "decoder_step.onnx", "postnet.onnx", "arrays.npz"):
            if not (self.folder / name).is_file():
                raise CheckpointError(f"the export lacks {name}", self.folder)
        arrays = dict(np.load(self.folder / "arrays.npz"))
        options = onnxruntime.SessionOptions()
        if threads is not None:
            options.intra_op_num_threads = threads
        self.sessions = {
            name: onnxruntime.InferenceSession(
                str(self.folder / f"{name}.onnx"), options, providers=["CPUExecutionProvider"]
            )
            for name in ("encoder", "decoder_step", "postnet")
        }
        given = meta["smoothing"] if smoothing == "model" else smoothing
        self.codec = self._codec(meta, arrays, meta_path, given)
        prenet = meta["prenet"]
        self.dropout = prenet["inference_dropout"] if prenet_dropout is None else prenet_dropout
        self.seed = seed

    @staticmethod
    def _codec(
        meta: dict[str, Any], arrays: dict[str, NDArray[Any]], source: Path, smoothing: Any
    ) -> MotionCodec:
        """The export's codec: the bundle of ``cospeech.json`` with the arrays beside it."""
        import torch

        bundle = meta["bundle"]
        vectors = bundle.get("word_vectors")
        if isinstance(vectors, dict) and "matrix" in vectors:
            bundle = {
                **bundle,
                "word_vectors": {**vectors, "matrix": torch.from_numpy(arrays["word_vectors"])},
            }
        # The feature statistics are the export's arrays (the checkpoint's, as exported).
        bundle = {
            **bundle,
            "stats": {"mean": arrays["feature_mean"], "std": arrays["feature_std"]},
        }
        motion = None
        if "motion_mean" in arrays and "motion_std" in arrays:
            motion = (arrays["motion_mean"], arrays["motion_std"])
        return MotionCodec.from_bundle(
            bundle,
            motion,
            source=str(source),
            smoothing=None if smoothing is None else (int(smoothing[0]), int(smoothing[1])),
            sample_rate=int(meta["sample_rate"]),
            fps=float(meta["fps"]),
        )

    def generate(
        self, wav: Path_ | Clip, tsv: Path_ | None = None, speaker: int | None = None
    ) -> Motion:
        """Motion for one clip (as :meth:`cospeech.generate.Generator.generate`)."""
        clip = self.codec.clip(GenerationInput(wav, tsv, speaker))
        return self.codec.to_motion(self.network(self.features(clip)), clip.name)

    def values(self, features: NDArray[np.float32]) -> NDArray[np.float64]:
        """The motion ``(T, C)`` in the representation's units (before smoothing), checked."""
        return self.codec.unnormalized(self.network(features))

    def network(self, features: NDArray[np.float32]) -> NDArray[np.float32]:
        """The exported network on ``(T, in_dim)`` normalised features: ``(T, out_dim)``."""
        meta, s = self.meta, self.sessions
        rng = np.random.default_rng(self.seed)
        p = meta["prenet"]["p"]
        steps = len(features)

        def mask(*shape: int) -> NDArray[np.float32]:
            if not self.dropout or p <= 0:
                return np.ones((1, *shape), np.float32)
            return (rng.random((1, *shape)) >= p).astype(np.float32) / np.float32(1 - p)

        x = np.ascontiguousarray(features, dtype=np.float32)[None]
        names = [i.name for i in s["encoder"].get_inputs()]
        given = [x, mask(steps, meta["prenet"]["encoder_mask"])]
        memory, keys = s["encoder"].run(None, dict(zip(names, given, strict=True)))
        behind, ahead, halo = (meta["window"][k] for k in ("behind", "ahead", "halo"))
        width = behind + ahead + 1
        # Rows past the last frame are blocked: zeros will do for their keys and values.
        keys = np.concatenate([keys[0], np.zeros((width, keys.shape[2]), np.float32)])
        values = np.concatenate([memory[0], np.zeros((width, memory.shape[2]), np.float32)])
        # Previous (row 0) and cumulative (row 1) weights; frame j at column halo + j.
        location = np.zeros((2, steps + width + 2 * halo), np.float32)
        state = {k: np.zeros((1, n), np.float32) for k, n in meta["states"].items()}
        frame = np.zeros((1, meta["out_dim"]), np.float32)
        positions = np.arange(width)
        decoded = np.empty((steps, meta["out_dim"]), np.float32)
        step_names = [i.name for i in s["decoder_step"].get_inputs()]
        previous = 0
        for t in range(steps):
            first = min(max(t - behind, 0), steps - 1)
            last = max(min(t + ahead, steps - 1), first)
            blocked = np.where(first + positions > last, -np.inf, 0.0).astype(np.float32)[None]
            inputs = [
                frame, *(state[k] for k in state),
                keys[None, first : first + width], values[None, first : first + width],
                location[None, :, first : first + width + 2 * halo], blocked,
                mask(meta["prenet"]["decoder_mask"]),
            ]  # fmt: skip
            frame, *new, weights = s["decoder_step"].run(
                None, dict(zip(step_names, inputs, strict=True))
            )
            state = dict(zip(state, new, strict=True))
            location[0, halo + previous : halo + previous + width] = 0.0
            location[0, halo + first : halo + first + width] = weights[0]
            location[1, halo + first : halo + first + width] += weights[0]
            previous = first
            decoded[t] = frame[0]
        (refined,) = s["postnet"].run(None, {"decoded": decoded[None]})
        return np.asarray(refined[0])
