"""The error boundary of the ``cospeech`` command, checkpoints from untrusted places, and inputs.

Every case a user can cause ends in one line (``cospeech...: error: ...``), no traceback, exit 2
for an option, 1 for failed work, 130 for Ctrl-C; a checkpoint never runs code or imports a
module it names.
"""

from __future__ import annotations

import http.server
import os
import signal
import subprocess
import sys
import threading
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
import soundfile
import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cospeech import cli
from cospeech.atomic import atomic_path
from cospeech.checkpoint import load_checkpoint
from cospeech.cli.main import COMMANDS
from cospeech.data.cache import read_cached_clip
from cospeech.data.clip import load_audio
from cospeech.data.transcript import read_transcript
from cospeech.errors import AudioError, CheckpointError, InputFileError, TranscriptError
from cospeech.features.word_vectors import WordVectors
from cospeech.generate import Generator
from cospeech.motion import genea_skeleton, smooth_random_motion, write_bvh


class _Evil:
    """Pickles as a call that creates ``marker``: what a malicious checkpoint holds."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def _evil_checkpoint(path: Path, marker: Path) -> Path:
    torch.save({"state_dict": {}, "payload": _Evil(marker)}, path)
    return path


def _cospeech(*args: str, cwd: Path, **kwargs) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "cospeech.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
        **kwargs,
    )


def _one_line(stderr: str, start: str = "cospeech") -> str:
    """The last stderr line, checked to be cospeech's own error with no traceback above."""
    assert "Traceback" not in stderr, stderr
    line = stderr.strip().splitlines()[-1]
    assert line.startswith(start) and ": error: " in line, stderr
    return line


# --- checkpoints from untrusted places --------------------------------------------------------


def test_a_malicious_checkpoint_served_over_http_runs_nothing(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("TORCH_HOME", str(tmp_path / "torch"))
    marker = tmp_path / "marker"
    served = tmp_path / "site"
    served.mkdir()
    _evil_checkpoint(served / "evil.ckpt", marker)
    requests: list[str] = []

    class Handler(http.server.SimpleHTTPRequestHandler):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, directory=str(served), **kwargs)

        def log_message(self, *args):
            requests.append(self.path)

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    url = f"http://127.0.0.1:{server.server_address[1]}/evil.ckpt"
    try:
        # The hole this closes: Lightning's own loader runs the payload of such a URL.
        from lightning.fabric.utilities.cloud_io import _load

        _load(url, map_location="cpu")  # downloads into $TORCH_HOME, then unpickles
        assert marker.exists(), "the test's checkpoint must be malicious"
        marker.unlink()
        requests.clear()
        out = _cospeech("validate", "--config", "tiny", "--ckpt_path", url, cwd=tmp_path)
        assert out.returncode == 2, out.stderr
        line = _one_line(out.stderr, "cospeech validate")
        assert "is a URL; cospeech reads checkpoints from local files only" in line
        for command in ("fit", "test", "predict"):  # in this process: the same code, quicker
            assert cli.main([command, "--config", "tiny", "--ckpt_path", url]) == 2
            assert "is a URL" in _one_line(capsys.readouterr().err, f"cospeech {command}")
        out = _cospeech(
            "generate", "--checkpoint", url, "--wav", "a.wav", "-o", "a.bvh", cwd=tmp_path
        )
        assert out.returncode == 2 and "is a URL" in _one_line(out.stderr)
    finally:
        server.shutdown()
    assert not marker.exists()
    assert requests == []  # refused before any request: nothing fetched, nothing to race


def test_a_malicious_local_checkpoint_is_refused_by_every_command(tmp_path, capsys):
    marker = tmp_path / "marker"
    evil = _evil_checkpoint(tmp_path / "evil.ckpt", marker)
    for command in ("validate", "fit"):
        assert cli.main([command, "--config", "tiny", "--ckpt_path", str(evil)]) == 1
        line = _one_line(capsys.readouterr().err)
        assert "refused: the file holds pickled objects" in line
    assert cli.main(["generate", "--checkpoint", str(evil), "--wav", str(evil), "-o", "x"]) == 1
    assert "refused" in _one_line(capsys.readouterr().err)
    assert not marker.exists()


@pytest.mark.parametrize(
    "hyper_parameters, field",
    [
        ({"network": {"class_path": "this.Zen", "init_args": {}}}, "network.class_path"),
        (
            {"network": {"class_path": "tacotron2", "init_args": {"attention": "this.s"}}},
            "network.init_args.attention",
        ),
        ({"_class_path": "this.Module", "lr": 0.1}, "_class_path"),
        ({"loss": {"x": {"class_path": "subprocess.Popen"}}}, "loss.x.class_path"),
    ],
)
def test_checkpoint_names_are_checked_before_anything_is_imported(
    tmp_path, hyper_parameters, field
):
    ckpt = tmp_path / "names.ckpt"
    torch.save({"state_dict": {}, "hyper_parameters": hyper_parameters}, ckpt)
    # `this` prints the Zen of Python when imported: a subprocess shows whether it was.
    out = _cospeech("validate", "--config", "tiny", "--ckpt_path", str(ckpt), cwd=tmp_path)
    assert out.returncode == 1
    line = _one_line(out.stderr, "cospeech validate")
    assert f"hyper_parameters.{field}" in line and "is not registered" in line
    assert "nothing was imported" in line
    assert "Beautiful is better than ugly" not in out.stdout + out.stderr
    with pytest.raises(CheckpointError):
        Generator.from_checkpoint(ckpt)
    assert "this" not in sys.modules


@pytest.mark.parametrize(
    "content, expected",
    [
        (b"", "empty file, not a checkpoint"),
        (b"hello, I am not a checkpoint", "not a torch checkpoint, or damaged"),
        (None, "not a torch checkpoint, or damaged"),  # a real one, cut short
    ],
)
def test_bad_ckpt_path_files_end_in_one_line(tmp_path, capsys, small_checkpoint, content, expected):
    bad = tmp_path / "bad.ckpt"
    bad.write_bytes(small_checkpoint.read_bytes()[:5000] if content is None else content)
    for command in ("validate", "fit", "test"):
        assert cli.main([command, "--config", "tiny", "--ckpt_path", str(bad)]) == 1
        assert expected in _one_line(capsys.readouterr().err)
    with pytest.raises(CheckpointError, match=expected):
        load_checkpoint(bad)


def test_an_explicit_option_a_checkpoint_would_replace_is_an_error(
    tmp_path, capsys, cache, small_checkpoint
):
    base = ["fit", "--config", "tiny", "--data.cache", str(cache), "--ckpt_path"]
    base += [str(small_checkpoint), "--trainer.default_root_dir", str(tmp_path)]
    assert cli.main([*base, "--model.lr", "0.5"]) == 2
    line = _one_line(capsys.readouterr().err)
    assert "--model.lr 0.5" in line and "model.lr 0.003" in line and "drop the option" in line
    assert cli.main([*base, "--model.network.attention.init_args.window", "7"]) == 2
    line = _one_line(capsys.readouterr().err)
    assert "model.network.attention.window 30" in line
    # A value that agrees with the checkpoint is no conflict; a recipe value it replaces warns.
    recipe = tmp_path / "other.yaml"
    recipe.write_text("model:\n  weight_decay: 0.5\n")
    args = [*base, "--config", str(recipe), "--model.lr", "0.003", "--trainer.max_steps", "3"]
    args += ["--trainer.enable_progress_bar", "false"]
    assert cli.main(args) == 0
    err = capsys.readouterr().err
    assert "warning: model.weight_decay: the checkpoint's 1e-06 replaces the config's 0.5" in err


def test_weights_only_is_not_an_option(capsys):
    assert cli.main(["validate", "--config", "tiny", "--weights_only", "false"]) == 2
    assert "unrecognized arguments: --weights_only" in _one_line(capsys.readouterr().err).lower()


# --- interrupted work --------------------------------------------------------------------------


def _stop_fit_midway(tmp_path: Path, cache: Path, signum: int, module: str) -> tuple[int, str]:
    """Starts `fit` of the tiny recipe, sends ``signum`` once it trains; (exit code, stderr)."""
    args = [sys.executable, "-X", "faulthandler", "-m", module, "fit", "--config", "tiny"]
    args += ["--data.cache", str(cache), "--trainer.max_steps", "100000"]
    args += ["--trainer.default_root_dir", str(tmp_path), "--trainer.enable_progress_bar", "false"]
    proc = subprocess.Popen(args, stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not list(tmp_path.glob("**/metrics.csv")) and time.monotonic() < deadline:
        time.sleep(0.5)  # the logger's file appears once training runs
    time.sleep(2)
    proc.send_signal(signum)
    try:
        _, err = proc.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGABRT)  # faulthandler: every thread's stack, to see where
        _, err = proc.communicate(timeout=60)
        pytest.fail(f"fit did not end within 120 s of signal {signum}:\n{err}")
    return proc.returncode, err


def test_ctrl_c_in_fit_saves_the_last_step_and_exits_130(tmp_path, cache):
    code, err = _stop_fit_midway(tmp_path, cache, signal.SIGINT, "cospeech.cli")
    assert code == 130, err
    assert "Traceback" not in err and err.strip().splitlines()[-1] == "cospeech fit: interrupted"
    assert list(tmp_path.glob("**/last.ckpt"))


def test_ctrl_c_in_fit_in_process_leaves_ctrl_c_working(tmp_path, capsys, monkeypatch, cache):
    # Lightning ignores SIGINT while it shuts an interrupted fit down; a program calling main()
    # (and what it starts next: ignored signals are inherited) must still stop on Ctrl-C.
    from cospeech.lit.module import GestureModule

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(GestureModule, "training_step", interrupted)
    before = signal.getsignal(signal.SIGINT)
    args = ["fit", "--config", "tiny", "--data.cache", str(cache), "--trainer.max_steps", "5"]
    args += ["--trainer.default_root_dir", str(tmp_path), "--trainer.enable_progress_bar", "false"]
    assert cli.main(args) == 130
    assert capsys.readouterr().err.strip().splitlines()[-1] == "cospeech fit: interrupted"
    assert signal.getsignal(signal.SIGINT) is before is signal.default_int_handler


def test_main_from_another_thread_leaves_the_signals_alone(capsys):
    codes = []
    worker = threading.Thread(target=lambda: codes.append(cli.main(["list", "recipes"])))
    worker.start()
    worker.join()
    assert codes == [0] and "tiny" in capsys.readouterr().out
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL


def test_ctrl_c_in_generate_says_interrupted(tmp_path, capsys, monkeypatch, small_checkpoint):
    wav = tmp_path / "a.wav"
    soundfile.write(wav, np.zeros(44100, dtype=np.float32), 44100)

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(Generator, "generate_many", interrupted)
    out = tmp_path / "a.bvh"
    argv = ["generate", "--checkpoint", str(small_checkpoint), "--wav", str(wav), "-o", str(out)]
    assert cli.main(argv) == 130
    assert capsys.readouterr().err.strip() == "cospeech: interrupted"
    assert not out.exists() and not list(tmp_path.glob(".a.bvh*"))


def test_sigterm_in_fit_saves_the_last_step_and_exits_143(tmp_path, cache):
    # As `timeout -s TERM`, a scheduler or `docker stop` ends it: Lightning stops after the step.
    code, err = _stop_fit_midway(tmp_path, cache, signal.SIGTERM, "cospeech")
    assert code == 143, err
    lines = err.strip().splitlines()
    assert "Traceback" not in err and lines[-1] == "cospeech fit: terminated (SIGTERM)"
    (saved,) = [x for x in lines if x.startswith("saved step ")]
    step = int(saved.split()[2].rstrip(":"))
    (last,) = tmp_path.glob("**/last.ckpt")
    assert saved.endswith(str(last)) and step > 0
    assert torch.load(last, weights_only=True)["global_step"] == step


def test_sigterm_in_generate_exits_143(tmp_path, capsys, monkeypatch, small_checkpoint):
    wav = tmp_path / "a.wav"
    soundfile.write(wav, np.zeros(44100, dtype=np.float32), 44100)

    def terminated(*args, **kwargs):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(30)  # the handler raises in here
        raise AssertionError("SIGTERM did not end the command")

    # main() takes SIGTERM only when nobody else has: it must be free, or this would kill pytest.
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL
    monkeypatch.setattr(Generator, "generate_many", terminated)
    out = tmp_path / "a.bvh"
    argv = ["generate", "--checkpoint", str(small_checkpoint), "--wav", str(wav), "-o", str(out)]
    assert cli.main(argv) == 143
    assert capsys.readouterr().err.strip().splitlines()[-1] == "cospeech: terminated (SIGTERM)"
    assert not out.exists() and signal.getsignal(signal.SIGTERM) == signal.SIG_DFL


def test_python_m_cospeech_and_the_recipe_list(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "cospeech", "list", "recipes"], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    lines = dict(line.split(None, 1) for line in done.stdout.strip().splitlines())
    assert set(lines) >= {"tiny", "genea2022_fsh", "genea2022_usk", "genea2023_dyadic"}
    assert lines["genea2022_fsh"].startswith("GENEA Challenge 2022, full body")
    assert all(text.endswith(".") for text in lines.values())  # a whole first sentence


# --- outputs -------------------------------------------------------------------------------


def test_outputs_are_checked_before_the_work(tmp_path, capsys, monkeypatch, small_checkpoint):
    wav = tmp_path / "a.wav"
    soundfile.write(wav, np.zeros(44100, dtype=np.float32), 44100)
    a_file = tmp_path / "file"
    a_file.write_text("x")

    def never(*args, **kwargs):
        raise AssertionError("the work started before its output was checked")

    monkeypatch.setattr(Generator, "from_checkpoint", never)
    generate = ["generate", "--checkpoint", str(small_checkpoint), "--wav", str(wav), "-o"]
    cases = {
        str(tmp_path / "missing" / "a.bvh"): "does not exist",
        str(a_file / "a.bvh"): "is not a folder",
        "/proc/a.bvh": "cannot write in this folder",  # read-only, even for root
    }
    for out, expected in cases.items():
        assert cli.main([*generate, out]) == 1
        assert expected in _one_line(capsys.readouterr().err)
    assert cli.main([*generate[:-1], "--wav", str(tmp_path), "-o", str(a_file)]) == 1
    assert "is a file; expected a folder" in _one_line(capsys.readouterr().err)


def test_a_full_disk_is_reported_with_the_path(tmp_path):
    # RLIMIT_FSIZE makes writes past 64 KiB fail with EFBIG ("File too large"), as a full disk.
    def small_files():
        import resource

        resource.setrlimit(resource.RLIMIT_FSIZE, (65536, 65536))

    out = _cospeech(
        "synthetic", "--out", "corpus", "--train", "1", "--val", "0", "--test", "0",
        cwd=tmp_path, preexec_fn=small_files,
    )  # fmt: skip
    assert out.returncode == 1
    line = _one_line(out.stderr)
    assert "corpus/trn/" in line and "File too large" in line
    assert not list(tmp_path.glob("corpus/**/.*.tmp*"))  # no temporary file left


def test_files_get_the_umask_mode_and_keep_an_existing_one(tmp_path):
    old = os.umask(0o022)
    try:
        bvh = tmp_path / "a.bvh"
        write_bvh(smooth_random_motion(genea_skeleton(), 5), bvh)
        assert bvh.stat().st_mode & 0o777 == 0o644
        bvh.chmod(0o640)
        write_bvh(smooth_random_motion(genea_skeleton(), 5), bvh)
        assert bvh.stat().st_mode & 0o777 == 0o640
        os.umask(0o077)
        with atomic_path(tmp_path / "b.txt") as tmp:
            tmp.write_text("b")
        assert (tmp_path / "b.txt").stat().st_mode & 0o777 == 0o600
    finally:
        os.umask(old)


# --- inputs, at the edge where they enter ----------------------------------------------------


def test_audio_with_non_finite_samples(tmp_path, capsys, small_checkpoint):
    wav = tmp_path / "nan.wav"
    audio = np.zeros(44100, dtype=np.float32)
    audio[22050] = np.nan
    soundfile.write(wav, audio, 44100, subtype="FLOAT")
    with pytest.raises(AudioError, match=r"1 sample\(s\) are not finite .* at 0.500 s"):
        load_audio(wav)
    out = tmp_path / "a.bvh"
    argv = ["generate", "--checkpoint", str(small_checkpoint), "--wav", str(wav), "-o", str(out)]
    assert cli.main(argv) == 1
    assert "nan.wav: 1 sample(s) are not finite" in _one_line(capsys.readouterr().err)


def test_transcript_times_within_bounds(tmp_path, capsys, small_checkpoint):
    tsv = tmp_path / "a.tsv"
    tsv.write_text("0.0\t0.5\thello\n1e308\t1e308\tworld\n")
    with pytest.raises(
        TranscriptError, match=r"a.tsv, line 2: start time '1e308' is past 1e\+06 s"
    ):
        read_transcript(tsv)
    tsv.write_text("0.0\t0.5\thello\n50\t51\tworld\n")  # a 1 s clip: another clip's words?
    wav = tmp_path / "a.wav"
    soundfile.write(wav, np.zeros(44100, dtype=np.float32), 44100)
    out = tmp_path / "a.bvh"
    argv = ["generate", "--checkpoint", str(small_checkpoint), "--wav", str(wav), "--tsv"]
    assert cli.main([*argv, str(tsv), "-o", str(out)]) == 1
    line = _one_line(capsys.readouterr().err)
    assert "a.tsv: word 2 ('world') starts at 50 s, after the end of the audio" in line


def test_word_vector_header_is_checked_before_allocating(tmp_path):
    vec = tmp_path / "v.vec"
    vec.write_text("1000000000 300\nhello " + " ".join(["0.1"] * 300) + "\n")
    started = time.monotonic()
    with pytest.raises(InputFileError, match="claims 1000000000 words of 300 values"):
        WordVectors.load(vec)
    assert time.monotonic() - started < 5  # refused from the header, not after a 1 TiB try
    vec.write_text("two words\nhello 0.1\n")
    with pytest.raises(InputFileError, match="line 1: expected the header"):
        WordVectors.load(vec)


def test_cached_arrays_never_unpickle(tmp_path):
    bad = tmp_path / "clip.npz"
    np.savez(bad, features=np.array([{"a": 1}], dtype=object))
    with pytest.raises(InputFileError, match="holds pickled objects"):
        read_cached_clip(bad)
    np.savez(bad, features=np.zeros(3))
    with pytest.raises(InputFileError, match="expected a 2-d float array"):
        read_cached_clip(bad)
    bad.write_bytes(b"PK\x03\x04 cut")
    with pytest.raises(InputFileError, match="not a readable cache file"):
        read_cached_clip(bad)
    assert zipfile.is_zipfile(bad) is False


# --- bad values of every command's options --------------------------------------------------

_BAD_OPTIONS = [
    (["demo", "--steps", "0"], "--steps: expected a whole number from 1 to"),
    (["generate", "--checkpoint", "c", "-o", "o", "--batch-size", "0"], "--batch-size"),
    (["generate", "--checkpoint", "c", "-o", "o", "--speaker", "-1"], "--speaker"),
    (["generate", "--checkpoint", "c", "-o", "o", "--seed", "-5"], "--seed"),
    (["generate", "--checkpoint", "c", "-o", "o", "--device", "gpu9"], "not a torch device"),
    (["generate", "--checkpoint", "c", "-o", "o", "--device", "cuda:3"], "CUDA device"),
    (["generate", "--checkpoint", "c", "-o", "o", "--quantize", "int4"], "invalid choice"),
    (["generate", "--wav", "a.wav"], "the following arguments are required"),
    (["evaluate", "--generated", "g", "--natural", "n", "--bin-width", "0"], "--bin-width"),
    (["evaluate", "--generated", "g", "--natural", "n", "--max-speed", "nan"], "--max-speed"),
    (["evaluate", "--generated", "g", "--natural", "n", "--bin-width", "1e-9"], "speed bins"),
    (["evaluate", "--generated", "g", "--natural", "n", "--max-speed", "1"], "expected 2 to"),
    (["evaluate", "--generated", "g", "--natural", "n", "--joints", "legs"], "invalid choice"),
    (
        ["evaluate", "--generated", "g", "--natural", "n", "--protocol=genea2022", "--bin-width=1"],
        "--bin-width: the genea2022 protocol fixes its histograms",
    ),
    (["evaluate", "--generated", "g", "--natural", "n", "--protocol", "x"], "invalid choice"),
    (["evaluate", "train-fgd", "--natural", "n", "-o", "f.pt", "--window", "1"], "--window"),
    (["evaluate", "train-fgd", "--natural", "n", "-o", "f.pt", "--steps", "-2"], "--steps"),
    (["evaluate", "train-fgd", "--natural", "n", "-o", "f.pt", "--lr", "0"], "--lr"),
    (["evaluate", "train-fgd", "--natural", "n", "-o", "f.pt", "--batch-size", "x"], "whole"),
    (["render", "a.bvh", "-o", "a.png", "--frames", "0"], "--frames"),
    (["render", "a.bvh", "-o", "a.png", "--panel", "100000"], "--panel"),
    (["render", "a.bvh", "-o", "a.png", "--gif-fps", "-1"], "--gif-fps"),
    (["render", "a.bvh", "-o", "a.png", "--start", "inf"], "--start"),
    (["render", "a.bvh", "-o", "a.png", "--views", "back"], "invalid choice"),
    (["render", "a.bvh", "-o", "a.avi"], "expected a .png, .gif, .mp4 file"),
    (["preprocess", "--data", "d", "--out", "c", "--workers", "-1"], "--workers"),
    (["preprocess", "--data", "d", "--out", "c", "--max-mismatch", "-1"], "--max-mismatch"),
    (["synthetic", "--out", "s", "--seconds", "0"], "--seconds"),
    (["synthetic", "--out", "s", "--seconds", "1e12"], "--seconds"),
    (["synthetic", "--out", "s", "--speakers", "0"], "--speakers"),
    (["synthetic", "--out", "s", "--train", "-1"], "--train"),
    (["list", "things"], "invalid choice"),
    (["nonsense"], "invalid choice"),
    (["--import"], "--import: expected a module name"),
    (["fit", "--config", "tiny", "--model.lr", "fast"], "model.lr: expected float"),
    (["fit", "--config", "tiny", "--data.batch_size", "0"], "data.batch_size"),
    (["fit", "--config", "tiny", "--trainer.max_steps", "many"], "trainer.max_steps"),
]


@pytest.mark.parametrize("argv, expected", _BAD_OPTIONS, ids=[" ".join(a) for a, _ in _BAD_OPTIONS])
def test_a_bad_option_is_one_line_and_exit_2(tmp_path, monkeypatch, capsys, argv, expected):
    monkeypatch.chdir(tmp_path)
    assert cli.main(argv) == 2
    assert expected in _one_line(capsys.readouterr().err)


_VALUES = st.one_of(
    st.integers(-(10**20), 10**20).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(str),
    st.sampled_from(["", "-", "--", "0", "-0", "1e308", "nan", "inf", "x", "cuda", "a.bvh"]),
    st.text(max_size=12),
)
_OPTIONS = {
    "demo": ["--steps", "--out"],
    "generate": ["--speaker", "--speaker-id", "--batch-size", "--seed", "--split", "--device"],
    "evaluate": ["--bin-width", "--max-speed", "--joints", "--protocol", "--out"],
    "render": ["--start", "--duration", "--panel", "--frames", "--gif-fps", "--views"],
    "preprocess": ["--workers", "--max-mismatch", "--splits", "--recipe"],
    "synthetic": ["--train", "--val", "--test", "--seconds", "--speakers", "--seed"],
    "list": [],
}
_REQUIRED = {
    "generate": ["--checkpoint", "c.ckpt", "-o", "out"],
    "evaluate": ["--generated", "g", "--natural", "n"],
    "render": ["a.bvh", "-o", "a.png"],
    "preprocess": ["--data", "d", "--out", "c"],
    "synthetic": ["--out", "s"],
}


@st.composite
def _command_lines(draw):
    command = draw(st.sampled_from(sorted(_OPTIONS)))
    argv = [command, *draw(st.sampled_from([_REQUIRED.get(command, []), []]))]
    for option in draw(st.lists(st.sampled_from(_OPTIONS[command] or ["--x"]), max_size=4)):
        argv += [option, draw(_VALUES)]
    if draw(st.booleans()):
        argv.insert(draw(st.integers(0, len(argv))), draw(_VALUES))
    return argv


def _recorder(ran: list[object], name: str):
    """A command handler that only records that it ran."""

    def handler(args) -> int:
        ran.append(name)
        return 0

    return handler


@settings(
    max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(argv=_command_lines())
def test_the_parser_never_lets_a_traceback_out(argv, capsys, monkeypatch, tmp_path):
    """Generated command lines: parsed and checked, or refused in one line; never a traceback.

    The commands themselves are replaced by a recorder (what they do is tested elsewhere).
    """
    monkeypatch.chdir(tmp_path)
    ran: list[object] = []
    for module in COMMANDS:
        for name in ("run", "run_train_fgd"):
            if hasattr(module, name):
                monkeypatch.setattr(module, name, _recorder(ran, f"{module.__name__}.{name}"))
    try:
        status = cli.main(argv)
    except SystemExit as exc:  # --help and --version exit 0 through argparse
        assert exc.code == 0, argv
        return
    captured = capsys.readouterr()
    assert status in (0, 2), (argv, captured.err)
    if status == 2:
        assert not ran
        _one_line(captured.err)
        assert len(captured.err.strip().splitlines()) == 1, captured.err
