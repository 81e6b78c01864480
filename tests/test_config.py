import pytest

from cospeech.config import instantiate, load_config, resolve_recipe
from cospeech.errors import ConfigError
from cospeech.motion import REPRESENTATIONS, ExpMapRepresentation


def test_load_merges_in_order_and_applies_overrides(tmp_path):
    a = tmp_path / "a.yaml"
    a.write_text("model:\n  width: 8\n  depth: 2\nseed: 1\n")
    b = tmp_path / "b.yaml"
    b.write_text("model:\n  width: 16\n")
    cfg = load_config(a, b, {"extra": True}, overrides=["seed=7", "model.depth=3"])
    assert cfg.model.width == 16 and cfg.model.depth == 3 and cfg.seed == 7 and cfg.extra


def test_bad_yaml_names_the_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("model: [unclosed\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml"):
        load_config(bad)
    listy = tmp_path / "list.yaml"
    listy.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="expected a mapping"):
        load_config(listy)


def test_unknown_recipe_is_a_clear_error():
    with pytest.raises(ConfigError, match="no packaged recipe"):
        resolve_recipe("no_such_recipe")


def test_instantiate_class_path_and_init_args(tmp_path):
    cfg = load_config(
        {
            "representation": {
                "class_path": "expmap",
                "init_args": {"joints": ["a", "b"], "root": "a"},
            }
        }
    )
    rep = instantiate(cfg.representation, REPRESENTATIONS, field="representation")
    assert isinstance(rep, ExpMapRepresentation)
    assert rep.joints == ["a", "b"] and rep.root == "a"
    dotted = instantiate(
        {"class_path": "cospeech.motion.representations.rotation.ExpMapRepresentation"},
        REPRESENTATIONS,
    )
    assert isinstance(dotted, ExpMapRepresentation)
    assert isinstance(instantiate("quaternion", REPRESENTATIONS), REPRESENTATIONS.get("quaternion"))


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ({"init_args": {}}, "class_path"),
        ({"class_path": "expmap", "oops": 1}, "unexpected keys"),
        ({"class_path": "expmap", "init_args": [1]}, "init_args: expected a mapping"),
        ({"class_path": "expmap", "init_args": {"nope": 1}}, "cannot build 'expmap'"),
        ({"class_path": "os.system"}, "not a subclass"),
        ({"class_path": "unknown_rep"}, "unknown motion representation"),
    ],
)
def test_instantiate_errors_name_the_field(spec, message):
    with pytest.raises(ConfigError, match=message) as info:
        instantiate(spec, REPRESENTATIONS, field="model.representation")
    assert "model.representation" in str(info.value) or "motion representation" in str(info.value)
