"""The model protocol's contract, over every registered family."""

from __future__ import annotations

import importlib
import inspect
import subprocess
import sys

import pytest
import torch

from cospeech.errors import GenerationError
from cospeech.models import NETWORKS, GestureNetwork, build_network
from cospeech.parts import part_spec

# Small sizes per family, so the contract runs in seconds.
SMALL = {
    "tacotron2": {
        "encoder_dim": 16, "prenet_dim": 8, "attention_rnn_dim": 16, "decoder_rnn_dim": 16,
        "postnet_channels": 8, "inference_prenet_dropout": False,
    },
    "flow": {"dim": 16, "layers": 1, "heads": 2, "radius": 4, "ff_dim": 16, "seed_frames": 4},
}  # fmt: skip
SMALL["flow_velocity"] = SMALL["flow"]
SMALL["tacotron2_streaming"] = SMALL["tacotron2"]


@pytest.mark.parametrize("family", NETWORKS.names())
def test_every_family_keeps_the_protocol(family):
    torch.manual_seed(0)
    spec = {"class_path": family, "init_args": {"in_dim": 7, "out_dim": 5, **SMALL[family]}}
    net = build_network(spec)
    assert isinstance(net, GestureNetwork) and (net.in_dim, net.out_dim) == (7, 5)
    assert part_spec(build_network(part_spec(net))) == part_spec(net)
    inputs, targets = torch.randn(2, 12, 7), torch.randn(2, 12, 5)
    lengths = torch.tensor([12, 8])
    out = net.train()(inputs, lengths, targets)
    assert out.decoder.shape == out.postnet.shape == targets.shape
    assert out.postnet[1, 8:].abs().max() == 0
    total, _ = net.default_loss(3)(out, targets, lengths)
    total.backward()
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in net.parameters())
    net.eval()
    cache = net.generation_cache(2)
    gen = net.generate(inputs, lengths, seed=3, keep_alignments=False, cache=cache)
    assert gen.postnet.shape == targets.shape and gen.postnet[1, 8:].abs().max() == 0
    torch.testing.assert_close(net.generate(inputs, lengths, seed=3).postnet, gen.postnet)
    # Its options are keyword arguments of generate, with their defaults.
    parameters = inspect.signature(type(net).generate).parameters
    for name, default in net.generation_options().items():
        assert parameters[name].default == default
    assert net.check_generation_options(dict(net.generation_options())) is not None
    # It streams what it generates for the whole clip, or says it cannot.
    try:
        stream = net.stream()
    except GenerationError as exc:
        assert "cannot stream" in str(exc)
    else:
        pieces = [stream.push(inputs[0, :5]), stream.push(inputs[0, 5:]), stream.finish()]
        whole = net.generate(inputs[:1], seed=3).postnet[0]
        torch.testing.assert_close(torch.cat(pieces), whole, atol=1e-5, rtol=1e-5)


MOVED = {
    **{f"cospeech.nn.{m}": f"cospeech.execution.{m}" for m in (
        "fused", "deferred", "teacher_forced", "free_run", "context_split", "gates", "product",
        "quantize", "dropout",
    )},
    "cospeech.nn.tacotron2": "cospeech.models.tacotron2.layers",
    "cospeech.nn.prenet": "cospeech.models.tacotron2.prenet",
    "cospeech.models.tacotron2_gesture": "cospeech.models.tacotron2.network",
    "cospeech.models.reference": "cospeech.models.tacotron2.reference",
}  # fmt: skip


@pytest.mark.parametrize(("old", "new"), MOVED.items())
def test_old_module_paths_import_the_moved_modules(old, new):
    assert importlib.import_module(old) is importlib.import_module(new)


def test_the_networks_and_inference_import_no_lightning():
    code = (
        "import sys, cospeech.models, cospeech.execution.quantize, cospeech.generate, "
        "cospeech.stream, cospeech.onnx; "
        "print(sorted(m for m in sys.modules if m.split('.')[0].endswith('lightning')))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and done.stdout.strip() == "[]", done.stderr
