"""The scripts in examples/ run as documented."""

import importlib
from pathlib import Path

import pytest

from cospeech.generate import Generator
from cospeech.motion import read_bvh

EXAMPLES = Path(__file__).parent.parent / "examples"


@pytest.fixture
def examples(monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLES))
    return lambda name: importlib.import_module(name)


def test_generate_folder(examples, cache, corpus, tmp_path):
    from cospeech.lit.cli import run_lightning_cli

    args = ["fit", "--config", "tiny", "--data.cache", str(cache), "--trainer.max_steps", "3"]
    args += ["--trainer.default_root_dir", str(tmp_path), "--trainer.enable_progress_bar", "false"]
    checkpoint = Path(run_lightning_cli(args).trainer.checkpoint_callback.last_model_path)
    generate = examples("generate_folder")
    wav_dir = corpus / "tst" / "wav"
    argv = [str(checkpoint), str(wav_dir), str(tmp_path / "out"), "--speaker", "0"]
    (written,) = generate.main([*argv, "--tsv", str(corpus / "tst" / "tsv")])
    assert abs(read_bvh(written).n_frames - 600) <= 1


def test_train_on_folder(examples, corpus, tmp_path):
    train = examples("train_on_folder")
    argv = [str(corpus), "--recipe", "tiny", "--steps", "3", "--out", str(tmp_path)]
    checkpoint = train.main(argv)
    assert checkpoint.is_file() and Generator.from_checkpoint(checkpoint).model is not None
