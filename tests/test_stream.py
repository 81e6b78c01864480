"""Streaming generation: `Generator.stream` and `cospeech stream` give the whole clip's motion."""

import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from cospeech.errors import BVHError
from cospeech.generate import Generator, dataset_inputs
from cospeech.motion import parse_bvh, read_bvh
from cospeech.motion.bvh_stream import BVHStreamWriter

RATE = 44100


@pytest.fixture(scope="module")
def live(corpus, realtime_checkpoint):
    """(a held-out clip, a generator of tiny_realtime after 2 steps, its input, the checkpoint)."""
    generator = Generator.from_checkpoint(realtime_checkpoint)
    item = dataset_inputs(corpus, "val")[0][0]
    return generator.clip(item), generator, item, realtime_checkpoint


@pytest.mark.parametrize("chunk", ["10ms", "100ms", "random"])
def test_generator_stream_equals_generate(live, chunk):
    clip, generator, _, _ = live
    whole = generator.generate(clip)
    if chunk == "random":
        cuts = np.cumsum(np.random.default_rng(1).integers(1, 9000, size=400))
    else:
        size = {"10ms": RATE // 100, "100ms": RATE // 10}[chunk]
        cuts = np.arange(size, len(clip.audio), size)
    chunks = np.split(clip.audio, cuts[cuts < len(clip.audio)])
    pieces = list(generator.stream(chunks, speaker=clip.speaker))
    assert all(p.n_frames for p in pieces[:-1])  # only frames that were decided come out
    streamed = np.concatenate([p.channels for p in pieces])
    assert streamed.shape == whole.channels.shape
    np.testing.assert_allclose(streamed, whole.channels, atol=1e-3, rtol=0)


def test_a_stream_says_what_it_waits_for(live):
    _, generator, _, _ = live
    stream = generator.open_stream(0)
    # The frame rule's 33 ms, the encoder's one frame; the attention reads none ahead.
    assert stream.lookahead_seconds == pytest.approx(2 / 30, abs=1e-4)


def test_smoothing_streams_too(live):
    clip, g, _, _ = live
    smoothed = Generator(
        g.model, g.pipeline, g.stats, g.representation, g.motion_mean, g.motion_std,
        smoothing=(9, 3), sample_rate=g.sample_rate,
    )  # fmt: skip
    whole = smoothed.generate(clip)
    chunks = np.array_split(clip.audio, 150)
    streamed = np.concatenate([p.channels for p in smoothed.stream(chunks, clip.speaker)])
    np.testing.assert_allclose(streamed, whole.channels, atol=1e-3, rtol=0)
    assert smoothed.open_stream(0).lookahead_seconds == pytest.approx(6 / 30, abs=1e-4)


def run_cli(*args, **kwargs):
    kwargs.setdefault("stdout", subprocess.PIPE)
    return subprocess.run(
        [sys.executable, "-m", "cospeech", *map(str, args)],
        stderr=subprocess.PIPE, timeout=300, **kwargs,
    )  # fmt: skip


def test_cli_streams_a_wav_to_a_file_as_generate_writes_it(live, tmp_path):
    _, _, item, ckpt = live
    done = run_cli("stream", "--checkpoint", ckpt, "--wav", item.wav, "--speaker", item.speaker,
                   "-o", tmp_path / "s.bvh")  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert b"algorithmic latency 167 ms" in done.stderr
    run_cli("generate", "--checkpoint", ckpt, "--wav", item.wav, "--speaker", item.speaker,
            "-o", tmp_path / "g.bvh", check=True)  # fmt: skip
    streamed, generated = read_bvh(tmp_path / "s.bvh"), read_bvh(tmp_path / "g.bvh")
    assert streamed.n_frames == generated.n_frames == 599
    np.testing.assert_allclose(streamed.channels, generated.channels, atol=2e-3, rtol=0)


def test_cli_pipes_pcm_in_and_bvh_frames_out(live, tmp_path):
    clip, generator, item, ckpt = live
    pcm = (np.clip(clip.audio, -1, 32767 / 32768) * 32768).astype("<i2").tobytes()
    piped = run_cli("stream", "--checkpoint", ckpt, "--speaker", item.speaker, "--quiet",
                    input=pcm)  # fmt: skip
    assert piped.returncode == 0 and not piped.stderr, piped.stderr
    text = piped.stdout.decode()
    # A pipe gets the header without its Frames line, then a line per frame.
    assert "Frames:" not in text
    head, frames = text.split("Frame Time:", 1)
    n = frames.count("\n") - 1
    motion = parse_bvh(f"{head}Frames: {n}\nFrame Time:{frames}")
    expected = generator.generate(
        type(clip)(np.frombuffer(pcm, "<i2") / 32768.0, RATE, speaker=clip.speaker)
    )
    assert motion.n_frames == expected.n_frames
    np.testing.assert_allclose(motion.channels, expected.channels, atol=2e-3, rtol=0)
    # Standard output redirected to a file gets a BVH with its count.
    with open(tmp_path / "out.bvh", "wb") as out:
        done = run_cli("stream", "--checkpoint", ckpt, "--pcm", "f32le", "--quiet",
                       input=clip.audio.astype("<f4").tobytes(), stdout=out)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert read_bvh(tmp_path / "out.bvh").n_frames == expected.n_frames


def test_ctrl_c_ends_with_a_valid_bvh_of_the_frames_so_far(live, tmp_path):
    _, _, item, ckpt = live
    out = tmp_path / "live.bvh"
    child = subprocess.Popen(
        [sys.executable, "-m", "cospeech", "stream", "--checkpoint", str(ckpt), "--wav",
         str(item.wav), "--realtime", "-o", str(out)],
        stderr=subprocess.PIPE,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        growing = 0
        while time.monotonic() < deadline:  # until the file has its first frames
            time.sleep(0.1)
            try:  # (a read may fall between a write of frame lines and of their count)
                growing = read_bvh(out).n_frames if out.is_file() else 0
            except BVHError:
                continue
            if growing:
                break
        # While it streams, the file is a BVH of the frames so far.
        assert 0 < growing < 599
        time.sleep(2.0)  # two seconds of speech at real time
        child.send_signal(signal.SIGINT)
        _, err = child.communicate(timeout=60)
    finally:
        child.kill()
    assert child.returncode == 130, err
    motion = read_bvh(out)
    assert 0 < motion.n_frames < 599
    assert f"interrupted: wrote {motion.n_frames} frames".encode() in err


def test_cli_refusals_are_one_line(live, small_checkpoint, tmp_path, capsys):
    from cospeech.cli import main

    _, _, item, ckpt = live
    cases = [
        (["--checkpoint", ckpt, "--realtime"], 2, "--realtime paces a --wav file"),
        (["--checkpoint", ckpt, "--rate", "16000"], 2, "--rate 16000: the checkpoint's features"),
        (["--checkpoint", small_checkpoint, "--wav", item.wav], 1, "cannot stream"),
        (["--checkpoint", ckpt, "--wav", item.wav, "--speaker", 99], 2, "knows 17 speakers"),
        (["--checkpoint", ckpt, "--chunk-ms", "0"], 2, "--chunk-ms"),
        (["--checkpoint", ckpt, "--wav", item.wav, "--rate", "44100"], 2, "a --wav file names"),
        (["--checkpoint", ckpt, "--wav", tmp_path / "none.wav"], 1, "none.wav: file not found"),
    ]
    for args, code, message in cases:  # the command's own entry point, in this process
        assert main(["stream", *map(str, args)]) == code, args
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and message in lines[0], lines
    # Standard input that ends at once, through the installed command.
    done = run_cli(
        "stream", "--checkpoint", ckpt, "-o", tmp_path / "empty.bvh", "--quiet", input=b""
    )
    lines = done.stderr.decode().strip().splitlines()
    assert done.returncode == 1 and len(lines) == 1 and "too short for one" in lines[0], lines
    assert not (tmp_path / "empty.bvh").exists()  # a stream that failed leaves no header behind


def test_bvh_stream_writer_file_is_valid_after_every_write(live, tmp_path):
    _, generator, _, _ = live
    skeleton = generator.representation.skeleton
    rng = np.random.default_rng(0)
    frames = rng.normal(size=(12, skeleton.n_channels))
    path = tmp_path / "w.bvh"
    with open(path, "wb") as f:
        writer = BVHStreamWriter(f, skeleton, 1 / 30)
        assert read_bvh(path).n_frames == 0
        for lo, hi in [(0, 1), (1, 1), (1, 5), (5, 12)]:
            writer.write(frames[lo:hi])
            motion = read_bvh(path)
            assert motion.n_frames == hi
            np.testing.assert_allclose(motion.channels, frames[:hi], atol=1e-6)


def python_blocks(page):
    from pathlib import Path

    text = (Path(__file__).parents[1] / "docs" / page).read_text(encoding="utf-8")
    return [block.split("```")[0] for block in text.split("```python\n")[1:]]


def test_the_avatar_pages_streaming_snippet_runs(live, monkeypatch, tmp_path):
    clip, _, _, ckpt = live
    played = []

    class Avatar:
        def play(self, channels):
            played.append(channels)

    code = python_blocks("avatars.md")[0].replace('"last.ckpt"', repr(str(ckpt)))
    chunks = np.array_split(clip.audio, 200)
    exec(code, {"microphone_chunks": lambda: iter(chunks), "avatar": Avatar()})
    assert sum(len(p) for p in played) == clip.n_frames


@pytest.fixture(scope="module")
def mixamo(tmp_path_factory):
    from cospeech.motion.retarget.examples import write_example_character

    path = tmp_path_factory.mktemp("character") / "mixamo.bvh"
    write_example_character("mixamo", path, fps=24.0)
    return path


def test_generation_and_streams_end_on_the_character(live, mixamo):
    from cospeech.motion.retarget import Character, Retargeter

    clip, generator, _, ckpt = live
    whole = generator.generate(clip)
    on = Generator.from_checkpoint(ckpt, character=mixamo)
    generated = on.generate(clip)
    character = Character.read(mixamo)
    assert generated.skeleton == character.skeleton and generated.fps == pytest.approx(24.0)
    expected = Retargeter(whole.skeleton, character)(whole)
    np.testing.assert_allclose(generated.channels, expected.channels, atol=1e-9)
    # A stream puts each decided frame on the character, at the model's rate.
    pieces = list(on.stream(np.array_split(clip.audio, 60), clip.speaker))
    streamed = np.concatenate([p.channels for p in pieces])
    assert pieces[0].skeleton == character.skeleton
    at_model_rate = Retargeter(whole.skeleton, character, fps=0)(whole)
    np.testing.assert_allclose(
        joint_positions_of(pieces, character.skeleton),
        joint_positions_of([at_model_rate], character.skeleton),
        atol=5e-2,  # the stream's float32 features against the whole clip's, as above
    )
    assert streamed.shape == at_model_rate.channels.shape


def joint_positions_of(pieces, skeleton):
    from cospeech.motion import Motion
    from cospeech.motion.kinematics import joint_positions

    return joint_positions(Motion(skeleton, np.concatenate([p.channels for p in pieces])))


def test_the_commands_take_a_character(live, mixamo, tmp_path, capsys):
    from cospeech.cli import main

    _, _, item, ckpt = live
    done = run_cli("generate", "--checkpoint", ckpt, "--wav", item.wav, "--speaker", item.speaker,
                   "--character", mixamo, "-o", tmp_path / "g.bvh")  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert b"52 of 63 joints follow the source" in done.stderr
    generated = read_bvh(tmp_path / "g.bvh")
    assert generated.skeleton.n_joints == 63 and generated.fps == pytest.approx(24.0)
    argv = [
        "stream",
        "--checkpoint",
        str(ckpt),
        "--wav",
        str(item.wav),
        "--speaker",
        str(item.speaker),
        "--character",
        str(mixamo),
        "-o",
        str(tmp_path / "s.bvh"),
    ]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "mixamo.bvh is at 24 fps; a stream keeps the model's 30 fps" in err
    streamed = read_bvh(tmp_path / "s.bvh")
    assert streamed.skeleton.n_joints == 63 and streamed.n_frames == 599
    argv = ["generate", "--checkpoint", str(ckpt), "--wav", str(item.wav), "--character",
            str(mixamo), "-o", str(tmp_path / "g.npz")]  # fmt: skip
    assert main(argv) == 2
    assert "--character writes the character's BVH, not .npz" in capsys.readouterr().err
    assert main([*argv[:-1], str(tmp_path / "x.bvh"), "--map", str(tmp_path / "none.yaml")]) == 1
    assert "none.yaml: cannot read the map" in capsys.readouterr().err
    assert not (tmp_path / "x.bvh").exists()
