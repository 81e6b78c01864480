"""The seed's small Tacotron2, loaded through models/tacotron2/reference.py, gives its numbers."""

from pathlib import Path

import numpy as np
import pytest
import torch

from cospeech.models import Tacotron2Gesture
from cospeech.models.tacotron2.reference import (
    ReferenceCheckpointError,
    SeedPaddingTacotron2Gesture,
    from_reference_checkpoint,
)

FIXTURE = Path(__file__).parent.parent / "fixtures" / "tacotron2_small_parity.npz"
SEED_POSTNET = FIXTURE.parent / "seed_padded_postnet.npz"


@pytest.fixture(scope="module")
def fixture():
    return dict(np.load(FIXTURE))


@pytest.fixture(scope="module")
def state(fixture):
    return {
        k.removeprefix("state_dict/"): torch.from_numpy(np.array(v))
        for k, v in fixture.items()
        if k.startswith("state_dict/")
    }


def load(state, model_class):
    # The fixture was recorded with every dropout off and BatchNorm in eval mode.
    return from_reference_checkpoint(
        {"state_dict": state},
        model_class=model_class,
        inference_prenet_dropout=False,
        p_attention_dropout=0.0,
        p_decoder_dropout=0.0,
    ).eval()


@pytest.fixture(scope="module")
def model(state):
    return load(state, SeedPaddingTacotron2Gesture)


@pytest.fixture(scope="module")
def default_model(state):
    return load(state, Tacotron2Gesture)


def channels_last(array):
    return torch.from_numpy(array).transpose(1, 2)


def test_sizes_are_read_from_the_weights(model):
    assert model.encoder.prenet.layers[0].in_features == 427
    assert model.decoder.projection.out_features == 78
    assert model.decoder.attention.window == 30


def test_teacher_forced_pass_matches(model, fixture):
    with torch.no_grad():
        out = model(
            channels_last(fixture["inputs"]),
            torch.from_numpy(fixture["lengths"]),
            channels_last(fixture["targets"]),
        )
    np.testing.assert_allclose(
        out.decoder.transpose(1, 2).numpy(), fixture["tf_decoder_out"], atol=1e-5
    )
    np.testing.assert_allclose(out.alignments.numpy(), fixture["tf_alignments"], atol=1e-5)
    # Outputs past item 1's length (70) are zero, as the seed's.
    assert not out.postnet[1, 70:].any() and not out.decoder[1, 70:].any()
    # The postnet of the padded batch, against the seed's code run on it (seed_padded_postnet.npz;
    # the parity fixture's own tf_postnet_out has the wrong shape, see tests/fixtures/README.md).
    # The seed's postnet reads the decoder's outputs past item 1's length: without that, its last
    # valid frames differed by up to 1.1.
    seed = np.load(SEED_POSTNET)
    np.testing.assert_allclose(
        out.decoder.transpose(1, 2).numpy(), seed["tf_decoder_out"], atol=1e-5
    )
    np.testing.assert_allclose(
        out.postnet.transpose(1, 2).numpy(), seed["tf_postnet_out"], atol=1e-4
    )


def test_default_model_equals_the_seed_unpadded_and_is_batch_invariant(default_model, fixture):
    # cospeech zeroes padding before convolutions: the full-length item is the seed's, and the
    # padded item equals itself run alone (the seed's padded item leaks its padding).
    inputs, targets = channels_last(fixture["inputs"]), channels_last(fixture["targets"])
    lengths = torch.from_numpy(fixture["lengths"])
    with torch.no_grad():
        out = default_model(inputs, lengths, targets)
        n = int(lengths[1])
        alone = default_model(inputs[1:, :n], lengths[1:], targets[1:, :n])
    full = int(lengths.argmax())
    np.testing.assert_allclose(
        out.decoder[full].T.numpy(), fixture["tf_decoder_out"][full], atol=1e-5
    )
    np.testing.assert_allclose(out.decoder[1, :n], alone.decoder[0], atol=1e-5)
    np.testing.assert_allclose(out.postnet[1, :n], alone.postnet[0], atol=1e-5)


def test_free_running_generation_matches(model, fixture):
    out = model.generate(channels_last(fixture["inf_inputs"]), prenet_dropout=False)
    np.testing.assert_allclose(
        out.decoder.transpose(1, 2).numpy(), fixture["inf_decoder_out"], atol=1e-5
    )
    np.testing.assert_allclose(
        out.postnet.transpose(1, 2).numpy(), fixture["inf_postnet_out"], atol=1e-5
    )
    np.testing.assert_allclose(out.alignments.numpy(), fixture["inf_alignments"], atol=1e-5)


def test_path_checkpoint_and_mismatch_messages(state, tmp_path):
    path = tmp_path / "checkpoint_21000.pt"
    torch.save({"state_dict": state, "iteration": 21000}, path)
    assert from_reference_checkpoint(path).decoder.projection.out_features == 78
    broken = dict(state)
    broken.pop("decoder.attention_rnn.bias_hh")
    broken["decoder.extra.weight"] = torch.zeros(1)
    broken["postnet.convolutions.4.0.conv.weight"] = torch.zeros(78, 48, 3)
    with pytest.raises(ReferenceCheckpointError) as info:
        from_reference_checkpoint(broken)
    message = str(info.value)
    assert "missing: decoder.attention_rnn.bias_hh" in message
    assert "unexpected: decoder.extra.weight" in message
    assert (
        "postnet.convolutions.4.conv.weight: checkpoint (78, 48, 3), model (78, 48, 5)" in message
    )
    with pytest.raises(ReferenceCheckpointError, match=r"no 'encoder\.prenet\.layers\.0\.weight'"):
        from_reference_checkpoint({"something": torch.zeros(1)})


def test_inference_dropout_is_the_seeds_and_seedable(model, fixture):
    inputs = channels_last(fixture["inf_inputs"])
    a = model.generate(inputs, prenet_dropout=True, seed=3).postnet
    b = model.generate(inputs, prenet_dropout=True, seed=3).postnet
    c = model.generate(inputs, prenet_dropout=True, seed=4).postnet
    assert torch.equal(a, b) and not torch.equal(a, c)
