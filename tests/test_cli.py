import subprocess
import sys

from cospeech.cli import main
from cospeech.motion import genea_skeleton, smooth_random_motion, write_bvh


def test_help_and_list(capsys):
    assert main([]) == 0
    assert "usage: cospeech" in capsys.readouterr().out
    assert main(["list"]) == 0
    assert "representation: euler, expmap" in capsys.readouterr().out


def test_bvh_info_and_clean_errors(tmp_path, capsys):
    path = tmp_path / "a.bvh"
    write_bvh(smooth_random_motion(genea_skeleton(), 30), path)
    assert main(["bvh-info", str(path)]) == 0
    assert "83 joints, 498 channels, 30 frames at 30 fps" in capsys.readouterr().out
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT a\n{\n")
    assert main(["bvh-info", str(bad)]) == 1
    err = capsys.readouterr().err
    assert (
        err.startswith("cospeech: error: ") and "bad.bvh, line 3" in err and "Traceback" not in err
    )


def test_console_script_runs():
    out = subprocess.run(
        [sys.executable, "-m", "cospeech.cli", "--version"], capture_output=True, text=True
    )
    assert out.returncode == 0 and out.stdout.startswith("cospeech ")


def test_preprocess_errors_are_clean(tmp_path, capsys):
    assert main(["preprocess", "--data", str(tmp_path / "none"), "--out", str(tmp_path / "c")]) == 1
    assert "dataset root is not a folder" in capsys.readouterr().err
    (tmp_path / "data").mkdir()
    args = ["preprocess", "--data", str(tmp_path / "data"), "--out", str(tmp_path / "c")]
    assert main([*args, "--word-vectors", str(tmp_path / "missing.vec")]) == 1
    assert "missing.vec: word vector file not found" in capsys.readouterr().err
    assert main([*args, "--recipe", "nope"]) == 1
    assert "no packaged recipe" in capsys.readouterr().err


def test_synthetic_then_preprocess(tmp_path, capsys):
    corpus = tmp_path / "corpus"
    assert (
        main(
            [
                "synthetic",
                "--out",
                str(corpus),
                "--train",
                "2",
                "--val",
                "0",
                "--test",
                "0",
                "--seconds",
                "3",
            ]
        )
        == 0
    )
    cache = tmp_path / "cache"
    args = ["preprocess", "--data", str(corpus), "--out", str(cache), "--workers", "0", "--quiet"]
    assert main([*args, "--word-vectors", str(corpus / "vectors.vec")]) == 0
    assert "2 clip(s) written" in capsys.readouterr().out
    assert (cache / "manifest.json").is_file()
