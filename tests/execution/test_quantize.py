"""Int8 dynamic quantisation: the decoder's layers become int8, the output stays close."""

import pytest
import torch
from torch import nn
from torch.ao.nn.quantized import dynamic as nnqd

from cospeech.execution.fused import fused_run
from cospeech.execution.quantize import Int8Linear, Int8LSTMCell, quantize
from cospeech.models import Tacotron2Gesture


def test_int8_model_is_close_to_fp32_and_leaves_the_original_alone():
    torch.manual_seed(0)
    model = Tacotron2Gesture(
        in_dim=12, out_dim=6, encoder_dim=32, prenet_dim=16, attention_rnn_dim=64,
        decoder_rnn_dim=64, postnet_channels=16, inference_prenet_dropout=False,
    ).eval()  # fmt: skip
    int8 = quantize(model, min_weights=0)  # every linear layer, however small
    assert type(model.decoder.attention_rnn) is nn.LSTMCell  # the original is untouched
    assert type(int8.decoder.attention_rnn) is not nn.LSTMCell
    assert type(int8.decoder.projection) is not nn.Linear
    assert type(int8.encoder.prenet.layers[0]) is nn.Linear  # the encoder stays float
    assert type(int8.decoder.attention.query) is nn.Linear  # the attention stays float
    assert int8.decoder.inference_cells() is not None  # int8 cells run fused
    inputs, lengths = torch.randn(2, 30, 12), torch.tensor([30, 21])
    fp32, q = model.generate(inputs, lengths), int8.generate(inputs, lengths)
    scale = fp32.postnet.abs().max()
    assert 0 < (q.postnet - fp32.postnet).abs().max() < 0.05 * scale
    assert not q.postnet[1, 21:].any()


@pytest.mark.parametrize("batch", [1, 4])
def test_int8_cell_is_close_to_the_float_cell_and_runs_the_same_fused(batch):
    torch.manual_seed(0)
    cell = nn.LSTMCell(48, 32)
    x, h, c = torch.randn(batch, 48), torch.randn(batch, 32), torch.randn(batch, 32)
    int8 = Int8LSTMCell(cell)
    with torch.no_grad():
        expected = cell(x, (h, c))
        got = int8(x, (h, c))
        fused = fused_run(int8, batch)((x[:, :20], x[:, 20:]), (h, c))
    for a, b, f in zip(got, expected, fused, strict=True):
        assert 0 < float((a - b).abs().max()) < 0.02  # quantisation error, not a wrong gate
        torch.testing.assert_close(f, a, atol=1e-6, rtol=0)
    zero = torch.zeros(batch, 32)
    torch.testing.assert_close(int8(x)[0], int8(x, (zero, zero))[0])


def test_int8_linear_layers_call_the_kernel_directly_with_the_parents_results():
    torch.manual_seed(0)
    model = nn.Sequential(nn.Linear(12, 8), nn.ReLU(), nn.Linear(8, 5))
    int8 = quantize(model, min_weights=0)
    assert [type(int8[i]) for i in (0, 2)] == [Int8Linear, Int8Linear]
    x = torch.randn(3, 12)
    with torch.no_grad():
        hidden = int8[0](x)
        # The parent's forward on the same packed weights: the same kernel, bit for bit.
        assert torch.equal(hidden, nnqd.Linear.forward(int8[0], x))
        assert torch.equal(int8(x), nnqd.Linear.forward(int8[2], torch.relu(hidden)))
        assert 0 < float((int8(x) - model(x)).abs().max()) < 0.05
        # What the direct call does not cover takes the parent's path: fp16 weights...
        half = Int8Linear(12, 8, dtype=torch.float16)
        half.set_weight_bias(model[0].weight.detach(), model[0].bias.detach())
        torch.testing.assert_close(half(x), model[0](x), atol=1e-2, rtol=0)
        # ...and the parent's error for a float64 input.
        with pytest.raises(RuntimeError, match="Float"):
            int8[0](x.double())


def test_small_linear_layers_stay_float():
    torch.manual_seed(0)
    model = nn.Sequential(nn.Linear(1024, 512), nn.Linear(512, 8))
    int8 = quantize(model)  # MIN_WEIGHTS: 2 ** 19, the first layer's count
    assert [type(layer) for layer in int8] == [Int8Linear, nn.Linear]
    assert torch.equal(int8[1].weight, model[1].weight)
    assert [type(layer) for layer in quantize(model, min_weights=1 << 20)] == [nn.Linear] * 2
    cells = quantize(nn.Sequential(nn.LSTMCell(4, 4)))  # cells are int8 at any size
    assert type(cells[0]) is Int8LSTMCell


def test_unknown_mode_is_refused():
    with pytest.raises(ValueError, match="int8"):
        quantize(nn.Linear(2, 2), "int4")
