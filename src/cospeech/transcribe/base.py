"""The interface of word-timing backends: transcription of speech, forced alignment of a text.

A backend turns 16 kHz mono speech into word-timed :class:`~cospeech.data.Word` rows, the rows
of GENEA's transcript TSV::

    TRANSCRIBERS.get("pocketsphinx")().transcribe(audio)       # words from the audio alone
    TRANSCRIBERS.get("pocketsphinx")().align(audio, "the text")  # the given words placed

A backend of your own subclasses :class:`Transcriber` and registers under a name; the contract
kit's :func:`~cospeech.testing.check_transcriber` checks it.
"""

from __future__ import annotations

import re
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from cospeech.data.transcript import Word
from cospeech.errors import UsageError
from cospeech.parts import Part
from cospeech.registry import Registry

__all__ = ["TRANSCRIBERS", "Transcriber", "Transcription", "text_tokens"]


@dataclass
class Transcription:
    """Word timings found in one recording.

    Args:
        words: The words placed, in time order (``text`` as given, or as recognised).
        duration: The recording's length, seconds.
        backend: The backend's registered name.
        unaligned: Forced alignment only: the given words that could not be placed, as written,
            in the text's order (they are not in ``words``).
        notes: What the user should know: a silent recording, low confidence, words placed
            with a guessed pronunciation, a text that does not fit the audio.
        confidence: Per word of ``words``, the backend's confidence in ``[0, 1]``, or None.
    """

    words: list[Word]
    duration: float
    backend: str
    unaligned: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    confidence: list[float] | None = None

    def summary(self) -> str:
        """One line: how many words, over how long, and how many could not be placed."""
        count = f"{len(self.words)} word{'' if len(self.words) == 1 else 's'}"
        line = f"{count} over {self.duration:.2f} s ({self.backend})"
        if self.unaligned:
            line += f"; {len(self.unaligned)} of the text's words not placed"
        return line


# A token's word characters: letters and digits of any script, and apostrophes inside a word
# ("don't", "o'clock"); hyphens and other punctuation split or go.
_WORD = re.compile(r"[^\W_]+(?:['’][^\W_]+)*")


def text_tokens(text: str) -> list[str]:
    """The words of a plain text, as an aligner places them: punctuation gone, case kept.

    ``"Well -- it's 10 o'clock, isn't it?"`` -> ``["Well", "it's", "10", "o'clock", "isn't",
    "it"]``; a hyphenated word is two (``"so-called"`` -> ``["so", "called"]``).
    """
    return [m.group(0).replace("’", "'") for m in _WORD.finditer(text)]


class Transcriber(Part, ABC):
    """Word timings from speech: :meth:`transcribe` in every backend, :meth:`align` in aligners.

    Audio comes in as ``(n_samples,)`` float32 mono at :attr:`sample_rate` (callers resample:
    :func:`~cospeech.transcribe.transcribe_file` does). A backend loads its model on first use
    and keeps it, so one instance serves many recordings.
    """

    #: Samples per second the backend takes.
    sample_rate: ClassVar[int] = 16000

    @property
    def name(self) -> str:
        """The registered name (the class name for an unregistered subclass)."""
        return TRANSCRIBERS.alias_of(type(self)) or type(self).__name__

    @abstractmethod
    def transcribe(self, audio: NDArray[np.float32]) -> Transcription:
        """The words spoken, with their times, from the audio alone.

        Args:
            audio: ``(n_samples,)`` float32 mono speech at :attr:`sample_rate`.
        """

    def align(self, audio: NDArray[np.float32], text: str) -> Transcription:
        """The words of ``text`` placed on the audio (forced alignment).

        Every word of :func:`text_tokens(text) <text_tokens>` ends up either in ``words`` or in
        ``unaligned``, in the text's order.

        Args:
            audio: ``(n_samples,)`` float32 mono speech at :attr:`sample_rate`.
            text: What is said, as plain text (punctuation and case as written).

        Raises:
            UsageError: The backend transcribes only (the default).
        """
        raise UsageError(
            f"the {self.name} backend transcribes but does not align a given text; "
            "use --backend pocketsphinx for --text/--text-file"
        )


TRANSCRIBERS: Registry[Transcriber] = Registry("transcriber", Transcriber)
