"""The two-pass teacher-forced run equals the decoder's step-by-step run, and when it is taken."""

import pytest
import torch
from torch import Tensor

import cospeech.models.tacotron2.layers as tacotron2
from cospeech.models.tacotron2.attention import ATTENTIONS
from cospeech.models.tacotron2.layers import Decoder
from cospeech.models.tacotron2.teacher_forced import teacher_forced

OUT, MEMORY, ATTENTION_RNN, DECODER_RNN = 6, 10, 16, 12


def attention(name: str):  # type: ignore[no-untyped-def]
    kwargs = {"attention_dim": 8}
    if name not in ("content", "stepwise_monotonic"):
        kwargs["n_filters"] = 4
    if name in ("locality_constrained", "locality_lookahead"):
        kwargs["window"] = 3
    return ATTENTIONS.get(name)(ATTENTION_RNN, MEMORY, **kwargs)


class _StepByStep(Decoder):
    """The stepwise training run (deferred cells, one step after the other)."""

    @property
    def two_passes(self) -> bool:
        return False


def decoders(name: str) -> tuple[Decoder, Decoder]:
    torch.manual_seed(0)
    ours = Decoder(OUT, MEMORY, attention(name), 8, ATTENTION_RNN, DECODER_RNN).train()
    reference = _StepByStep(OUT, MEMORY, attention(name), 8, ATTENTION_RNN, DECODER_RNN).train()
    reference.load_state_dict(ours.state_dict())
    return ours, reference


def run(decoder: Decoder, memory: Tensor, lengths: Tensor, targets: Tensor):  # type: ignore[no-untyped-def]
    memory = memory.clone().requires_grad_()
    decoder.zero_grad()
    torch.manual_seed(3)  # the same dropout masks (and the monotonic attention's noise)
    out, alignments = decoder(memory, lengths, targets, prenet_dropout=True)
    after = torch.rand(4)  # where the generator was left
    loss = (out * torch.linspace(-1, 1, OUT)).sum() + (alignments * 0.5).sum()
    loss.backward()
    grads = {n: p.grad.clone() for n, p in decoder.named_parameters() if p.grad is not None}
    return out.detach(), alignments.detach(), after, memory.grad, grads


@pytest.mark.parametrize("name", ATTENTIONS.names())
def test_two_passes_equal_the_step_by_step_run(name):
    """Padded batch, dropout on: outputs, alignments, draws and every gradient."""
    ours, reference = decoders(name)
    memory, lengths = torch.randn(3, 14, MEMORY), torch.tensor([14, 9, 4])
    targets = torch.randn(3, 14, OUT)
    got, expected = run(ours, memory, lengths, targets), run(reference, memory, lengths, targets)
    for a, b in zip(got[:2], expected[:2], strict=True):
        torch.testing.assert_close(a, b, atol=1e-6, rtol=1e-5)
    assert torch.equal(got[2], expected[2])
    torch.testing.assert_close(got[3], expected[3], atol=1e-6, rtol=1e-5)
    assert got[4].keys() == expected[4].keys()
    for key, grad in expected[4].items():
        torch.testing.assert_close(got[4][key], grad, atol=1e-6, rtol=1e-5, msg=key)


def test_two_passes_under_bfloat16_autocast_stay_near_the_step_by_step_run():
    ours, reference = decoders("locality_constrained")
    memory, lengths = torch.randn(2, 12, MEMORY), torch.tensor([12, 7])
    targets = torch.randn(2, 12, OUT)
    with torch.autocast("cpu", dtype=torch.bfloat16):
        got = run(ours, memory, lengths, targets)
        expected = run(reference, memory, lengths, targets)
    assert got[0].dtype == expected[0].dtype
    torch.testing.assert_close(got[0].float(), expected[0].float(), atol=0.05, rtol=0.05)
    assert all(p.grad.dtype == torch.float32 for p in ours.parameters() if p.grad is not None)


class _Spy:
    def __init__(self) -> None:
        self.calls = 0

    def __call__(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        self.calls += 1
        return teacher_forced(*args, **kwargs)


class _OwnStep(Decoder):
    def step(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        return super().step(*args, **kwargs)


@pytest.mark.parametrize(
    ("decoder_class", "teacher_forcing", "grad", "taken"),
    [
        (Decoder, 1.0, True, True),
        (Decoder, 0.6, True, False),  # scheduled sampling: steps read their own outputs
        (Decoder, 1.0, False, False),  # no autograd: the stepwise run
        (_OwnStep, 1.0, True, False),  # a subclass's own step is called step by step
    ],
)
def test_when_the_two_passes_are_taken(decoder_class, teacher_forcing, grad, taken, monkeypatch):
    spy = _Spy()
    monkeypatch.setattr(tacotron2, "teacher_forced", spy)
    decoder = decoder_class(OUT, MEMORY, attention("location_sensitive"), 8, 16, 12).train()
    memory, lengths, targets = torch.randn(2, 5, MEMORY), torch.tensor([5, 3]), torch.randn(2, 5, 6)
    with torch.set_grad_enabled(grad):
        out, _ = decoder(memory, lengths, targets, True, teacher_forcing=teacher_forcing)
    assert out.shape == (2, 5, OUT)
    assert spy.calls == int(taken)
