"""A user's own parts from the shell: the real ``cospeech`` command in a subprocess.

The routes of docs/extending.md are run by tests/test_docs_extending.py; these are the cases
around them: an unregistered part, a module name given with ``--import``, an import that fails.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from cospeech.data.synthetic import write_synthetic_corpus

COSPEECH = str(Path(sys.executable).parent / "cospeech")
QUIET = ["--trainer.enable_progress_bar", "false", "--trainer.enable_model_summary", "false"]


def run(*args: str, cwd: Path, env: dict[str, str], status: int = 0) -> subprocess.CompletedProcess:
    done = subprocess.run(
        [COSPEECH, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == status, f"{args}\n{done.stdout}\n{done.stderr}"
    return done


@pytest.fixture(scope="module")
def shell(tmp_path_factory) -> tuple[Path, dict[str, str]]:
    """A folder with a small corpus, and the environment to run the command in."""
    root = tmp_path_factory.mktemp("shell")
    write_synthetic_corpus(root / "corpus", {"trn": 2, "val": 1, "tst": 1}, seconds=6.0)
    return root, dict(os.environ)


def fit(root: Path, env: dict[str, str], name: str, *extra: str):
    """The checkpoint of a 3-step fit, and the finished process."""
    args = ["fit", "--config", "tiny", "--trainer.max_steps", "3", *QUIET]
    args += ["--trainer.default_root_dir", f"runs/{name}", *extra]
    done = run(*args, cwd=root, env=env)
    assert "cospeech fit: finished at step 3\n" in done.stderr
    last = root / "runs" / name / "lightning_logs" / "version_0" / "checkpoints" / "last.ckpt"
    return last, done


DATA = ["--data.root", "corpus", "--data.word_vectors", "corpus/vectors.vec"]


def test_an_unregistered_part_trains_and_its_checkpoint_says_what_to_do(shell):
    root, env = shell
    (root / "unregistered.py").write_text(
        "from cospeech.models.tacotron2.attention import ContentAttention\n\n\n"
        "class PlainAttention(ContentAttention):\n    pass\n"
    )
    # Found in the current folder without --import, as python -m would; announced as such.
    checkpoint, done = fit(
        root, env, "unregistered", *DATA, "--data.cache", "cache",
        "--model.network.attention", "unregistered.PlainAttention",
    )  # fmt: skip
    assert (
        "cospeech fit: warning: unregistered.PlainAttention is not registered: this run trains, "
        "but its checkpoints will not generate until the class is registered in its module"
    ) in done.stderr
    done = run("generate", "--checkpoint", str(checkpoint), "--wav", "corpus/tst/wav",
               "-o", "out", cwd=root, env=env, status=1)  # fmt: skip
    assert "'unregistered.PlainAttention' is not registered" in done.stderr
    assert "--import MODULE" in done.stderr
    # Imported, it is still not registered: the message says to register it.
    done = run("--import", "unregistered", "generate", "--checkpoint", str(checkpoint),
               "--wav", "corpus/tst/wav", "-o", "out", cwd=root, env=env, status=1)  # fmt: skip
    assert "'unregistered.PlainAttention' is imported but not registered" in done.stderr
    assert "@ATTENTIONS.register('my_attention')" in done.stderr


def test_a_missing_import_is_one_line(shell):
    root, env = shell
    done = run("--import", "no_such_module", "list", cwd=root, env=env, status=1)
    assert done.stderr.strip() == (
        "cospeech: error: --import no_such_module: no module 'no_such_module' (give a module on "
        "the Python path, one in the current folder, or a .py file)"
    )


def test_a_parts_own_config_error_is_one_line_not_a_traceback(shell):
    """jsonargparse wraps a constructor's error in its union message: it comes out as itself."""
    root, env = shell
    (root / "picky.py").write_text(
        "from cospeech.errors import ConfigError\n"
        "from cospeech.models import NETWORKS\n"
        "from cospeech.models.tacotron2.network import Tacotron2Gesture\n\n\n"
        "@NETWORKS.register('picky_tacotron2')\n"
        "class Picky(Tacotron2Gesture):\n"
        "    def __init__(self, *args, width: int = 3, **kwargs):\n"
        "        if width % 2 == 0:\n"
        "            raise ConfigError(f'width: expected an odd number, got {width}')\n"
        "        super().__init__(*args, **kwargs)\n"
    )
    args = ["--import", "picky", "fit", "--config", "tiny", *DATA, *QUIET,
            "--model.network", "picky_tacotron2", "--model.network.width", "4",
            "--trainer.max_steps", "1", "--trainer.default_root_dir", "runs/picky"]  # fmt: skip
    done = run(*args, cwd=root, env=env, status=2)
    lines = [line for line in done.stderr.splitlines() if "error" in line]
    assert lines == ["cospeech: error: width: expected an odd number, got 4"], done.stderr
    assert "Traceback" not in done.stderr
