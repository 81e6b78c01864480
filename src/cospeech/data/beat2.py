"""BEAT2's files: recording names, the split file, and word timings from TextGrids.

A BEAT2 language folder (``beat_english_v2.0.0/``) holds ``smplxflame_30/<id>.npz`` (SMPL-X
motion, :mod:`cospeech.motion.smplx`), ``wave16k/<id>.wav`` (16 kHz speech, int16 or float32),
``textgrid/<id>.TextGrid`` (Montreal Forced Aligner's words and phones) and
``train_test_split.csv`` (``id,type``: ``train``, ``val``, ``test`` or ``additional``).

A recording's id is ``<speaker>_<name>_<type>_<start>_<end>`` (``2_scott_0_1_1``): the speaker's
id from 1, their name, ``0`` for a speech (a monologue read to camera) or ``1`` for a
conversation, and the first and last recording numbers it covers. For speeches the number also
encodes the emotion asked for (BEAT's protocol: 1-64 neutral, 65-72 happiness, 73-80 anger,
81-86 sadness, 87-94 contempt, 95-102 surprise, 103-110 fear, 111-118 disgust). Loaders that
derive from BEAT's original code read the type from the start number's token (the fourth, not
the third) and so label almost every speech's emotion wrongly; cospeech reads each from its
own token.
"""

from __future__ import annotations

from dataclasses import dataclass
from os import PathLike
from pathlib import Path

from cospeech.data.genea2022 import check_unique, metadata_lines
from cospeech.data.transcript import Word
from cospeech.errors import MetadataError, TranscriptError

__all__ = [
    "EMOTIONS",
    "SPLIT_FILE",
    "SPLIT_TYPES",
    "Beat2Name",
    "parse_beat2_name",
    "read_split_file",
    "read_textgrid_words",
]

#: The split file in a language folder.
SPLIT_FILE = "train_test_split.csv"
#: Its ``type`` values.
SPLIT_TYPES = ("train", "val", "test", "additional")
#: Emotions of BEAT's speeches, by index.
EMOTIONS = ("neutral", "happiness", "anger", "sadness", "contempt", "surprise", "fear", "disgust")
# The last recording number of each emotion's block of speeches.
_EMOTION_ENDS = (64, 72, 80, 86, 94, 102, 110, 118)
_KINDS = {"0": "speech", "1": "conversation"}


@dataclass(frozen=True)
class Beat2Name:
    """A BEAT2 recording id, read token by token.

    Args:
        stem: The id as written (``2_scott_0_1_1``).
        speaker: The speaker's id, from 1.
        name: The speaker's name.
        kind: ``"speech"`` or ``"conversation"``.
        start: First recording number.
        end: Last recording number.
    """

    stem: str
    speaker: int
    name: str
    kind: str
    start: int
    end: int

    @property
    def speaker_index(self) -> int:
        """The zero-based speaker index cospeech's speaker embedding takes."""
        return self.speaker - 1

    @property
    def emotion(self) -> str | None:
        """The emotion a speech was recorded in (by its start number), None for conversations."""
        if self.kind != "speech":
            return None
        for emotion, last in zip(EMOTIONS, _EMOTION_ENDS, strict=True):
            if 1 <= self.start <= last:
                return emotion
        return None


def parse_beat2_name(stem: str) -> Beat2Name:
    """Reads a recording id (``2_scott_0_1_1``).

    Raises:
        MetadataError: It has not five ``_``-separated tokens, or a speaker id, type or
            number that is not what BEAT2 writes (the message names the token).
    """
    tokens = stem.split("_")
    expected = "expected <speaker>_<name>_<type>_<start>_<end>, e.g. 2_scott_0_1_1"
    if len(tokens) != 5:
        raise MetadataError(f"recording id {stem!r}: {len(tokens)} tokens, {expected}")
    speaker, name, kind, start, end = tokens
    for label, value in (("speaker", speaker), ("start", start), ("end", end)):
        if not value.isdigit():
            raise MetadataError(
                f"recording id {stem!r}: {label} {value!r} is not a number; {expected}"
            )
    if int(speaker) < 1:
        raise MetadataError(f"recording id {stem!r}: speaker ids start at 1")
    if kind not in _KINDS:
        raise MetadataError(
            f"recording id {stem!r}: type {kind!r}, expected 0 (speech) or 1 (conversation)"
        )
    return Beat2Name(stem, int(speaker), name, _KINDS[kind], int(start), int(end))


def read_split_file(path: str | PathLike[str]) -> dict[str, str]:
    """``train_test_split.csv`` as recording id -> split type.

    Raises:
        MetadataError: Naming the file and line: a row without two fields, a type other than
            :data:`SPLIT_TYPES`, an id listed twice.
    """
    path = Path(path)
    if not path.is_file():
        raise MetadataError("split file not found (a BEAT2 language folder has one)", path)
    splits: dict[str, str] = {}
    seen: dict[str, int] = {}
    for number, fields in metadata_lines(path):
        if number == 1 and fields[:2] == ["id", "type"]:
            continue
        if len(fields) != 2:
            raise MetadataError(f"expected 2 fields (id,type), got {len(fields)}", path, number)
        stem, kind = fields
        if kind not in SPLIT_TYPES:
            raise MetadataError(
                f"type {kind!r}: expected one of {', '.join(SPLIT_TYPES)}", path, number
            )
        check_unique(stem, seen, path, number)
        splits[stem] = kind
    return splits


def read_textgrid_words(path: str | PathLike[str], tier: str = "words") -> list[Word]:
    """The words of a TextGrid's word tier (read by Praat, through parselmouth).

    The tier named ``tier``, else the one interval tier whose name has "word" in it. Empty
    intervals (silences) are left out.

    Raises:
        TranscriptError: The file is not a TextGrid Praat reads, or has no word tier (the
            message lists its tiers).
    """
    import parselmouth
    from parselmouth.praat import call

    path = Path(path)
    if not path.is_file():
        raise TranscriptError("file not found", path)
    try:
        grid = parselmouth.read(str(path))
    except parselmouth.PraatError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else "unreadable"
        raise TranscriptError(f"not a TextGrid Praat reads: {first}", path) from None
    if not isinstance(grid, parselmouth.TextGrid):
        raise TranscriptError(f"a Praat {type(grid).__name__}, expected a TextGrid", path)
    names = [
        call(grid, "Get tier name...", i) for i in range(1, call(grid, "Get number of tiers") + 1)
    ]
    intervals = [i for i, _ in enumerate(names, 1) if call(grid, "Is interval tier...", i)]
    chosen = [i for i in intervals if names[i - 1] == tier] or [
        i for i in intervals if "word" in names[i - 1].lower()
    ]
    if len(chosen) != 1:
        what = "no word tier" if not chosen else "several word tiers"
        raise TranscriptError(
            f"{what}: expected an interval tier named {tier!r} "
            f"(tiers: {', '.join(names) or 'none'})",
            path,
        )
    (index,) = chosen
    words = []
    for j in range(1, call(grid, "Get number of intervals...", index) + 1):
        label = call(grid, "Get label of interval...", index, j).strip()
        if label:
            start = call(grid, "Get start time of interval...", index, j)
            end = call(grid, "Get end time of interval...", index, j)
            words.append(Word(float(start), float(end), label))
    return words
