"""cospeech's dropout is F.dropout bit for bit: masks, outputs, gradients, generator state."""

import pytest
import torch
import torch.nn.functional as F

import cospeech.execution.dropout as module
from cospeech.execution.dropout import dropout, dropout_noise, keep_mask, uniform_draws_bernoulli

SHAPES = {
    "small": (3, 5),  # below the size where the uniform draw pays: bernoulli_
    "cell state": (16, 1024),
    "transposed": (4, 30, 512),  # (B, C, T) views of (B, T, C): masks fill memory order
    "long": (2, 9000),
}


def shaped(name: str, dtype: torch.dtype) -> torch.Tensor:
    x = torch.randn(SHAPES[name]).to(dtype)
    return x.transpose(1, 2) if name == "transposed" else x


@pytest.mark.parametrize("uniform", [True, False], ids=["as probed", "bernoulli only"])
@pytest.mark.parametrize("dtype", [torch.float32, torch.float64, torch.bfloat16])
@pytest.mark.parametrize("p", [0.1, 0.5, 0.7])
@pytest.mark.parametrize("name", list(SHAPES))
def test_dropout_is_f_dropout(name, p, dtype, uniform, monkeypatch):
    if not uniform:
        monkeypatch.setattr(module, "uniform_draws_bernoulli", lambda *_: False)
    torch.manual_seed(0)
    x = shaped(name, dtype)
    grad = torch.randn(x.shape).to(dtype)
    ours, theirs = x.clone().requires_grad_(), x.clone().requires_grad_()
    torch.manual_seed(7)
    y = dropout(ours, p, True)
    after = torch.rand(3)
    torch.manual_seed(7)
    expected = F.dropout(theirs, p, True)
    assert torch.equal(y, expected)
    assert y.stride() == expected.stride()
    assert torch.equal(after, torch.rand(3))  # the global generator left where F.dropout leaves it
    y.backward(grad)
    expected.backward(grad)
    assert torch.equal(ours.grad, theirs.grad)


def test_dropout_outside_training_and_at_the_ends_is_f_dropout():
    x = torch.randn(16, 1024)
    assert dropout(x, 0.5, False) is x
    assert torch.equal(dropout(x, 1.0, True), torch.zeros_like(x))
    assert torch.equal(dropout(x, 0.0, True), x)


@pytest.mark.parametrize("keep", [0.3, 0.5, 0.9])
@pytest.mark.parametrize("name", list(SHAPES))
def test_keep_mask_is_bernoulli_from_the_same_generator(name, keep):
    x = shaped(name, torch.float32)
    generator = torch.Generator().manual_seed(11)
    mask = keep_mask(x, keep, generator)
    after = torch.rand(3, generator=generator)
    generator.manual_seed(11)
    expected = torch.empty_like(x).bernoulli_(keep, generator=generator)
    assert torch.equal(mask, expected)
    assert torch.equal(after, torch.rand(3, generator=generator))
    assert set(mask.unique().tolist()) <= {0.0, 1.0}


def test_the_probe_tells_whether_the_uniform_draw_is_bernoulli_here():
    # Both ways round: on a CPU where PyTorch draws bernoulli_ with MKL (Intel's) the probe
    # must say no, or every mask there would silently differ from F.dropout's.
    generator = torch.Generator().manual_seed(3)
    drawn = torch.empty(50_000).bernoulli_(0.5, generator=generator)
    generator.manual_seed(3)
    uniform = torch.empty(50_000, dtype=torch.float64).uniform_(generator=generator)
    agree = torch.equal(drawn, uniform.lt(0.5).float())
    assert uniform_draws_bernoulli("cpu", torch.float32) == agree


def test_no_probe_off_the_cpu():
    assert uniform_draws_bernoulli("cuda", torch.float32) is False
    assert uniform_draws_bernoulli("meta", torch.float32) is False


@pytest.mark.parametrize("p", [0.1, 0.5])
@pytest.mark.parametrize("name", list(SHAPES))
def test_dropout_noise_times_x_is_f_dropout_with_the_same_draws(name, p):
    x = shaped(name, torch.float32)
    torch.manual_seed(2)
    noise = dropout_noise(x, p)
    after = torch.rand(3)
    torch.manual_seed(2)
    expected = F.dropout(x, p, True)
    assert noise is not None
    assert torch.equal(x * noise, expected)
    assert torch.equal(after, torch.rand(3))


def test_dropout_noise_at_the_ends_and_outside_training():
    x = torch.randn(4, 5)
    assert dropout_noise(x, 0.5, training=False) is None
    assert dropout_noise(x, 0.0) is None
    assert torch.equal(x * dropout_noise(x, 1.0), F.dropout(x, 1.0, True))  # type: ignore[operator]
    with pytest.raises(ValueError, match=r"between 0 and 1, but got 1\.5"):
        dropout_noise(x, 1.5)
