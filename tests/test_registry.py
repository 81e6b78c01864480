from abc import ABC

import pytest

from cospeech.errors import ConfigError, RegistryError
from cospeech.registry import Registry


class Base(ABC):  # noqa: B024 - an abstract base like the library's, without methods
    pass


class Other:
    pass


def make() -> Registry[Base]:
    return Registry("widget", Base)


def test_register_and_get_by_alias():
    reg = make()

    @reg.register("plain")
    class Plain(Base):
        pass

    assert reg.get("plain") is Plain
    assert reg.names() == ["plain"]
    assert "plain" in reg and len(reg) == 1
    assert reg.alias_of(Plain) == "plain"


def test_get_by_dotted_path_checks_base():
    reg = make()
    assert reg.get(f"{__name__}.Base") is Base
    with pytest.raises(RegistryError, match="not a subclass"):
        reg.get(f"{__name__}.Other")
    with pytest.raises(RegistryError, match="cannot import"):
        reg.get("no_such_module_xyz.Thing")
    with pytest.raises(RegistryError, match="has no 'Missing'"):
        reg.get(f"{__name__}.Missing")


def test_unknown_alias_lists_the_known_ones():
    reg = make()
    reg.register("alpha")(type("A", (Base,), {}))
    with pytest.raises(RegistryError, match="unknown widget 'beta'; registered: alpha"):
        reg.get("beta")


def test_refuses_duplicates_bad_aliases_and_wrong_base():
    reg = make()
    reg.register("one")(type("A", (Base,), {}))
    with pytest.raises(RegistryError, match="already registered"):
        reg.register("one")(type("B", (Base,), {}))
    with pytest.raises(RegistryError, match="snake_case"):
        reg.register("NotSnake")
    with pytest.raises(RegistryError, match="not a subclass"):
        reg.register("other")(Other)  # type: ignore[arg-type]


def test_registry_error_is_a_config_error_and_reads_cleanly():
    err = RegistryError("unknown widget 'x'")
    assert isinstance(err, ConfigError) and isinstance(err, KeyError)
    assert str(err) == "unknown widget 'x'"


def test_registered_only_refuses_imports_but_accepts_registered_paths():
    from cospeech.models.tacotron2.attention import ATTENTIONS, LocationSensitiveAttention
    from cospeech.registry import registered_only

    path = f"{LocationSensitiveAttention.__module__}.{LocationSensitiveAttention.__qualname__}"
    with registered_only():
        assert ATTENTIONS.get("location_sensitive") is LocationSensitiveAttention
        assert ATTENTIONS.get(path) is LocationSensitiveAttention
        for name in ("os.system", "collections.OrderedDict", "json.JSONDecoder"):
            with pytest.raises(RegistryError, match="not registered"):
                ATTENTIONS.get(name)
    assert ATTENTIONS.get(path) is LocationSensitiveAttention  # outside the block as before
