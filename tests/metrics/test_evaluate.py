"""evaluate over folders, the FGD model file, and what bad input says."""

import json

import numpy as np
import pytest
import torch

from cospeech.cli import main
from cospeech.errors import CheckpointError, InputFileError
from cospeech.metrics import FGDModel, evaluate_folders, load_folder, train_fgd_model
from cospeech.motion import Motion, Skeleton, genea_skeleton, smooth_random_motion


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    root = tmp_path_factory.mktemp("bvh")
    sk = genea_skeleton()
    for side, seed in (("natural", 0), ("generated", 100)):
        (root / side).mkdir()
        for i in range(3):
            motion = smooth_random_motion(sk, 150, seed=seed + i)
            motion.to_bvh(root / side / f"clip_{i}.bvh")
    return root


@pytest.fixture(scope="module")
def fgd_model(folders):
    natural = load_folder(folders / "natural", "upper")
    model, mse = train_fgd_model([s.positions for s in natural], natural[0].joints, steps=30)
    assert np.isfinite(mse)
    return model


def test_fgd_model_file_round_trips_and_identical_sets_score_zero(folders, fgd_model, tmp_path):
    path = tmp_path / "fgd.pt"
    fgd_model.save(path)
    loaded = FGDModel.load(path)
    natural = [s.positions for s in load_folder(folders / "natural", "upper")]
    assert np.allclose(loaded.features(natural), fgd_model.features(natural), atol=1e-6)
    assert loaded.distance(natural, natural) == pytest.approx(0.0, abs=1e-6)
    assert loaded.joints == fgd_model.joints and loaded.window == 30


def test_evaluate_folders_pairs_clips_and_reports_every_metric(folders, fgd_model, tmp_path):
    fgd_model.save(tmp_path / "fgd.pt")
    report = evaluate_folders(
        folders / "generated", folders / "natural", fgd=[tmp_path / "fgd.pt"], joints="upper"
    )
    assert set(report.metrics) == {
        "jerk (units/s^3)",
        "acceleration (units/s^2)",
        "hellinger (speed)",
        "fgd (fgd, 30 fr)",
        "l1 diversity",
        "apd",
        "joint mae (units)",
    }
    assert report.metrics["jerk (units/s^3)"]["natural"].n == 3
    assert report.settings["paired clips"] == 3
    assert len(report.per_joint["joint mae (units)"]) == 19
    table = report.table()
    assert table.splitlines()[0].split() == ["metric", "generated", "natural"] and "±" in table
    report.write_json(tmp_path / "m.json")
    data = json.loads((tmp_path / "m.json").read_text())
    assert data["metrics"]["fgd (fgd, 30 fr)"]["generated"]["std"] is None


def test_bad_inputs_name_the_file_and_what_was_expected(folders, tmp_path, capsys):
    # A missing folder, an empty one.
    assert main(["evaluate", "--generated", str(tmp_path / "nope"), "--natural", "x"]) == 1
    assert "nope: folder not found" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    with pytest.raises(InputFileError, match=r"empty: no \.bvh files in this folder"):
        load_folder(tmp_path / "empty")
    # A skeleton without the chosen joint set.
    sk = Skeleton(
        ["root", "hand"], [-1, 0], np.array([[0, 0, 0], [0, 10, 0.0]]), [("Zrotation",)] * 2
    )
    (tmp_path / "small").mkdir()
    Motion(sk, np.zeros((40, 2)), 1 / 30).to_bvh(tmp_path / "small" / "a.bvh")
    with pytest.raises(InputFileError, match=r"a\.bvh: skeleton has no joint\(s\) b_l_wrist"):
        load_folder(tmp_path / "small", "upper")
    # Different joints on the two sides.
    with pytest.raises(
        InputFileError, match="expected the same joints in the same order everywhere"
    ):
        evaluate_folders(tmp_path / "small", folders / "natural")
    # An unknown joint set.
    with pytest.raises(InputFileError, match="unknown joint set 'legs'; expected one of all"):
        load_folder(folders / "natural", "legs")
    # An FGD file that is something else, or missing.
    torch.save({"state_dict": {}}, tmp_path / "other.pt")
    with pytest.raises(CheckpointError, match=r"other\.pt: not an FGD model"):
        FGDModel.load(tmp_path / "other.pt")
    with pytest.raises(CheckpointError, match=r"missing\.pt: file not found"):
        FGDModel.load(tmp_path / "missing.pt")
    # Audio folder without any of the clips' speech.
    (tmp_path / "wav").mkdir()
    with pytest.raises(InputFileError, match=r"no <clip>\.wav for any clip"):
        evaluate_folders(folders / "generated", folders / "natural", audio=tmp_path / "wav")


def test_clips_too_short_for_the_fgd_windows_are_named(folders, fgd_model, tmp_path):
    fgd_model.save(tmp_path / "fgd.pt")
    (tmp_path / "short").mkdir()
    smooth_random_motion(genea_skeleton(), 20).to_bvh(tmp_path / "short" / "clip_0.bvh")
    with pytest.raises(InputFileError, match="its windows are 30 frames"):
        evaluate_folders(
            tmp_path / "short", folders / "natural", fgd=[tmp_path / "fgd.pt"], joints="upper"
        )


def test_fgd_model_refuses_motion_of_other_joints(folders, fgd_model):
    full = [s.positions for s in load_folder(folders / "natural", "full")]
    with pytest.raises(ValueError, match="this FGD model was trained on 19"):
        fgd_model.features(full)
