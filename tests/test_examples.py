"""The scripts in examples/ run as documented."""

import importlib
from pathlib import Path

import pytest

from cospeech.generate import Generator
from cospeech.motion import read_bvh
from tests.own_data import write_own_corpus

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


def test_train_on_folder_of_a_19_joint_capture_at_24_fps(examples, tmp_path):
    """A plain folder, no word vectors, the own_skeleton overlay (docs/your-own-data.md)."""
    capture = write_own_corpus(tmp_path / "capture", "small", fps=24, clips={"trn": 2}, seconds=4)
    train = examples("train_on_folder")
    argv = [str(capture), "--recipe", "tiny", "--recipe", "own_skeleton", "--steps", "3"]
    checkpoint = train.main([*argv, "--out", str(tmp_path / "runs")])
    motion = Generator.from_checkpoint(checkpoint).generate(capture / "trn" / "take01.wav")
    assert motion.skeleton.names == read_bvh(capture / "trn" / "take01.bvh").skeleton.names
    assert len(motion.skeleton.names) == 19 and abs(motion.n_frames - 120) <= 1  # 4 s at 30 fps
