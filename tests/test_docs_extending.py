"""docs/extending.md, run: every bash block in order, in a fresh folder, as a user types it.

The one change: ``pip install`` puts the example package into a folder of its own (on
``PYTHONPATH``) instead of the test environment, which the test must not alter.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from cospeech.motion import read_bvh

ROOT = Path(__file__).parent.parent
PAGE = ROOT / "docs" / "extending.md"
INSTALL = "pip install ./examples/my_parts"


def bash_blocks(page: Path) -> list[str]:
    return re.findall(r"^```bash\n(.*?)^```", page.read_text(encoding="utf-8"), re.M | re.S)


@pytest.fixture(scope="module")
def ran(tmp_path_factory):
    folder = tmp_path_factory.mktemp("extending")
    shutil.copytree(
        ROOT / "examples", folder / "examples", ignore=shutil.ignore_patterns("build", "*.egg-info")
    )
    site = folder / "site"
    script = "\n".join(bash_blocks(PAGE))
    assert INSTALL in script
    script = script.replace(
        INSTALL,
        f'"{sys.executable}" -m pip install -q --no-deps --no-build-isolation --target "{site}" '
        "./examples/my_parts",
    )
    env = {**os.environ, "PYTHONPATH": str(site)}
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env['PATH']}"
    done = subprocess.run(
        ["bash", "-euo", "pipefail", "-c", script],
        cwd=folder,
        env=env,
        capture_output=True,
        text=True,
        timeout=1200,
    )
    assert done.returncode == 0, f"{done.stdout[-3000:]}\n{done.stderr[-5000:]}"
    return folder, done, env


def last_ckpt(folder: Path, run: str) -> Path:
    return folder / "runs" / run / "lightning_logs" / "version_0" / "checkpoints" / "last.ckpt"


def checkpoint(folder: Path, run: str) -> dict:
    return torch.load(last_ckpt(folder, run), weights_only=True)


def generated_frames(folder: Path, run: str) -> int:
    (bvh,) = (folder / "runs" / run / "generated").glob("*.bvh")
    return read_bvh(bvh).n_frames


def test_a_parts_arguments_are_shown(ran):
    assert "--attention.window WINDOW" in ran[1].stdout
    assert "causal_content" in ran[1].stdout  # cospeech list attention, after the install


def test_the_installed_packages_parts_by_alias(ran):
    folder = ran[0]
    saved = checkpoint(folder, "causal")
    attention = saved["hyper_parameters"]["network"]["init_args"]["attention"]
    assert attention == {"class_path": "causal_content", "init_args": {"attention_dim": 32}}
    assert saved["hyper_parameters"]["loss"]["jerk"]["class_path"] == "jerk"
    assert saved["hyper_parameters"]["loss"]["jerk"]["init_args"]["weight"] == 0.1
    assert saved["global_step"] == 5
    assert abs(generated_frames(folder, "causal") - 180) <= 1


def test_dotted_paths_and_another_representation(ran):
    folder = ran[0]
    saved = checkpoint(folder, "rot6d")
    hparams = saved["hyper_parameters"]
    assert hparams["network"]["init_args"]["attention"]["class_path"] == "content"
    assert hparams["network"]["init_args"]["out_dim"] == 153
    assert hparams["loss"]["jerk"]["class_path"] == "jerk"
    assert saved["cospeech"]["representation"]["spec"]["class_path"] == "rot6d"
    assert abs(generated_frames(folder, "rot6d") - 180) <= 1


def test_a_changed_extractor_list_and_an_imported_module(ran):
    folder = ran[0]
    saved = checkpoint(folder, "audio")
    attention = saved["hyper_parameters"]["network"]["init_args"]["attention"]
    assert attention == {
        "class_path": "wide_location",
        "init_args": {"attention_dim": 32, "n_filters": 8, "kernel_size": 61},
    }
    bundle = saved["cospeech"]
    extractors = [e["class_path"] for e in bundle["features"]["extractors"]]
    assert extractors == ["log_mel", "prosody", "speaker"] and len(bundle["feature_names"]) == 85
    assert abs(generated_frames(folder, "audio") - 180) <= 1


def test_without_its_module_the_checkpoint_is_refused_with_the_way(ran):
    folder = ran[0]
    path = last_ckpt(folder, "audio")
    command = [str(Path(sys.executable).parent / "cospeech"), "generate", "--checkpoint"]
    done = subprocess.run(
        [*command, str(path), "--data", "corpus", "--split", "tst", "-o", "refused"],
        cwd=folder,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 1 and "Traceback" not in done.stderr
    assert "attention 'wide_location' is not registered" in done.stderr
    assert "'cospeech.parts' entry point" in done.stderr and "--import MODULE" in done.stderr
    assert not (folder / "refused").exists()


def _cospeech(ran, *args: str) -> subprocess.CompletedProcess[str]:
    """A command as the page's shell runs it (the example package importable)."""
    folder, _, env = ran
    command = [str(Path(sys.executable).parent / "cospeech"), *args]
    return subprocess.run(command, cwd=folder, env=env, capture_output=True, text=True, timeout=300)


def test_a_family_of_ones_own_trains_and_generates_with_its_option(ran):
    folder, done, _ = ran
    assert "gru" in done.stdout  # cospeech list network
    assert "gru family:" in done.stdout and "--amplitude AMPLITUDE" in done.stdout  # --help
    saved = checkpoint(folder, "gru")
    network = saved["hyper_parameters"]["network"]
    assert network["class_path"] == "gru" and network["init_args"]["hidden"] == 32
    assert abs(generated_frames(folder, "gru") - 180) <= 1
    # The option reaches the family: amplitude 0 is the clip's mean pose, held.
    ckpt = str(last_ckpt(folder, "gru"))
    wav = str(folder / "corpus" / "tst" / "wav" / "tst_synthetic_000.wav")
    for amplitude in ("0", "1"):
        out = str(folder / f"amplitude{amplitude}.bvh")
        done = _cospeech(ran, "generate", "--checkpoint", ckpt, "--wav", wav,
                         "--speaker", "0", "--amplitude", amplitude, "-o", out)  # fmt: skip
        assert done.returncode == 0, done.stderr
    still, moving = (read_bvh(folder / f"amplitude{a}.bvh").channels for a in ("0", "1"))
    assert still.std(axis=0).max() < 1e-3 < moving.std(axis=0).max()


def test_the_packages_own_tests_run_the_contract_kit(ran):
    assert "3 passed" in ran[1].stdout  # python -m pytest -q examples/my_parts/tests


def test_another_familys_option_is_refused_by_its_flag(ran):
    folder = ran[0]
    causal = str(last_ckpt(folder, "causal"))
    done = _cospeech(ran, "generate", "--checkpoint", causal, "--data", "corpus",
                     "--amplitude", "0.5", "-o", "refused")  # fmt: skip
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "--amplitude: generation option 'amplitude': the tacotron2 family" in done.stderr
    assert not (folder / "refused").exists()
