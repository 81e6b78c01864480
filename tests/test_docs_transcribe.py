"""docs/transcribe.md, run: its bash block in order, its console lines and its Python, as a user.

Its recording is speech espeak-ng speaks word by word (the transcription tests' own), its model
the session's tiny checkpoint, copied in under the page's names.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from cospeech.data.transcript import read_transcript
from tests.docs_page import blocks, user_env
from tests.transcribe.speech import spoken_words, write_wav
from tests.transcribe.test_transcribe import WORDS, onset_errors

pytest.importorskip("pocketsphinx", reason="the sphinx extra: pip install 'cospeech[sphinx]'")

PAGE = Path(__file__).parent.parent / "docs" / "transcribe.md"
TEXT = PAGE.read_text(encoding="utf-8")


def test_the_pages_commands_run(tmp_path, tiny_checkpoint):
    audio, truth = spoken_words(WORDS)
    write_wav(tmp_path / "speech.wav", audio)
    (tmp_path / "text.txt").write_text(" ".join(WORDS).capitalize() + ".\n", encoding="utf-8")
    shutil.copy(tiny_checkpoint, tmp_path / "model.ckpt")
    script = "\n".join(blocks(TEXT, "bash"))
    done = subprocess.run(["bash", "-euo", "pipefail", "-c", script], cwd=tmp_path, env=user_env(),
                          capture_output=True, text=True, timeout=900)  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    for line in blocks(TEXT, "console")[1].splitlines():
        assert line in done.stdout, (line, done.stdout)
    aligned = read_transcript(tmp_path / "speech.tsv")
    assert max(onset_errors(aligned, truth)) <= 0.1
    grid = read_transcript(tmp_path / "speech.TextGrid")  # read back by Praat
    assert [(round(w.start, 3), w.text) for w in grid] == [(w.start, w.text) for w in aligned]
    assert len(read_transcript(tmp_path / "motion.tsv")) >= 10
    assert (tmp_path / "motion.bvh").read_bytes() == (tmp_path / "again.bvh").read_bytes()

    python = "\n".join(blocks(TEXT, "python")[:1])
    done = subprocess.run([sys.executable, "-c", python], cwd=tmp_path, env=user_env(),
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.splitlines() == [f"{len(WORDS)} words over 12.55 s (pocketsphinx)", "[] []"]

    # --tsv and --transcribe together are refused before anything is read.
    done = subprocess.run(
        [sys.executable, "-m", "cospeech.cli", "generate", "--checkpoint", "model.ckpt", "--wav",
         "speech.wav", "--tsv", "speech.tsv", "--transcribe", "-o", "x.bvh"],
        cwd=tmp_path, env=user_env(), capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode != 0 and "--tsv and --transcribe" in done.stderr
