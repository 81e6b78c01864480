"""A streaming Tacotron2 fed features in chunks gives what it generates for the whole clip."""

import pytest
import torch

from cospeech.errors import ConfigError, GenerationError
from cospeech.models import FlowGesture, StreamingTacotron2, Tacotron2Gesture
from cospeech.models.tacotron2.attention import (
    LocationSensitiveAttention,
    LookaheadLocalityAttention,
)

IN, OUT = 10, 6


def network(encoder_lookahead=2, lookahead=1, postnet_lookahead=1, seed=0):
    torch.manual_seed(seed)
    net = StreamingTacotron2(
        in_dim=IN, out_dim=OUT, encoder_dim=16, prenet_dim=8, attention_rnn_dim=32,
        decoder_rnn_dim=24, postnet_channels=8,
        attention=LookaheadLocalityAttention(32, 16, 8, 4, 7, window=5, lookahead=lookahead),
        encoder_lookahead=encoder_lookahead, postnet_lookahead=postnet_lookahead,
    ).eval()  # fmt: skip
    for m in net.modules():  # batch norms that do something, as trained ones do
        if isinstance(m, torch.nn.BatchNorm1d):
            m.running_mean.uniform_(-0.5, 0.5)
            m.running_var.uniform_(0.5, 2.0)
    return net


def streamed(net, x, sizes):
    stream = net.stream()
    pieces, i, decided = [], 0, []
    for n in sizes:
        if i >= len(x):
            break
        pieces.append(stream.push(x[i : i + n]))
        i = min(i + n, len(x))
        decided.append((i, sum(len(p) for p in pieces)))
    pieces.append(stream.finish())
    return torch.cat(pieces), decided


@pytest.mark.parametrize(
    "lookaheads", [(2, 1, 1), (1, 0, 0), (0, 0, 0), (3, 4, 2)], ids=lambda v: "-".join(map(str, v))
)
@pytest.mark.parametrize("sizes", ["1", "3", "all", "mixed"])
def test_stream_equals_whole_clip_generation(lookaheads, sizes):
    net = network(*lookaheads)
    frames = 73
    x = torch.randn(frames, IN)
    whole = net.generate(x[None], prenet_dropout=False).postnet[0]
    chunks = {"1": [1] * frames, "3": [3] * 25, "all": [frames], "mixed": [7, 1, 20, 45]}[sizes]
    got, decided = streamed(net, x, chunks)
    assert got.shape == whole.shape
    torch.testing.assert_close(got, whole, atol=1e-5, rtol=1e-5)
    # Pose t comes out once frame t + lookahead_frames is in, not later.
    for pushed, out in decided:
        assert out == max(0, pushed - net.lookahead_frames)


def test_lookahead_is_the_parts_sum_and_the_network_honours_it():
    net = network(2, 1, 1)
    assert net.lookahead_frames == 4
    x = torch.randn(1, 40, IN)
    base = net.generate(x, prenet_dropout=False).postnet[0]
    later = x.clone()
    later[:, 25:] += 3.0  # frames from 25 on: poses up to 25 - 4 - 1 = 20 must not change
    changed = net.generate(later, prenet_dropout=False).postnet[0]
    torch.testing.assert_close(base[:21], changed[:21], atol=1e-6, rtol=0)
    assert (base[21] - changed[21]).abs().max() > 0  # and pose 21 reads frame 25


def test_a_clip_shorter_than_the_lookahead():
    net = network(2, 1, 1)
    x = torch.randn(3, IN)
    whole = net.generate(x[None], prenet_dropout=False).postnet[0]
    got, decided = streamed(net, x, [1, 1, 1])
    assert [d[1] for d in decided] == [0, 0, 0]
    torch.testing.assert_close(got, whole, atol=1e-5, rtol=1e-5)


def test_training_pass_runs_and_learns_through_every_part():
    net = network().train()
    x, y = torch.randn(2, 30, IN), torch.randn(2, 30, OUT)
    out = net(x, torch.tensor([30, 21]), y)
    (out.postnet.square().mean() + out.decoder.square().mean()).backward()
    assert all(p.grad is not None for p in net.parameters())


def test_what_cannot_stream_says_so():
    net = network()
    net.inference_prenet_dropout = True
    with pytest.raises(GenerationError, match="prenet_dropout=False"):
        net.stream()
    net.stream(prenet_dropout=False)  # asked for deterministic: streams
    with pytest.raises(GenerationError, match=r"bidirectional LSTM.*realtime"):
        Tacotron2Gesture(in_dim=4, out_dim=3, encoder_dim=8, prenet_dim=4, attention_rnn_dim=8,
                         decoder_rnn_dim=8, postnet_channels=4).stream()  # fmt: skip
    with pytest.raises(GenerationError, match="flow family cannot stream"):
        FlowGesture(in_dim=4, out_dim=3, dim=8, layers=1, heads=2, ff_dim=8).stream()
    stream = net.stream(prenet_dropout=False)
    stream.push(torch.randn(5, IN))
    stream.finish()
    with pytest.raises(GenerationError, match="finished"):
        stream.push(torch.randn(1, IN))


def test_unbounded_attention_and_impossible_lookaheads_are_refused():
    with pytest.raises(ConfigError, match="bounded look-ahead"):
        StreamingTacotron2(
            in_dim=4, out_dim=3, encoder_dim=8, prenet_dim=4, attention_rnn_dim=8,
            decoder_rnn_dim=8, postnet_channels=4,
            attention=LocationSensitiveAttention(8, 8, 4, 2, 3),
        )  # fmt: skip
    with pytest.raises(ConfigError, match=r"encoder: look-ahead .* from 0 to 6"):
        StreamingTacotron2(in_dim=4, out_dim=3, encoder_lookahead=7)
    with pytest.raises(ConfigError, match="postnet: look-ahead"):
        StreamingTacotron2(in_dim=4, out_dim=3, postnet_lookahead=-1)
