import json
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import soundfile

import cospeech.data.cache as cache_module
from cospeech.atomic import TEMPORARY_GLOB
from cospeech.data.cache import load_manifest, preprocess
from cospeech.errors import Terminated


def clip_files(cache):
    return sorted(p for p in cache.rglob("*.npz") if not p.name.startswith("."))


def arrays(cache):
    out = {}
    for path in clip_files(cache):
        with np.load(path) as data:
            out[str(path.relative_to(cache))] = {k: data[k] for k in data.files}
    return out


def assert_same_cache(a, b):
    left, right = arrays(a), arrays(b)
    assert left.keys() == right.keys()
    for name in left:
        assert left[name].keys() == right[name].keys()
        for key in left[name]:
            np.testing.assert_array_equal(
                left[name][key], right[name][key], err_msg=f"{name}:{key}"
            )
    assert json.loads((a / "manifest.json").read_text()) == json.loads(
        (b / "manifest.json").read_text()
    )


def test_cache_is_built(cache):
    manifest = load_manifest(cache)
    assert sorted(manifest["clips"]) == ["trn", "tst", "val"]
    assert len(manifest["feature_names"]) == 427
    assert manifest["slices"]["speaker"] == [410, 427]
    assert len(manifest["representation"]["channels"]) == 78
    assert len(manifest["stats"]["mean"]) == 427
    with np.load(cache / "trn" / "trn_synthetic_000.npz") as data:
        assert data["features"].shape == (599, 427) and data["features"].dtype == np.float32
        assert data["motion"].shape == (599, 78)
    with np.load(cache / "tst" / "tst_synthetic_000.npz") as data:
        assert "motion" not in data


def test_rerun_is_a_no_op(corpus, cache):
    before = {p: p.stat().st_mtime_ns for p in clip_files(cache)}
    summary = preprocess(
        corpus, cache, word_vectors=corpus / "vectors.vec", workers=0, progress=False
    )
    assert summary.written == 0 and summary.up_to_date == 9
    assert {p: p.stat().st_mtime_ns for p in clip_files(cache)} == before


def test_killed_run_then_rerun_gives_the_same_cache(corpus, cache, tmp_path):
    out = tmp_path / "cache"
    command = [
        sys.executable,
        "-m",
        "cospeech.cli",
        "preprocess",
        "--data",
        str(corpus),
        "--out",
        str(out),
        "--word-vectors",
        str(corpus / "vectors.vec"),
        "--workers",
        "0",
        "--quiet",
    ]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while len(clip_files(out)) < 3 and time.monotonic() < deadline:
        time.sleep(0.02)
    process.send_signal(signal.SIGKILL)
    process.wait()
    partial = len(clip_files(out))
    assert 3 <= partial < 9 and not (out / "manifest.json").exists()
    for path in clip_files(out):  # every clip file that exists is whole
        with np.load(path) as data:
            assert data["features"].shape[1] == 427
    summary = preprocess(
        corpus, out, word_vectors=corpus / "vectors.vec", workers=0, progress=False
    )
    assert summary.up_to_date == partial and summary.written == 9 - partial
    assert not list(out.rglob(TEMPORARY_GLOB))
    assert_same_cache(out, cache)


def test_bad_clips_are_summarised(corpus, tmp_path):
    root = shutil.copytree(corpus, tmp_path / "data")
    # audio shortened to 5 s while its motion stays 20 s; an empty wav; a missing file
    audio, rate = soundfile.read(root / "trn" / "wav" / "trn_synthetic_001.wav")
    soundfile.write(root / "trn" / "wav" / "trn_synthetic_001.wav", audio[: 5 * rate], rate)
    soundfile.write(root / "trn" / "wav" / "trn_synthetic_002.wav", np.zeros(0), rate)
    (root / "val" / "bvh" / "val_synthetic_000.bvh").unlink()
    summary = preprocess(
        root, tmp_path / "cache", word_vectors=root / "vectors.vec", workers=0, progress=False
    )
    failed = "\n".join(summary.failed)
    assert summary.written == 6
    assert "trn/trn_synthetic_001: audio is 5.00 s but motion 20.00 s" in failed
    assert "trn/trn_synthetic_002:" in failed and "no samples" in failed
    assert any("val_synthetic_000: missing" in p for p in summary.problems)
    manifest = load_manifest(tmp_path / "cache")
    assert [c["name"] for c in manifest["clips"]["trn"]] == [
        f"trn_synthetic_00{i}" for i in (0, 3, 4, 5)
    ]
    assert "2 clip(s) failed" in str(summary)


def test_a_bad_recipe_fails_before_any_worker_starts(corpus, tmp_path):
    import pytest
    import yaml

    from cospeech.config import resolve_recipe
    from cospeech.errors import ConfigError

    recipe = yaml.safe_load(resolve_recipe("genea2022_fsh").read_text())
    recipe["data"]["features"]["extractors"][0]["init_args"]["n_mels"] = "many"
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(recipe))
    # With workers, a failure inside each worker's initializer would only break the pool.
    with pytest.raises(ConfigError, match=r"extractors\[0\]\.init_args\.n_mels: expected int"):
        preprocess(corpus, tmp_path / "cache", recipe=path, workers=2, progress=False)
    assert not list((tmp_path / "cache").rglob("*.npz"))


def test_a_stopped_run_says_what_it_wrote_and_a_rerun_goes_on(
    corpus, tmp_path, capsys, monkeypatch
):
    record = cache_module._record

    def stop_after_two(summary, *outcome):
        record(summary, *outcome)
        if summary.written == 2:
            raise Terminated

    monkeypatch.setattr(cache_module, "_record", stop_after_two)
    out = tmp_path / "cache"
    args = dict(word_vectors=corpus / "vectors.vec", workers=0, progress=False)
    with pytest.raises(Terminated):
        preprocess(corpus, out, **args)
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith(f"preprocess stopped: 2 clip(s) written to {out}, 7 left")
    assert len(list(out.rglob("*.npz"))) == 2
    monkeypatch.setattr(cache_module, "_record", record)
    summary = preprocess(corpus, out, **args)
    assert (summary.written, summary.up_to_date) == (7, 2)
