"""``Generator``: a checkpoint in, motion for new speech out (no Lightning needed).

::

    generator = Generator.from_checkpoint("model.ckpt")
    motion = generator.generate("speech.wav", "speech.tsv", speaker=3)
    motion.to_bvh("speech.bvh")

A checkpoint written by :class:`~cospeech.lit.GestureModule` carries the inference bundle
(:mod:`cospeech.bundle`): the feature pipeline and its statistics, the word vectors or a
reference to them, the motion representation and the training data's skeleton. Nothing else
is needed. Checkpoints load with ``weights_only=True`` and their configs build registered parts
only.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
from numpy.typing import NDArray

from cospeech.bundle import (
    BUNDLE_KEY,
    MALFORMED,
    bundle_pipeline,
    bundle_representation,
    finite_vector,
    malformed,
)
from cospeech.checkpoint import load_checkpoint
from cospeech.data.batch import collate_clips
from cospeech.data.clip import FPS, SAMPLE_RATE, Clip, check_model_rate
from cospeech.data.genea2023 import DyadicEntry, open_dataset
from cospeech.errors import CheckpointError, ConfigError, CospeechError, GenerationError
from cospeech.features.pipeline import FeaturePipeline, FeatureStats
from cospeech.models import GestureNetwork, build_network
from cospeech.motion import Motion, MotionRepresentation
from cospeech.motion.postprocess import savgol_smooth
from cospeech.motion.resample import check_fps, resample, same_rate
from cospeech.plugins import load_entry_points
from cospeech.registry import registered_only

if TYPE_CHECKING:
    from cospeech.stream import MotionStream

__all__ = [
    "GenerationInput",
    "Generator",
    "dataset_inputs",
    "decode_output",
    "load_checkpoint",
    "torch_device",
]

Path_ = str | PathLike[str]


@dataclass(frozen=True)
class GenerationInput:
    """One clip to generate for: its audio, optional transcript and speaker, and a name.

    Args:
        wav: The speech (a file or a loaded clip).
        tsv: Its transcript.
        speaker: Zero-based speaker index.
        name: Output name (default: the file stem).
        interlocutor: In a dyadic recording, the other party's input (its ``bvh`` is read), for
            models with interlocutor features.
        bvh: The party's motion: read for an interlocutor only.
    """

    wav: Path_ | Clip
    tsv: Path_ | None = None
    speaker: int | None = None
    name: str | None = None
    interlocutor: GenerationInput | None = None
    bvh: Path_ | None = None

    @property
    def label(self) -> str:
        """The clip's name (the file stem by default)."""
        if self.name is not None:
            return self.name
        return self.wav.name if isinstance(self.wav, Clip) else Path(self.wav).stem


def dataset_inputs(root: Path_, split: str) -> tuple[list[GenerationInput], list[str]]:
    """The clips of a GENEA 2022- or 2023-layout split as inputs (speakers from its metadata).

    In the 2023 layout each input carries its interlocutor's (with its motion).

    Returns:
        The inputs, and the problems the dataset reader found (missing files and such).
    """
    entries, problems = open_dataset(root).entries(split)
    items = []
    for e in entries:
        interlocutor = None
        if isinstance(e, DyadicEntry):
            other = e.interlocutor
            interlocutor = GenerationInput(other.wav, other.tsv, other.speaker, bvh=other.bvh)
        items.append(GenerationInput(e.wav, e.tsv, e.speaker, e.name, interlocutor))
    return items, problems


def torch_device(device: str | torch.device) -> torch.device:
    """``device`` as a torch device that this machine has.

    Raises:
        ConfigError: If it is no device name, or names a device that is not here.
    """
    if isinstance(device, torch.device):
        return device
    try:
        parsed = torch.device(device)
    except (RuntimeError, TypeError, ValueError):
        raise ConfigError(
            f"device {device!r}: not a torch device name; expected cpu, cuda, cuda:N or mps"
        ) from None
    if parsed.type == "cuda":
        count = torch.cuda.device_count() if torch.cuda.is_available() else 0
        if (parsed.index or 0) >= count:
            raise ConfigError(f"device {device!r}: this machine has {count} CUDA device(s)")
    elif parsed.type == "mps" and not torch.backends.mps.is_available():
        raise ConfigError(f"device {device!r}: MPS is not available on this machine")
    elif parsed.type not in ("cpu", "cuda", "mps"):
        raise ConfigError(f"device {device!r}: expected cpu, cuda, cuda:N or mps")
    return parsed


def decode_output(
    values: NDArray[np.floating],
    representation: MotionRepresentation,
    smoothing: tuple[int, int] | None = (9, 3),
    fps: float = 30.0,
) -> Motion:
    """Motion values ``(frames, C)`` (the representation's units) -> smoothed, decoded motion."""
    data = np.asarray(values, dtype=np.float64)
    if smoothing is not None:
        data = savgol_smooth(data, *smoothing)
    return representation.decode(data, 1.0 / fps)


class Generator:
    """Generates motion for speech with a trained network of any family.

    Args:
        model: The network, a :class:`~cospeech.models.GestureNetwork` (put in eval mode).
        pipeline: The feature pipeline it was trained with.
        stats: The training set's feature statistics.
        representation: The fitted motion representation (decodes to its skeleton).
        motion_mean: ``(C,)`` mean the network's outputs are scaled back with (models trained
            with ``normalize_motion``), or None.
        motion_std: ``(C,)`` the matching standard deviation, or None.
        smoothing: Savitzky-Golay ``(window, order)`` applied to the output, or None (the
            preset: 9, 3, as the seed).
        prenet_dropout: Tacotron2 only: None for the model's default (the seed's: on at
            inference); False for deterministic output.
        seed: Seed of generation's random draws (Tacotron2: the inference dropout; flow: the
            noise), so that a call gives the same motion every time.
        device: Where the network runs.
        batch_size: Clips decoded together by :meth:`generate_many`.
        sample_rate: Audio rate the features were computed at (audio is resampled to it).
        quantize: ``"int8"`` for int8 dynamic quantisation of the decoder's linear layers and
            cells (Tacotron2, CPU only; faster, with a small deviation from fp32), or None.
        options: The family's generation options (flow: ``steps``, ``solver``, ``guidance``,
            ``window``, ``overlap``; see ``generation_options()`` of the network's class).
        fps: The model's frame rate (the checkpoint's ``fps``): features are computed at it.
        output_fps: The frame rate of the motion returned, resampled from the model's
            (:func:`cospeech.motion.resample`); None for the model's own.
    """

    def __init__(
        self,
        model: GestureNetwork,
        pipeline: FeaturePipeline,
        stats: FeatureStats,
        representation: MotionRepresentation,
        motion_mean: NDArray[np.floating] | None = None,
        motion_std: NDArray[np.floating] | None = None,
        smoothing: tuple[int, int] | None = (9, 3),
        prenet_dropout: bool | None = None,
        seed: int | None = 0,
        device: str | torch.device = "cpu",
        batch_size: int = 16,
        sample_rate: int = SAMPLE_RATE,
        quantize: str | None = None,
        options: Mapping[str, Any] | None = None,
        fps: float = FPS,
        output_fps: float | None = None,
    ) -> None:
        self.sample_rate = sample_rate
        self.fps = fps
        self.output_fps = None if output_fps is None else check_fps(output_fps, "output fps")
        self.device = torch_device(device)
        if quantize is not None:
            if self.device.type != "cpu":
                raise ValueError(f"quantize={quantize!r} runs on the CPU only, not {device}")
            model = model.quantized(quantize)
        self.model = model.eval().to(self.device)
        self.pipeline = pipeline
        self.stats = stats
        self.representation = representation
        self.motion_mean = None if motion_mean is None else np.asarray(motion_mean, np.float64)
        self.motion_std = None if motion_std is None else np.asarray(motion_std, np.float64)
        self.smoothing = smoothing
        given = dict(options or {})
        if prenet_dropout is not None:
            given["prenet_dropout"] = prenet_dropout
        self.options = model.check_generation_options(given)
        self.seed = seed
        self.batch_size = batch_size
        # What the network builds per batch size, built once (Tacotron2: its fused cells, whose
        # copy of the weights takes 45-60 ms at the preset's size, a third of a 1-s clip).
        self._caches: dict[int, Any] = {}
        channels = model.out_dim
        if representation.dim != channels:
            raise CheckpointError(
                f"the representation has {representation.dim} channels, the model {channels}"
            )

    @classmethod
    def from_checkpoint(
        cls, path: Path_, word_vectors: Path_ | None = None, **options: Any
    ) -> Generator:
        """A generator from a checkpoint of :class:`~cospeech.lit.GestureModule`.

        Args:
            path: The ``.ckpt`` file.
            word_vectors: A ``.vec``/``.bin`` file for the transcript features, when the
                checkpoint only refers to one (large vocabularies are not embedded).
            **options: Other :class:`Generator` arguments (``device``, ``smoothing``, ...);
                ``smoothing`` defaults to the checkpoint's (the recipe's ``model.smoothing``).

        Raises:
            CheckpointError: If the checkpoint is unreadable, lacks the bundle (not trained
                with a GestureDataModule), or names parts that are not registered (a
                part of your own: import the module that registers it first, or install it
                as a ``cospeech.parts`` entry point; see :mod:`cospeech.plugins`).
        """
        source = str(path)
        if "device" in options:  # before the load, so that a typo is not blamed on the file
            options["device"] = torch_device(options["device"])
        load_entry_points()  # installed packages' parts, which the checkpoint may name
        checkpoint = load_checkpoint(path)
        try:
            return cls._from_contents(checkpoint, source, word_vectors, options)
        except CospeechError:
            raise
        except MALFORMED as exc:  # the last net: any field of a kind nothing above expects
            raise malformed(source, exc) from exc

    @classmethod
    def _from_contents(
        cls,
        checkpoint: dict[str, Any],
        source: str,
        word_vectors: Path_ | None,
        options: dict[str, Any],
    ) -> Generator:
        bundle = checkpoint.get(BUNDLE_KEY)
        if not isinstance(bundle, dict):
            raise CheckpointError(
                "the checkpoint has no cospeech bundle (features, statistics, representation); "
                "it was not trained with a GestureDataModule",
                source,
            )
        hparams = checkpoint.get("hyper_parameters") or {}
        state = checkpoint["state_dict"]
        if not isinstance(hparams, dict) or not isinstance(hparams.get("network") or {}, dict):
            raise CheckpointError("hyper_parameters.network: expected a mapping", source)
        if not isinstance(state, dict) or not all(isinstance(k, str) for k in state):
            raise CheckpointError("state_dict: expected a mapping of parameter names", source)
        network = {k.removeprefix("model."): v for k, v in state.items() if k.startswith("model.")}
        try:
            with registered_only():
                model = build_network(hparams.get("network"), "hyper_parameters.network")
            model.load_state_dict(network)
        except (CospeechError, *MALFORMED) as exc:
            raise CheckpointError(f"cannot rebuild the network: {exc}", source) from exc
        pipeline, stats = bundle_pipeline(bundle, word_vectors, source)
        representation = bundle_representation(bundle, source)
        mean = std = None
        if hparams.get("normalize_motion"):
            channels = model.out_dim
            mean = finite_vector(
                state.get("motion_mean"), channels, "state_dict.motion_mean", source
            )
            std = finite_vector(
                state.get("motion_std"), channels, "state_dict.motion_std", source, positive=True
            )
        rate = bundle.get("sample_rate", SAMPLE_RATE)
        if not isinstance(rate, int) or isinstance(rate, bool) or not 8000 <= rate <= 192_000:
            raise CheckpointError(
                f"sample_rate: expected an audio rate in Hz, got {rate!r}", source
            )
        options.setdefault("sample_rate", rate)
        try:
            options.setdefault("fps", check_model_rate(bundle.get("fps", FPS), rate, "fps"))
        except CospeechError as exc:
            raise CheckpointError(str(exc), source) from exc
        if "smoothing" not in options and "smoothing" in hparams:
            options["smoothing"] = _smoothing(hparams["smoothing"], source)
        return cls(model, pipeline, stats, representation, mean, std, **options)

    # ----------------------------------------------------------------------------------------
    def clip(self, item: GenerationInput) -> Clip:
        """The clip of an input, loaded at the pipeline's sample rate.

        An input's speaker, when it names one, replaces the speaker of a clip given loaded.
        """
        clip = self._party(item, motion=False)
        if item.interlocutor is not None:
            clip = dataclasses.replace(clip, interlocutor=self._party(item.interlocutor, True))
        return clip

    def _party(self, item: GenerationInput, motion: bool) -> Clip:
        """One party's clip: given loaded (its speaker replaced when named) or read."""
        if isinstance(item.wav, Clip):
            clip = item.wav
            if item.speaker is not None:
                clip = dataclasses.replace(clip, speaker=item.speaker)
            if not same_rate(clip.fps, self.fps):  # the model's rate, its motion resampled
                moved = None if clip.motion is None else resample(clip.motion, self.fps)
                clip = dataclasses.replace(clip, fps=self.fps, motion=moved)
            return clip
        bvh = item.bvh if motion else None
        return Clip.from_files(item.wav, item.tsv, item.speaker, bvh, self.sample_rate, self.fps)

    @property
    def n_speakers(self) -> int | None:
        """Speakers the checkpoint knows (indices ``0 .. n - 1``), None without speaker input."""
        from cospeech.features.speaker import SpeakerExtractor

        for e in self.pipeline.extractors:
            if isinstance(e, SpeakerExtractor):
                return e.n_speakers
        return None

    def features(self, clip: Clip) -> NDArray[np.float32]:
        """``(frames, D)`` normalised input features of a clip."""
        if clip.speaker is None:
            warnings.warn(
                f"clip {clip.name!r}: no speaker given; the speaker features are zero",
                stacklevel=2,
            )
        return self.stats.normalize(self.pipeline.extract(clip).values)

    def to_motion(self, values: NDArray[np.floating], name: str = "clip") -> Motion:
        """Network output ``(frames, C)`` -> smoothed, decoded motion at the output rate.

        Raises:
            GenerationError: The output is not finite (broken weights or statistics).
        """
        data = self.unnormalized(values, name)
        motion = decode_output(data, self.representation, self.smoothing, self.fps)
        return motion if self.output_fps is None else resample(motion, self.output_fps)

    def unnormalized(self, values: NDArray[np.floating], name: str = "clip") -> NDArray[np.float64]:
        """Network output ``(frames, C)`` in the representation's units, checked.

        The motion statistics are undone for models trained on normalised motion.

        Raises:
            GenerationError: The output is not finite (broken weights or statistics).
        """
        data = np.asarray(values, dtype=np.float64)
        if not np.isfinite(data).all():
            raise GenerationError(
                f"clip {name!r}: the model's output is not finite; the checkpoint's weights or "
                "feature statistics are broken (or the input features are out of range)"
            )
        if self.motion_std is not None and self.motion_mean is not None:
            data = data * self.motion_std + self.motion_mean
        return data

    def generate(
        self, wav: Path_ | Clip, tsv: Path_ | None = None, speaker: int | None = None
    ) -> Motion:
        """Motion for one clip: a frame per ``1 / fps`` s of its audio (at :attr:`output_fps`).

        Args:
            wav: The speech (any rate; resampled to the pipeline's), or a loaded :class:`Clip`.
            tsv: Its word-timed transcript; without one the text features are zero and the
                silence flag comes from the audio energy (with a warning).
            speaker: Zero-based speaker index; without one the speaker features are zero.
        """
        return self.generate_many([GenerationInput(wav, tsv, speaker)])[0]

    def generate_many(
        self, items: Iterable[GenerationInput], progress: bool = False
    ) -> list[Motion]:
        """Motion for many clips, decoded ``batch_size`` at a time in one padded batch."""
        return [motion for _, motion in self.iter_generate(list(items), progress)]

    def cache(self, batch_size: int) -> Any:
        """The network's generation cache for batches of ``batch_size``, built on first use.

        The generator's model does not change, so the cache stays valid; a folder's batches
        come in at most two sizes (full ones and the last).
        """
        if batch_size not in self._caches:
            if len(self._caches) >= 2:
                self._caches.pop(next(iter(self._caches)))
            with torch.no_grad():
                self._caches[batch_size] = self.model.generation_cache(batch_size)
        return self._caches[batch_size]

    def iter_generate(
        self, items: Sequence[GenerationInput], progress: bool = False
    ) -> Iterable[tuple[GenerationInput, Motion]]:
        """Yields ``(input, motion)`` as each batch finishes (longest clips batched together)."""
        from tqdm import tqdm

        clips = [(item, self.clip(item)) for item in items]
        order = sorted(range(len(clips)), key=lambda i: -clips[i][1].n_frames)
        bar = tqdm(
            total=len(clips), desc="generate", unit="clip", disable=not progress or not clips
        )
        for start in range(0, len(order), self.batch_size):
            chunk = [clips[i] for i in order[start : start + self.batch_size]]
            batch = collate_clips([(c.name, self.features(c), None) for _, c in chunk])
            out = self.model.generate(
                batch.features.to(self.device),
                batch.lengths.to(self.device),
                seed=self.seed,
                keep_alignments=False,
                cache=self.cache(len(chunk)),
                **self.options,
            )
            values = out.postnet.float().cpu().numpy()
            for k, (item, _) in enumerate(chunk):
                n = int(batch.lengths[k])
                yield item, self.to_motion(values[k, :n], item.label)
                bar.update()
        bar.close()

    def open_stream(self, speaker: int | None = None, name: str = "stream") -> MotionStream:
        """A :class:`~cospeech.stream.MotionStream`: push audio chunks, get frames as decided.

        Raises:
            FeatureError: A feature needs the whole recording (a transcript, Praat's pitch).
            GenerationError: The network cannot stream (train the ``realtime`` recipe).
        """
        from cospeech.stream import MotionStream

        return MotionStream(self, speaker, name)

    def stream(
        self, chunks: Iterable[NDArray[np.floating]], speaker: int | None = None
    ) -> Iterator[Motion]:
        """Motion for live audio: each piece as soon as the chunks so far decide it.

        The pieces joined are :meth:`generate`'s motion for the whole recording, to rounding.

        Args:
            chunks: Mono float samples at :attr:`sample_rate`, in pieces of any size.
            speaker: Zero-based speaker index, or None.

        Yields:
            The frames each chunk decided (chunks that decide none yield nothing), then the
            last ones once the chunks end.
        """
        stream = self.open_stream(speaker)
        for chunk in chunks:
            motion = stream.push(chunk)
            if motion.n_frames:
                yield motion
        yield stream.finish()

    def generate_to_folder(
        self, items: Sequence[GenerationInput], out: Path_, progress: bool = True
    ) -> list[Path]:
        """Writes ``<out>/<name>.bvh`` for every input, atomically; finished files are skipped.

        Returns:
            The files written by this call.
        """
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        todo = [item for item in items if not (out / f"{item.label}.bvh").is_file()]
        written = []
        for item, motion in self.iter_generate(todo, progress):
            path = out / f"{item.label}.bvh"
            motion.to_bvh(path)
            written.append(path)
        return written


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
