"""Contract of every registered attention variant, and the locality window's slicing."""

import pytest
import torch

from cospeech.models.tacotron2.attention import (
    ATTENTIONS,
    ContentAttention,
    LocalityConstrainedAttention,
    LookaheadLocalityAttention,
)
from cospeech.testing import check_attention, example

Q, D = 12, 10


def make(name):
    """The variant's own small example (window 5, look-ahead 2: ``example_args``)."""
    return example(ATTENTIONS.get(name), query_dim=Q, memory_dim=D).double()


def run(att, memory, lengths, steps, queries):
    processed = att.process_memory(memory)
    state = att.init_state(memory, lengths)
    contexts, weights = [], []
    for t in range(steps):
        c, w, state = att(queries[:, t], memory, processed, state, t, lengths)
        contexts.append(c)
        weights.append(w)
    return torch.stack(contexts, 1), torch.stack(weights, 1)


@pytest.mark.parametrize("name", ATTENTIONS.names())
def test_contract(name):
    check_attention(ATTENTIONS.get(name))


@pytest.mark.parametrize(
    ("name", "ahead"), [("locality_constrained", 5), ("locality_lookahead", 2)]
)
def test_locality_weights_stay_in_the_window(name, ahead):
    att = make(name)
    memory = torch.randn(2, 30, D, dtype=torch.float64)
    lengths = torch.tensor([30, 12])
    _, weights = run(att, memory, lengths, 30, torch.randn(2, 30, Q, dtype=torch.float64))
    for t in range(30):
        for b, n in enumerate(lengths.tolist()):
            first = min(max(t - 5, 0), n - 1)
            last = max(min(t + ahead, n - 1), first)
            outside = torch.ones(30, dtype=torch.bool)
            outside[first : last + 1] = False
            assert not weights[b, t, outside].any(), (b, t)


@pytest.mark.parametrize(
    ("window", "ahead"), [(1, None), (5, None), (30, None), (5, 0), (4, 1), (2, 7)], ids=str
)
def test_sliced_window_equals_the_masked_full_length_computation(window, ahead):
    torch.manual_seed(1)
    if ahead is None:
        att = LocalityConstrainedAttention(Q, D, 8, 4, 31, window=window).double()
    else:
        att = LookaheadLocalityAttention(Q, D, 8, 4, 31, window=window, lookahead=ahead).double()
    memory = torch.randn(3, 80, D, dtype=torch.float64)
    lengths = torch.tensor([80, 50, 7])
    processed = att.process_memory(memory)
    keys = ContentAttention.process_memory(att, memory)
    sliced = masked = att.init_state(memory, lengths)
    for t in range(95):
        query = torch.randn(3, Q, dtype=torch.float64)
        c1, w1, sliced = att(query, memory, processed, sliced, t, lengths)
        # the seed's way: energies over all frames, then the window as a mask
        c2, w2, masked = ContentAttention.forward(att, query, memory, keys, masked, t, lengths)
        torch.testing.assert_close(c1, c2, atol=1e-6, rtol=0)
        torch.testing.assert_close(w1, w2, atol=1e-6, rtol=0)


@pytest.mark.parametrize("training", [True, False], ids=["train", "eval"])
@pytest.mark.parametrize("name", ["forward", "stepwise_monotonic"])
def test_monotonic_variants_never_move_back_or_skip(name, training):
    torch.manual_seed(2)
    att = make(name).train(training)
    memory = torch.randn(2, 25, D, dtype=torch.float64)
    lengths = torch.tensor([25, 10])
    _, weights = run(att, memory, lengths, 25, torch.randn(2, 25, Q, dtype=torch.float64))
    positions = torch.arange(25).expand_as(weights)
    support = weights > 1e-12
    first = torch.where(support, positions, 99).amin(-1)
    last = torch.where(support, positions, -1).amax(-1)
    assert (first[:, 1:] >= first[:, :-1]).all()  # nothing moves back
    assert (last[:, 1:] - last[:, :-1] <= 1).all()  # nothing skips ahead
    assert (last[:, 0] <= 1).all()  # they start on the first frame


@pytest.mark.parametrize("lookahead", [-1, 1.5, True])
def test_lookahead_must_be_frames(lookahead):
    with pytest.raises(ValueError, match="lookahead"):
        LookaheadLocalityAttention(Q, D, lookahead=lookahead)


def test_lookahead_attention_reads_no_frame_past_its_lookahead():
    """Changing the memory past t + A changes nothing up to step t (what streaming relies on)."""
    torch.manual_seed(3)
    att = LookaheadLocalityAttention(Q, D, 8, 4, 7, window=4, lookahead=1).double().eval()
    memory = torch.randn(1, 20, D, dtype=torch.float64)
    queries = torch.randn(1, 20, Q, dtype=torch.float64)
    lengths = torch.tensor([20])
    contexts, weights = run(att, memory, lengths, 20, queries)
    changed = memory.clone()
    changed[:, 12:] += 1.0
    contexts2, weights2 = run(att, changed, lengths, 20, queries)
    torch.testing.assert_close(contexts[:, :11], contexts2[:, :11], atol=0, rtol=0)
    torch.testing.assert_close(weights[:, :11], weights2[:, :11], atol=0, rtol=0)
    assert not torch.allclose(contexts[:, 11], contexts2[:, 11])
