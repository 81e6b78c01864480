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


def test_custom_parts_train_and_their_checkpoint_generates(examples, cache, corpus, tmp_path):
    custom = examples("custom_parts")
    checkpoint = custom.main(["--out", str(tmp_path), "--steps", "4", "--cache", str(cache)])
    generator = Generator.from_checkpoint(checkpoint)  # the parts are registered by the import
    assert isinstance(generator.model.decoder.attention, custom.CausalContentAttention)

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
