"""`cospeech fit` -> checkpoint -> `cospeech generate`, resuming, DDP, loggers, the demo."""

import os
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import torch

from cospeech.cli import main
from cospeech.errors import CheckpointError
from cospeech.generate import Generator
from cospeech.motion import read_bvh

QUIET = ["--trainer.enable_progress_bar", "false", "--trainer.enable_model_summary", "false"]
TST = "tst_synthetic_000"


def fit(cache, root_dir, *extra):
    args = ["fit", "--config", "tiny", "--data.cache", str(cache)]
    args += ["--trainer.default_root_dir", str(root_dir), *QUIET, *extra]
    assert main(args) == 0
    (checkpoint,) = Path(root_dir).glob("lightning_logs/*/checkpoints/last.ckpt")
    return checkpoint


@pytest.fixture(scope="module")
def trained(cache, tmp_path_factory):
    return fit(cache, tmp_path_factory.mktemp("fit"), "--trainer.max_steps", "20")


def test_checkpoint_generates_alone_in_a_fresh_directory(trained, corpus, tmp_path, monkeypatch):
    # Only the checkpoint and the speech are there; the recorded word-vector path is gone too.
    checkpoint = torch.load(trained, weights_only=True)
    assert checkpoint["cospeech"]["word_vectors"]["matrix"].shape[1] == 300  # embedded
    checkpoint["cospeech"]["word_vectors"]["path"] = str(tmp_path / "moved" / "vectors.vec")
    torch.save(checkpoint, tmp_path / "model.ckpt")
    shutil.copy(corpus / "tst" / "wav" / f"{TST}.wav", tmp_path / "a.wav")
    shutil.copy(corpus / "tst" / "tsv" / f"{TST}.tsv", tmp_path / "a.tsv")
    monkeypatch.chdir(tmp_path)
    argv = ["generate", "--checkpoint", "model.ckpt", "--wav", "a.wav", "--tsv", "a.tsv"]
    assert main([*argv, "--speaker", "1", "-o", "a.bvh"]) == 0
    motion = read_bvh("a.bvh")
    assert abs(motion.n_frames - 30 * 20.0) <= 1 and motion.skeleton.n_joints == 83
    assert np.isfinite(motion.channels).all() and motion.channels.std(axis=0).max() > 0

    # the Python API gives the same motion (the BVH holds 6 decimals)
    generated = Generator.from_checkpoint("model.ckpt").generate("a.wav", "a.tsv", speaker=1)
    np.testing.assert_allclose(generated.channels, motion.channels, atol=1e-5)


def test_generation_without_transcript_or_speaker(trained, corpus):
    generator = Generator.from_checkpoint(trained, prenet_dropout=False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        motion = generator.generate(corpus / "tst" / "wav" / f"{TST}.wav")
    messages = " ".join(str(w.message) for w in caught)
    assert "no transcript" in messages and "no speaker" in messages
    assert abs(motion.n_frames - 600) <= 1


def test_batched_generation_equals_one_at_a_time(trained, corpus):
    from cospeech.data.clip import Clip
    from cospeech.generate import GenerationInput

    generator = Generator.from_checkpoint(trained, prenet_dropout=False, smoothing=None)
    wav = corpus / "val" / "wav"
    clips = [Clip.from_files(w) for w in sorted(wav.glob("*.wav"))]
    clips[1].audio = clips[1].audio[: len(clips[1].audio) // 2]  # a shorter clip in the batch
    items = [GenerationInput(c, speaker=0, name=f"c{k}") for k, c in enumerate(clips)]
    together = generator.generate_many(items)
    alone = [generator.generate_many([item])[0] for item in items]
    assert together[1].n_frames < together[0].n_frames
    for a, b in zip(together, alone, strict=True):
        np.testing.assert_allclose(a.channels, b.channels, atol=1e-4)


def test_a_generator_builds_its_cells_once_per_batch_size(trained, corpus, monkeypatch):
    from cospeech.generate import GenerationInput

    generator = Generator.from_checkpoint(trained, prenet_dropout=False, batch_size=2)
    decoder = generator.model.decoder
    built: list[int] = []
    build = decoder.inference_cells
    monkeypatch.setattr(decoder, "inference_cells", lambda n: built.append(n) or build(n))
    wavs = sorted((corpus / "val" / "wav").glob("*.wav"))
    items = [GenerationInput(w, speaker=0, name=f"c{k}") for k, w in enumerate([*wavs, wavs[0]])]
    first = generator.generate_many(items)  # batches of 2 and 1
    again = generator.generate_many(items)
    assert sorted(built) == [1, 2]
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a.channels, b.channels)


def test_a_loaded_clip_takes_the_speaker_of_its_input(trained, corpus):
    from cospeech.data.clip import Clip
    from cospeech.generate import GenerationInput

    generator = Generator.from_checkpoint(trained)
    clip = Clip.from_files(corpus / "tst" / "wav" / f"{TST}.wav")
    assert generator.clip(GenerationInput(clip, speaker=2)).speaker == 2
    assert generator.clip(GenerationInput(clip)).speaker is None


def test_folder_generation_skips_finished_files(trained, corpus, tmp_path, capsys):
    argv = ["generate", "--checkpoint", str(trained), "--data", str(corpus), "--split", "tst"]
    assert main([*argv, "-o", str(tmp_path), "--quiet"]) == 0
    written = tmp_path / f"{TST}.bvh"
    stamp = written.stat().st_mtime_ns
    assert main([*argv, "-o", str(tmp_path), "--quiet"]) == 0
    assert "0 BVH file(s)" in capsys.readouterr().out and written.stat().st_mtime_ns == stamp
    assert not list(tmp_path.glob(".*.tmp*"))


def test_int8_generation_from_the_command_line(trained, corpus, tmp_path):
    wav = corpus / "tst" / "wav" / f"{TST}.wav"
    argv = ["generate", "--checkpoint", str(trained), "--wav", str(wav), "--speaker", "0"]
    assert main([*argv, "--quantize", "int8", "-o", str(tmp_path / "q.bvh")]) == 0
    assert main([*argv, "-o", str(tmp_path / "f.bvh")]) == 0
    q, f = read_bvh(tmp_path / "q.bvh"), read_bvh(tmp_path / "f.bvh")
    assert q.n_frames == f.n_frames and not np.array_equal(q.channels, f.channels)
    assert np.abs(q.channels - f.channels).max() < 5.0  # degrees / centimetres


def test_resume_continues_the_step_count_and_optimizer(trained, cache, tmp_path):
    resumed = fit(cache, tmp_path, "--trainer.max_steps", "30", "--ckpt_path", str(trained))
    before = torch.load(trained, weights_only=True)
    after = torch.load(resumed, weights_only=True)
    assert (before["global_step"], after["global_step"]) == (20, 30)
    # Adam's per-parameter step counts went on from 20, not from 0
    steps = {float(s["step"]) for s in after["optimizer_states"][0]["state"].values()}
    assert steps == {30.0}


def test_predict_writes_bvh(trained, cache, tmp_path):
    out = tmp_path / "predicted"
    args = ["predict", "--config", "tiny", "--data.cache", str(cache), "--ckpt_path", str(trained)]
    args += ["--trainer.callbacks+=cospeech.lit.BVHWriter", f"--trainer.callbacks.output_dir={out}"]
    assert main([*args, "--trainer.default_root_dir", str(tmp_path), *QUIET]) == 0
    assert abs(read_bvh(out / f"{TST}.bvh").n_frames - 600) <= 1


def test_print_config_resolves_a_packaged_recipe(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["fit", "--config", "tiny", "--print_config"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    assert (
        "cospeech.models.tacotron2.attention.LocalityConstrainedAttention" in out
        and "max_steps: 600" in out
    )


def test_a_mismatched_network_is_refused_by_name(cache, tmp_path, capsys):
    args = ["fit", "--config", "tiny", "--data.cache", str(cache)]
    args += ["--model.network.in_dim", "400", "--trainer.default_root_dir", str(tmp_path)]
    code = main([*args, *QUIET])
    assert code == 1
    assert "model.network.in_dim is 400 but the data has 427" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("place", "value"),
    [
        (("hyper_parameters", "network", "init_args", "attention", "class_path"), "os.system"),
        (("cospeech", "representation", "spec", "class_path"), "subprocess.Popen"),
        (("cospeech", "features", "extractors", 0, "class_path"), "builtins.eval"),
    ],
)
def test_checkpoints_naming_unregistered_classes_are_refused(trained, tmp_path, place, value):
    checkpoint = torch.load(trained, weights_only=True)
    node = checkpoint
    for key in place[:-1]:
        node = node[key]
    node[place[-1]] = value
    torch.save(checkpoint, tmp_path / "evil.ckpt")
    with pytest.raises(CheckpointError, match="not registered"):
        Generator.from_checkpoint(tmp_path / "evil.ckpt")


class _Payload:
    def __reduce__(self):
        return (os.system, ("echo pwned",))


def test_pickled_objects_in_a_checkpoint_are_refused(tmp_path):
    torch.save({"state_dict": {}, "x": _Payload()}, tmp_path / "pickle.ckpt")
    with pytest.raises(CheckpointError, match="weights_only=True and never runs code") as err:
        Generator.from_checkpoint(tmp_path / "pickle.ckpt")
    assert "\n" not in str(err.value) and "GLOBAL" in str(err.value)  # one line, naming it
    (tmp_path / "junk.ckpt").write_bytes(bytes(range(256)) * 8)
    with pytest.raises(CheckpointError, match=r"junk\.ckpt: not a torch checkpoint"):
        Generator.from_checkpoint(tmp_path / "junk.ckpt")


def test_ddp_on_two_cpu_processes(cache, tmp_path):
    cospeech = Path(sys.executable).with_name("cospeech")
    args = [str(cospeech), "fit", "--config", "tiny", "--data.cache", str(cache)]
    args += ["--trainer.accelerator", "cpu", "--trainer.devices", "2"]
    args += ["--trainer.strategy", "ddp", "--trainer.max_steps", "3"]
    args += ["--trainer.default_root_dir", str(tmp_path), *QUIET]
    env = {**os.environ, "PL_DISABLE_FORK": "1"}
    run = subprocess.run(args, capture_output=True, text=True, timeout=300, env=env)
    assert run.returncode == 0, run.stderr[-3000:]
    assert "distributed_backend=gloo" in run.stderr + run.stdout
    (checkpoint,) = tmp_path.glob("lightning_logs/*/checkpoints/last.ckpt")
    assert torch.load(checkpoint, weights_only=True)["global_step"] == 3


def test_wandb_logger_offline(cache, tmp_path, monkeypatch):
    pytest.importorskip("wandb")
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("WANDB_SILENT", "true")
    logger = ["--trainer.logger+=lightning.pytorch.loggers.WandbLogger"]
    logger += ["--trainer.logger.init_args.offline", "true"]
    logger += ["--trainer.logger.init_args.save_dir", str(tmp_path)]
    fit(
        cache,
        tmp_path,
        "--trainer.max_steps",
        "8",
        "--trainer.check_val_every_n_epoch",
        "1",
        *logger,
    )
    (run,) = (tmp_path / "wandb").glob("offline-run-*")
    assert list(run.glob("run-*.wandb"))
    assert list(run.glob("files/media/images/val/alignment_*.png"))


@pytest.mark.parametrize("config", ["tiny", "tiny_flow"])
def test_demo_end_to_end(tmp_path, capsys, config):
    from cospeech.demo import run_demo

    result = run_demo(tmp_path / "demo", steps=4, progress=False, seconds=6.0, config=config)
    out = capsys.readouterr().out
    (bvh,) = result.generated
    assert abs(read_bvh(bvh).n_frames - 30 * 6.0) <= 1
    assert str(result.checkpoint) in out and "mean pose" in out
    assert result.model_error > 0 and result.mean_pose_error > 0
    # The suggested next command, pasted, gives the demo's own output again.
    (line,) = [x for x in out.splitlines() if x.startswith("next (this gives")]
    command = line.split(": ", 1)[1].split()
    assert (
        command[:2] == ["cospeech", "generate"] and "--tsv" in command and "--speaker-id" in command
    )
    done = subprocess.run(
        [sys.executable, "-m", "cospeech", *command[1:]],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    np.testing.assert_array_equal(read_bvh(tmp_path / bvh.name).channels, read_bvh(bvh).channels)
