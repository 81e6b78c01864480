"""Speaker identity as a one-hot vector."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cospeech.data.clip import Clip
from cospeech.features.base import FEATURES, FeatureError, StreamableExtractor

__all__ = ["SpeakerExtractor"]


@FEATURES.register("speaker")
class SpeakerExtractor(StreamableExtractor):
    """One-hot over ``n_speakers`` (17 for GENEA 2022), the same on every frame (streamable).

    Args:
        n_speakers: Number of speakers (from the dataset's metadata).
        require_speaker: Refuse clips without a speaker instead of giving all zeros.
    """

    group = "speaker"
    normalize = False

    def __init__(self, n_speakers: int = 17, require_speaker: bool = True) -> None:
        if n_speakers < 1:
            raise FeatureError(f"n_speakers must be at least 1, got {n_speakers}")
        self.n_speakers = n_speakers
        self.require_speaker = require_speaker

    @property
    def dim(self) -> int:  # noqa: D102
        return self.n_speakers

    @property
    def names(self) -> list[str]:  # noqa: D102
        return [f"speaker_{i}" for i in range(self.n_speakers)]

    def extract(self, clip: Clip) -> NDArray[np.floating]:  # noqa: D102
        return self.one_hot(clip, clip.n_frames)

    def reach(self, sample_rate: int, hop: int) -> tuple[int, int]:  # noqa: D102
        return 0, 0

    def extract_span(  # noqa: D102
        self, audio: NDArray[np.float32], first: int, count: int, clip: Clip
    ) -> NDArray[np.floating]:
        return self.one_hot(clip, count)

    def one_hot(self, clip: Clip, frames: int) -> NDArray[np.float32]:
        """``(frames, n_speakers)``: the clip's speaker on every frame (zeros without one).

        Raises:
            FeatureError: No speaker where one is required, or an index out of range.
        """
        out = np.zeros((frames, self.n_speakers), dtype=np.float32)
        if clip.speaker is None:
            if self.require_speaker:
                raise FeatureError(f"clip {clip.name!r} has no speaker id")
            return out
        if not 0 <= clip.speaker < self.n_speakers:
            raise FeatureError(
                f"clip {clip.name!r}: speaker index {clip.speaker} outside "
                f"0..{self.n_speakers - 1} (indices are zero-based: GENEA metadata's speaker id "
                f"minus 1, ids 1..{self.n_speakers})"
            )
        out[:, clip.speaker] = 1.0
        return out
