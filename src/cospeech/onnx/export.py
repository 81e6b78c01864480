"""``export_onnx``: a Tacotron2-family checkpoint as ONNX graphs and plain-data files.

The decoder is exported as one step with fixed shapes, so that any runtime can loop it: the
attention's window is passed in (``W + A + 1`` encoder frames and, around them, the previous
and cumulative weights the location convolution reads), not found by indexing with the step
inside the graph. Where the window lies at step ``t`` is the runtime's arithmetic, written in
``cospeech.json`` and done by :class:`~cospeech.onnx.OnnxGenerator`::

    first = min(max(t - W, 0), L - 1);  last = max(min(t + A, L - 1), first)
    frames first .. first + W + A (clamped to L - 1); blocked (-inf) past last

The prenets' dropout is an input (multipliers, 1 for none), so a runtime may keep the seed's
inference dropout with masks of its own drawing.
"""

from __future__ import annotations

import json
import logging
import warnings
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import Tensor, nn

from cospeech.errors import CospeechError, GenerationError, OutputError
from cospeech.models.tacotron2.network import Tacotron2Gesture
from cospeech.nn.attention import LocalityConstrainedAttention

__all__ = ["FORMAT", "export_onnx"]

#: ``cospeech.json``'s ``format``; its ``version`` changes with the graphs' inputs.
FORMAT = "cospeech-onnx"
VERSION = 1
STATES = ("attention_hidden", "attention_cell", "decoder_hidden", "decoder_cell", "context")


def _prenet(layers: nn.ModuleList, x: Tensor, mask: Tensor) -> Tensor:
    """The prenet with its dropout as multipliers.

    ``mask`` holds every layer's, one after the other along the last axis: 1 where kept (and
    no dropout), 0 or ``1 / (1 - p)`` where dropping.
    """
    start = 0
    for layer in layers:
        width = _width(layer)
        x = F.relu(layer(x)) * mask[..., start : start + width]
        start += width
    return x


def _width(layer: nn.Module) -> int:
    """A prenet layer's output size."""
    assert isinstance(layer, nn.Linear)
    return layer.out_features


class EncoderGraph(nn.Module):
    """Features ``(1, T, in_dim)`` and prenet masks ``(1, T, dim)`` -> memory and its keys.

    The encoder of one unpadded clip (batch one: no packing), and the attention's projection of
    its frames, which every step's window reads.
    """

    def __init__(self, network: Tacotron2Gesture) -> None:
        super().__init__()
        attention = network.decoder.attention
        assert isinstance(attention, LocalityConstrainedAttention)
        self.encoder, self.keys = network.encoder, attention.memory

    def forward(self, features: Tensor, prenet_mask: Tensor) -> tuple[Tensor, Tensor]:
        x = _prenet(self.encoder.prenet.layers, features, prenet_mask).transpose(1, 2)
        for conv in self.encoder.convolutions:
            x = F.relu(conv(x))
        memory, _ = self.encoder.lstm(x.transpose(1, 2))
        return memory, self.keys(memory)


class DecoderStepGraph(nn.Module):
    """One decoder step on its attention window: the previous frame and state in, the next out.

    :meth:`~cospeech.nn.attention.LocalityConstrainedAttention.forward` finds its window by the
    step index; here the window comes in, so the graph's shapes are fixed. Its location
    features are the location convolution over the window's surroundings (no padding) and the
    dense layer, as :class:`~cospeech.nn.attention.LocationSensitiveAttention` computes them.
    """

    def __init__(self, network: Tacotron2Gesture) -> None:
        super().__init__()
        self.decoder = network.decoder
        attention = self.decoder.attention
        assert isinstance(attention, LocalityConstrainedAttention)
        self.attention = attention

    def forward(
        self,
        frame: Tensor,
        attention_hidden: Tensor,
        attention_cell: Tensor,
        decoder_hidden: Tensor,
        decoder_cell: Tensor,
        context: Tensor,
        keys: Tensor,
        values: Tensor,
        location: Tensor,
        blocked: Tensor,
        prenet_mask: Tensor,
    ) -> tuple[Tensor, ...]:
        d, a = self.decoder, self.attention
        x = _prenet(d.prenet.layers, frame, prenet_mask)
        h, c = d.attention_rnn(torch.cat([x, context], -1), (attention_hidden, attention_cell))
        features = F.conv1d(location, a.location_conv.weight).transpose(1, 2)
        hidden = keys + a.location_dense(features) + a.query(h)[:, None]
        weights = torch.softmax(a.v(torch.tanh(hidden))[..., 0] + blocked, dim=1)
        context = torch.bmm(weights[:, None], values)[:, 0]
        dh, dc = d.decoder_rnn(torch.cat([h, context], -1), (decoder_hidden, decoder_cell))
        output = d.projection(torch.cat([dh, context], -1))
        return output, h, c, dh, dc, context, weights


class PostnetGraph(nn.Module):
    """Decoded motion ``(1, T, C)`` -> refined motion: the decoder's plus the postnet's."""

    def __init__(self, network: Tacotron2Gesture) -> None:
        super().__init__()
        self.postnet = network.postnet

    def forward(self, decoded: Tensor) -> Tensor:
        return decoded + self.postnet(decoded)


def export_onnx(checkpoint: str | PathLike[str], out: str | PathLike[str]) -> dict[str, Any]:
    """Exports a Tacotron2-family checkpoint into the folder ``out`` (created).

    It holds ``encoder.onnx``, ``decoder_step.onnx`` and ``postnet.onnx``, ``cospeech.json``
    (the window rule, the states' sizes, the feature pipeline and representation) and
    ``arrays.npz`` (the statistics, and the word vectors where the checkpoint embeds them).

    Returns:
        What ``cospeech.json`` holds.

    Raises:
        GenerationError: The checkpoint's network is not of the Tacotron2 family with a locality
            window (the flow family is not exported).
        OutputError: ``out`` cannot be written.
    """
    from cospeech.inference import InferenceCheckpoint

    contents = InferenceCheckpoint.read(checkpoint)
    network = contents.build_network()
    codec = contents.codec(smoothing=None)
    codec.check_network(network.in_dim, network.out_dim, contents.source)
    attention = getattr(getattr(network, "decoder", None), "attention", None)
    if not isinstance(network, Tacotron2Gesture) or not isinstance(
        attention, LocalityConstrainedAttention
    ):
        raise GenerationError(
            f"export: the {network.family()} network is not exported; ONNX export takes the "
            "Tacotron2 family with a locality-constrained attention (the preset, realtime)"
        )
    bundle = contents.bundle
    folder = Path(out)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create the folder: {exc.strerror or exc}", folder) from exc
    network = network.eval().float()
    decoder = network.decoder
    width = attention.window + attention.ahead + 1
    taps = 2 * attention.halo + 1
    encoder_mask = sum(_width(layer) for layer in network.encoder.prenet.layers)
    decoder_mask = sum(_width(layer) for layer in decoder.prenet.layers)
    frames = 40
    memory_dim = network.encoder.lstm.hidden_size * (2 if network.encoder.lstm.bidirectional else 1)
    sizes = {
        "attention_hidden": decoder.attention_rnn.hidden_size,
        "attention_cell": decoder.attention_rnn.hidden_size,
        "decoder_hidden": decoder.decoder_rnn.hidden_size,
        "decoder_cell": decoder.decoder_rnn.hidden_size,
        "context": memory_dim,
    }
    step_inputs = [torch.zeros(1, network.out_dim)] + [torch.zeros(1, sizes[s]) for s in STATES]
    step_inputs += [
        torch.zeros(1, width, attention.memory.out_features),
        torch.zeros(1, width, memory_dim),
        torch.zeros(1, 2, width + taps - 1),
        torch.zeros(1, width),
        torch.ones(1, decoder_mask),
    ]
    graphs = {
        "encoder.onnx": (
            EncoderGraph(network),
            (torch.zeros(1, frames, network.in_dim), torch.ones(1, frames, encoder_mask)),
            ["features", "prenet_mask"],
            ["memory", "keys"],
        ),
        "decoder_step.onnx": (
            DecoderStepGraph(network),
            tuple(step_inputs),
            ["frame", *STATES, "keys", "values", "location", "blocked", "prenet_mask"],
            ["output", *(f"new_{s}" for s in STATES), "weights"],
        ),
        "postnet.onnx": (
            PostnetGraph(network),
            (torch.zeros(1, frames, network.out_dim),),
            ["decoded"],
            ["refined"],
        ),
    }
    for name, (module, args, inputs, outputs) in graphs.items():
        time_axes: dict[str, dict[int, Any]] | None = None
        if name != "decoder_step.onnx":
            frames_dim = torch.export.Dim("frames", min=1, max=10**7)
            time_axes = {i: {1: frames_dim} for i in inputs}
        _export(module, args, folder / name, inputs, outputs, time_axes)
    meta: dict[str, Any] = {
        "format": FORMAT,
        "version": VERSION,
        "family": network.family(),
        "in_dim": network.in_dim,
        "out_dim": network.out_dim,
        "fps": codec.fps,
        "sample_rate": codec.sample_rate,
        "window": {"behind": attention.window, "ahead": attention.ahead, "halo": attention.halo},
        "states": sizes,
        "prenet": {
            "p": float(decoder.prenet.p),
            "encoder_mask": encoder_mask,
            "decoder_mask": decoder_mask,
            "inference_dropout": bool(network.inference_prenet_dropout),
        },
        "lookahead_frames": getattr(network, "lookahead_frames", None),
        "smoothing": contents.smoothing,
        "normalize_motion": codec.motion_mean is not None,
        "bundle": _plain_bundle(bundle),
    }
    arrays = {
        "feature_mean": codec.stats.mean,
        "feature_std": codec.stats.std,
    }
    if codec.motion_mean is not None and codec.motion_std is not None:
        arrays["motion_mean"], arrays["motion_std"] = codec.motion_mean, codec.motion_std
    matrix = (bundle.get("word_vectors") or {}).get("matrix")
    if isinstance(matrix, torch.Tensor):
        arrays["word_vectors"] = matrix.float().numpy()
    np.savez(folder / "arrays.npz", **arrays)  # type: ignore[arg-type]
    (folder / "cospeech.json").write_text(json.dumps(meta, indent=1), encoding="utf-8")
    return meta


def _plain_bundle(bundle: dict[str, Any]) -> dict[str, Any]:
    """The bundle as JSON data: the word vectors' matrix goes to ``arrays.npz``."""
    plain = dict(bundle)
    vectors = plain.get("word_vectors")
    if isinstance(vectors, dict) and "matrix" in vectors:
        plain["word_vectors"] = {**vectors, "matrix": "arrays.npz:word_vectors"}
    plain.pop("recipe", None)
    return plain


def _export(
    module: nn.Module,
    args: tuple[Tensor, ...],
    path: Path,
    inputs: list[str],
    outputs: list[str],
    dynamic: dict[str, dict[int, Any]] | None,
) -> None:
    quiet = logging.getLogger("torch.onnx")
    level = quiet.level
    quiet.setLevel(logging.ERROR)  # its notes on torchvision's operators, absent here
    with warnings.catch_warnings(), torch.no_grad():
        warnings.simplefilter("ignore")  # the exporter's notes on its own internals
        try:
            program = torch.onnx.export(
                module,
                args,
                input_names=inputs,
                output_names=outputs,
                dynamic_shapes=None if dynamic is None else tuple(dynamic.values()),
                dynamo=True,
                external_data=False,
                verbose=False,
            )
        except Exception as exc:  # the exporter's own errors are many kinds
            raise CospeechError(f"export: {path.name}: torch.onnx.export failed: {exc}") from exc
        finally:
            quiet.setLevel(level)
    assert program is not None
    program.save(str(path))
    if dynamic is not None:
        _free_time_axis(path)


def _free_time_axis(path: Path) -> None:
    """Marks the outputs' time axis as free, as the inputs' is.

    The exporter writes the LSTM's output length as the example's (40 frames); ONNX Runtime
    runs any length but warns on every call that the shape differs from the model's.
    """
    import onnx

    model = onnx.load(str(path))
    for output in model.graph.output:
        dims = output.type.tensor_type.shape.dim
        if len(dims) > 1 and dims[1].HasField("dim_value"):
            dims[1].dim_param = "frames"
    del model.graph.value_info[:]  # the intermediate shapes, some fixed the same way
    onnx.save(model, str(path))
