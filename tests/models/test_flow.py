"""The flow family: local attention, the flow-matching pass, sampling and its options."""

from __future__ import annotations

import math

import pytest
import torch

from cospeech.errors import ConfigError, GenerationOptionError
from cospeech.losses import WeightedSum
from cospeech.models import NETWORKS, build_network
from cospeech.models.flow import (
    SOLVERS,
    FlowGesture,
    FlowMatchingLoss,
    FlowOutput,
    VelocityFlowGesture,
)
from cospeech.models.flow.network import _smootherstep, _windows
from cospeech.models.flow.transformer import LocalSelfAttention
from cospeech.nn.output import GestureOutput

FAMILIES = (FlowGesture, VelocityFlowGesture)


def small(family: type[FlowGesture] = FlowGesture, **overrides) -> FlowGesture:
    arguments = dict(in_dim=12, out_dim=5, dim=32, layers=2, heads=2, radius=6, ff_dim=64)
    torch.manual_seed(0)
    net = family(**{**arguments, **overrides})
    with torch.no_grad():  # the head starts at zero: give it something to say
        net.transformer.head.weight.normal_(0, 0.2)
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


@pytest.mark.parametrize("family", FAMILIES)
def test_the_training_pass(family):
    net = small(family).train()
    inputs, targets = torch.randn(3, 20, 12), torch.randn(3, 20, 5)
    lengths = torch.tensor([20, 14, 3])
    torch.manual_seed(5)  # dropout's
    out = net(inputs, lengths, targets, generator=torch.Generator().manual_seed(1))
    assert isinstance(out, FlowOutput) and out.alignments is None
    assert out.postnet.shape == targets.shape and out.postnet[1, 14:].abs().max() == 0
    torch.manual_seed(5)  # the same draws give the same pass
    again = net(inputs, lengths, targets, generator=torch.Generator().manual_seed(1))
    torch.testing.assert_close(out.postnet, again.postnet)
    total, parts = net.default_loss(3)(out, targets, lengths)
    if family is VelocityFlowGesture:
        assert set(parts) == {"flow_matching"}
        assert out.velocity[1, 14:].abs().max() == 0 == out.velocity_target[2, 3:].abs().max()
    else:  # it predicts the motion: its velocity is unbounded near t = 1, and not given
        assert set(parts) == {"pose_mse"} and out.velocity is None
    assert total > 0
    total.backward()
    assert net.transformer.head.weight.grad.abs().sum() > 0
    assert net.transformer.condition[0].weight.grad.abs().sum() > 0


def test_the_two_networks_read_one_prediction_as_the_same_flow():
    # A velocity v at x_t is the motion estimate x_t + (1 - t) v: each reads the other's.
    x, v = torch.randn(2, 7, 5), torch.randn(2, 7, 5)
    t = torch.tensor([0.3, 0.8])
    motion_net, velocity_net = small(FlowGesture), small(VelocityFlowGesture)
    by_velocity = velocity_net.training_output(v, x, t, x, x)
    for item, time in enumerate(t.tolist()):
        again = motion_net.velocity_of(by_velocity.postnet[item], x[item], time)
        torch.testing.assert_close(again, v[item])
        assert torch.equal(velocity_net.velocity_of(v[item], x[item], time), v[item])


def test_the_flow_matching_loss_is_zero_on_the_true_velocity():
    target = torch.randn(2, 9, 4)
    output = FlowOutput(target, target, None, target.clone(), target.clone())
    assert FlowMatchingLoss().of(output, target, torch.tensor([9, 4])) == 0
    with pytest.raises(ConfigError, match="needs a network that predicts the flow's velocity"):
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
@pytest.mark.parametrize("family", FAMILIES)
def test_generation_is_seeded_and_per_clip(options, family):
    net = small(family, seed_frames=6)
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
    first = net.generate(inputs[:, :20], seed=3, window=20, overlap=8).postnet
    # The next window starts 8 frames back and is given the first 4 as seed poses: up to
    # there the motion is the first window's alone ...
    torch.testing.assert_close(whole[:, :16], first[:, :16])
    # ... then it fades from the old frames to the new window's own over the other 4.
    assert not torch.allclose(whole[:, 16:20], first[:, 16:20])
    fade = _smootherstep(8, inputs)
    assert fade[0] > 0 and fade[-1] < 1 and (fade.diff() > 0).all()
    assert fade[:2].diff() < fade[3:5].diff() and fade[-2:].diff() < fade[3:5].diff()
    torch.testing.assert_close(fade + fade.flip(0), torch.ones(8))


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
    with pytest.raises(GenerationOptionError, match="guidance: expected a finite number, 0 or"):
        net.generate(inputs, guidance=-1.0)
    with pytest.raises(GenerationOptionError, match="euler, midpoint"):
        net.generate(inputs, solver="rk9")
    with pytest.raises(ConfigError, match="no quantised form"):
        net.quantized("int8")


@pytest.mark.parametrize(
    ("name", "family", "term"),
    [("flow", FlowGesture, "pose_mse"), ("flow_velocity", VelocityFlowGesture, "flow_matching")],
)
def test_the_family_is_a_registered_network_with_its_own_default_loss(name, family, term):
    net = build_network({"class_path": name, "init_args": {"in_dim": 12, "out_dim": 5}})
    assert NETWORKS.get(name) is family and net.family() == name and type(net) is family
    loss = net.default_loss(3)
    assert isinstance(loss, WeightedSum) and set(loss.terms) == {term}
    with pytest.raises(ConfigError, match="multiple of heads"):
        FlowGesture(dim=30, heads=4)
