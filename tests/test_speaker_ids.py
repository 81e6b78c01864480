"""Speaker ids: GENEA metadata counts from 1, indices from 0; neither is taken for the other."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cospeech import cli
from cospeech.motion import read_bvh


def _generate(
    checkpoint: Path, corpus: Path, out: Path, *extra: str
) -> subprocess.CompletedProcess[str]:
    wav = next(iter(sorted((corpus / "tst" / "wav").glob("*.wav"))))
    tsv = corpus / "tst" / "tsv" / f"{wav.stem}.tsv"
    args = ["generate", "--checkpoint", str(checkpoint), "--wav", str(wav), "--tsv", str(tsv)]
    return subprocess.run(
        [sys.executable, "-m", "cospeech.cli", *args, "-o", str(out), "--quiet", *extra],
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_metadata_id_is_index_plus_one(
    small_checkpoint: Path, corpus: Path, tmp_path: Path
) -> None:
    by_id = _generate(small_checkpoint, corpus, tmp_path / "id.bvh", "--speaker-id", "3")
    assert by_id.returncode == 0, by_id.stderr
    assert "speaker index 2 (metadata id 3)" in by_id.stdout
    by_index = _generate(small_checkpoint, corpus, tmp_path / "index.bvh", "--speaker", "2")
    assert "speaker index 2 (metadata id 3)" in by_index.stdout
    assert (
        _generate(small_checkpoint, corpus, tmp_path / "other.bvh", "--speaker", "3").returncode
        == 0
    )
    a, b, c = (read_bvh(tmp_path / f"{n}.bvh").channels for n in ("id", "index", "other"))
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)  # index 3 is another speaker: a different motion


def test_unknown_speakers_are_usage_errors(
    small_checkpoint: Path, corpus: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # In-process (the subprocess runs above show the command as a user runs it).
    wav = next(iter(sorted((corpus / "tst" / "wav").glob("*.wav"))))
    base = ["generate", "--checkpoint", str(small_checkpoint), "--wav", str(wav), "--quiet"]
    out = tmp_path / "x.bvh"
    # The tiny recipe has GENEA 2022's 17 speakers.
    for extra, shown in (
        (["--speaker-id", "18"], "--speaker-id 18: the checkpoint knows 17 speakers"),
        (["--speaker", "17"], "--speaker 17: the checkpoint knows 17 speakers"),
    ):
        assert cli.main([*base, "-o", str(out), *extra]) == 2
        line = capsys.readouterr().err.strip()
        assert shown in line and "metadata ids 1..17 with --speaker-id" in line
        assert not out.exists()
    assert cli.main([*base, "-o", str(out), "--speaker", "1", "--speaker-id", "2"]) == 2
    assert "not allowed with argument" in capsys.readouterr().err
    assert cli.main([*base, "-o", str(out), "--speaker-id", "0"]) == 2
    assert "--speaker-id" in capsys.readouterr().err
