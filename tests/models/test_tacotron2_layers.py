"""The convolution stacks' layers: channels-last at inference, Conv1d's results."""

import pytest
import torch

from cospeech.models.tacotron2.layers import Conv1dBlock, ConvBlock, Encoder, Postnet


def trained_block(cls, seed=0):
    torch.manual_seed(seed)
    block = cls(12, 16, 5)
    with torch.no_grad():  # running statistics and affine parameters away from 0 and 1
        block.norm.running_mean.uniform_(-1, 1)
        block.norm.running_var.uniform_(0.5, 2)
        block.norm.weight.uniform_(0.5, 1.5)
        block.norm.bias.uniform_(-1, 1)
    return block


@pytest.mark.parametrize("layout", ["channels-last", "contiguous"])
def test_eval_block_equals_conv1d_and_batchnorm1d(layout):
    block, reference = trained_block(ConvBlock), trained_block(Conv1dBlock)
    frames = torch.randn(3, 40, 12)  # (B, T, C), as the stacks hold it
    x = frames.transpose(1, 2)
    if layout == "contiguous":
        x = x.contiguous()
    block.eval(), reference.eval()
    with torch.no_grad():
        got, expected = block(x), reference(x)
    assert got.shape == (3, 16, 40)
    torch.testing.assert_close(got, expected, atol=1e-6, rtol=1e-5)
    if layout == "channels-last":  # the layout carries on to the next layer
        assert got.transpose(1, 2).is_contiguous()


def test_training_block_is_conv1d_and_batchnorm1d_exactly():
    block, reference = trained_block(ConvBlock), trained_block(Conv1dBlock)
    x = torch.randn(3, 40, 12).transpose(1, 2)
    got, expected = block(x), reference(x)
    assert torch.equal(got, expected)
    assert torch.equal(block.norm.running_mean, reference.norm.running_mean)  # updated alike


def test_stacks_build_their_block_class():
    class SeedEncoder(Encoder):
        block = Conv1dBlock

    assert {type(c) for c in Encoder(10, 16).convolutions} == {ConvBlock}
    assert {type(c) for c in SeedEncoder(10, 16).convolutions} == {Conv1dBlock}
    assert {type(c) for c in Postnet(6, 16).convolutions} == {ConvBlock}


@pytest.mark.parametrize(
    ("argument", "value", "message"),
    [
        (
            "p_attention_dropout",
            2.0,
            "model.network.p_attention_dropout: expected a number from 0 to 1",
        ),
        ("decoder_rnn_dim", 0, "model.network.decoder_rnn_dim: expected a whole number from 1"),
    ],
)
def test_a_bad_size_or_probability_is_named_before_the_first_step(argument, value, message):
    """Torch would say it only at the first forward pass, as a traceback."""
    from cospeech.errors import ConfigError
    from cospeech.models import Tacotron2Gesture

    with pytest.raises(ConfigError, match=message):
        Tacotron2Gesture(in_dim=7, out_dim=5, **{argument: value})
