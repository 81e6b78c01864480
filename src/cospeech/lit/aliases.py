"""jsonargparse and cospeech's registries: aliases as ``class_path`` values, one-line errors.

LightningCLI parses ``cospeech fit`` with jsonargparse, which resolves a ``class_path`` without
dots by class name only. :func:`install_aliases` teaches it the registries' aliases, and
:func:`argument_error_message` turns its many-line errors into one line naming the key.
"""

from __future__ import annotations

import importlib
import re
from collections.abc import Callable
from typing import Any

from cospeech.errors import RegistryError
from cospeech.registry import Registry, registries

__all__ = ["argument_error_message", "install_aliases"]


def _classes(typehint: Any) -> list[type]:
    if isinstance(typehint, type):
        return [typehint]
    if isinstance(typehint, tuple):
        return [c for t in typehint for c in _classes(t)]
    return [c for t in getattr(typehint, "__args__", ()) for c in _classes(t)]


# Names without a dot that resolved to no class, with the registries of the argument's kind:
# what an error message then says instead of jsonargparse's "Expected a dot import path".
_UNRESOLVED: list[tuple[Registry[Any], str]] = []


def _alias_resolver(original: Callable[[Any, str], str]) -> Callable[[Any, str], str]:
    def resolve(typehint: Any, name: str) -> str:
        if not isinstance(name, str) or "." in name:
            return original(typehint, name)
        bases = _classes(typehint)
        kinds = [r for r in registries() if any(issubclass(r.base, c) for c in bases)]
        for registry in kinds:
            path = registry.resolve_alias(name)
            if path is not None and any(issubclass(registry.get(name), c) for c in bases):
                return path
        resolved = original(typehint, name)
        if "." not in resolved:
            _UNRESOLVED.extend((registry, name) for registry in kinds)
        return resolved

    resolve.cospeech_aliases = True  # type: ignore[attr-defined]
    return resolve


def install_aliases() -> None:
    """Makes jsonargparse resolve cospeech's registry aliases as ``class_path`` values.

    jsonargparse resolves a name without dots by class name only and has no hook for a
    registry's aliases, so its one resolver function is wrapped: an alias registered for a
    subclass of the argument's type resolves to that class's dotted path; any other name goes
    on to jsonargparse as before.
    """
    _UNRESOLVED.clear()
    # Private modules: each that holds the resolver is wrapped (_from_config imports it by name).
    for name in ("_typehints", "_from_config"):
        try:
            module = importlib.import_module(f"jsonargparse.{name}")
        except ImportError:
            continue
        current = getattr(module, "resolve_class_path_by_name", None)
        if current is not None and not getattr(current, "cospeech_aliases", False):
            module.resolve_class_path_by_name = _alias_resolver(current)  # type: ignore[attr-defined]


_NOISE = re.compile(
    r"^(Subtypes:|Given value type:|Given value:|Errors:|tip:|"
    r"Does not validate against any of the Union subtypes|- Expected a <class 'NoneType'>|"
    r"- Expected a path but .* either not accessible or invalid)"
)


def argument_error_message(exc: BaseException) -> str:
    """One line for jsonargparse's error about an option or config value (its text spans many).

    An unknown part name gets the registry's message (the registered aliases); otherwise the
    error's own lines, without the union bookkeeping, joined.
    """
    for registry, name in _UNRESOLVED:
        try:
            registry.get(name)
        except RegistryError as unknown:
            return str(unknown)
    lines = (line.strip() for line in str(exc).splitlines())
    kept = [line.removeprefix("- ") for line in lines if line and not _NOISE.match(line)]
    text = re.sub(r"<class '([\w.]+)'>", r"\1", " ".join(kept))
    # Nested parts: 'Parser key "model.network": ... Parser key "attention": ...' -> one path.
    keys = re.findall(r'Parser key "([^"]+)":', text)
    text = re.split(r'Parser key "[^"]+":', text)[-1]
    text = re.sub(r"Type .*? expects a function or a callable class: ", "", text)
    text = re.sub(r"\.? ?Got value: Namespace\(.*$", "", text).strip()
    text = text.replace("Expected a ", "expected ")
    return f"{'.'.join(keys)}: {text}" if keys else text
