"""The synthetic corpus in BEAT2's layout, from the shell and read back by cospeech's readers."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import soundfile

from cospeech.data.beat2 import parse_beat2_name, read_split_file, read_textgrid_words
from cospeech.data.synthetic_beat2 import write_synthetic_beat2
from cospeech.motion.smplx import SMPLX_JOINTS, SmplxModel, read_smplx_npz, smplx_joint_positions


def _cospeech(*args: str, cwd) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "cospeech", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=300)  # fmt: skip


def test_the_layout_from_the_shell_reads_back(tmp_path):
    done = _cospeech("synthetic", "--layout", "beat2", "--out", "beat", "--train", "3",
                     "--val", "1", "--test", "1", "--seconds", "4", cwd=tmp_path)  # fmt: skip
    assert done.returncode == 0, done.stderr
    root = tmp_path / "beat"
    assert "wrote 5 recordings of 4 s in BEAT2's layout" in done.stdout
    split = read_split_file(root / "train_test_split.csv")
    assert sorted(split.values()) == ["test", "train", "train", "train", "val"]
    emotions = set()
    model = SmplxModel.read(root / "SMPLX_NEUTRAL_2020.npz")
    for stem in split:
        name = parse_beat2_name(stem)
        assert name.kind == "speech" and 1 <= name.speaker <= 3
        emotions.add(name.emotion)
        raw = np.load(root / "smplxflame_30" / f"{stem}.npz")
        assert raw["poses"].shape == (120, 165) and raw["poses"].dtype == np.float32
        assert raw["expressions"].shape == (120, 100) and raw["betas"].shape == (300,)
        motion = read_smplx_npz(root / "smplxflame_30" / f"{stem}.npz")
        assert np.isfinite(smplx_joint_positions(motion, model)).all()
        info = soundfile.info(root / "wave16k" / f"{stem}.wav")
        assert (info.samplerate, info.channels, info.subtype) == (16000, 1, "PCM_16")
        words = read_textgrid_words(root / "textgrid" / f"{stem}.TextGrid")
        assert words and all(0 <= w.start < w.end <= 4.0 for w in words)
    assert {"neutral", "happiness"} <= emotions


def test_the_motion_follows_the_speech_and_the_seed(tmp_path):
    first = write_synthetic_beat2(tmp_path / "a", {"train": 1}, seconds=6.0, seed=3)
    again = write_synthetic_beat2(tmp_path / "b", {"train": 1}, seconds=6.0, seed=3)
    (stem,) = read_split_file(first / "train_test_split.csv")
    a = np.load(first / "smplxflame_30" / f"{stem}.npz")
    b = np.load(again / "smplxflame_30" / f"{stem}.npz")
    assert all(np.array_equal(a[k], b[k]) for k in a.files)
    audio, rate = soundfile.read(first / "wave16k" / f"{stem}.wav")
    hop = rate // 30
    loud = np.sqrt([np.mean(audio[i * hop : (i + 1) * hop] ** 2) for i in range(180)])
    jaw = np.linalg.norm(a["poses"].reshape(180, 55, 3)[:, SMPLX_JOINTS.index("jaw")], axis=1)
    assert np.corrcoef(loud, jaw)[0, 1] > 0.9
    hands = a["poses"].reshape(180, 55, 3)[:, SMPLX_JOINTS.index("right_elbow")]
    assert np.ptp(np.linalg.norm(hands, axis=1)) > 0.05  # the elbows gesture


def test_options_beat2_does_not_take_are_refused_before_writing(tmp_path):
    done = _cospeech("synthetic", "--layout", "beat2", "--out", "x", "--fps", "60", cwd=tmp_path)
    assert done.returncode == 2 and "BEAT2's motion is at 30 fps" in done.stderr
    done = _cospeech("synthetic", "--layout", "beat2", "--dyadic", "--out", "x", cwd=tmp_path)
    assert done.returncode == 2 and "--dyadic is GENEA 2023's layout" in done.stderr
    assert not (tmp_path / "x").exists()
