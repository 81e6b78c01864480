"""The LightningCLI composition: override forms, the printed config, last.ckpt, cache checks."""

from __future__ import annotations

import json

import pytest
import torch
import yaml

from cospeech.cli import main
from cospeech.data.cache import preprocess
from cospeech.data.datamodule import GestureDataModule
from cospeech.data.synthetic import write_synthetic_corpus

QUIET = ["--trainer.enable_progress_bar", "false", "--trainer.enable_model_summary", "false"]


def printed(capsys, *args: str) -> dict:
    """The config ``cospeech fit ... --print_config`` prints, parsed."""
    with pytest.raises(SystemExit) as exit_:
        main(["fit", *args, "--print_config"])
    assert exit_.value.code == 0
    return yaml.safe_load(capsys.readouterr().out)


def attention_of(config: dict) -> dict:
    return config["model"]["network"]["init_args"]["attention"]


@pytest.mark.parametrize(
    "override",
    [
        ["--model.network.attention.init_args.window", "20"],
        ["--model.network.attention.window", "20"],
        ["--model.network.init_args.attention.init_args.window", "20"],
    ],
)
def test_a_nested_option_merges_with_the_recipe(capsys, override):
    config = printed(capsys, "--config", "tiny", *override)
    assert attention_of(config)["init_args"] == {
        "attention_dim": 32,
        "n_filters": 8,
        "kernel_size": 31,
        "window": 20,
    }
    assert config["model"]["network"]["init_args"]["encoder_dim"] == 64  # the recipe's, kept


@pytest.mark.parametrize(
    ("option", "root"),
    [
        ("rot6d", "body_world"),  # an alias: the recipe's joints and root are kept
        ('{"class_path": "rot6d", "init_args": {"root": null}}', None),
        ("cospeech.motion.representations.rotation.Rot6DRepresentation", "body_world"),
    ],
)
def test_another_representation_by_alias_mapping_or_path(capsys, option, root):
    config = printed(capsys, "--config", "tiny", "--data.representation", option)
    representation = config["data"]["representation"]
    assert representation["class_path"].endswith("Rot6DRepresentation")
    assert len(representation["init_args"]["joints"]) == 25
    assert representation["init_args"]["root"] == root


def test_a_second_config_changes_one_part_and_keeps_the_rest(capsys, tmp_path):
    extra = tmp_path / "attention.yaml"
    extra.write_text("model:\n  network:\n    attention:\n      class_path: content\n")
    config = printed(capsys, "--config", "tiny", "--config", str(extra))
    assert attention_of(config) == {
        "class_path": "cospeech.models.tacotron2.attention.ContentAttention",
        "init_args": {"attention_dim": 32},
    }
    network = config["model"]["network"]["init_args"]
    assert (network["encoder_dim"], network["attention_rnn_dim"]) == (64, 128)


def test_a_parts_arguments_are_listed(capsys):
    with pytest.raises(SystemExit):
        main(["fit", "--config", "tiny", "--model.network.attention.help", "locality_constrained"])
    out = capsys.readouterr().out
    assert "--attention.window WINDOW" in out and "default: 30" in out


@pytest.mark.parametrize(
    ("option", "message"),
    [
        (
            ["--model.network.attention.init_args.windw", "20"],
            "model.network.attention: Option 'windw' is not accepted",
        ),
        (
            ["--model.network.attention.window", "wide"],
            "model.network.attention.window: expected int. Got value: wide",
        ),
        (
            ["--model.network.attention", "fancy"],
            "unknown attention 'fancy'; registered: content, forward, locality_constrained, "
            "locality_lookahead, location_sensitive, stepwise_monotonic (or give a dotted class "
            "path)",
        ),
        (["--data.batch_size", "x"], "data.batch_size: expected int. Got value: x"),
    ],
)
def test_a_wrong_option_is_one_line_naming_it(capsys, option, message):
    assert main(["fit", "--config", "tiny", *option]) == 2
    assert capsys.readouterr().err == f"cospeech fit: error: {message}\n"


# The paper's numbers (DESIGN.md's table of the preset) where --print_config shows them.
PAPER = {
    ("trainer", "max_steps"): 25000,
    ("trainer", "gradient_clip_val"): 1.0,
    ("model", "network", "init_args", "in_dim"): 427,
    ("model", "network", "init_args", "out_dim"): 78,
    ("model", "network", "init_args", "encoder_dim"): 512,
    ("model", "network", "init_args", "encoder_convolutions"): 3,
    ("model", "network", "init_args", "encoder_kernel"): 5,
    ("model", "network", "init_args", "prenet_dim"): 256,
    ("model", "network", "init_args", "attention_rnn_dim"): 1024,
    ("model", "network", "init_args", "decoder_rnn_dim"): 1024,
    ("model", "network", "init_args", "postnet_channels"): 512,
    ("model", "network", "init_args", "postnet_convolutions"): 5,
    ("model", "network", "init_args", "postnet_kernel"): 5,
    ("model", "network", "init_args", "p_attention_dropout"): 0.1,
    ("model", "network", "init_args", "p_decoder_dropout"): 0.1,
    ("model", "network", "init_args", "inference_prenet_dropout"): True,
    ("model", "network", "init_args", "attention", "init_args", "attention_dim"): 128,
    ("model", "network", "init_args", "attention", "init_args", "n_filters"): 32,
    ("model", "network", "init_args", "attention", "init_args", "kernel_size"): 31,
    ("model", "network", "init_args", "attention", "init_args", "window"): 30,
    ("model", "loss", "root_pose", "init_args", "weight"): 0.01,
    ("model", "loss", "root_velocity", "init_args", "weight"): 0.01,
    ("model", "lr"): 1e-4,
    ("model", "weight_decay"): 1e-6,
    ("model", "teacher_forcing"): 1.0,
    ("model", "smoothing"): [9, 3],
    ("data", "batch_size"): 64,
    ("data", "crop_frames"): 300,
    ("data", "train_splits"): ["trn", "val"],
    ("data", "stats_splits"): ["trn"],
}


def test_the_printed_preset_states_the_papers_numbers(capsys):
    config = printed(capsys, "--config", "genea2022_fsh")
    for path, value in PAPER.items():
        node = config
        for key in path:
            node = node[key]
        assert node == value, path
    extractors = config["data"]["features"]["extractors"]
    assert [e["class_path"].rsplit(".", 1)[1] for e in extractors] == [
        "LogMelExtractor",
        "MFCCExtractor",
        "ProsodyExtractor",
        "TranscriptExtractor",
        "SpeakerExtractor",
    ]
    assert "optimizer" not in config  # the module's own Adam: model.lr and model.weight_decay


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """Two training clips of 6 s: one batch an epoch, so validation every n epochs is every n
    steps."""
    root = tmp_path_factory.mktemp("small")
    corpus = write_synthetic_corpus(root / "corpus", {"trn": 2, "val": 1}, seconds=6.0)
    cache = root / "cache"
    preprocess(corpus, cache, "tiny", corpus / "vectors.vec", workers=0, progress=False)
    return corpus, cache


def fit_small(small, root, *extra: str) -> int:
    """Fits the tiny recipe on the small cache; the global step of the last.ckpt written."""
    args = ["fit", "--config", "tiny", "--data.cache", str(small[1]), *QUIET]
    assert main([*args, "--trainer.default_root_dir", str(root), *extra]) == 0
    (last,) = sorted(root.glob("lightning_logs/version_*/checkpoints/last.ckpt"))[-1:]
    return int(torch.load(last, weights_only=True)["global_step"])


@pytest.mark.parametrize(("steps", "every"), [(13, 5), (7, 3), (11, 4)])
def test_last_ckpt_holds_the_last_step(small, tmp_path, steps, every):
    step = fit_small(
        small, tmp_path, "--trainer.max_steps", str(steps),
        "--trainer.check_val_every_n_epoch", str(every),
    )  # fmt: skip
    assert step == steps


def test_last_ckpt_after_a_resume_holds_the_last_step(small, tmp_path, capsys):
    assert fit_small(small, tmp_path / "a", "--trainer.max_steps", "13") == 13
    (first,) = (tmp_path / "a").glob("lightning_logs/*/checkpoints/last.ckpt")
    step = fit_small(
        small, tmp_path / "b", "--trainer.max_steps", "40",
        "--trainer.check_val_every_n_epoch", "7", "--ckpt_path", str(first),
    )  # fmt: skip
    assert step == 40
    summary = capsys.readouterr().err
    assert "cospeech fit: finished at step 40" in summary
    assert f"last checkpoint  {tmp_path / 'b'}" in summary and "val/loss" in summary


def test_a_cache_of_another_representation_is_refused_naming_both(small, tmp_path, capsys):
    args = ["fit", "--config", "tiny", "--data.cache", str(small[1]), *QUIET]
    args += ["--data.representation", "euler", "--trainer.default_root_dir", str(tmp_path)]
    assert main(args) == 1
    err = capsys.readouterr().err
    assert f"{small[1]}: the cache was preprocessed with other representation" in err
    assert "data.representation.class_path is 'expmap' in the cache but 'euler'" in err


def test_a_cache_of_other_features_is_refused_naming_the_field(small, tmp_path, capsys):
    args = ["fit", "--config", "tiny", "--data.cache", str(small[1]), *QUIET]
    args += ["--data.features.zero", "[prosody]", "--trainer.default_root_dir", str(tmp_path)]
    assert main(args) == 1
    assert "data.features.zero is [] in the cache but ['prosody']" in capsys.readouterr().err


def test_a_cache_without_word_vectors_is_announced(small, tmp_path):
    with pytest.warns(UserWarning, match="no word vectors: the 300 text columns"):
        preprocess(small[0], tmp_path / "cache", "tiny", workers=0, progress=False)
    manifest = json.loads((tmp_path / "cache" / "manifest.json").read_text())
    assert manifest["spec"]["word_vectors"] is None
    data = GestureDataModule(cache=str(tmp_path / "cache"), train_splits=["trn"])
    with pytest.warns(UserWarning, match=r"data.cache .*: no word vectors: the 300 text columns"):
        data.setup("fit")


def test_the_same_recipe_written_two_ways_shares_one_cache(small):
    """The manifest's spec is canonical: the CLI's full spec matches `preprocess --recipe`'s."""
    manifest = json.loads((small[1] / "manifest.json").read_text())
    representation = manifest["spec"]["representation"]
    assert representation["class_path"] == "expmap"
    assert representation["init_args"]["fill"] == "rest"  # a default, stated
    summary = preprocess(
        small[0],
        small[1],
        {"data": {"features": manifest["spec"]["features"], "representation": representation}},
        small[0] / "vectors.vec",
        workers=0,
        progress=False,
    )
    assert summary.written == 0 and summary.up_to_date == 3


def test_the_print_config_commands_of_the_training_page_run(capsys, tmp_path, monkeypatch):
    """docs/training.md's block of --print_config and help commands, each through cli.main."""
    import re
    import shlex
    from pathlib import Path

    page = (Path(__file__).parent.parent / "docs" / "training.md").read_text(encoding="utf-8")
    (block,) = [b for b in re.findall(r"```bash\n(.*?)```", page, re.S) if "--print_config" in b]
    monkeypatch.chdir(tmp_path)
    outputs = []
    for line in block.replace("\\\n", " ").splitlines():
        words = shlex.split(line, comments=True)
        if not words:
            continue
        target = None
        if ">" in words:
            words, target = words[: words.index(">")], words[words.index(">") + 1]
        assert words[0] == "cospeech"
        with pytest.raises(SystemExit) as exit_:
            main(words[1:])
        assert exit_.value.code == 0, line
        out = capsys.readouterr().out
        if target is not None:
            Path(target).write_text(out, encoding="utf-8")
        outputs.append(out)
    assert outputs[0] == outputs[1]  # the printed config rebuilds the same config
    assert "window: 20" in outputs[2]
    assert "Rot6DRepresentation" in outputs[3] and "Rot6DRepresentation" in outputs[4]
    assert "--attention.window WINDOW" in outputs[5]
