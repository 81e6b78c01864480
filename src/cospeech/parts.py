"""Parts that remember how they were built, so any part can be written back as plain data.

Every swappable part (attention, loss term, feature extractor, representation, network) derives
from :class:`Part`. A part records the arguments it was constructed with, defaults included,
whoever built it: a recipe through LightningCLI, a user in Python, or the registry.
:func:`part_spec` turns a part back into its ``{class_path, init_args}`` spec: what a
preprocessing cache's manifest, a checkpoint's hyper-parameters and its inference bundle store,
so that they hold plain data (loadable with ``torch.load(weights_only=True)``) and rebuild the
same part::

    attention = LocalityConstrainedAttention(1024, 512, window=20)
    part_spec(attention)
    # {'class_path': 'locality_constrained',
    #  'init_args': {'query_dim': 1024, 'memory_dim': 512, 'attention_dim': 128, ...}}
"""

from __future__ import annotations

import inspect
from collections.abc import Iterable, Mapping
from os import PathLike
from typing import Any

from cospeech.errors import ConfigError
from cospeech.registry import alias_of_class

__all__ = ["Part", "part_spec", "plain", "unregistered"]


class Part:
    """Mixin of every part's base class: records the constructor's arguments.

    The record is taken in ``__new__``, before ``__init__`` runs, so subclasses need no call of
    their own; a subclass whose constructor takes an argument that is not plain data (a built
    sub-part) is recorded as that sub-part's spec by :func:`plain`.
    """

    _part_arguments: dict[str, Any]

    def __new__(cls, *args: Any, **kwargs: Any) -> Any:  # noqa: D102
        obj = super().__new__(cls)
        arguments: dict[str, Any] = {}
        signature = inspect.signature(cls.__init__)
        try:
            bound = signature.bind(obj, *args, **kwargs)
        except TypeError:
            pass  # wrong arguments: __init__ raises the proper error; unpickling passes none
        else:
            bound.apply_defaults()
            parameters = signature.parameters
            for name, value in list(bound.arguments.items())[1:]:
                if parameters[name].kind is inspect.Parameter.VAR_KEYWORD:
                    arguments.update(value)
                elif parameters[name].kind is not inspect.Parameter.VAR_POSITIONAL:
                    arguments[name] = value
        # object.__setattr__: nn.Module's own __setattr__ needs its __init__ to have run.
        object.__setattr__(obj, "_part_arguments", arguments)
        return obj

    def record_argument(self, name: str, value: Any) -> None:
        """Replaces the recorded value of ``name`` (e.g. by the sub-part built from it)."""
        self._part_arguments[name] = value

    @classmethod
    def example_args(cls) -> dict[str, Any]:
        """Arguments that build a small example of this part, for the contract checks.

        :mod:`cospeech.testing` builds each part it checks with them (plus the sizes its kind
        gives, such as an attention's ``query_dim``); the default is none (the defaults'
        part). A part whose defaults are large, or that needs an argument, says so here.
        """
        return {}


def part_spec(part: Part, skip: Iterable[str] = ()) -> dict[str, Any]:
    """The ``{class_path, init_args}`` spec that rebuilds ``part``.

    ``class_path`` is the registry alias when the class is registered, else its dotted path.

    Args:
        part: The part.
        skip: Arguments left out (those its owner fills in, such as an attention's
            ``query_dim``).

    Raises:
        ConfigError: If an argument is not plain data (numbers, strings, lists, mappings, parts).
    """
    cls = type(part)
    class_path = alias_of_class(cls) or f"{cls.__module__}.{cls.__qualname__}"
    left_out = set(skip)
    init_args = {
        name: plain(value, f"{class_path}.{name}")
        for name, value in getattr(part, "_part_arguments", {}).items()
        if name not in left_out
    }
    return {"class_path": class_path, "init_args": init_args}


def plain(value: Any, field: str = "value") -> Any:
    """``value`` as plain data: parts as their specs, tuples as lists, paths as strings.

    Raises:
        ConfigError: Naming ``field`` for anything else (a function, an open file, an array).
    """
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, Part):
        return part_spec(value)
    if isinstance(value, PathLike):
        return str(value)
    if isinstance(value, list | tuple):
        return [plain(v, f"{field}[{k}]") for k, v in enumerate(value)]
    if isinstance(value, Mapping):
        return {str(k): plain(v, f"{field}.{k}") for k, v in value.items()}
    raise ConfigError(
        f"{field}: a {type(value).__name__} cannot be written into a config or checkpoint; "
        "give plain values (numbers, strings, lists, mappings) or parts"
    )


def unregistered(spec: Any) -> list[str]:
    """The class paths of a spec (or of nested specs) that name no registered class.

    :func:`part_spec` writes registered classes by alias, so these are the dotted ones: parts
    a checkpoint could not rebuild.
    """
    if isinstance(spec, Mapping):
        found = [spec["class_path"]] if "." in str(spec.get("class_path", "")) else []
        return found + [p for value in spec.values() for p in unregistered(value)]
    if isinstance(spec, list | tuple):
        return [p for value in spec for p in unregistered(value)]
    return []
