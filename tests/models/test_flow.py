"""The flow family: local attention, the flow-matching pass, sampling and its options."""

from __future__ import annotations

import math

import pytest
import torch

from cospeech.errors import ConfigError, GenerationOptionError
from cospeech.losses import WeightedSum
from cospeech.models import NETWORKS, build_network
from cospeech.models.flow import SOLVERS, FlowGesture, FlowMatchingLoss, FlowOutput
from cospeech.models.flow.network import _windows
from cospeech.models.flow.velocity import LocalSelfAttention
from cospeech.nn.output import GestureOutput


def small(**overrides) -> FlowGesture:
    arguments = dict(in_dim=12, out_dim=5, dim=32, layers=2, heads=2, radius=6, ff_dim=64)
    torch.manual_seed(0)
    net = FlowGesture(**{**arguments, **overrides})
    with torch.no_grad():  # the head starts at zero (v = 0): give it something to say
        net.velocity.head.weight.normal_(0, 0.2)
    return net.eval()


def dense_reference(att: LocalSelfAttention, x, valid):
    batch, frames, dim = x.shape
    heads, r = att.heads, att.radius
    q, k, v = (a.transpose(1, 2) for a in att.qkv(x).view(batch, frames, 3, heads, -1).unbind(2))
    offset = torch.arange(frames)[None, :] - torch.arange(frames)[:, None]
    bias = att.offset_bias[:, offset.clamp(-r, r) + r].masked_fill(offset.abs() > r, -math.inf)
    bias = bias[None] + torch.where(valid, 0.0, -math.inf)[:, None, None, :]
    weights = torch.softmax(q @ k.transpose(-1, -2) / math.sqrt(dim // heads) + bias, -1)
    return att.out((weights @ v).transpose(1, 2).reshape(batch, frames, dim))


@pytest.mark.parametrize(("frames", "radius"), [(23, 5), (7, 9), (40, 1), (30, 10)])
def test_local_attention_equals_dense_banded_attention(frames, radius):
    torch.manual_seed(frames)
    att = LocalSelfAttention(16, 2, radius).eval()
    with torch.no_grad():
        att.offset_bias.normal_()
    x = torch.randn(2, frames, 16)
    lengths = torch.tensor([frames, max(1, frames - 6)])
    valid = torch.arange(frames)[None] < lengths[:, None]
    with torch.no_grad():
        got = att(x, att.block_bias(valid))
        want = dense_reference(att, x, valid)
    for item, n in enumerate(lengths.tolist()):
        torch.testing.assert_close(got[item, :n], want[item, :n], atol=1e-5, rtol=1e-5)


def test_the_training_pass_regresses_the_flow_velocity():
    net = small().train()
    inputs, targets = torch.randn(3, 20, 12), torch.randn(3, 20, 5)
    lengths = torch.tensor([20, 14, 3])
    torch.manual_seed(5)  # dropout's
    out = net(inputs, lengths, targets, generator=torch.Generator().manual_seed(1))
    assert isinstance(out, FlowOutput) and out.alignments is None
    assert out.velocity.shape == out.postnet.shape == targets.shape
    assert out.velocity[1, 14:].abs().max() == 0 and out.velocity_target[2, 3:].abs().max() == 0
    torch.manual_seed(5)  # the same draws give the same pass
    again = net(inputs, lengths, targets, generator=torch.Generator().manual_seed(1))
    torch.testing.assert_close(out.velocity, again.velocity)
    total, parts = net.default_loss(3)(out, targets, lengths)
    assert set(parts) == {"flow_matching"} and total > 0
    total.backward()
    assert net.velocity.head.weight.grad.abs().sum() > 0
    assert net.velocity.condition[0].weight.grad.abs().sum() > 0


def test_the_flow_matching_loss_is_zero_on_the_true_velocity():
    target = torch.randn(2, 9, 4)
    output = FlowOutput(target, target, None, target.clone(), target.clone())
    assert FlowMatchingLoss().of(output, target, torch.tensor([9, 4])) == 0
    with pytest.raises(ConfigError, match="needs a flow-family network"):
        FlowMatchingLoss().of(GestureOutput(target, target, None), target, torch.tensor([9, 4]))


def test_there_is_no_teacher_forcing_to_set():
    net = small().train()
    with pytest.raises(ConfigError, match="no teacher forcing"):
        net(torch.randn(1, 8, 12), torch.tensor([8]), torch.randn(1, 8, 5), teacher_forcing=0.5)


@pytest.mark.parametrize(
    "options",
    [
        {},
        {"solver": "midpoint", "steps": 3},
        {"guidance": 0.0},
        {"guidance": 2.5, "window": 12, "overlap": 4},
    ],
)
def test_generation_is_seeded_and_per_clip(options):
    net = small(seed_frames=6)
    inputs = torch.randn(3, 30, 12)
    lengths = torch.tensor([30, 21, 5])
    a = net.generate(inputs, lengths, seed=1, **options).postnet
    assert a.shape == (3, 30, 5) and torch.isfinite(a).all()
    assert a[1, 21:].abs().max() == 0 and a[2, 5:].abs().max() == 0
    torch.testing.assert_close(net.generate(inputs, lengths, seed=1, **options).postnet, a)
    assert (net.generate(inputs, lengths, seed=2, **options).postnet - a).abs().max() > 1e-2
    # A clip gets the same motion alone as in a padded batch.
    alone = net.generate(inputs[1:2, :21], lengths[1:2], seed=1, **options).postnet
    torch.testing.assert_close(alone[0], a[1, :21], atol=1e-5, rtol=1e-5)


def test_guidance_changes_the_motion():
    net = small()
    inputs = torch.randn(1, 25, 12)
    runs = {g: net.generate(inputs, seed=0, guidance=g).postnet for g in (0.0, 1.0, 2.0)}
    assert (runs[0.0] - runs[1.0]).abs().max() > 1e-3
    assert (runs[2.0] - runs[1.0]).abs().max() > 1e-3


def test_each_window_continues_the_last_frames_of_the_one_before():
    assert _windows(100, 40, 10) == [(0, 40), (30, 70), (60, 100)]
    assert _windows(30, None, 10) == [(0, 30)] == _windows(30, 40, 10)
    net = small(seed_frames=8)
    inputs = torch.randn(1, 40, 12)
    whole = net.generate(inputs, seed=3, window=20, overlap=8).postnet
    # The first window alone is the first 20 frames: later windows keep their seed frames.
    first = net.generate(inputs[:, :20], seed=3, window=20, overlap=8).postnet
    torch.testing.assert_close(whole[:, :20], first)


def test_solvers_converge_at_their_order():
    def velocity(x, t):
        return -x

    for name, order in (("euler", 1), ("midpoint", 2)):
        solver = SOLVERS.get(name)()
        errors = []
        for steps in (10, 20):
            x = torch.ones(1)
            for i in range(steps):
                x = solver.step(velocity, x, i / steps, 1 / steps)
            errors.append(abs(x.item() - math.exp(-1)))
        assert errors[0] / errors[1] == pytest.approx(2**order, rel=0.15)


def test_generation_options_are_checked_with_the_family_named():
    net = small()
    inputs = torch.randn(1, 10, 12)
    assert FlowGesture.generation_options() == {
        "steps": 10, "solver": "euler", "guidance": 1.0, "window": None, "overlap": None
    }  # fmt: skip
    with pytest.raises(ConfigError, match=r"'prenet_dropout': the flow family .*steps, solver"):
        net.generate(inputs, prenet_dropout=False)
    with pytest.raises(ConfigError, match="overlap"):
        net.generate(inputs, window=20, overlap=net.seed_frames + 1)
    with pytest.raises(ConfigError, match="window"):
        net.generate(inputs, window=5, overlap=5)
    with pytest.raises(ConfigError, match="steps"):
        net.generate(inputs, steps=0)
    with pytest.raises(GenerationOptionError, match="euler, midpoint"):
        net.generate(inputs, solver="rk9")
    with pytest.raises(ConfigError, match="no quantised form"):
        net.quantized("int8")


def test_the_family_is_a_registered_network_with_its_own_default_loss():
    net = build_network({"class_path": "flow", "init_args": {"in_dim": 12, "out_dim": 5}})
    assert NETWORKS.get("flow") is FlowGesture and net.family() == "flow"
    loss = net.default_loss(3)
    assert isinstance(loss, WeightedSum) and set(loss.terms) == {"flow_matching"}
    with pytest.raises(ConfigError, match="multiple of heads"):
        FlowGesture(dim=30, heads=4)
