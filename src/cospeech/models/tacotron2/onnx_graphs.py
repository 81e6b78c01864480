"""The Tacotron2 family as ONNX graphs: the encoder, one decoder step and the postnet.

The decoder is exported as one step with fixed shapes, so that any runtime can loop it: the
attention's window is passed in (``W + A + 1`` encoder frames and, around them, the previous
and cumulative weights the location convolution reads), not found by indexing with the step
inside the graph. Where the window lies at step ``t`` is the runtime's arithmetic, written in
``cospeech.json`` and done by :class:`~cospeech.onnx.OnnxGenerator`::

    first = min(max(t - W, 0), L - 1);  last = max(min(t + A, L - 1), first)
    frames first .. first + W + A (clamped to L - 1); blocked (-inf) past last

The prenets' dropout is an input (multipliers, 1 for none), so a runtime may keep the seed's
inference dropout with masks of its own drawing. :func:`onnx_graphs` is what
:meth:`Tacotron2Gesture.onnx_graphs <cospeech.models.tacotron2.Tacotron2Gesture.onnx_graphs>`
gives :func:`cospeech.onnx.export_onnx`, which writes them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from cospeech.errors import GenerationError
from cospeech.models.base import OnnxGraph, OnnxGraphs
from cospeech.models.tacotron2.attention import LocalityConstrainedAttention

if TYPE_CHECKING:
    from cospeech.models.tacotron2.network import Tacotron2Gesture

__all__ = ["STATES", "onnx_graphs"]

#: The decoder step's recurrent state, in the order of its inputs and outputs.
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

    :meth:`~cospeech.models.tacotron2.attention.LocalityConstrainedAttention.forward` finds
    its window by the step index; here the window comes in, so the graph's shapes are fixed.
    Its location features are the location convolution over the window's surroundings (no
    padding) and the dense layer, as
    :class:`~cospeech.models.tacotron2.attention.LocationSensitiveAttention` computes them.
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


def onnx_graphs(network: Tacotron2Gesture) -> OnnxGraphs:
    """The network's three graphs with example inputs, and the window, state and prenet sizes.

    Raises:
        GenerationError: The attention is not locality-constrained (no fixed window to cut).
    """
    attention = network.decoder.attention
    if not isinstance(attention, LocalityConstrainedAttention):
        raise GenerationError(
            f"export: the {network.family()} network's {type(attention).__name__} is not "
            "exported; ONNX export takes the Tacotron2 family with a locality-constrained "
            "attention (the preset, realtime)"
        )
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
        "encoder.onnx": OnnxGraph(
            EncoderGraph(network),
            (torch.zeros(1, frames, network.in_dim), torch.ones(1, frames, encoder_mask)),
            ["features", "prenet_mask"],
            ["memory", "keys"],
            free_time=True,
        ),
        "decoder_step.onnx": OnnxGraph(
            DecoderStepGraph(network),
            tuple(step_inputs),
            ["frame", *STATES, "keys", "values", "location", "blocked", "prenet_mask"],
            ["output", *(f"new_{s}" for s in STATES), "weights"],
            free_time=False,
        ),
        "postnet.onnx": OnnxGraph(
            PostnetGraph(network),
            (torch.zeros(1, frames, network.out_dim),),
            ["decoded"],
            ["refined"],
            free_time=True,
        ),
    }
    meta: dict[str, Any] = {
        "window": {"behind": attention.window, "ahead": attention.ahead, "halo": attention.halo},
        "states": sizes,
        "prenet": {
            "p": float(decoder.prenet.p),
            "encoder_mask": encoder_mask,
            "decoder_mask": decoder_mask,
            "inference_dropout": bool(network.inference_prenet_dropout),
        },
        "lookahead_frames": getattr(network, "lookahead_frames", None),
    }
    return OnnxGraphs(graphs, meta)
