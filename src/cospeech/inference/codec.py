"""``MotionCodec``: clips into a network's inputs, a network's values back into motion.

Every way of running a trained network (PyTorch's :class:`~cospeech.generate.Generator`, the
live :class:`~cospeech.stream.MotionStream`, ONNX Runtime's
:class:`~cospeech.onnx.OnnxGenerator`) goes through one codec, so the checks and the steps are
the same everywhere::

    clip      --features()-->   (T, in_dim) normalised float32        the network's input
    (T, C)    --unnormalized()-> the representation's units, checked finite
              --to_motion()-->  smoothed, decoded to the skeleton, at the output rate
                                (on the user's character, after put_on())
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from cospeech.bundle import bundle_pipeline, bundle_representation, finite_vector
from cospeech.data.clip import FPS, SAMPLE_RATE, Clip
from cospeech.errors import CheckpointError, GenerationError
from cospeech.features.pipeline import FeaturePipeline, FeatureStats
from cospeech.inference.inputs import GenerationInput, Path_
from cospeech.motion import Motion, MotionRepresentation
from cospeech.motion.postprocess import savgol_smooth
from cospeech.motion.resample import check_fps, resample, same_rate

if TYPE_CHECKING:
    from cospeech.motion.retarget import Character, Retargeter

__all__ = ["MotionCodec", "decode_output"]


def decode_output(
    values: NDArray[np.floating],
    representation: MotionRepresentation,
    smoothing: tuple[int, int] | None = (9, 3),
    fps: float = FPS,
) -> Motion:
    """Motion values ``(frames, C)`` (the representation's units) -> smoothed, decoded motion."""
    data = np.asarray(values, dtype=np.float64)
    if smoothing is not None:
        data = savgol_smooth(data, *smoothing)
    return representation.decode(data, 1.0 / fps)


class MotionCodec:
    """The feature pipeline, the statistics and the representation of one trained model.

    Args:
        pipeline: The feature pipeline it was trained with.
        stats: The training set's feature statistics.
        representation: The fitted motion representation (decodes to its skeleton).
        motion_mean: ``(C,)`` mean the network's outputs are scaled back with (models trained
            with ``normalize_motion``), or None.
        motion_std: ``(C,)`` the matching standard deviation, or None.
        smoothing: Savitzky-Golay ``(window, order)`` applied to the output, or None.
        sample_rate: Audio rate the features were computed at (audio is resampled to it).
        fps: The model's frame rate: features are computed at it.
        output_fps: The frame rate of the motion returned, resampled from the model's; None
            for the model's own.
    """

    def __init__(
        self,
        pipeline: FeaturePipeline,
        stats: FeatureStats,
        representation: MotionRepresentation,
        motion_mean: NDArray[np.floating] | None = None,
        motion_std: NDArray[np.floating] | None = None,
        smoothing: tuple[int, int] | None = (9, 3),
        sample_rate: int = SAMPLE_RATE,
        fps: float = FPS,
        output_fps: float | None = None,
    ) -> None:
        self.pipeline = pipeline
        self.stats = stats
        self.representation = representation
        self.motion_mean = None if motion_mean is None else np.asarray(motion_mean, np.float64)
        self.motion_std = None if motion_std is None else np.asarray(motion_std, np.float64)
        self.smoothing = smoothing
        self.sample_rate = sample_rate
        self.fps = fps
        self.output_fps = None if output_fps is None else check_fps(output_fps, "output fps")
        #: Puts the motion on a character (:meth:`put_on`), or None for the model's skeleton.
        self.retargeter: Retargeter | None = None

    @classmethod
    def from_bundle(
        cls,
        bundle: dict[str, Any],
        motion_stats: tuple[Any, Any] | None = None,
        word_vectors: Path_ | None = None,
        source: str = "checkpoint",
        **options: Any,
    ) -> MotionCodec:
        """The codec of an inference bundle (:mod:`cospeech.bundle`), every field checked.

        Args:
            bundle: The bundle.
            motion_stats: The ``(mean, std)`` of the motion (lists, arrays or tensors) for
                models trained with ``normalize_motion``, or None.
            word_vectors: A ``.vec``/``.bin`` file replacing the bundle's.
            source: Where the bundle came from, for messages.
            **options: ``smoothing``, ``sample_rate``, ``fps``, ``output_fps``.

        Raises:
            CheckpointError: Naming the field that is missing or of the wrong kind.
        """
        pipeline, stats = bundle_pipeline(bundle, word_vectors, source)
        representation = bundle_representation(bundle, source)
        mean = std = None
        if motion_stats is not None:
            channels = representation.dim
            mean = finite_vector(motion_stats[0], channels, "state_dict.motion_mean", source)
            std = finite_vector(
                motion_stats[1], channels, "state_dict.motion_std", source, positive=True
            )
        return cls(pipeline, stats, representation, mean, std, **options)

    @property
    def in_dim(self) -> int:
        """Feature columns per frame."""
        return self.pipeline.dim

    @property
    def out_dim(self) -> int:
        """Motion channels per frame (the representation's)."""
        return self.representation.dim

    @property
    def n_speakers(self) -> int | None:
        """Speakers the model knows (indices ``0 .. n - 1``), None without speaker input."""
        from cospeech.features.speaker import SpeakerExtractor

        for e in self.pipeline.extractors:
            if isinstance(e, SpeakerExtractor):
                return e.n_speakers
        return None

    def check_network(self, in_dim: int, out_dim: int, source: str = "checkpoint") -> None:
        """Refuses a network whose sizes are not the codec's.

        Raises:
            CheckpointError: Naming both sizes.
        """
        if out_dim != self.out_dim:
            raise CheckpointError(
                f"the representation has {self.out_dim} channels, the model {out_dim}", source
            )
        if in_dim != self.in_dim:
            raise CheckpointError(
                f"the feature pipeline has {self.in_dim} columns, the model takes {in_dim}", source
            )

    def put_on(
        self,
        character: Character | Path_,
        joint_map: Mapping[str, str | None] | Path_ | None = None,
    ) -> Retargeter:
        """Motion from now on goes on ``character`` (a BVH file of it, or a loaded one).

        The motion comes at the output rate when one is set, else at the character file's.

        Args:
            character: The character (:class:`~cospeech.motion.retarget.Character`) or its BVH.
            joint_map: Pairs replacing the ones found, or a YAML map file of them.

        Raises:
            MotionError: The model's skeleton has unknown offsets (SMPL-X motion trained
                without the model file: give the representation the file's offsets first,
                :func:`~cospeech.motion.files.supply_offsets`).
            RetargetError: No joint in common, or a map against the hierarchies.
        """
        from cospeech.motion.retarget import Retargeter

        skeleton = self.representation.skeleton
        self.retargeter = Retargeter(skeleton, character, joint_map, fps=self.output_fps)
        return self.retargeter

    # -- in -------------------------------------------------------------------------------------
    def clip(self, item: GenerationInput) -> Clip:
        """The clip of an input, loaded at the pipeline's sample rate and the model's frame rate.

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

    def features(self, clip: Clip) -> NDArray[np.float32]:
        """``(frames, in_dim)`` normalised input features of a clip."""
        if clip.speaker is None and self.n_speakers is not None:
            warnings.warn(
                f"clip {clip.name!r}: no speaker given; the speaker features are zero",
                stacklevel=2,
            )
        return self.stats.normalize(self.pipeline.extract(clip).values)

    # -- out ------------------------------------------------------------------------------------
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

    def to_motion(self, values: NDArray[np.floating], name: str = "clip") -> Motion:
        """Network output ``(frames, C)`` -> smoothed, decoded motion at the output rate.

        Raises:
            GenerationError: The output is not finite (broken weights or statistics).
        """
        data = self.unnormalized(values, name)
        motion = decode_output(data, self.representation, self.smoothing, self.fps)
        if self.retargeter is not None:  # at the output rate, or the character's
            return self.retargeter(motion)
        return motion if self.output_fps is None else resample(motion, self.output_fps)

    def decode(self, data: NDArray[np.floating]) -> Motion:
        """Values already unnormalised and smoothed -> motion at the model's rate."""
        return self.representation.decode(np.asarray(data, np.float64), 1.0 / self.fps)
