"""GENEA 2023 dyadic end to end: the interlocutor-aware model learns what the monadic cannot."""

from pathlib import Path

import numpy as np
import pytest

from cospeech.cli import main
from cospeech.data.genea2023 import Genea2023Dataset
from cospeech.data.synthetic import write_synthetic_dyadic_corpus
from cospeech.motion import read_bvh

STEPS = "600"  # as `cospeech demo` trains the tiny recipe


@pytest.fixture(scope="module")
def corpus(tmp_path_factory) -> Path:
    return write_synthetic_dyadic_corpus(tmp_path_factory.mktemp("dyadic"))


@pytest.fixture(scope="module")
def trained(corpus, tmp_path_factory) -> dict[str, tuple[float, Path]]:
    """Validation loss and checkpoint of the tiny recipe without and with the interlocutor."""
    from cospeech.lit.cli import run_lightning_cli

    results = {}
    for recipe in ("tiny", "tiny_dyadic"):
        root = tmp_path_factory.mktemp(recipe)
        args = ["fit", "--config", recipe, "--data.root", str(corpus)]
        args += ["--data.cache", str(root / "cache"), "--data.word_vectors"]
        args += [str(corpus / "vectors.vec"), "--trainer.max_steps", STEPS]
        args += ["--trainer.default_root_dir", str(root), "--trainer.enable_progress_bar", "false"]
        cli = run_lightning_cli(args)
        (metrics,) = cli.trainer.validate(cli.model, datamodule=cli.datamodule, verbose=False)
        checkpoint = Path(cli.trainer.checkpoint_callback.last_model_path)
        results[recipe] = (metrics["val/loss"], checkpoint)
    return results


def test_the_dyadic_model_beats_the_monadic_one_on_validation(trained):
    monadic, dyadic = trained["tiny"][0], trained["tiny_dyadic"][0]
    print({"monadic val/loss": monadic, "dyadic val/loss": dyadic})
    assert dyadic < 0.85 * monadic, (dyadic, monadic)


def test_dyadic_generation_from_a_checkpoint(trained, corpus, tmp_path):
    checkpoint = str(trained["tiny_dyadic"][1])
    out = tmp_path / "tst"
    args = ["generate", "--checkpoint", checkpoint, "--no-dropout", "--quiet"]
    assert main([*args, "--data", str(corpus), "--split", "tst", "-o", str(out)]) == 0
    (bvh,) = sorted(out.glob("*.bvh"))
    from_dataset = read_bvh(bvh)
    assert from_dataset.n_frames == 599  # 20 s at 30 fps, the seed's frame rule
    assert np.isfinite(from_dataset.channels).all()

    # The same recording named file by file gives the same motion.
    (entry,), _ = Genea2023Dataset(corpus).entries("tst")
    other = entry.interlocutor
    files = ["--wav", str(entry.wav), "--tsv", str(entry.tsv), "--speaker", str(entry.speaker)]
    files += ["--interlocutor-wav", str(other.wav), "--interlocutor-tsv", str(other.tsv)]
    files += ["--interlocutor-bvh", str(other.bvh), "--interlocutor-speaker", str(other.speaker)]
    single = tmp_path / "single.bvh"
    assert main([*args, *files, "-o", str(single)]) == 0
    np.testing.assert_allclose(read_bvh(single).channels, from_dataset.channels, atol=1e-4)

    # Without the interlocutor, a clear error and no file.
    alone = tmp_path / "alone.bvh"
    assert main([*args, *files[:6], "-o", str(alone)]) == 1
    assert not alone.exists()


def test_interlocutor_files_without_its_audio_are_refused(trained, corpus, tmp_path, capsys):
    stem = "tst_dyadic_000"
    wav = corpus / "tst" / "main-agent" / "wav" / f"{stem}.wav"
    bvh = corpus / "tst" / "interloctr" / "bvh" / f"{stem}.bvh"
    args = ["generate", "--checkpoint", str(trained["tiny_dyadic"][1]), "--wav", str(wav)]
    assert main([*args, "--interlocutor-bvh", str(bvh), "-o", str(tmp_path / "x.bvh")]) == 1
    assert "need --interlocutor-wav" in capsys.readouterr().err
