"""An explicit name-to-class registry for each kind of swappable part.

Each kind of part (attention, loss term, motion representation, ...) owns one
:class:`Registry`. Parts register under a snake_case alias with a decorator; configs name a part
either by that alias or by a dotted class path, which lets users plug in their own subclass
without editing the library::

    REPRESENTATIONS = Registry("motion representation", MotionRepresentation)

    @REPRESENTATIONS.register("expmap")
    class ExpMapRepresentation(MotionRepresentation): ...

    REPRESENTATIONS.get("expmap")                      # -> ExpMapRepresentation
    REPRESENTATIONS.get("my_pkg.reps.MyRepresentation")  # any importable subclass
"""

from __future__ import annotations

import importlib
import re
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from typing import Any, Generic, TypeVar

from cospeech.errors import RegistryError

T = TypeVar("T")

_ALIAS = re.compile(r"^[a-z][a-z0-9_]*$")

# Set while building parts from an untrusted source (a checkpoint's embedded config): a dotted
# path then resolves only to a class already registered, so no module is ever imported from it.
_REGISTERED_ONLY: ContextVar[bool] = ContextVar("cospeech_registered_only", default=False)

# Every registry made, so that a class's alias can be found without knowing its kind.
_REGISTRIES: list[Registry[Any]] = []

UNREGISTERED_HINT = (
    "install the package that provides it (it registers its parts through a 'cospeech.parts' "
    "entry point) or pass --import MODULE (Python: import that module first)"
)


@contextmanager
def registered_only() -> Iterator[None]:
    """Within the block, every :meth:`Registry.get` resolves registered classes only.

    Used when a config comes from a file that may not be trusted (a checkpoint): a
    ``class_path`` such as ``os.system`` or any unregistered class is refused instead of being
    imported. A user's own part is accepted once the module registering it is imported.
    """
    token = _REGISTERED_ONLY.set(True)
    try:
        yield
    finally:
        _REGISTERED_ONLY.reset(token)


class Registry(Generic[T]):
    """Maps aliases to subclasses of one base class.

    Args:
        kind: Human-readable name of the kind of part, used in error messages.
        base: Every registered or resolved class must be a subclass of it.
    """

    def __init__(self, kind: str, base: type) -> None:
        # ``type`` rather than ``type[T]``: abstract base classes are the usual base.
        self.kind = kind
        self.base: type = base
        self._classes: dict[str, type[T]] = {}
        _REGISTRIES.append(self)

    def register(self, alias: str) -> Callable[[type[T]], type[T]]:
        """Class decorator registering a subclass of ``base`` under ``alias``.

        Raises:
            RegistryError: If the alias is not snake_case, is taken, or the class is not a
                subclass of ``base``.
        """
        if not _ALIAS.match(alias):
            raise RegistryError(f"{self.kind} alias {alias!r} is not snake_case")

        def decorator(cls: type[T]) -> type[T]:
            self._check_class(cls, alias)
            if alias in self._classes:
                taken = self._classes[alias]
                raise RegistryError(
                    f"{self.kind} alias {alias!r} is already registered to "
                    f"{taken.__module__}.{taken.__qualname__}"
                )
            self._classes[alias] = cls
            return cls

        return decorator

    def get(self, name: str) -> type[T]:
        """Resolves a registered alias or a dotted ``module.Class`` path.

        Raises:
            RegistryError: If the name is unknown, cannot be imported, or is not a subclass of
                ``base``.
        """
        if not isinstance(name, str):
            raise RegistryError(
                f"{self.kind}: expected a registered name or a dotted class path, got "
                f"{type(name).__name__} {name!r}"
            )
        if name in self._classes:
            return self._classes[name]
        if _REGISTERED_ONLY.get():
            for cls in self._classes.values():
                if f"{cls.__module__}.{cls.__qualname__}" == name:
                    return cls
            module_name, _, attr = name.rpartition(".")
            if isinstance(getattr(sys.modules.get(module_name), attr, None), type):
                raise RegistryError(
                    f"{self.kind} {name!r} is imported but not registered, and a config from a "
                    "file builds registered parts only: register it in its module (for an "
                    "attention: @ATTENTIONS.register('my_attention')) and import that module "
                    "as you do now"
                )
            raise RegistryError(
                f"{self.kind} {name!r} is not registered, and this config comes from a file, "
                f"so nothing is imported for it; registered: {', '.join(self.names()) or 'none'}"
                f" (a part of your own: {UNREGISTERED_HINT})"
            )
        if "." not in name:
            raise RegistryError(
                f"unknown {self.kind} {name!r}; registered: {', '.join(self.names()) or 'none'}"
                " (or give a dotted class path)"
            )
        module_name, _, attr = name.rpartition(".")
        if not module_name or not attr:
            raise RegistryError(
                f"{self.kind} {name!r}: expected a dotted path like 'package.Class'"
            )
        try:
            module = importlib.import_module(module_name)
        except (ImportError, ValueError, TypeError) as exc:  # the last two: relative names ('..x')
            raise RegistryError(
                f"{self.kind} {name!r}: cannot import {module_name!r}: {exc}"
            ) from exc
        obj = getattr(module, attr, None)
        if obj is None:
            raise RegistryError(f"{self.kind} {name!r}: module {module_name!r} has no {attr!r}")
        self._check_class(obj, name)
        return obj  # type: ignore[no-any-return]

    def alias_of(self, cls: type) -> str | None:
        """The alias ``cls`` is registered under, or None."""
        for alias, registered in self._classes.items():
            if registered is cls:
                return alias
        return None

    def resolve_alias(self, name: str) -> str | None:
        """The dotted class path registered under alias ``name``, or None."""
        cls = self._classes.get(name)
        return None if cls is None else f"{cls.__module__}.{cls.__qualname__}"

    def names(self) -> list[str]:
        """Registered aliases, sorted."""
        return sorted(self._classes)

    def is_registered(self, cls: type) -> bool:
        """Whether ``cls`` itself is registered (not merely a subclass of ``base``)."""
        return self.alias_of(cls) is not None

    def __contains__(self, name: object) -> bool:
        return name in self._classes

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __len__(self) -> int:
        return len(self._classes)

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}, {self.base.__qualname__}, names={self.names()})"

    def _check_class(self, obj: object, name: str) -> None:
        if not (isinstance(obj, type) and issubclass(obj, self.base)):
            raise RegistryError(
                f"{self.kind} {name!r} is {obj!r}, not a subclass of "
                f"{self.base.__module__}.{self.base.__qualname__}"
            )


def registries() -> list[Registry[Any]]:
    """Every registry, in the order they were made."""
    return list(_REGISTRIES)


def alias_of_class(cls: type) -> str | None:
    """The alias ``cls`` is registered under in any registry, or None."""
    for registry in _REGISTRIES:
        alias = registry.alias_of(cls)
        if alias is not None:
            return alias
    return None
