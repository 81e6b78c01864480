"""Edge inputs of evaluation: each a one-line error naming the clip and folder, or a warning."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cospeech.errors import ConfigError, InputFileError
from cospeech.metrics import (
    EvaluationReport,
    Stat,
    evaluate,
    evaluate_folders,
    file_digest,
    load_folder,
    train_fgd_model,
)
from cospeech.motion import Skeleton, read_bvh
from cospeech.motion.resample import resample
from cospeech.motion.synthetic import smooth_random_motion


def _skeleton(names: tuple[str, ...] = ("root", "a", "b")) -> Skeleton:
    return Skeleton(
        names=names,
        parents=np.arange(-1, len(names) - 1),
        offsets=np.tile([0.0, 10.0, 0.0], (len(names), 1)),
        channels=tuple(
            ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")
            for _ in names
        ),
    )


def _folder(
    root: Path, name: str, frames: dict[str, int], fps: float = 30.0, sk: Skeleton | None = None
) -> Path:
    folder = root / name
    folder.mkdir(parents=True, exist_ok=True)
    for i, (stem, n) in enumerate(frames.items()):
        smooth_random_motion(sk or _skeleton(), n, fps, seed=i).to_bvh(folder / f"{stem}.bvh")
    return folder


def test_too_short_clips_are_named(tmp_path: Path) -> None:
    nat = _folder(tmp_path, "nat", {"a": 60, "b": 60})
    gen = _folder(tmp_path, "gen", {"a": 60, "b": 3})
    with pytest.raises(
        InputFileError, match=r"clip 'b' of .*gen has 3 frame\(s\); the jerk needs 4"
    ):
        evaluate_folders(gen, nat)


def test_clips_shorter_than_the_diversity_window_give_no_diversity(tmp_path: Path) -> None:
    nat = _folder(tmp_path, "nat", {"a": 20, "b": 20})
    report = evaluate_folders(nat, nat)
    assert report.metrics["l1 diversity"]["generated"].format() == "nan"  # no pairs, no crash


def test_joint_mismatches_say_what_differs(tmp_path: Path) -> None:
    nat = _folder(tmp_path, "nat", {"a": 40})
    gen = _folder(tmp_path, "gen", {"a": 40}, sk=_skeleton(("root", "a", "c")))
    with pytest.raises(
        InputFileError, match=r"clip 'a' of .*gen lacks b; has extra c, against clip 'a' of .*nat"
    ):
        evaluate_folders(gen, nat)
    mixed = _folder(tmp_path, "mixed", {"x": 40})
    _folder(tmp_path, "mixed", {"y": 40}, sk=_skeleton(("root", "a", "c")))
    with pytest.raises(
        InputFileError, match=r"y\.bvh: lacks b; has extra c, against x\.bvh.*--joints"
    ):
        load_folder(mixed)
    seqs = load_folder(nat)
    swapped = [type(s)(s.name, s.positions[:, ::-1], s.fps, s.joints[::-1]) for s in seqs]
    with pytest.raises(InputFileError, match="same joints in another order"):
        evaluate(swapped, seqs)


def test_unpaired_clips_warn(tmp_path: Path) -> None:
    nat = _folder(tmp_path, "nat", {"a": 40, "b": 40})
    gen = _folder(tmp_path, "gen", {"a": 40, "z": 40})
    with pytest.warns(
        UserWarning, match=r"1 of 2 generated clip\(s\) have no natural clip .*\(z\).*use 1 pair"
    ):
        report = evaluate_folders(gen, nat)
    assert report.settings["paired clips"] == 1


def test_histograms_need_two_bins(tmp_path: Path) -> None:
    nat = _folder(tmp_path, "nat", {"a": 40})
    with pytest.raises(ConfigError, match="makes 1 speed bins; expected 2 or more"):
        evaluate_folders(nat, nat, max_speed=2.5)


def test_fgd_files_of_one_name_get_their_hash_and_rates_must_match(tmp_path: Path) -> None:
    nat = _folder(tmp_path, "nat", {"a": 90, "b": 90})
    seqs = load_folder(nat)
    paths = []
    for seed, sub in ((0, "run1"), (1, "run2")):
        model, _ = train_fgd_model([s.positions for s in seqs], seqs[0].joints, steps=2, seed=seed)
        (tmp_path / sub).mkdir()
        model.save(tmp_path / sub / "fgd30.pt")
        paths.append(tmp_path / sub / "fgd30.pt")
    report = evaluate_folders(nat, nat, fgd=paths)
    rows = [m for m in report.metrics if m.startswith("fgd")]
    assert rows == [f"fgd (fgd30@{file_digest(p)[:8]}, 30 fr)" for p in paths]
    one = evaluate_folders(nat, nat, fgd=str(paths[0]))  # one file as a string, not its letters
    assert [m for m in one.metrics if m.startswith("fgd")] == ["fgd (fgd30, 30 fr)"]
    fast = _folder(tmp_path, "fast", {"a": 180, "b": 180}, fps=60.0)
    with pytest.raises(InputFileError, match="trained on 30-fps motion, the clips are at 60 fps"):
        evaluate_folders(fast, fast, fgd=paths[:1])
    short = _folder(tmp_path, "short", {"a": 90, "b": 20})
    with pytest.warns(
        UserWarning, match=r"1 clip\(s\) shorter than its 30-frame window give it nothing \(b\)"
    ):
        evaluate_folders(short, nat, fgd=paths[:1])
    with pytest.raises(
        InputFileError, match=r"its longest clip has 20\); expected clips long enough"
    ):
        train_fgd_model([np.zeros((20, 3, 3))], ("root", "a", "b"))


def test_cli_warnings_are_one_line_and_debug_goes_anywhere(tmp_path: Path) -> None:
    nat = _folder(tmp_path, "nat", {"a": 40, "b": 40})
    gen = _folder(tmp_path, "gen", {"a": 40, "z": 40})
    args = ["--generated", str(gen), "--natural", str(nat), "--out", str(tmp_path / "e")]
    done = subprocess.run(
        [sys.executable, "-m", "cospeech.cli", "evaluate", *args, "--quiet", "--debug"],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    (line,) = [x for x in done.stderr.splitlines() if "no natural clip" in x]
    assert line.startswith("cospeech: warning: 1 of 2 generated clip(s)")
    assert "UserWarning" not in done.stderr and "Traceback" not in done.stderr


def test_cca_rows_print_enough_digits() -> None:
    # CCA lives near 1: at 4 digits 0.99995767 and 1 print alike.
    report = EvaluationReport(
        metrics={
            "cca (global)": {"generated": Stat(0.9999576670837576, float("nan"), 1)},
            "apd": {"generated": Stat(0.9999576670837576, float("nan"), 1)},
        }
    )
    table = report.table()
    assert "0.9999576671" in table and "apd           1" in table


def test_a_folder_at_mixed_rates_is_resampled_with_a_warning(tmp_path: Path) -> None:
    nat = _folder(tmp_path, "nat", {"a": 90, "b": 90})
    gen = _folder(tmp_path, "gen", {"a": 90, "b": 90})  # the natural clips themselves
    resample(read_bvh(gen / "b.bvh"), 60).to_bvh(gen / "b.bvh")  # b written at 60 fps
    with pytest.warns(UserWarning, match=r"gen: 1 of 2 file\(s\) at 60 fps \(the first: b.bvh\)"):
        report = evaluate_folders(gen, nat)
    # 60 fps back to 30 is every other frame: the clips equal the natural ones again.
    assert report.metrics["joint mae (units)"]["generated"].format() == "0 ± 0"
