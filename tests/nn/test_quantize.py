"""Int8 dynamic quantisation: the decoder's layers become int8, the output stays close."""

import pytest
import torch
from torch import nn

from cospeech.models import Tacotron2Gesture
from cospeech.nn.quantize import quantize


def test_int8_model_is_close_to_fp32_and_leaves_the_original_alone():
    torch.manual_seed(0)
    model = Tacotron2Gesture(
        in_dim=12, out_dim=6, encoder_dim=32, prenet_dim=16, attention_rnn_dim=64,
        decoder_rnn_dim=64, postnet_channels=16, inference_prenet_dropout=False,
    ).eval()  # fmt: skip
    int8 = quantize(model)
    assert type(model.decoder.attention_rnn) is nn.LSTMCell  # the original is untouched
    assert type(int8.decoder.attention_rnn) is not nn.LSTMCell
    assert type(int8.decoder.projection) is not nn.Linear
    assert type(int8.encoder.prenet.layers[0]) is nn.Linear  # the encoder stays float
    assert int8.decoder.inference_cells() is None  # quantized cells run as modules
    inputs, lengths = torch.randn(2, 30, 12), torch.tensor([30, 21])
    fp32, q = model.generate(inputs, lengths), int8.generate(inputs, lengths)
    scale = fp32.postnet.abs().max()
    assert 0 < (q.postnet - fp32.postnet).abs().max() < 0.05 * scale
    assert not q.postnet[1, 21:].any()


def test_unknown_mode_is_refused():
    with pytest.raises(ValueError, match="int8"):
        quantize(nn.Linear(2, 2), "int4")
