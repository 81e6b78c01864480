"""A training run killed with SIGKILL and resumed from its last checkpoint ends with the weights
of the run that was never interrupted (same seed): crops and dropout are keyed by batch number."""

import os
import signal
import subprocess
import sys
import time

import torch

from cospeech.seeding import KeyedCropSampler

STEPS, EVERY = 24, 6
CHECKPOINTS = f"""
trainer:
  callbacks:
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint
      init_args:
        save_last: true
        save_top_k: -1
        every_n_train_steps: {EVERY}
        filename: "{{step}}"
"""


def fit_command(cache, root, config, *extra):
    args = [
        sys.executable,
        "-m",
        "cospeech.cli",
        "fit",
        "--config",
        "tiny",
        "--config",
        str(config),
    ]
    args += ["--data.cache", str(cache), "--trainer.max_steps", str(STEPS)]
    args += ["--trainer.default_root_dir", str(root), "--trainer.enable_progress_bar", "false"]
    # Epochs of 5 batches and validation every 2 epochs: the checkpoint resumed from (step 12)
    # falls mid-epoch and after a validation, where a resumed run's random streams would part
    # from the original's.
    args += ["--data.crops_per_epoch", "40", "--trainer.check_val_every_n_epoch", "2"]
    return [*args, "--trainer.logger", "false", *extra]


def weights(path):
    return torch.load(path, map_location="cpu", weights_only=True)["state_dict"]


def step_checkpoints(root):
    return sorted(root.rglob("step=*.ckpt"), key=lambda p: int(p.stem.split("=")[1]))


def test_killed_and_resumed_fit_reaches_the_uninterrupted_weights(cache, tmp_path):
    config = tmp_path / "checkpoints.yaml"
    config.write_text(CHECKPOINTS)
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    straight = tmp_path / "straight"
    subprocess.run(fit_command(cache, straight, config), check=True, env=env, capture_output=True)
    reference = weights(next(straight.rglob("last.ckpt")))

    # The same run, killed once its second checkpoint is on disk.
    killed = tmp_path / "killed"
    proc = subprocess.Popen(fit_command(cache, killed, config), env=env, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 300
    while len(step_checkpoints(killed)) < 2 and proc.poll() is None:
        assert time.monotonic() < deadline, "no checkpoint within 5 minutes"
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the run finished before it could be killed"
    last = step_checkpoints(killed)[-1]
    done = int(last.stem.split("=")[1])
    assert done < STEPS and not list(killed.rglob(".*.tmp*"))  # no half-written checkpoint

    resumed = tmp_path / "resumed"
    command = fit_command(cache, resumed, config, "--ckpt_path", str(last))
    subprocess.run(command, check=True, env=env, capture_output=True)
    final = weights(next(resumed.rglob("last.ckpt")))
    assert final.keys() == reference.keys()
    for name, value in reference.items():
        assert torch.equal(final[name], value), name


def test_crops_depend_on_the_batch_number_and_rank_only():
    at = {"batch": 0}
    sampler = KeyedCropSampler(1000, 4, batches=3, start=lambda: at["batch"], seed=7)
    first = list(sampler)
    assert len(first) == len(sampler) == 12 and first == list(sampler)
    at["batch"] = 1  # resumed at batch 1: batches 1 and 2 are the ones the first pass drew
    assert list(sampler)[:8] == first[4:]
    other_rank = KeyedCropSampler(1000, 4, batches=3, start=lambda: 0, seed=7, rank=1, world=2)
    assert list(other_rank) != first
