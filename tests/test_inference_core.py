"""The inference core: a checkpoint read once into one object, one codec for every backend."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from cospeech.errors import CheckpointError, GenerationError
from cospeech.generate import Generator, dataset_inputs
from cospeech.inference import InferenceCheckpoint, MotionCodec


@pytest.fixture(scope="module")
def read(small_checkpoint):
    return InferenceCheckpoint.read(small_checkpoint)


def test_the_checkpoint_is_read_into_plain_checked_fields(read, small_checkpoint):
    assert read.source == str(small_checkpoint)
    assert read.network["class_path"] == "tacotron2"
    assert all(isinstance(v, torch.Tensor) for v in read.state.values())
    assert not any(k.startswith("model.") for k in read.state)
    assert (read.sample_rate, read.fps, read.smoothing) == (44100, 30.0, (9, 3))
    codec = read.codec()
    assert isinstance(codec, MotionCodec) and codec.out_dim == 78 and codec.in_dim == 427
    assert read.codec(smoothing=None).smoothing is None


def test_a_generator_of_the_read_checkpoint_is_from_checkpoints(read, small_checkpoint, corpus):
    item = dataset_inputs(corpus, "val")[0][0]
    ours = Generator.from_inference(read, prenet_dropout=False).generate_many([item])[0]
    theirs = Generator.from_checkpoint(small_checkpoint, prenet_dropout=False)
    np.testing.assert_array_equal(ours.channels, theirs.generate_many([item])[0].channels)
    # The generator's parts are its codec's.
    assert theirs.representation is theirs.codec.representation


def test_the_codec_refuses_non_finite_output_and_undoes_motion_statistics(read):
    codec = read.codec()
    bad = np.zeros((10, codec.out_dim))
    bad[3, 5] = np.inf
    with pytest.raises(GenerationError, match="clip 'x': the model's output is not finite"):
        codec.to_motion(bad, "x")
    scaled = MotionCodec(
        codec.pipeline, codec.stats, codec.representation,
        motion_mean=np.full(codec.out_dim, 2.0), motion_std=np.full(codec.out_dim, 3.0),
    )  # fmt: skip
    np.testing.assert_array_equal(scaled.unnormalized(np.ones((2, codec.out_dim))), 5.0)


def test_a_field_of_the_wrong_kind_is_named(small_checkpoint):
    contents = torch.load(small_checkpoint, weights_only=True)
    contents["cospeech"]["sample_rate"] = "fast"
    with pytest.raises(CheckpointError, match="sample_rate: expected an audio rate in Hz"):
        InferenceCheckpoint.from_contents(contents, "x.ckpt")
    contents = torch.load(small_checkpoint, weights_only=True)
    contents["hyper_parameters"]["smoothing"] = [9]
    with pytest.raises(CheckpointError, match=r"hyper_parameters\.smoothing: expected"):
        InferenceCheckpoint.from_contents(contents, "x.ckpt")


def test_the_network_runs_under_no_grad_whatever_the_family_does(read, corpus):
    """A family need not disable gradients itself: the generator does (a plugin's too)."""
    generator = Generator.from_inference(read, prenet_dropout=False)
    seen = []
    original = generator.model.generate

    def recording(*args, **kwargs):
        seen.append(torch.is_grad_enabled())
        return original(*args, **kwargs)

    generator.model.generate = recording
    generator.generate_many([dataset_inputs(corpus, "val")[0][0]])
    assert seen == [False]
