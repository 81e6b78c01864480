"""Recipe YAML loading and ``{class_path, init_args}`` instantiation.

Recipes are omegaconf YAML files. A part is written the LightningCLI way::

    representation:
      class_path: expmap            # a registry alias or a dotted class path
      init_args:
        joints: [b_root, b_spine0]

Packaged recipes live in ``cospeech/recipes/`` and are found by bare name (``tiny``,
``genea2022_fsh``); anything else is a path to a YAML file.
"""

from __future__ import annotations

import collections.abc
import types
import typing
from collections.abc import Mapping, Sequence
from importlib import resources
from os import PathLike
from pathlib import Path
from typing import Any, TypeVar

import yaml
from omegaconf import DictConfig, ListConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from cospeech.errors import ConfigError, CospeechError
from cospeech.registry import Registry

T = TypeVar("T")

__all__ = [
    "check_arguments",
    "class_spec",
    "instantiate",
    "load_config",
    "recipe_names",
    "recipe_section",
    "resolve_recipe",
    "to_container",
]


def recipe_names() -> list[str]:
    """Names of the recipes packaged with cospeech."""
    root = resources.files("cospeech") / "recipes"
    if not root.is_dir():
        return []
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".yaml"))


def resolve_recipe(name_or_path: str | PathLike[str]) -> Path:
    """Finds a recipe file: an existing path, or the name of a packaged recipe.

    Raises:
        ConfigError: If it is neither.
    """
    path = Path(name_or_path)
    if path.is_file():
        return path
    name = str(name_or_path)
    packaged = resources.files("cospeech") / "recipes" / f"{name.removesuffix('.yaml')}.yaml"
    if packaged.is_file():
        return Path(str(packaged))
    known = ", ".join(recipe_names()) or "none"
    raise ConfigError(
        f"recipe {name!r}: no such file, and no packaged recipe of that name ({known})"
    )


def load_config(
    *sources: str | PathLike[str] | Mapping[str, Any], overrides: Sequence[str] = ()
) -> DictConfig:
    """Loads and merges recipes, later sources winning, then applies dotlist overrides.

    Args:
        *sources: Recipe names, YAML paths, or mappings.
        overrides: ``key.sub=value`` strings, applied last (as on a command line).

    Raises:
        ConfigError: Naming the file when a YAML file cannot be parsed or is not a mapping.
    """
    configs: list[DictConfig] = []
    for source in sources:
        if isinstance(source, Mapping):
            configs.append(OmegaConf.create(dict(source)))
            continue
        path = resolve_recipe(source)
        try:
            loaded = OmegaConf.load(path)
        except (OmegaConfBaseException, yaml.YAMLError, ValueError, OSError) as exc:
            raise ConfigError(f"{path}: not valid YAML: {' '.join(str(exc).split())}") from exc
        if not isinstance(loaded, DictConfig):
            raise ConfigError(f"{path}: expected a mapping at the top level, got a list")
        configs.append(loaded)
    try:
        merged = OmegaConf.merge(*configs) if configs else OmegaConf.create({})
        if overrides:
            merged = OmegaConf.merge(merged, OmegaConf.from_dotlist(list(overrides)))
    except OmegaConfBaseException as exc:
        raise ConfigError(f"cannot merge config: {exc}") from exc
    assert isinstance(merged, DictConfig)
    return merged


def recipe_section(recipe: Any, name: str) -> Any:
    """A data section of a recipe (``features``, ``representation``) as plain containers.

    Recipes are LightningCLI configs, where these sit under ``data`` (the DataModule's
    arguments); a bare mapping with the section at the top level is accepted too.

    Raises:
        ConfigError: If the recipe has no such section.
    """
    recipe = to_container(recipe)
    if isinstance(recipe, dict):
        data = recipe.get("data")
        if isinstance(data, dict) and isinstance(data.get("init_args"), dict):
            data = data["init_args"]
        for place in (data, recipe):
            if isinstance(place, dict) and place.get(name) is not None:
                return place[name]
    raise ConfigError(f"the recipe has no '{name}' section (expected data.{name})")


def to_container(node: Any) -> Any:
    """Plain Python containers (dict/list) from an omegaconf node, interpolations resolved."""
    if isinstance(node, DictConfig | ListConfig):
        try:
            return OmegaConf.to_container(node, resolve=True)
        except OmegaConfBaseException as exc:
            raise ConfigError(f"cannot resolve config: {exc}") from exc
    return node


def instantiate(spec: Any, registry: Registry[T], *, field: str = "config", **extra: Any) -> T:
    """Builds a part from ``{class_path, init_args}`` (or a bare alias string).

    Args:
        spec: A mapping with ``class_path`` and optional ``init_args``, or a string naming the
            class (then built with no arguments).
        registry: The registry of this kind of part; ``class_path`` resolves through it, so the
            class is always a subclass of the registry's base.
        field: Where ``spec`` sits in the config, for error messages (``model.attention``).
        **extra: Keyword arguments added to ``init_args`` (for values known only at run time).

    Raises:
        ConfigError: If the spec is malformed, names an unknown class, or the class rejects its
            arguments.
    """
    class_path, init_args = class_spec(spec, field)
    cls = registry.get(class_path)
    check_arguments(cls, init_args, f"{field}.init_args")
    try:
        return cls(**{**init_args, **extra})
    except CospeechError:
        raise
    except (TypeError, ValueError, ArithmeticError, LookupError, AttributeError) as exc:
        # A constructor given a value of the wrong kind fails deep inside; say where it came from.
        raise ConfigError(f"{field}: cannot build {class_path!r}: {exc}") from exc


def class_spec(spec: Any, field: str = "config") -> tuple[str, dict[str, Any]]:
    """``(class_path, init_args)`` of a ``{class_path, init_args}`` mapping or a bare name.

    Raises:
        ConfigError: Naming ``field`` if the spec is not of that shape.
    """
    spec = to_container(spec)
    if isinstance(spec, str):
        spec = {"class_path": spec}
    if not isinstance(spec, dict) or "class_path" not in spec:
        raise ConfigError(f"{field}: expected a class name or a mapping with 'class_path'")
    unknown = set(spec) - {"class_path", "init_args"}
    if unknown:
        raise ConfigError(
            f"{field}: unexpected keys {sorted(map(str, unknown))}; expected 'class_path' and "
            "'init_args'"
        )
    class_path = spec["class_path"]
    if not isinstance(class_path, str):
        raise ConfigError(
            f"{field}.class_path: expected a name or dotted path, got {type(class_path).__name__}"
        )
    init_args = spec.get("init_args") or {}
    if not isinstance(init_args, dict) or not all(isinstance(k, str) for k in init_args):
        raise ConfigError(
            f"{field}.init_args: expected a mapping of argument names, got "
            f"{type(init_args).__name__}"
        )
    return class_path, init_args


def check_arguments(cls: type, arguments: Mapping[str, Any], field: str) -> None:
    """Checks ``arguments`` against the simple annotations of ``cls.__init__``.

    Values for parameters annotated with plain types (``int``, ``float``, ``bool``, ``str``,
    ``None`` and unions of them, containers by their outer type) must be of those types (an
    ``int`` passes for ``float``; a ``bool`` does not pass for ``int``). Other annotations are
    left to the class. What a config file holds then fails here, naming the field, not deep in
    numpy on first use.

    Raises:
        ConfigError: ``{field}.{name}: expected ..., got ...``.
    """
    try:
        hints = typing.get_type_hints(cls.__init__)  # type: ignore[misc]
    except Exception:  # unresolvable annotations (a user's class): leave the check to it
        return
    for name, value in arguments.items():
        hint = hints.get(name)
        if hint is None:
            continue
        allowed = _simple_types(hint)
        if allowed is None or _matches(value, allowed):
            continue
        expected = " or ".join(sorted({t.__name__ for t in allowed}))
        raise ConfigError(
            f"{field}.{name}: expected {expected}, got {type(value).__name__} {value!r}"
        )


def _simple_types(hint: Any) -> tuple[type, ...] | None:
    """The runtime types a hint allows, or None when it is not a simple one."""
    if hint is None or hint is type(None):
        return (type(None),)
    if hint in (int, float, bool, str):
        return (hint,)
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        parts = [_simple_types(a) for a in typing.get_args(hint)]
        if any(p is None for p in parts):
            return None
        return tuple(t for p in parts if p is not None for t in p)
    if origin in (list, tuple, dict, collections.abc.Sequence, collections.abc.Mapping):
        return (list, tuple) if origin in (list, tuple, collections.abc.Sequence) else (dict,)
    return None


def _matches(value: Any, allowed: tuple[type, ...]) -> bool:
    if isinstance(value, bool):
        return bool in allowed
    if isinstance(value, int) and float in allowed:
        return True
    return isinstance(value, allowed)
