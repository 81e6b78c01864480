"""The ``FeatureExtractor`` contract and its registry."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
from numpy.typing import NDArray

from cospeech.data.clip import Clip
from cospeech.errors import CospeechError
from cospeech.parts import Part
from cospeech.registry import Registry

__all__ = ["FEATURES", "FeatureError", "FeatureExtractor", "StreamableExtractor", "frame_hop"]


class FeatureError(CospeechError, ValueError):
    """A clip lacks what an extractor needs (a transcript, a speaker, enough audio)."""


def check_size(part: str, name: str, value: int, low: int, high: int) -> int:
    """``value`` when a whole number in ``[low, high]``; the bounds are what the maths can do.

    Raises:
        FeatureError: Naming the extractor and the argument.
    """
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise FeatureError(
            f"{part}: {name} must be a whole number from {low} to {high}, got {value!r}"
        )
    return value


class FeatureExtractor(Part, ABC):
    """Turns a clip into a ``(clip.n_frames, dim)`` float32 matrix at the clip's frame rate.

    Frame-count rule: every extractor returns exactly :attr:`Clip.n_frames` frames (the seed's
    rule: the shortest of its streams, see :func:`cospeech.data.audio_frame_count`). Subclasses
    compute their natural frames in :meth:`extract`; :meth:`__call__` crops them to the rule and
    refuses an extractor that comes up short instead of padding silently.

    Subclasses set ``group`` (the name of their column slice, e.g. ``"mel"``) and ``normalize``
    (whether training-set mean/std normalisation applies: yes for continuous audio features, no
    for one-hot and flag columns).
    """

    # Usually class attributes; a wrapper (``interlocutor``) sets them per instance.
    group: str
    normalize: bool = True

    @property
    @abstractmethod
    def dim(self) -> int:
        """Number of columns."""

    @property
    def names(self) -> list[str]:
        """Name of every column."""
        return [f"{self.group}_{i}" for i in range(self.dim)]

    @property
    def absent_word_vectors(self) -> int:
        """Columns that take word vectors but have none loaded, so are all zero."""
        return 0

    @property
    def reads_transcript(self) -> bool:
        """Whether the columns come from the clip's transcript (a clip without one matters)."""
        return False

    @abstractmethod
    def extract(self, clip: Clip) -> NDArray[np.floating]:
        """``(T, dim)`` with ``T >= clip.n_frames``: the extractor's own frames."""

    def __call__(self, clip: Clip) -> NDArray[np.float32]:
        """``(clip.n_frames, dim)`` float32."""
        n = clip.n_frames
        values = np.asarray(self.extract(clip), dtype=np.float32)
        if values.ndim != 2 or values.shape[1] != self.dim:
            raise FeatureError(
                f"{type(self).__name__} returned {values.shape}, expected (frames, {self.dim})"
            )
        if len(values) < n:
            raise FeatureError(
                f"{type(self).__name__} gave {len(values)} frames for clip {clip.name!r}, which "
                f"needs {n}"
            )
        return np.ascontiguousarray(values[:n])

    def __repr__(self) -> str:
        return f"{type(self).__name__}(dim={self.dim})"


def frame_hop(sample_rate: int, fps: float) -> int:
    """Samples between frames: the seed's ``int(1 / fps * sample_rate)``, 1470 at 44.1 kHz."""
    return int(1 / fps * sample_rate)


class StreamableExtractor(FeatureExtractor):
    """An extractor whose frame ``k`` reads only the audio around ``k * hop``: live audio works.

    Frame ``k`` depends on samples ``[k * hop - behind, k * hop + ahead)`` of the audio alone
    (:meth:`reach`), zero before the first sample and after the last, as centred frames are
    padded. :class:`~cospeech.features.streaming.FeatureStream` feeds :meth:`extract_span` the
    audio of the frames it can decide; the offline :meth:`extract` gives the same frames (the
    default is :meth:`extract_span` over the whole zero-padded clip).
    """

    @abstractmethod
    def reach(self, sample_rate: int, hop: int) -> tuple[int, int]:
        """``(behind, ahead)``: the samples around frame ``k``'s centre that it reads."""

    @abstractmethod
    def extract_span(
        self, audio: NDArray[np.float32], first: int, count: int, clip: Clip
    ) -> NDArray[np.floating]:
        """Frames ``first .. first + count - 1``, ``(count, dim)``.

        Args:
            audio: Samples ``[first * hop - behind, (first + count - 1) * hop + ahead)`` of the
                clip's audio, zeros outside it.
            first: Index of the first frame (frame 0 may be special: a derivative's start).
            count: Frames wanted.
            clip: The clip they belong to, for its sample rate, frame rate and speaker (its
                ``audio`` is not read).
        """

    def extract(self, clip: Clip) -> NDArray[np.floating]:  # noqa: D102
        hop = frame_hop(clip.sample_rate, clip.fps)
        behind, ahead = self.reach(clip.sample_rate, hop)
        count = 1 + len(clip.audio) // hop
        padded = np.zeros(behind + (count - 1) * hop + ahead, dtype=np.float32)
        n = min(len(clip.audio), len(padded) - behind)
        padded[behind : behind + n] = clip.audio[:n]
        return self.extract_span(padded, 0, count, clip)


FEATURES: Registry[FeatureExtractor] = Registry("feature extractor", FeatureExtractor)
