"""The one way cospeech reads a torch file it did not just write: local, ``weights_only``, checked.

Every command that reads a checkpoint or an FGD model comes here: ``generate`` and Python's
:meth:`~cospeech.generate.Generator.from_checkpoint`, ``evaluate --fgd``, and the LightningCLI
subcommands' ``--ckpt_path`` (:class:`~cospeech.lit.cli.GestureCLI` checks the file here before
Lightning sees it, and makes Lightning's own load ``weights_only`` too).

- Only local files: a URL is refused, not fetched. A checked download could differ from the
  file Lightning fetches again a moment later, and commands never touch the network.
- ``torch.load(weights_only=True)``: a pickled object (``os.system``, ``subprocess.Popen``)
  is refused by torch's unpickler before it can run; the refusal is one line here.
- :func:`check_names`: the hyper-parameters LightningCLI merges into its config may name only
  registered parts, checked on the plain data before jsonargparse imports anything. (What
  ``Generator`` rebuilds is built under :func:`~cospeech.registry.registered_only`, whose
  registries refuse the same names with the kind of part and its registered aliases.)
"""

from __future__ import annotations

import importlib.util
import re
from collections.abc import Mapping
from os import PathLike
from pathlib import Path
from typing import Any

import torch

from cospeech.errors import CheckpointError, UsageError
from cospeech.registry import UNREGISTERED_HINT, registries

__all__ = ["check_names", "load_checkpoint", "load_torch_file", "local_path"]

# A scheme such as http://, s3://, file:// (fsspec and Lightning would open it).
_URL = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*://")
# A string jsonargparse or a registry could import: `package.module.Name`.
_DOTTED = re.compile(r"^[A-Za-z_]\w*(\.[A-Za-z_]\w*)+$")


def local_path(value: str | PathLike[str], option: str = "checkpoint") -> Path:
    """``value`` as a local path; a URL is a usage error that says to download it first.

    Raises:
        UsageError: If ``value`` is a URL.
    """
    text = str(value)
    if _URL.match(text):
        raise UsageError(
            f"{option} {text}: is a URL; cospeech reads checkpoints from local files only "
            "(what it checks must be what it loads, and commands never use the network): "
            "download it first (for example: curl -LO URL) and give the file"
        )
    return Path(text)


def load_torch_file(path: str | PathLike[str], what: str = "checkpoint") -> Any:
    """A local torch file loaded with ``weights_only=True`` on the CPU.

    Raises:
        UsageError: If ``path`` is a URL.
        CheckpointError: If the file is missing, not a torch file, damaged, or holds pickled
            objects other than tensors and plain containers.
    """
    path = local_path(path, what)
    if not path.is_file():
        raise CheckpointError("file not found" if not path.exists() else "not a file", path)
    if path.stat().st_size == 0:
        raise CheckpointError(f"empty file, not a {what}", path)
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except OSError as exc:
        if exc.filename is not None:  # the system's: no permission, an I/O error
            raise CheckpointError(f"cannot read file: {exc.strerror or exc}", path) from exc
        raise CheckpointError(_load_failure(exc, what), path) from exc  # torch's: damaged
    except Exception as exc:  # torch raises many kinds on a foreign or unsafe file
        raise CheckpointError(_load_failure(exc, what), path) from exc


def load_checkpoint(path: str | PathLike[str]) -> dict[str, Any]:
    """A cospeech (Lightning) checkpoint loaded safely: :func:`load_torch_file`, then checked.

    Raises:
        UsageError: If ``path`` is a URL.
        CheckpointError: As :func:`load_torch_file`, or if it is no Lightning checkpoint.
    """
    checkpoint = load_torch_file(path)
    if not isinstance(checkpoint, dict) or "state_dict" not in checkpoint:
        raise CheckpointError("not a cospeech checkpoint: no 'state_dict'", path)
    return checkpoint


def check_names(value: Any, path: str | PathLike[str], field: str) -> None:
    """Refuses any string in ``value`` that could import a module, unless it names a part.

    A ``class_path``, or any dotted string that starts with an installed module's name
    (jsonargparse imports one where a class or a callable is expected), must be a registered
    alias or the dotted path of a registered class. Nothing is imported to decide: a top-level
    module is only looked up.

    Raises:
        CheckpointError: Naming the field and the string.
    """
    if isinstance(value, Mapping):
        for key, item in value.items():
            check_names(key, path, field)
            check_names(item, path, f"{field}.{key}")
    elif isinstance(value, list | tuple):
        for k, item in enumerate(value):
            check_names(item, path, f"{field}[{k}]")
    elif (
        isinstance(value, str)
        and (field.endswith("class_path") or _importable(value))
        and not _registered(value)
    ):
        raise CheckpointError(
            f"{field}: {value!r} is not registered, and names in a checkpoint build "
            f"registered parts only, so nothing was imported for it (a part of your own: "
            f"{UNREGISTERED_HINT})",
            path,
        )


def _importable(value: str) -> bool:
    """Whether ``value`` is ``module.name...`` with an installed top-level module (not imported)."""
    if not _DOTTED.match(value):
        return False
    try:
        return importlib.util.find_spec(value.split(".", 1)[0]) is not None
    except (ImportError, ValueError):
        return False


def _registered(name: str) -> bool:
    for registry in registries():
        if name in registry:
            return True
        if any(registry.resolve_alias(alias) == name for alias in registry.names()):
            return True
    return False


def _load_failure(exc: BaseException, what: str) -> str:
    """One line saying why ``torch.load(weights_only=True)`` refused a file (torch's is a page)."""
    lines = [" ".join(line.split()) for line in str(exc).splitlines() if line.strip()]
    refused = next((ln for ln in lines if "GLOBAL" in ln or "global" in ln), None)
    if refused is not None:
        return (
            f"refused: the file holds pickled objects other than tensors and plain data "
            f"({refused[:200]}); cospeech loads {what}s with weights_only=True and never runs "
            "code from them"
        )
    if lines and lines[0].startswith("Weights only load failed"):  # garbage, not a pickle
        detail = next((ln for ln in lines if "Unsupported" in ln), "unreadable pickle data")
    else:
        detail = f"{type(exc).__name__}: {lines[0] if lines else ''}".rstrip(": ")
    return f"not a torch {what}, or damaged ({detail[:160]})"
