"""Checks of the ``cospeech`` command's options: value types with ranges, and outputs.

Values are checked when the line is parsed (an argparse ``type``), outputs before any work
starts, so a bad option costs a second, not a finished generation. The bounds are what the
work can do, not what an experiment would want: a batch of zero clips, a frame rate of
``-1``, a 10^12-second clip (an allocation no machine has) are refused.
"""

from __future__ import annotations

import argparse
import math
import tempfile
from collections.abc import Callable
from os import PathLike
from pathlib import Path

from cospeech.errors import ConfigError, OutputError

__all__ = ["SEED", "check_range", "count", "output_file", "output_folder", "real"]


def check_range(
    field: str, value: float, low: float, high: float, low_open: bool = False, whole: bool = False
) -> None:
    """Refuses a value outside ``[low, high]`` (``(low, high]`` if ``low_open``), or not finite.

    Used by classes whose arguments come from recipes (LightningCLI reads the annotation's type,
    not its range); the command line's options use :func:`count` and :func:`real`.

    Raises:
        ConfigError: Naming ``field``.
    """
    number = isinstance(value, int | float) and not isinstance(value, bool)
    if (
        not number
        or (whole and not isinstance(value, int))
        or not _inside(value, low, high, low_open)
    ):
        raise ConfigError(f"{field}: expected {_span(low, high, low_open, whole)}, got {value!r}")


def _inside(value: float, low: float, high: float, low_open: bool) -> bool:
    return math.isfinite(value) and low <= value <= high and not (low_open and value == low)


def _span(low: float, high: float, low_open: bool, whole: bool) -> str:
    kind, lo, hi = (
        ("a whole number", str(int(low)), str(int(high)))
        if whole
        else ("a number", f"{low:g}", f"{high:g}")
    )
    if low_open:
        return f"{kind} above {lo} and at most {hi}"
    return f"{kind} from {lo} to {hi}"


def count(low: int = 1, high: int = 10**6) -> Callable[[str], int]:
    """An argparse type: a whole number from ``low`` to ``high``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(
                f"expected {_span(low, high, False, True)}, got {value}"
            )
        return value

    return parse


def real(low: float, high: float, low_open: bool = False) -> Callable[[str], float]:
    """An argparse type: a finite number from ``low`` (excluded if ``low_open``) to ``high``."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not _inside(value, low, high, low_open):
            raise argparse.ArgumentTypeError(
                f"expected {_span(low, high, low_open, False)}, got {text}"
            )
        return value

    return parse


#: Seeds: what numpy's and torch's generators both take.
SEED = count(0, 2**32 - 1)


def output_file(path: str | PathLike[str], option: str) -> Path:
    """``path`` when a file can be written there (its folder exists and takes files).

    Raises:
        OutputError: Naming the option, the path and what is wrong.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"{option} {path}: is a folder; expected a file name")
    if not path.parent.is_dir():
        what = "is not a folder" if path.parent.exists() else "does not exist"
        raise OutputError(f"{option} {path}: the folder {path.parent} {what}")
    _probe(path.parent, option)
    return path


def output_folder(path: str | PathLike[str], option: str) -> Path:
    """``path`` when files can be written in it, or it can be made (it is not made here).

    A command that fails then leaves no empty folder behind.

    Raises:
        OutputError: Naming the option, the path and what is wrong.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OutputError(f"{option} {path}: is a file; expected a folder")
    existing = next(p for p in (path, *path.absolute().parents) if p.exists())
    if not existing.is_dir():
        raise OutputError(f"{option} {path}: {existing} is a file, so the folder cannot be made")
    _probe(existing, option)
    return path


def _probe(folder: Path, option: str) -> None:
    # Permission bits say nothing for root or on read-only mounts: try.
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        message = f"{option} {folder}: cannot write in this folder: {exc.strerror or exc}"
        raise OutputError(message) from exc
