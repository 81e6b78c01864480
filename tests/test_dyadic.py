"""GENEA 2023 dyadic end to end: the interlocutor-aware model learns to use the interlocutor."""

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from cospeech.cli import main
from cospeech.data.genea2023 import Genea2023Dataset
from cospeech.data.synthetic import write_synthetic_dyadic_corpus
from cospeech.motion import read_bvh

STEPS = "600"  # as `cospeech demo` trains the tiny recipe


@pytest.fixture(scope="module")
def corpus(tmp_path_factory) -> Path:
    return write_synthetic_dyadic_corpus(tmp_path_factory.mktemp("dyadic"))


@pytest.fixture(scope="module")
def trained(corpus, tmp_path_factory) -> tuple[Any, Path]:
    """The tiny_dyadic recipe trained on the corpus: its CLI object and last checkpoint."""
    from cospeech.lit.cli import run_lightning_cli

    root = tmp_path_factory.mktemp("tiny_dyadic")
    args = ["fit", "--config", "tiny_dyadic", "--data.root", str(corpus)]
    args += ["--data.cache", str(root / "cache"), "--data.word_vectors"]
    args += [str(corpus / "vectors.vec"), "--trainer.max_steps", STEPS]
    args += ["--trainer.default_root_dir", str(root), "--trainer.enable_progress_bar", "false"]
    cli = run_lightning_cli(args)
    return cli, Path(cli.trainer.checkpoint_callback.last_model_path)


def test_the_dyadic_model_predicts_held_out_motion_from_the_interlocutor(trained):
    """On the validation recordings, the true interlocutor's features give a lower loss than
    the other recording's interlocutor: what the model learned of the interlocutor generalises.

    One trained model against itself, so the outcome does not hang on where 600 free-running
    steps end up: comparing with a separately trained monadic model did (the same recipes gave
    dyadic/monadic validation losses of 0.235/0.393, 0.274/0.289 and 0.456/0.390 as nothing
    but the order of floating-point sums changed; 0.185/0.286 and 0.297/0.262 at this corpus's
    stronger coupling). This ratio was 0.55-0.80x over four trainings.
    """
    cli = trained[0]
    module = cli.model.eval()
    batch = next(iter(cli.datamodule.val_dataloader()))
    assert len(batch.lengths) == 2  # both validation recordings, each with its interlocutor
    names = cli.datamodule.manifest["feature_names"]
    heard = torch.tensor([name.startswith("interlocutor_") for name in names])
    assert 0 < int(heard.sum()) < len(names)
    target = module.to_model_space(batch.motion)

    def loss(features: torch.Tensor) -> float:
        torch.manual_seed(0)  # the same prenet dropout for both
        with torch.no_grad():
            output = module.model(features, batch.lengths, target, module.teacher_forcing)
            return float(module.loss(output, target, batch.lengths)[0])

    swapped = torch.where(heard, batch.features.roll(1, 0), batch.features)
    true, other = loss(batch.features), loss(swapped)
    print({"val/loss, its interlocutor": true, "the other recording's": other})
    assert true < 0.9 * other, (true, other)


def test_dyadic_generation_from_a_checkpoint(trained, corpus, tmp_path):
    checkpoint = str(trained[1])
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
    args = ["generate", "--checkpoint", str(trained[1]), "--wav", str(wav)]
    assert main([*args, "--interlocutor-bvh", str(bvh), "-o", str(tmp_path / "x.bvh")]) == 1
    assert "need --interlocutor-wav" in capsys.readouterr().err
