"""The decoder's free run (buffers allocated once per sequence) gives the stepwise results."""

import pytest
import torch

from cospeech.execution.fused import FusedLSTMCell, ifog_gates
from cospeech.execution.gates import GateBuffer
from cospeech.execution.product import KINDS, FixedProduct, onednn_available
from cospeech.execution.quantize import quantize
from cospeech.models import Tacotron2Gesture
from cospeech.models.tacotron2.attention import ATTENTIONS, LocalityConstrainedAttention
from cospeech.models.tacotron2.attention.sliding import SlidingWindowRun
from cospeech.models.tacotron2.prenet import Prenet

ENCODER, ATTENTION_RNN = 16, 32


def attention(name: str):
    kwargs = {"attention_dim": 8}
    if name not in ("content", "stepwise_monotonic"):
        kwargs["n_filters"] = 4
        kwargs["kernel_size"] = 7
    if name in ("locality_constrained", "locality_lookahead"):
        kwargs["window"] = 5
    if name == "locality_lookahead":
        kwargs["lookahead"] = 2
    return ATTENTIONS.get(name)(ATTENTION_RNN, ENCODER, **kwargs)


def small_model(name: str = "locality_constrained", seed: int = 0) -> Tacotron2Gesture:
    torch.manual_seed(seed)
    return Tacotron2Gesture(
        in_dim=10, out_dim=6, encoder_dim=ENCODER, prenet_dim=8,
        attention_rnn_dim=ATTENTION_RNN, decoder_rnn_dim=24, postnet_channels=8,
        attention=attention(name),
    ).eval()  # fmt: skip


def both_ways(model, memory, lengths, dropout=False, cells=None):
    """(free run, stepwise loop) outputs and alignments, dropout drawn from the same seed."""
    with torch.no_grad():
        runs = []
        for method in (model.decoder, model.decoder.stepwise):
            generator = torch.Generator().manual_seed(7)
            runs.append(method(memory, lengths, None, dropout, generator=generator, cells=cells))
    return runs


# Lengths that reach every path of the sliding window: a clip shorter than the window, one of
# a single frame, a longer one (at batch one the cells take the context from the memory's
# projection), a batch of one length, and unequal lengths (whose last steps each item's window
# takes on its own).
LENGTHS = [[3], [1], [40], [20, 20], [23, 9, 16, 1]]


@pytest.mark.parametrize("lengths", LENGTHS, ids=str)
@pytest.mark.parametrize("name", ATTENTIONS.names())
def test_free_run_equals_the_stepwise_loop(name, lengths):
    model = small_model(name)
    lengths = torch.tensor(lengths)
    memory = torch.randn(len(lengths), int(lengths.max()), ENCODER)
    memory = memory * (torch.arange(memory.shape[1])[None, :, None] < lengths[:, None, None])
    (free, free_alignments), (stepwise, stepwise_alignments) = both_ways(model, memory, lengths)
    torch.testing.assert_close(free, stepwise, atol=1e-6, rtol=1e-6)
    torch.testing.assert_close(free_alignments, stepwise_alignments, atol=1e-6, rtol=1e-6)


def test_free_run_draws_the_same_prenet_dropout():
    model = small_model()
    lengths = torch.tensor([30, 30])
    memory = torch.randn(2, 30, ENCODER)
    (free, _), (stepwise, _) = both_ways(model, memory, lengths, dropout=True)
    (undropped, _), _ = both_ways(model, memory, lengths, dropout=False)
    torch.testing.assert_close(free, stepwise, atol=1e-6, rtol=1e-6)
    assert (free - undropped).abs().max() > 1e-3  # the dropout did happen


def test_a_prenet_with_its_own_forward_is_called_as_it_is():
    class Louder(Prenet):
        def forward(self, x, dropout, generator=None):
            return 4 * super().forward(x, dropout, generator)

    model = small_model()
    louder = model.decoder.prenet = Louder(6, [8, 8])
    lengths = torch.tensor([30])
    memory = torch.randn(1, 30, ENCODER)
    (free, _), (stepwise, _) = both_ways(model, memory, lengths, dropout=True)
    torch.testing.assert_close(free, stepwise, atol=1e-6, rtol=1e-6)
    model.decoder.prenet = Prenet(6, [8, 8])
    model.decoder.prenet.load_state_dict(louder.state_dict())
    (plain, _), _ = both_ways(model, memory, lengths, dropout=True)
    assert (plain - free).abs().max() > 1e-3  # its forward mattered


def test_free_run_with_int8_cells_and_cells_built_once():
    model = quantize(small_model())
    lengths = torch.tensor([25, 12, 25])
    memory = torch.randn(3, 25, ENCODER)
    cells = model.decoder.inference_cells(3)
    (free, _), (stepwise, _) = both_ways(model, memory, lengths, cells=cells)
    torch.testing.assert_close(free, stepwise, atol=1e-6, rtol=1e-6)
    (again, _), _ = both_ways(model, memory, lengths, cells=cells)
    assert torch.equal(again, free)  # the cells keep no state between calls


def batch_one_cells(model, layout="transposed"):
    """Batch-one fused cells in ``layout`` (the transposed one splits the context out)."""
    decoder = model.decoder
    return tuple(
        FusedLSTMCell.of(c, 1, layout) for c in (decoder.attention_rnn, decoder.decoder_rnn)
    )


@pytest.mark.parametrize("layout", ["transposed", "onednn"])
def test_free_run_at_batch_one_in_either_fp32_layout(layout):
    if layout == "onednn" and not onednn_available():
        pytest.skip("no oneDNN here")
    model = small_model()
    cells = batch_one_cells(model, layout)
    memory, lengths = torch.randn(1, 30, ENCODER), torch.tensor([30])
    (free, _), (stepwise, _) = both_ways(model, memory, lengths, cells=cells)
    torch.testing.assert_close(free, stepwise, atol=1e-6, rtol=1e-6)


@pytest.mark.parametrize("int8", [False, True], ids=["fp32", "int8"])
@pytest.mark.parametrize("batch", [1, 2])
def test_cells_take_the_context_from_the_projected_memory_at_batch_one(monkeypatch, batch, int8):
    import cospeech.execution.product as product

    monkeypatch.setattr(product, "intel_cpu", lambda: True)  # fp32's transposed layout splits
    float_model = small_model()
    model = quantize(float_model) if int8 else float_model
    attends = []
    run = SlidingWindowRun.attend
    monkeypatch.setattr(
        SlidingWindowRun, "attend", lambda self, *args: attends.append(1) or run(self, *args)
    )
    lengths = torch.full((batch,), 30)
    memory = torch.randn(batch, 30, ENCODER)
    (free, _), (stepwise, _) = both_ways(model, memory, lengths)
    assert len(attends) == (2 * 30 if batch == 1 else 0)  # both cells' share, every step
    if int8 and batch == 1:
        # The int8 rest of the input is quantised without the context, which stays float: not
        # the unsplit int8 path's numbers, but as close to fp32 (tiny model: both about 1.3e-3
        # on average over four seeds; a wrong bias or window would be far off).
        (exact, _), _ = both_ways(float_model, memory, lengths)
        split_error = (free - exact).abs().mean()
        assert split_error < 1.5 * (stepwise - exact).abs().mean()
    else:
        torch.testing.assert_close(free, stepwise, atol=1e-6, rtol=1e-6)


def test_fp32_cells_built_once_keep_their_context_split():
    model = small_model()
    cells = batch_one_cells(model)
    memory, lengths = torch.randn(1, 30, ENCODER), torch.tensor([30])
    (first, _), (stepwise, _) = both_ways(model, memory, lengths, cells=cells)
    torch.testing.assert_close(first, stepwise, atol=1e-6, rtol=1e-6)
    start, stop = ATTENTION_RNN, ATTENTION_RNN + ENCODER  # the decoder cell's context columns
    split = cells[1].split_context(start, stop)
    assert cells[1].split_context(start, stop) is split  # copied once, not per call
    weight = cells[1].product.weight  # transposed: a row per input column
    assert torch.equal(split.rest, torch.cat([weight[:start], weight[stop:]]))
    assert torch.equal(split.context, weight[start:stop])
    (again, _), _ = both_ways(model, memory, lengths, cells=cells)
    assert torch.equal(again, first)


def test_generation_runs_free_only_in_eval_mode(monkeypatch):
    model = small_model()
    calls = []
    run = type(model.decoder.attention).inference_run
    monkeypatch.setattr(
        LocalityConstrainedAttention,
        "inference_run",
        lambda self, *args: calls.append(1) or run(self, *args),
    )
    inputs = torch.randn(1, 12, 10)
    model.generate(inputs, prenet_dropout=False)
    assert calls == [1]
    model.train()  # the cells' state dropout is a training thing: the stepwise loop runs it
    model.generate(inputs, prenet_dropout=False)
    assert calls == [1]


@pytest.mark.parametrize("batch", [1, 3])
def test_gate_buffer_equals_ifog_gates(batch):
    torch.manual_seed(0)
    pre, c = torch.randn(batch, 64), torch.randn(batch, 16)
    expected_h, expected_c = ifog_gates(pre, c)
    gates = GateBuffer(batch, 16, pre)
    gates.all.copy_(pre)
    h = torch.empty(batch, 16)
    gates.finish(c, h)
    assert torch.equal(h, expected_h)
    assert torch.equal(c, expected_c)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("rows", [1, 4])
def test_fixed_product_writes_into_out(kind, rows):
    if kind == "onednn" and not onednn_available():
        pytest.skip("no oneDNN here")
    torch.manual_seed(0)
    weight, bias = torch.randn(12, 20), torch.randn(12)
    product = FixedProduct.of(weight, bias, rows, kind)
    wide = torch.randn(rows, 30)
    x = wide[:, 5:25]  # a strided slice, as the free run's cells read their input
    out = torch.full((rows, 12), torch.nan)
    assert product(x, out=out) is out
    torch.testing.assert_close(out, x @ weight.t() + bias)
