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
