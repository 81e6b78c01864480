"""A plain folder of recordings through preprocessing: what is left out, why, and said once.

One folder with its recordings in the root: ``a`` at 30 fps, ``b`` at 60 fps, ``c`` audio
without motion, ``d`` with motion a second and more shorter than its audio (a mispairing).
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest
import soundfile

from cospeech.config import load_config
from cospeech.data.cache import default_cache, load_manifest, preprocess
from cospeech.data.folder import FolderDataset
from cospeech.data.synthetic import SyntheticSpeaker, synthesize_clip
from cospeech.motion import write_bvh
from cospeech.motion.resample import resample

SECONDS = 3.0


def _clip(root: Path, name: str, seed: int, fps: float | None, motion_seconds: float = SECONDS):
    audio, _, motion = synthesize_clip(SECONDS, SyntheticSpeaker.make(seed, 3), seed=seed)
    soundfile.write(root / f"{name}.wav", audio, 44100)
    if fps is not None:
        n = round(motion_seconds * 30)
        write_bvh(resample(motion.slice_frames(slice(0, n)), fps), root / f"{name}.bvh")


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("capture")
    _clip(root, "a", 0, 30)
    _clip(root, "b", 1, 60)
    _clip(root, "c", 2, None)
    _clip(root, "d", 3, 30, motion_seconds=1.5)
    return root


@pytest.fixture(scope="module")
def realtime(folder, tmp_path_factory):
    cache = tmp_path_factory.mktemp("realtime")
    return cache, preprocess(folder, cache, recipe="tiny_realtime", workers=0, progress=False)


def test_the_root_is_the_training_split(folder):
    dataset = FolderDataset(folder)
    assert FolderDataset.is_layout(folder) and dataset.splits() == ["trn"]
    entries, problems = dataset.entries("trn")
    assert [e.name for e in entries] == ["a", "b", "d"] and {e.speaker for e in entries} == {0}
    assert problems == [f"trn/c: missing {folder / 'c.bvh'}"]


def test_the_summary_says_each_thing_once(realtime):
    cache, summary = realtime
    assert summary.written == 2 and summary.usable == 2
    assert summary.failed == ["trn/d: audio is 3.00 s but motion 1.50 s (more than 1.0 s apart)"]
    assert summary.resampled == {60.0: 1}
    assert summary.no_transcript is None  # an audio-only recipe reads no transcript
    text = str(summary)
    assert "motion resampled to the model's 30 fps: 1 clip(s) at 60 fps" in text
    assert "transcript" not in text
    assert sorted(p.name for p in (cache / "trn").glob("*.npz")) == ["a.npz", "b.npz"]


def test_a_recipe_that_reads_text_counts_the_clips_without_one(folder, tmp_path):
    with pytest.warns(UserWarning, match="word"):  # no word vectors: once, not per clip
        summary = preprocess(folder, tmp_path, recipe="tiny", workers=0, progress=False)
    assert summary.no_transcript == (
        "3 of 3 clip(s) have no transcript (the first: trn/a): their word features are zero "
        "and silence comes from the audio"
    )


def test_another_recipe_rebuilds_and_says_why(folder, realtime, tmp_path):
    recipe = load_config("tiny_realtime", overrides=["data.fps=60"])
    cache = tmp_path / "cache"
    preprocess(folder, cache, recipe="tiny_realtime", workers=0, progress=False)
    summary = preprocess(folder, cache, recipe=recipe, workers=0, progress=False)
    assert summary.rebuilt == "2 cached clip(s) were made with data.fps 30.0, the recipe has 60.0"
    assert summary.resampled == {30.0: 1} and load_manifest(cache)["spec"]["fps"] == 60
    # The default cache folders of the two recipes are two.
    assert default_cache(folder, recipe) != default_cache(folder, load_config("tiny_realtime"))


def test_preprocess_exits_1_when_no_clip_made_it(tmp_path):
    root = tmp_path / "mispaired"
    root.mkdir()
    _clip(root, "only", 0, 30, motion_seconds=1.0)
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    done = subprocess.run(
        ["cospeech", "preprocess", "--data", str(root), "--recipe", "tiny_realtime", "--quiet"],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 1 and "Traceback" not in done.stderr
    assert "trn/only: audio is 3.00 s but motion 1.00 s" in done.stdout
    assert "cospeech preprocess: no clip made it into the cache" in done.stderr


def test_a_training_split_without_motion_is_a_problem(tmp_path):
    root = tmp_path / "speech_only"
    root.mkdir()
    _clip(root, "a", 0, None)
    summary = preprocess(root, tmp_path / "c", recipe="tiny_realtime", workers=0, progress=False)
    assert summary.problems == [
        "trn: no clip has motion (no .bvh beside its .wav files); training on this split needs "
        "motion"
    ]


def test_a_representation_that_does_not_fit_leaves_no_cache_and_says_what_to_do(folder, tmp_path):
    from cospeech.errors import ConfigError

    genea = load_config("tiny_realtime", overrides=["data.representation.init_args.joints=[Hips]"])
    with pytest.raises(ConfigError, match=r"no joint 'Hips'.*add `--config own_skeleton`"):
        preprocess(folder, tmp_path / "c1", recipe=genea, workers=0, progress=False)
    assert not (tmp_path / "c1").exists()
    own = load_config(
        "tiny_realtime",
        "own_skeleton",
        overrides=["data.representation.init_args.joints=[b_Sholder*]"],
    )
    # With the overlay on the line, the names are what is wrong: it lists the skeleton's.
    with pytest.raises(ConfigError, match=r"case-sensitive; this skeleton's joints: body_world"):
        preprocess(folder, tmp_path / "c2", recipe=own, workers=0, progress=False)
    assert not (tmp_path / "c2").exists()
