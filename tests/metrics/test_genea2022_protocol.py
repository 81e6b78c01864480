"""``protocol="genea2022"`` equals GENEA 2022's official numerical evaluation scripts.

``genea2022_reference.json`` holds what the scripts themselves (genea_numerical_evaluations with
the seed repository's pymo) printed and wrote for the files ``genea2022_data`` makes; see
``make_genea2022_reference.py``. Every AJ, AA, Hellinger and CCA value must agree to 1e-6.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cospeech.errors import ConfigError, InputFileError
from cospeech.metrics import evaluate, evaluate_folders, load_folder, load_positions
from cospeech.motion import read_bvh
from cospeech.motion.genea import genea_skeleton
from cospeech.motion.synthetic import smooth_random_motion

from .genea2022_data import CONDITIONS, write_genea2022_files

REFERENCE = json.loads((Path(__file__).parent / "genea2022_reference.json").read_text())
REL = 1e-6


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("genea2022")
    hashes = write_genea2022_files(root)
    # The reference was computed on these exact bytes; a drift in the writer would void it.
    assert hashes == REFERENCE["files"]
    return root


@pytest.fixture(scope="module")
def reports(files: Path) -> dict[str, object]:
    return {
        c: evaluate_folders(files / c, files / "natural", protocol="genea2022") for c in CONDITIONS
    }


def test_positions_are_the_scripts_coordinates(files: Path) -> None:
    seq = load_positions(files / "natural" / "clip_a.bvh", protocol="genea2022")
    assert list(seq.joints) == REFERENCE["joints"]
    assert seq.fps == 30.0
    # pymo's DownSampler keeps values[0:-1]: one frame fewer than the file has.
    assert seq.n_frames == REFERENCE["positions"]["clip_a_frames"] == 419
    flat = seq.positions.reshape(seq.n_frames, -1)[::50]
    np.testing.assert_allclose(flat, REFERENCE["positions"]["clip_a"], rtol=0, atol=1e-9)
    # OFFSET + position channels: b_root sits at about twice its offset's height.
    default = load_positions(files / "natural" / "clip_a.bvh")
    root = default.joints.index("b_root")
    ratio = seq.positions[:, 1, 1].mean() / default.positions[:, root, 1].mean()
    assert 1.9 < ratio < 2.1


@pytest.mark.parametrize("condition", CONDITIONS)
def test_every_number_equals_the_official_scripts(
    reports: dict[str, object], condition: str
) -> None:
    report = reports[condition]
    ref = REFERENCE["sets"]
    m = report.metrics  # type: ignore[attr-defined]
    for side, name in (("generated", condition), ("natural", "natural")):
        for metric, key in (("jerk (units/s^3)", "aj"), ("acceleration (units/s^2)", "aa")):
            assert m[metric][side].mean == pytest.approx(ref[name][key]["mean"], rel=REL)
            assert m[metric][side].std == pytest.approx(ref[name][key]["std"], rel=REL)
    got = m["hellinger (speed)"]["generated"].mean
    assert got == pytest.approx(ref[condition]["hellinger_vel"], rel=REL)
    got = m["hellinger (acceleration)"]["generated"].mean
    assert got == pytest.approx(ref[condition]["hellinger_acc"], rel=REL)
    assert m["cca"]["generated"].mean == pytest.approx(ref[condition]["cca"]["mean"], rel=REL)
    assert m["cca"]["generated"].std == pytest.approx(
        ref[condition]["cca"]["std"], rel=REL, abs=1e-12
    )
    assert m["cca (global)"]["generated"].mean == pytest.approx(
        ref[condition]["cca"]["global"], rel=REL
    )


def test_the_conditions_are_told_apart(reports: dict[str, object]) -> None:
    # Not a vacuous match: the conditions differ from each other by far more than the tolerance.
    vel = [reports[c].metrics["hellinger (speed)"]["generated"].mean for c in CONDITIONS]  # type: ignore[attr-defined]
    assert len({round(v, 4) for v in vel}) == len(CONDITIONS)
    assert min(vel) > 1e-3


def test_default_protocol_differs_and_says_why(files: Path) -> None:
    default = evaluate_folders(files / "smoothed", files / "natural")
    genea = evaluate_folders(files / "smoothed", files / "natural", protocol="genea2022")
    aj_d = default.metrics["jerk (units/s^3)"]["natural"].mean
    aj_g = genea.metrics["jerk (units/s^3)"]["natural"].mean
    assert aj_g > 1.3 * aj_d  # bones about twice as long, different joints
    assert default.settings["protocol"] == "default"
    assert genea.settings["protocol"] == "genea2022"


def test_protocol_fixes_its_own_settings(files: Path) -> None:
    with pytest.raises(ConfigError, match="joints: the genea2022 protocol fixes its joints"):
        evaluate_folders(
            files / "smoothed", files / "natural", joints="upper", protocol="genea2022"
        )
    with pytest.raises(ConfigError, match="bin_width: the genea2022 protocol fixes its histograms"):
        evaluate_folders(files / "smoothed", files / "natural", protocol="genea2022", bin_width=1.0)
    with pytest.raises(ConfigError, match="protocol: unknown 'genea2023'"):
        load_positions(files / "natural" / "clip_a.bvh", protocol="genea2023")
    default = load_folder(files / "natural")
    with pytest.raises(InputFileError, match="genea2022 protocol scores the 58 joints"):
        evaluate(default, default, protocol="genea2022")


def test_other_skeletons_and_rates_are_refused_by_name(tmp_path: Path) -> None:
    path = tmp_path / "synthetic.bvh"
    smooth_random_motion(genea_skeleton(), 40).to_bvh(path)
    with pytest.raises(InputFileError, match=r"synthetic\.bvh.*no joint\(s\) p_l_scap, p_r_scap"):
        load_positions(path, protocol="genea2022")
    motion = read_bvh(path)
    motion.frame_time = 1 / 25
    motion.to_bvh(path)
    with pytest.raises(InputFileError, match=r"synthetic\.bvh.*25 fps; the genea2022 protocol"):
        load_positions(path, protocol="genea2022")


def test_cli_protocol(files: Path, tmp_path: Path) -> None:
    def run(*extra: str) -> subprocess.CompletedProcess[str]:
        sets = ["--generated", str(files / "noisy"), "--natural", str(files / "natural")]
        return subprocess.run(
            [sys.executable, "-m", "cospeech.cli", "evaluate", "--quiet", *sets, *extra],
            capture_output=True,
            text=True,
        )

    out = tmp_path / "eval"
    done = run("--protocol", "genea2022", "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert "hellinger (acceleration)" in done.stdout and "cca" in done.stdout
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["settings"]["protocol"] == "genea2022"
    got = metrics["metrics"]["hellinger (speed)"]["generated"]["mean"]
    assert got == pytest.approx(REFERENCE["sets"]["noisy"]["hellinger_vel"], rel=REL)
    refused = run("--protocol", "genea2022", "--joints", "upper", "--out", str(tmp_path / "x"))
    assert refused.returncode == 2
    assert "--joints: the genea2022 protocol fixes its joints" in refused.stderr
    assert len(refused.stderr.strip().splitlines()) == 1
