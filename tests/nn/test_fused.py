"""Fused inference cells equal nn.LSTMCell, and the decoder gives the same motion with them."""

import pytest
import torch

from cospeech.models import Tacotron2Gesture
from cospeech.nn.fused import FusedLSTMCell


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
    torch.manual_seed(1)
    model = Tacotron2Gesture(
        in_dim=10, out_dim=6, encoder_dim=16, prenet_dim=8, attention_rnn_dim=32,
        decoder_rnn_dim=32, postnet_channels=8, inference_prenet_dropout=False,
    ).eval()  # fmt: skip
    inputs, lengths = torch.randn(2, 40, 10), torch.tensor([40, 25])
    fused = model.generate(inputs, lengths)  # no autograd: fused cells
    with torch.enable_grad():
        plain = model._run(inputs, lengths, None, False, 1.0, None, True)  # nn.LSTMCell
    torch.testing.assert_close(fused.postnet, plain.postnet.detach(), atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(fused.alignments, plain.alignments.detach(), atol=1e-5, rtol=1e-5)
