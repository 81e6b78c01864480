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

from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
from numpy.typing import NDArray

from cospeech.data.batch import collate_clips
from cospeech.data.clip import FPS, SAMPLE_RATE, Clip
from cospeech.errors import ConfigError, MotionError
from cospeech.features.pipeline import FeaturePipeline, FeatureStats
from cospeech.inference import (
    CodecBackend,
    GenerationInput,
    InferenceCheckpoint,
    MotionCodec,
    dataset_inputs,
    decode_output,
)
from cospeech.inference.inputs import Path_
from cospeech.models import GestureNetwork
from cospeech.motion import Motion, MotionRepresentation
from cospeech.motion.files import MOTION_SUFFIXES, write_motion

if TYPE_CHECKING:
    from cospeech.motion.retarget import Character
    from cospeech.stream import MotionStream
    from cospeech.transcribe import Transcriber

__all__ = [
    "GenerationInput",
    "Generator",
    "dataset_inputs",
    "decode_output",
    "torch_device",
]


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


class Generator(CodecBackend):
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
        codec = MotionCodec(
            pipeline, stats, representation, motion_mean, motion_std, smoothing, sample_rate, fps,
            output_fps,
        )  # fmt: skip
        self._setup(model, codec, prenet_dropout, seed, device, batch_size, quantize, options)

    def _setup(
        self,
        model: GestureNetwork,
        codec: MotionCodec,
        prenet_dropout: bool | None = None,
        seed: int | None = 0,
        device: str | torch.device = "cpu",
        batch_size: int = 16,
        quantize: str | None = None,
        options: Mapping[str, Any] | None = None,
        source: str = "checkpoint",
    ) -> None:
        self.codec = codec
        self.device = torch_device(device)
        if quantize is not None:
            if self.device.type != "cpu":
                raise ValueError(f"quantize={quantize!r} runs on the CPU only, not {device}")
            model = model.quantized(quantize)
        self.model = model.eval().to(self.device)
        given = dict(options or {})
        if prenet_dropout is not None:
            given["prenet_dropout"] = prenet_dropout
        self.options = model.check_generation_options(given)
        self.seed = seed
        self.batch_size = batch_size
        # What the network builds per batch size, built once (Tacotron2: its fused cells).
        self._caches: dict[int, Any] = {}
        codec.check_network(model.in_dim, model.out_dim, source)

    @classmethod
    def from_inference(
        cls,
        checkpoint: InferenceCheckpoint,
        word_vectors: Path_ | None = None,
        smoothing: tuple[int, int] | str | None = "model",
        output_fps: float | None = None,
        character: Character | Path_ | None = None,
        joint_map: Mapping[str, str | None] | Path_ | None = None,
        **options: Any,
    ) -> Generator:
        """A generator of a checkpoint already read.

        Args:
            checkpoint: The checkpoint (:meth:`InferenceCheckpoint.read
                <cospeech.inference.InferenceCheckpoint.read>`).
            word_vectors: A ``.vec``/``.bin`` file for the transcript features, when the
                checkpoint only refers to one (large vocabularies are not embedded).
            smoothing: ``"model"`` for the checkpoint's (the recipe's ``model.smoothing``), a
                ``(window, order)``, or None.
            output_fps: The frame rate of the motion returned (None: the model's, or the
                character file's with a ``character``).
            character: A character to put the motion on (its BVH file, or a
                :class:`~cospeech.motion.retarget.Character`), streams included; None for the
                model's skeleton.
            joint_map: The character's joint pairs replacing the ones found, or a YAML map.
            **options: ``prenet_dropout``, ``seed``, ``device``, ``batch_size``, ``quantize``,
                ``options`` (the family's generation options), as :class:`Generator` takes.
        """
        if "device" in options:  # before anything is built, so that a typo is said first
            options["device"] = torch_device(options["device"])
        model = checkpoint.build_network()
        codec = checkpoint.codec(word_vectors, smoothing, output_fps)
        if character is not None:
            codec.put_on(character, joint_map)
        generator = cls.__new__(cls)
        generator._setup(model, codec, source=checkpoint.source, **options)
        return generator

    @classmethod
    def from_checkpoint(
        cls, path: Path_, word_vectors: Path_ | None = None, **options: Any
    ) -> Generator:
        """A generator from a checkpoint of :class:`~cospeech.lit.GestureModule`.

        Args:
            path: The ``.ckpt`` file.
            word_vectors: A ``.vec``/``.bin`` file for the transcript features, when the
                checkpoint only refers to one (large vocabularies are not embedded).
            **options: Other arguments of :meth:`from_inference` (``device``, ``smoothing``,
                ``output_fps``, ``character``, ...); ``smoothing`` defaults to the checkpoint's.

        Raises:
            CheckpointError: If the checkpoint is unreadable, lacks the bundle (not trained
                with a GestureDataModule), or names parts that are not registered (a
                part of your own: import the module that registers it first, or install it
                as a ``cospeech.parts`` entry point; see :mod:`cospeech.plugins`).
        """
        if "device" in options:  # before the load, so that a typo is not blamed on the file
            options["device"] = torch_device(options["device"])
        return cls.from_inference(InferenceCheckpoint.read(path), word_vectors, **options)

    def generate(
        self,
        wav: Path_ | Clip,
        tsv: Path_ | None = None,
        speaker: int | None = None,
        transcribe: str | Transcriber | None = None,
    ) -> Motion:
        """Motion for one clip: a frame per ``1 / fps`` s of its audio (at :attr:`output_fps`).

        Args:
            wav: The speech (any rate; resampled to the pipeline's), or a loaded :class:`Clip`.
            tsv: Its word-timed transcript; without one the text features are zero and the
                silence flag comes from the audio energy (with a warning). With
                ``transcribe``: where to keep the transcript made (a new file), or None.
            speaker: Zero-based speaker index; without one the speaker features are zero.
            transcribe: Word timings from the audio instead of a transcript: a backend's name
                (``"pocketsphinx"``, ``"faster_whisper"``) or a
                :class:`~cospeech.transcribe.Transcriber`; its notes come as warnings.

        Raises:
            ConfigError: ``transcribe`` with a ``tsv`` that exists (it would be overwritten).
        """
        if transcribe is None:
            return self.generate_many([GenerationInput(wav, tsv, speaker)])[0]
        from cospeech.data.transcript import write_transcript
        from cospeech.transcribe import load_transcriber, transcribe_clip

        if tsv is not None and Path(tsv).exists():
            raise ConfigError(
                f"tsv {tsv}: exists; with transcribe= it names the file to write. Pass it "
                "without transcribe= to use it"
            )
        clip = transcribe_clip(
            self.clip(GenerationInput(wav, None, speaker)), load_transcriber(transcribe)
        )
        if tsv is not None:
            write_transcript(clip.words or [], tsv, clip.duration)
        return self.generate_many([GenerationInput(clip)])[0]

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
            with torch.no_grad():  # a family need not do it itself (a plugin's too)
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

        network = self.model.stream(**self.options)
        return MotionStream(self.codec, network, speaker, name, self.device)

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
        self,
        items: Sequence[GenerationInput],
        out: Path_,
        progress: bool = True,
        suffix: str = ".bvh",
    ) -> list[Path]:
        """Writes ``<out>/<name><suffix>`` for every input, atomically; finished files are skipped.

        Args:
            items: The inputs.
            out: The folder (created).
            progress: Show a progress bar.
            suffix: ``.bvh``, or ``.npz`` for SMPL-X motion (:func:`cospeech.motion.write_motion`).

        Returns:
            The files written by this call.
        """
        out = Path(out)
        if suffix not in MOTION_SUFFIXES:
            raise MotionError(f"suffix {suffix!r}: expected one of {', '.join(MOTION_SUFFIXES)}")
        if suffix == ".npz" and self.codec.retargeter is not None:
            raise MotionError("motion on a character is written as .bvh, not SMPL-X .npz")
        out.mkdir(parents=True, exist_ok=True)
        todo = [item for item in items if not (out / f"{item.label}{suffix}").is_file()]
        written = []
        for item, motion in self.iter_generate(todo, progress):
            path = out / f"{item.label}{suffix}"
            write_motion(motion, path)
            written.append(path)
        return written
