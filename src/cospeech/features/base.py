"""The ``FeatureExtractor`` contract and its registry."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
from numpy.typing import NDArray

from cospeech.data.clip import Clip
from cospeech.errors import CospeechError
from cospeech.parts import Part
from cospeech.registry import Registry

__all__ = ["FEATURES", "FeatureError", "FeatureExtractor"]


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


FEATURES: Registry[FeatureExtractor] = Registry("feature extractor", FeatureExtractor)
