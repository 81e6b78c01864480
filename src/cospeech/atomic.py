"""Atomic file writes: a temporary file in the destination's folder, renamed into place.

An interrupted write (a crash, SIGKILL) then leaves the old file or none, never half of one;
the leftover temporary file matches :data:`TEMPORARY_GLOB` and can be swept on the next run.
The file gets the permissions a plain ``open`` would give: an existing file keeps its mode, a
new one gets ``0o666`` less the umask (``mkstemp`` alone would make every file ``0o600``).
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from os import PathLike
from pathlib import Path

from cospeech.errors import OutputError

__all__ = ["TEMPORARY_GLOB", "atomic_path", "new_file_mode"]

#: Names of the temporary files :func:`atomic_path` creates.
TEMPORARY_GLOB = ".*.tmp*"


@contextmanager
def atomic_path(path: str | PathLike[str]) -> Iterator[Path]:
    """Yields a temporary path to write; on success it replaces ``path``, on failure it is removed.

    The temporary name keeps ``path``'s suffix, for writers that choose the format by it.

    Raises:
        OutputError: If the folder is missing or not writable, or a write fails (a full disk),
            naming ``path``; whatever was at ``path`` is left as it was.
    """
    path = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(
            prefix=f".{path.name}.", suffix=f".tmp{path.suffix}", dir=path.parent
        )
        os.close(fd)
    except OSError as exc:
        raise _output_error(exc, path) from exc
    try:
        yield Path(tmp)
        os.chmod(tmp, _mode_for(path))
        os.replace(tmp, path)
    except BaseException as exc:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise _output_error(exc, path) from exc
        raise


def new_file_mode() -> int:
    """``0o666`` less the process's umask: the mode ``open(path, "w")`` gives a new file."""
    mask = os.umask(0o077)  # reading the umask means setting it (briefly tighter); put it back
    os.umask(mask)
    return 0o666 & ~mask


def _mode_for(path: Path) -> int:
    try:
        return stat.S_IMODE(path.stat().st_mode)
    except FileNotFoundError:
        return new_file_mode()


def _output_error(exc: OSError, path: Path) -> OutputError:
    if isinstance(exc, FileNotFoundError) and not path.parent.is_dir():
        return OutputError(f"cannot write: the folder {path.parent} does not exist", path)
    return OutputError(f"cannot write: {exc.strerror or exc}", path)
