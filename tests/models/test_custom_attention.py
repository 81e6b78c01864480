"""The docs' example of adding an attention variant, used through a dotted class path."""

import torch

from cospeech.models import Tacotron2Gesture
from cospeech.models.tacotron2.attention import ContentAttention
from cospeech.nn import length_mask


class CausalContentAttention(ContentAttention):
    """Content attention over encoder frames up to the current decoder step."""

    def allowed(self, lengths, step, max_len):
        positions = torch.arange(max_len, device=lengths.device)[None, :]
        last = torch.clamp(lengths - 1, max=step)[:, None]
        return length_mask(lengths, max_len) & (positions <= last)


def test_a_variant_from_outside_plugs_into_the_model():
    torch.manual_seed(0)
    model = Tacotron2Gesture(
        in_dim=6,
        out_dim=4,
        encoder_dim=8,
        prenet_dim=4,
        attention_rnn_dim=8,
        decoder_rnn_dim=8,
        postnet_channels=8,
        attention={
            "class_path": f"{__name__}.CausalContentAttention",
            "init_args": {"attention_dim": 4},
        },
    )
    assert isinstance(model.decoder.attention, CausalContentAttention)
    out = model(torch.randn(2, 12, 6), torch.tensor([12, 7]), torch.randn(2, 12, 4))
    weights = out.alignments
    torch.testing.assert_close(weights.sum(-1), torch.ones(2, 12))
    for t in range(12):
        assert not weights[:, t, t + 1 :].any()  # never ahead of the current step
    assert not weights[1, :, 7:].any()  # never on padding
