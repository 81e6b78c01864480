"""``FeatureStream``: a pipeline's frames from audio fed in chunks of any size, as they are decided.

Frame ``k`` of a :class:`~cospeech.features.StreamableExtractor` reads samples up to
``k * hop + ahead``; once those have arrived (and the frame is one the whole clip's frame-count
rule keeps, :func:`~cospeech.data.clip.audio_frame_count`), every extractor computes it from the
audio around it, so the frames are the offline pipeline's on the same audio. :meth:`finish`
decides the last ones, whose windows reach past the end (zeros there, as offline).
"""

from __future__ import annotations

import bisect

import numpy as np
from numpy.typing import NDArray

from cospeech.data.clip import FPS, Clip, audio_frame_count
from cospeech.features.base import FeatureError, StreamableExtractor, frame_hop
from cospeech.features.pipeline import FeaturePipeline, FeatureStats

__all__ = ["FeatureStream", "as_float_samples", "check_streamable"]


def as_float_samples(audio: NDArray[np.generic]) -> NDArray[np.float32]:
    """Samples as float32 in [-1, 1]: floats as they are, signed integers over their full scale.

    Raises:
        FeatureError: Unsigned integers (offset PCM), booleans, or anything not a number.
    """
    kind = audio.dtype.kind
    if kind == "f":
        return audio.astype(np.float32, copy=False)
    if kind == "i":
        scale = np.float64(2 ** (8 * audio.dtype.itemsize - 1))
        return np.asarray(audio.astype(np.float64) / scale, dtype=np.float32)
    raise FeatureError(
        f"audio chunks must be float samples in [-1, 1] or signed integer PCM (int16), got "
        f"{audio.dtype}"
    )


def check_streamable(pipeline: FeaturePipeline) -> list[StreamableExtractor]:
    """The pipeline's extractors, each a :class:`StreamableExtractor`.

    Raises:
        FeatureError: Naming the first that is not, and why live audio cannot have it.
    """
    for k, e in enumerate(pipeline.extractors):
        if not isinstance(e, StreamableExtractor):
            raise FeatureError(
                f"features.extractors[{k}] ({e.group}, {type(e).__name__}) is not streamable: "
                "its frames need the whole recording (a transcript, Praat's pitch path or a "
                "per-clip level); streaming takes log_mel, frame_prosody and speaker (the "
                "realtime recipe's)"
            )
    return [e for e in pipeline.extractors if isinstance(e, StreamableExtractor)]


class FeatureStream:
    """Audio chunks in, the pipeline's (normalised) frames out as soon as they are decided.

    Args:
        pipeline: A pipeline of streamable extractors.
        stats: Training statistics to normalise with, or None for raw values.
        sample_rate: Rate of the audio fed in (the pipeline's).
        speaker: Zero-based speaker index, or None (speaker columns zero, when allowed).
        fps: Frame rate.
        name: For messages.

    Raises:
        FeatureError: An extractor is not streamable.
    """

    def __init__(
        self,
        pipeline: FeaturePipeline,
        stats: FeatureStats | None = None,
        sample_rate: int = 44100,
        speaker: int | None = None,
        fps: float = FPS,
        name: str = "stream",
    ) -> None:
        self.extractors = check_streamable(pipeline)
        self.pipeline, self.stats = pipeline, stats
        self.sample_rate, self.fps = sample_rate, fps
        self.hop = frame_hop(sample_rate, fps)
        reaches = [e.reach(sample_rate, self.hop) for e in self.extractors]
        self.behind = max(r[0] for r in reaches)
        #: Samples past a frame's centre that its features read.
        self.ahead = max(r[1] for r in reaches)
        self._reaches = reaches
        # The fewest samples the frame rule keeps a frame of (monotone in the samples).
        self._rule_wait = 1 + bisect.bisect_left(
            range(1, 3 * self.hop), 1, key=lambda n: audio_frame_count(n, sample_rate, fps)
        )
        self.template = Clip(np.zeros(0, np.float32), sample_rate, speaker=speaker, name=name)
        self.frames = 0  # decided so far
        self.samples = 0  # received so far
        # Audio from sample `_start` on (negative: the zeros before the first sample).
        self._start = -self.behind
        self._chunks: list[NDArray[np.float32]] = [np.zeros(self.behind, np.float32)]
        self._finished = False

    @property
    def lookahead_seconds(self) -> float:
        """How long past a frame's time deciding it waits: the stream's look-ahead.

        The features' reach, or the clip's frame-count rule where that waits longer (the
        seed's rule keeps frame ``k`` once the audio is past ``(k + 1) / fps``: 33 ms at 30 fps).
        """
        return max(self.ahead, self._rule_wait) / self.sample_rate

    def _kept(self, samples: int) -> int:
        """Frames decided once ``samples`` are in: read by their windows and kept by the rule."""
        ready = (samples - self.ahead) // self.hop + 1
        if ready > self.frames:  # the rule's count costs an arange: asked only then
            ready = min(ready, audio_frame_count(samples, self.sample_rate, self.fps))
        return ready

    def push(self, audio: NDArray[np.floating]) -> NDArray[np.float32]:
        """Feeds samples; returns the frames they decide, ``(n, dim)`` (``n`` may be 0).

        Float samples are in [-1, 1]; signed integer ones (int16 from a sound card) are scaled
        by their full scale (32768 for int16), as sound files' are read.

        Raises:
            FeatureError: After :meth:`finish`, for audio that is not 1-D, or of a kind that
                is not signed integer or float samples.
        """
        if self._finished:
            raise FeatureError("the feature stream is finished; start a new one")
        chunk = np.asarray(audio)
        if chunk.ndim != 1:
            raise FeatureError(f"audio chunks must be 1-D (mono samples), got shape {chunk.shape}")
        chunk = as_float_samples(chunk)
        if len(chunk):
            self._chunks.append(chunk)
            self.samples += len(chunk)
        return self._decide(self._kept(self.samples))

    def finish(self) -> NDArray[np.float32]:
        """The frames left, their windows zero past the end: ``(n, dim)``.

        After it the stream has given :func:`~cospeech.data.clip.audio_frame_count` frames.
        """
        if self._finished:
            raise FeatureError("the feature stream is already finished")
        total = audio_frame_count(self.samples, self.sample_rate, self.fps)
        if total < 1:
            raise FeatureError(
                f"{self.template.name}: {self.samples} samples are too short for one frame"
            )
        out = self._decide(total)  # their spans padded with zeros past the end
        self._finished = True
        return out

    def _decide(self, until: int) -> NDArray[np.float32]:
        first, count = self.frames, until - self.frames
        if count <= 0:
            return np.zeros((0, self.pipeline.dim), np.float32)
        held = np.concatenate(self._chunks) if len(self._chunks) > 1 else self._chunks[0]
        columns = []
        for e, (behind, ahead) in zip(self.extractors, self._reaches, strict=True):
            lo = first * self.hop - behind - self._start
            hi = (until - 1) * self.hop + ahead - self._start
            span = held[lo:hi]
            if len(span) < hi - lo:  # the zeros past the end (finish)
                span = np.concatenate([span, np.zeros(hi - lo - len(span), np.float32)])
            values = np.asarray(e.extract_span(span, first, count, self.template), np.float32)
            if values.shape != (count, e.dim):
                raise FeatureError(
                    f"{type(e).__name__}.extract_span gave {values.shape}, expected ({count}, "
                    f"{e.dim})"
                )
            columns.append(values)
        out = np.concatenate(columns, axis=1)
        for group in self.pipeline.zero:
            out[:, self.pipeline.slices[group]] = 0.0
        self.frames = until
        # Keep what the next frame reads: from its first sample on.
        keep_from = until * self.hop - self.behind - self._start
        self._chunks = [held[keep_from:]]
        self._start += keep_from
        return out if self.stats is None else self.stats.normalize(out)
