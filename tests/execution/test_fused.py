"""Fused inference cells equal nn.LSTMCell, and the decoder gives the same motion with them."""

import pytest
import torch

from cospeech.execution.fused import FusedLSTMCell, concatenated, ifog, transposed_ifog
from cospeech.models import Tacotron2Gesture


def small_model(seed: int) -> Tacotron2Gesture:
    torch.manual_seed(seed)
    return Tacotron2Gesture(
        in_dim=10, out_dim=6, encoder_dim=16, prenet_dim=8, attention_rnn_dim=32,
        decoder_rnn_dim=32, postnet_channels=8, inference_prenet_dropout=False,
    ).eval()  # fmt: skip


@pytest.mark.parametrize("batch", [1, 3])
@pytest.mark.parametrize("built_for", [1, 3])
def test_fused_cell_equals_lstm_cell(batch, built_for):
    torch.manual_seed(0)
    cell = torch.nn.LSTMCell(24, 16)
    x, context = torch.randn(batch, 20), torch.randn(batch, 4)
    h, c = torch.randn(batch, 16), torch.randn(batch, 16)
    with torch.no_grad():
        expected = cell(torch.cat([x, context], -1), (h, c))
        got = FusedLSTMCell.of(cell, built_for)((x, context), (h, c))
    for a, b in zip(got, expected, strict=True):
        torch.testing.assert_close(a, b, atol=1e-6, rtol=1e-6)


def test_generation_with_fused_cells_equals_the_autograd_path():
    model = small_model(1)
    inputs, lengths = torch.randn(2, 40, 10), torch.tensor([40, 25])
    fused = model.generate(inputs, lengths)  # no autograd: fused cells
    with torch.enable_grad():
        plain = model._run(inputs, lengths, None, False, 1.0, None, True)  # nn.LSTMCell
    torch.testing.assert_close(fused.postnet, plain.postnet.detach(), atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(fused.alignments, plain.alignments.detach(), atol=1e-5, rtol=1e-5)


def test_cells_built_once_serve_every_call_and_only_inference():
    model = small_model(2)
    cells = model.decoder.inference_cells(2)
    assert cells is not None
    for steps in (40, 7):  # two calls, other lengths, the same cells
        inputs, lengths = torch.randn(2, steps, 10), torch.tensor([steps, steps - 3])
        built = model.generate(inputs, lengths)
        reused = model.generate(inputs, lengths, cells=cells)
        assert torch.equal(built.postnet, reused.postnet)
    targets = torch.randn(2, 7, 6)
    with pytest.raises(ValueError, match="cells are for inference"):
        model.decoder(torch.randn(2, 7, 16), lengths, targets, False, cells=cells)


@pytest.mark.parametrize("bias", [True, False], ids=["bias", "no-bias"])
def test_one_pass_transposed_weight_is_the_reordered_concatenation(bias):
    torch.manual_seed(0)
    cell = torch.nn.LSTMCell(6, 4, bias=bias)
    weight, expected_bias = concatenated(cell)
    transposed, got_bias = transposed_ifog(cell)
    assert transposed.is_contiguous() and not transposed.requires_grad
    assert torch.equal(transposed, ifog(weight).t())
    assert torch.equal(got_bias, ifog(expected_bias))
    product = FusedLSTMCell.of(cell, 1, "transposed").product
    assert product.kind == "transposed" and torch.equal(product.weight, transposed)
