"""A flow-family checkpoint through the same Generator and `cospeech generate` as Tacotron2."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from cospeech.cli import main
from cospeech.errors import GenerationOptionError
from cospeech.generate import GenerationInput, Generator
from cospeech.models import FlowGesture, Tacotron2Gesture
from cospeech.motion import read_bvh


@pytest.fixture(scope="module")
def clip(corpus):
    (wav,) = (corpus / "tst" / "wav").glob("*.wav")
    return GenerationInput(wav, speaker=0)


def cospeech(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "cospeech", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


def test_a_flow_checkpoint_generates_seeded_motion(flow_checkpoint, clip):
    generator = Generator.from_checkpoint(flow_checkpoint, options={"steps": 3})
    assert isinstance(generator.model, FlowGesture)
    first = generator.generate_many([clip])[0].channels
    assert np.isfinite(first).all()
    np.testing.assert_array_equal(generator.generate_many([clip])[0].channels, first)
    other = Generator.from_checkpoint(flow_checkpoint, seed=1, options={"steps": 3})
    assert np.abs(other.generate_many([clip])[0].channels - first).max() > 1e-3
    windowed = Generator.from_checkpoint(
        flow_checkpoint, options={"steps": 3, "window": 90, "overlap": 10, "solver": "midpoint"}
    )
    assert windowed.generate_many([clip])[0].n_frames == len(first)


def test_options_a_family_does_not_take_are_refused(flow_checkpoint, small_checkpoint):
    with pytest.raises(GenerationOptionError, match="the flow family does not take it"):
        Generator.from_checkpoint(flow_checkpoint, prenet_dropout=False)
    with pytest.raises(GenerationOptionError, match=r"overlap: expected 1 to .* seed_frames"):
        Generator.from_checkpoint(flow_checkpoint, options={"overlap": 10_000})
    with pytest.raises(GenerationOptionError, match="the tacotron2 family does not take it"):
        Generator.from_checkpoint(small_checkpoint, options={"guidance": 2.0})
    assert isinstance(Generator.from_checkpoint(small_checkpoint).model, Tacotron2Gesture)


def test_the_command_line_sets_the_sampler(flow_checkpoint, clip, tmp_path):
    done = cospeech(
        "generate", "--checkpoint", flow_checkpoint, "--wav", clip.wav, "-o", "a.bvh",
        "--steps", 2, "--guidance", 1.5, "--window", 300, "--overlap", 15, cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert abs(read_bvh(tmp_path / "a.bvh").n_frames - 600) <= 1  # the test clip: 20 s


@pytest.mark.parametrize(
    ("flow", "flag", "says"),
    [
        (True, ["--no-dropout"], "--no-dropout: generation option 'prenet_dropout'"),
        (True, ["--solver", "rk9"], "--solver: unknown ODE solver 'rk9'"),
        (True, ["--window", "10"], "--window: expected more frames than the overlap (15)"),
        (True, ["--overlap", "999"], "--overlap: expected 1 to the network's seed_frames (15)"),
        (False, ["--steps", "3"], "--steps: generation option 'steps': the tacotron2 family"),
        (True, ["--quantize", "int8"], "--quantize: the flow family has no quantised form"),
        (True, ["--guidance", "-1"], "argument --guidance: expected a number from 0 to 1000"),
    ],
)
def test_options_the_family_does_not_take_are_usage_errors(
    flow, flag, says, flow_checkpoint, small_checkpoint, clip, tmp_path, capsys
):
    checkpoint = flow_checkpoint if flow else small_checkpoint
    out = tmp_path / "b.bvh"
    code = main(
        ["generate", "--checkpoint", str(checkpoint), "--wav", str(clip.wav), "-o", str(out), *flag]
    )
    err = capsys.readouterr().err
    assert code == 2 and says in err, err
    assert len(err.strip().splitlines()) == 1, err
    assert not out.exists()
