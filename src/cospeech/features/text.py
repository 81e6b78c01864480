"""Transcript features: a word vector per frame, a laughter flag and a silence flag (the seed's)."""

from __future__ import annotations

import string
import warnings
from os import PathLike

import numpy as np
from numpy.typing import NDArray

from cospeech.data.clip import Clip
from cospeech.data.transcript import Word
from cospeech.features.base import FEATURES, FeatureError, FeatureExtractor
from cospeech.features.word_vectors import WordVectors

__all__ = ["NoTranscriptWarning", "TranscriptExtractor", "clean_token", "quiet_frames"]


class NoTranscriptWarning(UserWarning):
    """A clip without a transcript went through the transcript features (their text is zero).

    Preprocessing counts these into one summary line instead of a warning per clip.
    """


_PUNCTUATION = str.maketrans("", "", string.punctuation)


def clean_token(text: str) -> list[str]:
    """The words of a transcript token as the seed looks them up.

    Punctuation is removed and the rest split on single spaces: ``"Yeah,"`` -> ``["Yeah"]``,
    ``"so-called friends"`` -> ``["socalled", "friends"]``, ``"#laugh#"`` -> ``["laugh"]``,
    ``" "`` -> ``[]``.
    """
    word = text.translate(_PUNCTUATION).strip().replace("  ", " ")
    return word.split(" ") if word else []


def quiet_frames(
    audio: NDArray[np.floating],
    sample_rate: int,
    n_frames: int,
    fps: float = 30.0,
    threshold_db: float = -35.0,
) -> NDArray[np.float32]:
    """1.0 on frames whose RMS energy is ``threshold_db`` or more below the clip's loudest.

    The stand-in for the transcript's silence flag when a clip has no transcript.
    """
    hop = sample_rate / fps
    out = np.ones(n_frames, dtype=np.float32)
    edges = np.minimum((np.arange(n_frames + 1) * hop).astype(np.int64), len(audio))
    power = np.square(np.asarray(audio, dtype=np.float64))
    sums = np.concatenate([[0.0], np.cumsum(power)])[edges]
    counts = np.maximum(np.diff(edges), 1)
    rms = np.sqrt(np.diff(sums) / counts)
    loudest = rms.max(initial=0.0)
    if loudest > 0:
        out[20 * np.log10(np.maximum(rms, 1e-12) / loudest) > threshold_db] = 0.0
    return out


@FEATURES.register("transcript")
class TranscriptExtractor(FeatureExtractor):
    """``dim`` word-vector columns, then a laughter and a silence flag: 302 in the preset.

    Frames follow the word timings as the seed sets them: a row from ``start`` to ``end``
    seconds covers frames ``int(start * fps)`` to ``int(end * fps)`` (exclusive) and clears the
    silence flag there; a token of several words shares its frames evenly; a token containing
    ``#`` sets the laughter flag; unknown words leave zeros. Rows past the end of the audio are
    clipped to it. A clip without a transcript gets zero vectors and its silence flag from the
    audio energy (:func:`quiet_frames`), with a warning, unless ``require_transcript``.

    Args:
        word_vectors: A :class:`WordVectors` or the path of a ``.vec``/``.bin`` file; None gives
            zero vectors of ``dim`` (flags only).
        dim: Vector size when ``word_vectors`` is None.
        subword_oov: Subword vectors for unknown words (fastText ``.bin`` only).
        require_transcript: Refuse clips without a transcript instead of treating them as
            silence.
    """

    group = "text"
    normalize = False

    def __init__(
        self,
        word_vectors: WordVectors | str | PathLike[str] | None = None,
        dim: int = 300,
        subword_oov: bool = False,
        require_transcript: bool = False,
    ) -> None:
        if isinstance(word_vectors, WordVectors):
            self.record_argument("word_vectors", None)  # loaded vectors are no config value
        elif word_vectors is not None:
            word_vectors = WordVectors.load(word_vectors, subword_oov=subword_oov)
        self.word_vectors = word_vectors
        self.vector_dim = word_vectors.dim if word_vectors is not None else dim
        self.require_transcript = require_transcript

    @property
    def absent_word_vectors(self) -> int:  # noqa: D102
        return self.vector_dim if self.word_vectors is None else 0

    @property
    def dim(self) -> int:  # noqa: D102
        return self.vector_dim + 2

    @property
    def reads_transcript(self) -> bool:  # noqa: D102
        return True

    @property
    def names(self) -> list[str]:  # noqa: D102
        return [f"word_{i}" for i in range(self.vector_dim)] + ["laughter", "silence"]

    def extract(self, clip: Clip) -> NDArray[np.floating]:  # noqa: D102
        if clip.words is None and self.require_transcript:
            raise FeatureError(f"clip {clip.name!r} has no transcript")
        if clip.words is None:
            warnings.warn(
                f"clip {clip.name!r} has no transcript: word vectors and laughter are zero, "
                "silence is taken from the audio energy",
                NoTranscriptWarning,
                stacklevel=3,
            )
            out = self.features([], clip.n_frames, clip.fps)
            out[:, -1] = quiet_frames(clip.audio, clip.sample_rate, clip.n_frames, clip.fps)
            return out
        words = clip.words
        late = [w for w in words if w.end > clip.duration + 1 / clip.fps]
        if late:
            warnings.warn(
                f"clip {clip.name!r}: {len(late)} transcript row(s) end after the audio "
                f"({clip.duration:.2f} s), the first at {late[0].start:.2f}-{late[0].end:.2f} s "
                f"({late[0].text!r}); clipped to the audio",
                stacklevel=3,
            )
        return self.features(words, clip.n_frames, clip.fps)

    def features(self, words: list[Word], n_frames: int, fps: float = 30.0) -> NDArray[np.float32]:
        """``(n_frames, dim)`` for a transcript."""
        out = np.zeros((n_frames, self.dim), dtype=np.float32)
        out[:, -1] = 1.0
        for word in words:
            start, end = int(word.start * fps), int(word.end * fps)
            out[start:end, -1] = 0.0
            out[start:end, -2] = float("#" in word.text)
            if self.word_vectors is None:
                continue
            parts = clean_token(word.text)
            share = (end - start) / max(len(parts), 1)
            for k, part in enumerate(parts):
                vector = self.word_vectors.get(part)
                if vector is not None:
                    if len(parts) == 1:
                        out[start:end, : self.vector_dim] = vector
                    else:
                        lo, hi = start + int(share * k), start + int(share * (k + 1))
                        out[lo:hi, : self.vector_dim] = vector
        return out
