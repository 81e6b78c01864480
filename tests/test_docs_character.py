"""docs/character.md, run: its bash blocks in order, its console lines and its Python, as a user.

The page's model files are the session's checkpoints, copied in under the page's names, and its
speech is a clip of the synthetic corpus.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

from cospeech.motion import read_bvh
from tests.docs_page import blocks, user_env

PAGE = Path(__file__).parent.parent / "docs" / "character.md"
TEXT = PAGE.read_text(encoding="utf-8")


def test_the_pages_commands_run(tmp_path, corpus, tiny_checkpoint, realtime_checkpoint):
    shutil.copy(tiny_checkpoint, tmp_path / "model.ckpt")
    shutil.copy(realtime_checkpoint, tmp_path / "realtime.ckpt")
    for suffix in ("wav", "tsv"):
        shutil.copy(
            corpus / "val" / suffix / f"val_synthetic_000.{suffix}", tmp_path / f"speech.{suffix}"
        )
    script = "\n".join(blocks(TEXT, "bash"))
    done = subprocess.run(["bash", "-euo", "pipefail", "-c", script], cwd=tmp_path, env=user_env(),
                          capture_output=True, text=True, timeout=900)  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    said = done.stdout + done.stderr
    for line in blocks(TEXT, "console")[0].splitlines():  # each line, up to its "..."
        for part in line.split("..."):
            assert part.strip(" ,;()") in said, part
    character = read_bvh(tmp_path / "character.bvh").skeleton
    for name in ("on_my_character", "speech_on_my_character", "live"):
        assert read_bvh(tmp_path / f"{name}.bvh").skeleton == character, name
    assert "character.bvh: 52 of 63 joints follow the source" in done.stderr

    python = "\n".join(blocks(TEXT, "python"))
    done = subprocess.run([sys.executable, "-c", python], cwd=tmp_path, env=user_env(),
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    expected = [line.split("# ")[-1] for line in python.splitlines() if line.startswith("print(")]
    assert done.stdout.splitlines() == expected
    # The map file's excerpt on the page is what the command wrote.
    written = (tmp_path / "map.yaml").read_text().splitlines()
    for line in blocks(TEXT, "yaml")[0].splitlines():
        assert line in written, line
