"""A user's own parts, swapped from the shell: the real ``cospeech`` command in a subprocess.

The routes of docs/extending.md: a custom attention (registered alias from an installed
package's entry point, and dotted paths), a custom loss, another representation, a changed
extractor list, a module given with ``--import``; each trained by ``cospeech fit`` and generated
by ``cospeech generate``.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import torch

from cospeech.data.synthetic import write_synthetic_corpus
from cospeech.motion import read_bvh

COSPEECH = str(Path(sys.executable).parent / "cospeech")
EXAMPLES = Path(__file__).parent.parent / "examples"
QUIET = ["--trainer.enable_progress_bar", "false", "--trainer.enable_model_summary", "false"]


def run(*args: str, cwd: Path, env: dict[str, str], status: int = 0) -> subprocess.CompletedProcess:
    done = subprocess.run(
        [COSPEECH, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == status, f"{args}\n{done.stdout}\n{done.stderr}"
    return done


@pytest.fixture(scope="module")
def shell(tmp_path_factory) -> tuple[Path, dict[str, str]]:
    """A folder with a small corpus, and an environment where examples/my_parts is installed."""
    root = tmp_path_factory.mktemp("shell")
    site = root / "site"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "-q",
            "--no-deps",
            "--no-build-isolation",
            "--target",
            str(site),
            str(EXAMPLES / "my_parts"),
        ],
        check=True,
        capture_output=True,
    )
    write_synthetic_corpus(root / "corpus", {"trn": 2, "val": 1, "tst": 1}, seconds=6.0)
    env = {**os.environ, "PYTHONPATH": str(site)}
    return root, env


def fit(root: Path, env: dict[str, str], name: str, *extra: str) -> Path:
    args = ["fit", "--config", "tiny", "--trainer.max_steps", "3", *QUIET]
    args += ["--trainer.default_root_dir", f"runs/{name}", *extra]
    done = run(*args, cwd=root, env=env)
    assert "cospeech fit: finished at step 3" in done.stderr
    return root / "runs" / name / "lightning_logs" / "version_0" / "checkpoints" / "last.ckpt"


def generate(root: Path, env: dict[str, str], checkpoint: Path, *extra: str) -> int:
    """Generates the test clip from the checkpoint; its number of frames."""
    out = checkpoint.parent / "tst.bvh"
    wav = "corpus/tst/wav/tst_synthetic_000.wav"
    tsv = "corpus/tst/tsv/tst_synthetic_000.tsv"
    run(*extra, "generate", "--checkpoint", str(checkpoint), "--wav", wav, "--tsv", tsv,
        "--speaker", "0", "-o", str(out), "--quiet", cwd=root, env=env)  # fmt: skip
    return read_bvh(out).n_frames


def hparams(checkpoint: Path) -> dict:
    return torch.load(checkpoint, weights_only=True)["hyper_parameters"]


DATA = ["--data.root", "corpus", "--data.word_vectors", "corpus/vectors.vec"]


def test_an_installed_packages_attention_and_loss_by_alias(shell):
    root, env = shell
    assert "causal_content" in run("list", "attention", cwd=root, env=env).stdout
    checkpoint = fit(
        root, env, "alias", *DATA, "--data.cache", "cache",
        "--model.network.attention", "causal_content",
        "--model.loss.jerk", "jerk", "--model.loss.jerk.weight", "0.1",
    )  # fmt: skip
    saved = hparams(checkpoint)
    assert saved["network"]["init_args"]["attention"]["class_path"] == "causal_content"
    assert saved["loss"]["jerk"] == {
        "class_path": "jerk",
        "init_args": {"weight": 0.1, "outputs": ["decoder", "postnet"], "channels": None},
    }
    assert abs(generate(root, env, checkpoint) - 180) <= 1


def test_dotted_paths_and_another_representation(shell):
    root, env = shell
    checkpoint = fit(
        root, env, "dotted", *DATA, "--data.cache", "cache-rot6d",
        "--model.network.attention", "cospeech.nn.attention.ContentAttention",
        "--model.loss.jerk", "my_parts.JerkLoss",
        "--data.representation", "rot6d", "--model.network.out_dim", "153",
    )  # fmt: skip
    saved = hparams(checkpoint)
    assert saved["network"]["init_args"]["attention"]["class_path"] == "content"
    assert saved["loss"]["jerk"]["class_path"] == "jerk"
    bundle = torch.load(checkpoint, weights_only=True)["cospeech"]
    assert bundle["representation"]["spec"]["class_path"] == "rot6d"
    assert abs(generate(root, env, checkpoint) - 180) <= 1


def test_an_imported_module_and_a_changed_extractor_list(shell):
    root, env = shell
    (root / "local_parts.py").write_text(
        textwrap.dedent(
            """
            from cospeech.nn.attention import ATTENTIONS, LocationSensitiveAttention

            @ATTENTIONS.register("wide_location")
            class WideLocationAttention(LocationSensitiveAttention):
                '''Location-sensitive attention with a wider location kernel by default.'''

                def __init__(self, query_dim: int, memory_dim: int, attention_dim: int = 32,
                             n_filters: int = 8, kernel_size: int = 61) -> None:
                    super().__init__(query_dim, memory_dim, attention_dim, n_filters, kernel_size)
            """
        )
    )
    (root / "audio_only.yaml").write_text(
        textwrap.dedent(
            """
            model:
              network:
                in_dim: 85
                attention:
                  class_path: local_parts.WideLocationAttention
            data:
              features:
                extractors:
                  - class_path: log_mel
                    init_args: {n_mels: 64, n_fft: 4096}
                  - class_path: prosody
                  - class_path: speaker
                    init_args: {n_speakers: 17}
            """
        )
    )
    checkpoint = fit(
        root, env, "imported", "--config", "audio_only.yaml", "--import", "local_parts",
        "--data.root", "corpus", "--data.cache", "cache-audio",
    )  # fmt: skip
    attention = hparams(checkpoint)["network"]["init_args"]["attention"]
    # A new class_path keeps the recipe's arguments that the new class also takes
    # (jsonargparse's rule): the tiny recipe's kernel 31, not the class's default 61.
    assert attention == {
        "class_path": "wide_location",
        "init_args": {"attention_dim": 32, "n_filters": 8, "kernel_size": 31},
    }
    bundle = torch.load(checkpoint, weights_only=True)["cospeech"]
    assert len(bundle["feature_names"]) == 85
    # Without the module the checkpoint names a part nobody registered: refused, with the way.
    done = run("generate", "--checkpoint", str(checkpoint), "--wav", "corpus/tst/wav",
               "-o", "out", cwd=root, env=env, status=1)  # fmt: skip
    assert "'wide_location' is not registered" in done.stderr
    assert "--import MODULE" in done.stderr and "cospeech.parts" in done.stderr
    assert "Traceback" not in done.stderr
    assert abs(generate(root, env, checkpoint, "--import", "local_parts.py") - 180) <= 1


def test_an_unregistered_part_trains_and_its_checkpoint_says_what_to_do(shell):
    root, env = shell
    (root / "unregistered.py").write_text(
        "from cospeech.nn.attention import ContentAttention\n\n\n"
        "class PlainAttention(ContentAttention):\n    pass\n"
    )
    checkpoint = fit(
        root, env, "unregistered", *DATA, "--data.cache", "cache",
        "--model.network.attention", "unregistered.PlainAttention", "--import", "unregistered",
    )  # fmt: skip
    done = run("--import", "unregistered", "generate", "--checkpoint", str(checkpoint),
               "--wav", "corpus/tst/wav", "-o", "out", cwd=root, env=env, status=1)  # fmt: skip
    assert "'unregistered.PlainAttention' is not registered" in done.stderr
    assert "--import MODULE" in done.stderr


def test_a_missing_import_is_one_line(shell):
    root, env = shell
    done = run("--import", "no_such_module", "list", cwd=root, env=env, status=1)
    assert done.stderr.strip() == (
        "cospeech: error: --import no_such_module: no module 'no_such_module' (give a module on "
        "the Python path, one in the current folder, or a .py file)"
    )
