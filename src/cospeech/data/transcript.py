"""Word-timed transcripts: GENEA TSV files of ``start<TAB>end<TAB>word`` rows, and TextGrids."""

from __future__ import annotations

import math
from dataclasses import dataclass
from os import PathLike
from pathlib import Path

from cospeech.atomic import atomic_path
from cospeech.errors import TranscriptError

__all__ = [
    "Word",
    "format_textgrid",
    "format_transcript",
    "parse_transcript",
    "read_textgrid_words",
    "read_transcript",
    "write_transcript",
]


@dataclass(frozen=True)
class Word:
    """One transcript row: a token (possibly several words, punctuation, or empty) and its times.

    Args:
        start: Start time, seconds.
        end: End time, seconds (``>= start``).
        text: The token as written (``"Yeah,"``, ``"there is"``, ``"#laugh#"``, ``""``).
    """

    start: float
    end: float
    text: str


def read_transcript(path: str | PathLike[str]) -> list[Word]:
    """Reads a GENEA transcript TSV (or a Praat TextGrid: :func:`read_textgrid_words`).

    Real files have punctuation on tokens, two words in one row, and empty or whitespace-only
    words; all are kept as written. Blank lines are skipped.

    Raises:
        TranscriptError: Naming the file and line: unreadable or non-UTF-8 file, a row without
            three tab-separated fields, a time that is not a non-negative number, an end before
            its start.
    """
    if Path(path).suffix.lower() == ".textgrid":
        return read_textgrid_words(path)
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise TranscriptError(f"cannot read file: {exc.strerror or exc}", path) from exc
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise TranscriptError(
            f"not UTF-8 text (byte 0x{raw[exc.start]:02x}); save the transcript as UTF-8",
            path,
            line,
        ) from None
    return parse_transcript(text, path)


def parse_transcript(text: str, path: str | PathLike[str] | None = None) -> list[Word]:
    """Parses transcript text (see :func:`read_transcript`); ``path`` is for messages only."""
    words = []
    for number, line in enumerate(text.split("\n"), start=1):
        line = line.rstrip("\r")
        if not line.strip():
            continue
        fields = line.split("\t")
        if len(fields) < 3:
            raise TranscriptError(
                f"expected 3 tab-separated fields (start, end, word), got {len(fields)}: {line!r}",
                path,
                number,
            )
        start, end = (
            _time(f, name, path, number)
            for f, name in zip(fields[:2], ("start", "end"), strict=True)
        )
        if end < start:
            raise TranscriptError(f"end time {end} is before start time {start}", path, number)
        # A tab inside the word column is kept as part of the token.
        words.append(Word(start, end, "\t".join(fields[2:])))
    return words


#: Times past this (about 11 days) are no recording's: a unit mix-up or a damaged file.
MAX_SECONDS = 1e6


def _time(field: str, name: str, path: str | PathLike[str] | None, line: int) -> float:
    try:
        value = float(field)
    except ValueError:
        raise TranscriptError(
            f"{name} time {field!r} is not a number of seconds", path, line
        ) from None
    if not math.isfinite(value) or value < 0:
        raise TranscriptError(f"{name} time {field!r} must be a non-negative number", path, line)
    if value > MAX_SECONDS:
        raise TranscriptError(
            f"{name} time {field!r} is past {MAX_SECONDS:g} s; expected seconds from the start "
            "of the recording",
            path,
            line,
        )
    return value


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


def format_transcript(words: list[Word]) -> str:
    """GENEA's TSV of ``words``: ``start<TAB>end<TAB>word`` rows, times to the millisecond."""
    return "".join(f"{w.start:.3f}\t{w.end:.3f}\t{w.text}\n" for w in words)


def format_textgrid(tiers: dict[str, list[Word]], duration: float) -> str:
    """A long-format Praat TextGrid of interval tiers (Praat, MFA and BEAT2 read it).

    Args:
        tiers: Tier name -> its labelled intervals in time order; the gaps between them become
            empty intervals, as Praat keeps a tier's intervals contiguous.
        duration: The recording's length, seconds (the grid's end).
    """
    end = max([duration, *(w.end for words in tiers.values() for w in words)])
    parts = []
    for k, (name, words) in enumerate(tiers.items(), 1):
        intervals, t = [], 0.0
        for w in words:
            if w.start > t:
                intervals.append((t, w.start, ""))
            intervals.append((max(w.start, t), w.end, w.text))
            t = w.end
        if t < end:
            intervals.append((t, end, ""))
        body = "".join(
            f"        intervals [{j}]:\n            xmin = {s}\n            xmax = {e}\n"
            f'            text = "{_quoted(text)}"\n'
            for j, (s, e, text) in enumerate(intervals, 1)
        )
        parts.append(
            f'    item [{k}]:\n        class = "IntervalTier"\n        name = "{name}"\n'
            f"        xmin = 0\n        xmax = {end}\n"
            f"        intervals: size = {len(intervals)}\n{body}"
        )
    return (
        'File type = "ooTextFile"\nObject class = "TextGrid"\n\nxmin = 0\n'
        f"xmax = {end}\ntiers? <exists>\nsize = {len(tiers)}\nitem []:\n{''.join(parts)}"
    )


def _quoted(text: str) -> str:
    """A TextGrid string's body: Praat doubles a quote inside one."""
    return text.replace('"', '""')


def write_transcript(
    words: list[Word], path: str | PathLike[str], duration: float | None = None
) -> Path:
    """Writes ``words`` atomically: a ``.TextGrid`` path a TextGrid (its ``words`` tier), else TSV.

    Args:
        words: The words, in time order.
        path: The file; its suffix picks the format.
        duration: The recording's length, for a TextGrid's end (default: the last word's end).
    """
    path = Path(path)
    if path.suffix.lower() == ".textgrid":
        last = words[-1].end if words else 0.0
        text = format_textgrid({"words": words}, last if duration is None else duration)
    else:
        text = format_transcript(words)
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path
