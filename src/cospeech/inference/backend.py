"""``CodecBackend``: what every way of running a trained model shows of its codec.

:class:`~cospeech.generate.Generator` (PyTorch) and :class:`~cospeech.onnx.OnnxGenerator`
(ONNX Runtime) are a :class:`~cospeech.inference.MotionCodec` and a backend that runs the
network; the parts, rates and the clip -> features -> motion steps they share come from here.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cospeech.data.clip import Clip
from cospeech.features.pipeline import FeaturePipeline, FeatureStats
from cospeech.inference.codec import MotionCodec
from cospeech.inference.inputs import GenerationInput
from cospeech.motion import Motion, MotionRepresentation

__all__ = ["CodecBackend"]


class CodecBackend:
    """A backend over a codec (set as ``self.codec`` by the subclass)."""

    codec: MotionCodec

    @property
    def pipeline(self) -> FeaturePipeline:
        """The feature pipeline the model was trained with."""
        return self.codec.pipeline

    @property
    def stats(self) -> FeatureStats:
        """The training set's feature statistics."""
        return self.codec.stats

    @property
    def representation(self) -> MotionRepresentation:
        """The fitted motion representation (its skeleton is the output's)."""
        return self.codec.representation

    @property
    def motion_mean(self) -> NDArray[np.float64] | None:
        """``(C,)`` mean the outputs are scaled back with, or None."""
        return self.codec.motion_mean

    @property
    def motion_std(self) -> NDArray[np.float64] | None:
        """``(C,)`` standard deviation the outputs are scaled back with, or None."""
        return self.codec.motion_std

    @property
    def smoothing(self) -> tuple[int, int] | None:
        """Savitzky-Golay ``(window, order)`` of the output, or None."""
        return self.codec.smoothing

    @property
    def sample_rate(self) -> int:
        """Audio rate the features are computed at."""
        return self.codec.sample_rate

    @property
    def fps(self) -> float:
        """The model's frame rate."""
        return self.codec.fps

    @property
    def output_fps(self) -> float | None:
        """The rate of the motion returned, or None for the model's."""
        return self.codec.output_fps

    @property
    def n_speakers(self) -> int | None:
        """Speakers the checkpoint knows (indices ``0 .. n - 1``), None without speaker input."""
        return self.codec.n_speakers

    def clip(self, item: GenerationInput) -> Clip:
        """The clip of an input (:meth:`MotionCodec.clip <cospeech.inference.MotionCodec.clip>`)."""
        return self.codec.clip(item)

    def features(self, clip: Clip) -> NDArray[np.float32]:
        """``(frames, D)`` normalised input features of a clip."""
        return self.codec.features(clip)

    def to_motion(self, values: NDArray[np.floating], name: str = "clip") -> Motion:
        """Network output ``(frames, C)`` -> smoothed, decoded motion at the output rate."""
        return self.codec.to_motion(values, name)
