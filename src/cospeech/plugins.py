"""A user's own parts in every command: ``cospeech.parts`` entry points and ``--import``.

A package that defines parts declares the modules that register them as entry points of the
group ``cospeech.parts`` (the convention of pytest's and Lightning's plugins)::

    # pyproject.toml of the user's package
    [project.entry-points."cospeech.parts"]
    my_parts = "my_package.parts"

Every ``cospeech`` command (and :meth:`cospeech.Generator.from_checkpoint`) imports those
modules before it reads a recipe or a checkpoint, so their aliases are known everywhere once the
package is installed. For code that is not an installed package, ``cospeech --import MODULE``
(a module name, found from the current folder too, or a ``.py`` file) imports it first.
Both are code the user chose to run; a checkpoint can still name only registered parts.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from collections.abc import Iterable
from importlib.metadata import entry_points
from pathlib import Path

from cospeech.errors import ConfigError

__all__ = ["ENTRY_POINT_GROUP", "import_modules", "load_entry_points"]

ENTRY_POINT_GROUP = "cospeech.parts"

_loaded: set[str] = set()
_scanned = False


def load_entry_points(rescan: bool = False) -> list[str]:
    """Imports the module of every installed ``cospeech.parts`` entry point (once each).

    The installed packages are scanned once per process (a scan reads every package's
    metadata); ``rescan`` looks again, for a package installed since.

    Returns:
        The entry points' values (``module`` or ``module:attribute``) loaded by this call.

    Raises:
        ConfigError: Naming the entry point and its package when importing it fails.
    """
    global _scanned
    if _scanned and not rescan:
        return []
    loaded = []
    for point in entry_points(group=ENTRY_POINT_GROUP):
        if point.value in _loaded:
            continue
        try:
            point.load()
        except Exception as exc:  # a plugin's own import error, whatever its kind
            package = point.dist.name if point.dist is not None else "an installed package"
            raise ConfigError(
                f"entry point {point.name!r} = {point.value!r} of {package} "
                f"(group {ENTRY_POINT_GROUP}): cannot import it: {type(exc).__name__}: {exc}"
            ) from exc
        _loaded.add(point.value)
        loaded.append(point.value)
    _scanned = True
    return loaded


def import_modules(names: Iterable[str]) -> None:
    """Imports each module named: a dotted module name, or the path of a ``.py`` file.

    A module name is looked up from the current folder too (as ``python -m`` would), so
    ``cospeech --import my_parts fit ...`` finds ``./my_parts.py``.

    Raises:
        ConfigError: Naming the module when it cannot be found or raises on import.
    """
    for name in names:
        path = Path(name)
        try:
            if name.endswith(".py"):
                if not path.is_file():
                    raise ConfigError(f"--import {name}: no such file")
                _import_file(path)
            else:
                if "" not in sys.path and str(Path.cwd()) not in sys.path:
                    sys.path.append(str(Path.cwd()))
                importlib.import_module(name)
        except ConfigError:
            raise
        except ModuleNotFoundError as exc:
            raise ConfigError(
                f"--import {name}: no module {exc.name!r} (give a module on the Python path, "
                "one in the current folder, or a .py file)"
            ) from exc
        except Exception as exc:  # the module's own error on import
            raise ConfigError(f"--import {name}: {type(exc).__name__}: {exc}") from exc


def _import_file(path: Path) -> None:
    name = path.stem
    if name in sys.modules and getattr(sys.modules[name], "__file__", None) == str(path.resolve()):
        return
    spec = importlib.util.spec_from_file_location(name, path.resolve())
    if spec is None or spec.loader is None:
        raise ConfigError(f"--import {path}: not a Python module")
    module = importlib.util.module_from_spec(spec)
    # Registered before it runs, so the classes it defines have an importable dotted path.
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
