"""Deferred weight and row gradients equal autograd's, for a cell, rows, and the whole model."""

import pytest
import torch
from torch import Tensor, nn

from cospeech.execution.deferred import DeferredLSTMCell, DeferredRows
from cospeech.models import Tacotron2Gesture
from cospeech.models.tacotron2.attention import LocalityConstrainedAttention
from cospeech.models.tacotron2.layers import Decoder


def close(a: Tensor, b: Tensor) -> None:
    torch.testing.assert_close(a, b, atol=1e-5, rtol=1e-5)


@pytest.mark.parametrize("projected", [0, 5])
@pytest.mark.parametrize("bias", [True, False])
def test_deferred_cell_equals_autograd_through_the_cell(projected, bias):
    torch.manual_seed(0)
    cell = nn.LSTMCell(12, 16, bias=bias)
    steps, batch = 7, 3
    first = torch.randn(steps, batch, 5, requires_grad=True)
    second = torch.randn(steps, batch, 7, requires_grad=True)
    weights = torch.randn(steps, batch, 16)

    def run(deferred: bool) -> tuple[Tensor, list[Tensor]]:
        state = (torch.zeros(batch, 16), torch.zeros(batch, 16))
        runner = DeferredLSTMCell(cell, steps, batch, projected) if deferred else None
        outputs = []
        for t in range(steps):
            if runner is None:
                state = cell(torch.cat([first[t], second[t]], -1), state)
            else:
                head = runner.project(first[t]) if projected else first[t]
                state = runner((head, second[t]), state)
            outputs.append(state[0])
        loss = (torch.stack(outputs) * weights).sum()
        params = [first, second, *cell.parameters()]
        return loss, list(torch.autograd.grad(loss, params))

    loss, grads = run(deferred=False)
    deferred_loss, deferred_grads = run(deferred=True)
    close(deferred_loss, loss)
    for got, expected in zip(deferred_grads, grads, strict=True):
        close(got, expected)


def test_deferred_cell_refuses_more_steps_than_it_was_built_for():
    cell = nn.LSTMCell(4, 4)
    runner = DeferredLSTMCell(cell, steps=1, batch=1)
    state = (torch.zeros(1, 4), torch.zeros(1, 4))
    runner((torch.zeros(1, 4),), state)
    with pytest.raises(RuntimeError, match="more times than its steps"):
        runner((torch.zeros(1, 4),), state)


def test_deferred_rows_and_frames_equal_plain_indexing_and_its_gradient():
    """Rows and slices, in any mix and overlapping: the same values and the same gradient."""
    torch.manual_seed(0)
    source = torch.randn(2, 5, 4, requires_grad=True)  # (B, T, F), flattened rows 0..9
    picks = [torch.tensor([0, 3, 3, 9]), (1, 3), torch.tensor([9, 0, 5]), (0, 5), (4, 1)]

    def total(part) -> Tensor:  # type: ignore[no-untyped-def]
        return sum(
            ((part(p) * (i + 1.5) * torch.arange(4.0)).sum() for i, p in enumerate(picks)),
            torch.zeros(()),
        )

    def plain(pick) -> Tensor:  # type: ignore[no-untyped-def]
        if isinstance(pick, tuple):
            return source[:, pick[0] : pick[0] + pick[1]]
        return source.reshape(-1, 4).index_select(0, pick)

    rows = DeferredRows(source)
    deferred = total(lambda p: rows.frames(*p) if isinstance(p, tuple) else rows(p))
    expected_total = total(plain)
    close(deferred, expected_total)
    (got,) = torch.autograd.grad(deferred, source)
    (expected,) = torch.autograd.grad(expected_total, source)
    close(got, expected)
    with torch.no_grad():
        close(DeferredRows(source)(picks[0]), source.reshape(-1, 4)[picks[0]])
        view = DeferredRows(source).frames(1, 3)
        assert view.data_ptr() == source[:, 1].data_ptr()  # a view, nothing copied
        close(view, source[:, 1:4])


class _PlainRows:
    """A window source by plain index_select and slicing: autograd's own gradient per step."""

    def __init__(self, source: Tensor) -> None:
        self.source = source

    def __call__(self, rows: Tensor) -> Tensor:
        return self.source.reshape(-1, self.source.shape[-1]).index_select(0, rows)

    def frames(self, start: int, width: int) -> Tensor:
        return self.source[:, start : start + width]


class _IndexSelectRows(LocalityConstrainedAttention):
    """Window rows by plain index_select and slices: autograd's own gradient, one per step."""

    def process_memory(self, memory: Tensor):  # type: ignore[override]
        return self.windowed(_PlainRows(self.memory(memory)), _PlainRows(memory))


class _CellModules(Decoder):
    def training_cells(self, steps, batch_size):  # type: ignore[override]
        return None


class _AutogradTacotron2(Tacotron2Gesture):
    decoder_class = _CellModules


SIZES = dict(
    in_dim=10, out_dim=6, encoder_dim=16, prenet_dim=8, attention_rnn_dim=32,
    decoder_rnn_dim=24, postnet_channels=8,
)  # fmt: skip


def paired_models() -> tuple[Tacotron2Gesture, Tacotron2Gesture, tuple[Tensor, Tensor, Tensor]]:
    """cospeech's model, the same weights under plain autograd, and a padded batch."""
    torch.manual_seed(0)
    attention = dict(class_path="locality_constrained", init_args=dict(window=4))
    ours = Tacotron2Gesture(**SIZES, attention=attention).train()
    reference = _AutogradTacotron2(**SIZES, attention=_IndexSelectRows(32, 16, window=4)).train()
    reference.load_state_dict(ours.state_dict())
    batch = torch.randn(3, 30, 10), torch.tensor([30, 22, 9]), torch.randn(3, 30, 6)
    return ours, reference, batch


@pytest.mark.parametrize("teacher_forcing", [1.0, 0.6])
def test_model_loss_and_gradients_equal_autograds(teacher_forcing):
    """Padded batch, dropout on, scheduled sampling: the same loss and every gradient."""
    ours, reference, (inputs, lengths, targets) = paired_models()

    def loss_and_grads(model: Tacotron2Gesture) -> tuple[Tensor, dict[str, Tensor]]:
        torch.manual_seed(5)  # the same dropout masks and scheduled-sampling draws
        out = model(inputs, lengths, targets, teacher_forcing=teacher_forcing)
        loss = ((out.decoder - targets) ** 2).mean() + ((out.postnet - targets) ** 2).mean()
        model.zero_grad()
        loss.backward()
        return loss.detach(), {n: p.grad.clone() for n, p in model.named_parameters()}

    loss, grads = loss_and_grads(reference)
    our_loss, our_grads = loss_and_grads(ours)
    close(our_loss, loss)
    assert our_grads.keys() == grads.keys()
    for name, grad in grads.items():
        assert grad.abs().max() > 0, name  # every parameter is reached
        close(our_grads[name], grad)


def test_under_bfloat16_autocast_the_gradients_are_as_close_to_fp32_as_autograds():
    ours, reference, (inputs, lengths, targets) = paired_models()

    def gradient(model: Tacotron2Gesture, bf16: bool) -> Tensor:
        torch.manual_seed(5)
        model.zero_grad()
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
            out = model(inputs, lengths, targets, teacher_forcing=0.6)
            loss = ((out.postnet.float() - targets) ** 2).mean()
        loss.backward()
        assert all(p.grad.dtype == torch.float32 for p in model.parameters())
        return torch.cat([p.grad.flatten() for p in model.parameters()])

    fp32 = gradient(reference, bf16=False)
    theirs = float((gradient(reference, bf16=True) - fp32).norm() / fp32.norm())
    mine = float((gradient(ours, bf16=True) - fp32).norm() / fp32.norm())
    assert mine < max(1.5 * theirs, 0.02), (mine, theirs)


def test_deferred_cell_with_its_whole_input_projected_equals_autograd():
    """projected == input_size: the steps multiply only their hidden state."""
    torch.manual_seed(0)
    cell = nn.LSTMCell(6, 5)
    steps, batch = 4, 2
    inputs = torch.randn(batch, steps, 6, requires_grad=True)

    def run(deferred: bool) -> list[Tensor]:
        state = (torch.zeros(batch, 5), torch.zeros(batch, 5))
        runner = DeferredLSTMCell(cell, steps, batch, projected=6) if deferred else None
        projected = runner.project(inputs).unbind(1) if runner else inputs.unbind(1)
        total = torch.zeros(())
        for t in range(steps):
            state = runner((projected[t],), state) if runner else cell(projected[t], state)
            total = total + (state[0] * (t + 1)).sum() + state[1].sum()
        return list(torch.autograd.grad(total, [inputs, *cell.parameters()]))

    for got, expected in zip(run(deferred=True), run(deferred=False), strict=True):
        close(got, expected)
