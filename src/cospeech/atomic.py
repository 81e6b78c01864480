"""Atomic file writes: a temporary file in the destination's folder, renamed into place.

An interrupted write (a crash, SIGKILL) then leaves the old file or none, never half of one;
the leftover temporary file matches :data:`TEMPORARY_GLOB` and can be swept on the next run.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from os import PathLike
from pathlib import Path

__all__ = ["TEMPORARY_GLOB", "atomic_path"]

#: Names of the temporary files :func:`atomic_path` creates.
TEMPORARY_GLOB = ".*.tmp*"


@contextmanager
def atomic_path(path: str | PathLike[str]) -> Iterator[Path]:
    """Yields a temporary path to write; on success it replaces ``path``, on failure it is removed.

    The temporary name keeps ``path``'s suffix, for writers that choose the format by it.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{path.name}.", suffix=f".tmp{path.suffix}", dir=path.parent
    )
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
