"""``StreamingTacotron2``: Tacotron2 with a bounded look-ahead, fed features as they come.

The preset's encoder is a bidirectional LSTM over the utterance and its attention window
reaches 30 frames ahead, so its first pose waits for the whole clip. Here every part reads a
fixed number of frames ahead and no more: the encoder's convolutions ``encoder_lookahead``
frames (the first layers one each), its LSTM none (one direction), the attention ``A``
(:class:`~cospeech.models.tacotron2.attention.LookaheadLocalityAttention`), the postnet
``postnet_lookahead``. Pose ``t`` is then decided once feature frame ``t + lookahead_frames``
is in: :meth:`StreamingTacotron2.stream` carries every layer's state from one chunk of frames
to the next and gives the same frames as :meth:`~Tacotron2Gesture.generate` on the whole clip
(to rounding; ``tests/models/test_streaming.py``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from cospeech.errors import ConfigError, GenerationError
from cospeech.execution.deferred import DeferredRows
from cospeech.models.base import NETWORKS, NetworkStream
from cospeech.models.tacotron2.attention import Attention, LookaheadLocalityAttention
from cospeech.models.tacotron2.attention.location import LocalityConstrainedAttention
from cospeech.models.tacotron2.layers import ConvBlock, DecoderState, Encoder, Postnet
from cospeech.models.tacotron2.network import Tacotron2Gesture

__all__ = [
    "CausalEncoder",
    "CausalPostnet",
    "ShiftedConvBlock",
    "StreamingTacotron2",
    "Tacotron2Stream",
    "right_contexts",
]


def right_contexts(total: int, layers: int, kernel_size: int, part: str) -> list[int]:
    """Frames each layer reads ahead: ``total`` spread from the first layer on, ``k // 2`` each.

    Raises:
        ConfigError: ``total`` is negative or more than the layers can read ahead.
    """
    most = layers * (kernel_size // 2)
    if isinstance(total, bool) or not isinstance(total, int) or not 0 <= total <= most:
        raise ConfigError(
            f"{part}: look-ahead must be a whole number of frames from 0 to {most} "
            f"({layers} layers of kernel {kernel_size}), got {total!r}"
        )
    out = []
    for _ in range(layers):
        out.append(min(kernel_size // 2, total))
        total -= out[-1]
    return out


class ShiftedConvBlock(ConvBlock):
    """:class:`ConvBlock` reading ``right`` frames ahead and ``kernel_size - 1 - right`` behind.

    Args:
        in_channels: Input channels.
        out_channels: Output channels.
        kernel_size: Width.
        right: Frames ahead (0: causal).
    """

    def __init__(self, in_channels: int, out_channels: int, kernel_size: int, right: int) -> None:
        super().__init__(in_channels, out_channels, kernel_size)
        self.conv.padding = (0,)
        self.left, self.right = kernel_size - 1 - right, right

    def forward(self, x: Tensor) -> Tensor:
        """``(B, C_in, T)`` -> ``(B, C_out, T)``, zeros beyond both ends."""
        return self.valid(F.pad(x, (self.left, self.right)))

    def valid(self, x: Tensor) -> Tensor:
        """``(B, C_in, T)`` -> ``(B, C_out, T - kernel_size + 1)``: no padding."""
        return self.norm(self.conv(x))

    def folded(self) -> tuple[Tensor, Tensor]:
        """The convolution, then the batch norm's running statistics, as one linear map.

        Returns:
            ``(C_out, C_in * k)`` weight and ``(C_out,)`` bias, applied to a frame's unfolded
            ``(C_in, k)`` patch.
        """
        norm, conv = self.norm, self.conv
        assert norm.running_var is not None and norm.running_mean is not None
        scale = norm.weight / torch.sqrt(norm.running_var + norm.eps)
        weight = conv.weight.reshape(conv.out_channels, -1) * scale[:, None]
        bias = conv.bias if conv.bias is not None else torch.zeros_like(scale)
        return weight.detach(), ((bias - norm.running_mean) * scale + norm.bias).detach()


class CausalEncoder(Encoder):
    """The encoder with shifted convolutions and a one-way LSTM: ``lookahead`` frames ahead.

    Args:
        in_dim: Input features per frame.
        dim: Width of the prenet, convolutions and LSTM.
        n_convolutions: Convolution layers.
        kernel_size: Their width.
        dropout: Dropout after each convolution, in training.
        lookahead: Frames the convolutions read ahead in all.
    """

    def __init__(
        self,
        in_dim: int,
        dim: int = 512,
        n_convolutions: int = 3,
        kernel_size: int = 5,
        dropout: float = 0.5,
        lookahead: int = 1,
    ) -> None:
        super().__init__(in_dim, dim, n_convolutions, kernel_size, dropout)
        rights = right_contexts(lookahead, n_convolutions, kernel_size, "encoder")
        self.convolutions = nn.ModuleList(
            ShiftedConvBlock(dim, dim, kernel_size, r) for r in rights
        )
        self.lstm = nn.LSTM(dim, dim, batch_first=True)
        self.lookahead = lookahead


class CausalPostnet(Postnet):
    """The postnet with shifted convolutions: ``lookahead`` frames ahead in all.

    Args:
        dim: Motion channels.
        channels: Hidden channels.
        n_convolutions: Layers.
        kernel_size: Width.
        dropout: In training.
        lookahead: Frames read ahead (0: causal).
    """

    def __init__(
        self,
        dim: int,
        channels: int = 512,
        n_convolutions: int = 5,
        kernel_size: int = 5,
        dropout: float = 0.5,
        lookahead: int = 0,
    ) -> None:
        super().__init__(dim, channels, n_convolutions, kernel_size, dropout)
        rights = right_contexts(lookahead, n_convolutions, kernel_size, "postnet")
        sizes = [dim] + [channels] * (n_convolutions - 1) + [dim]
        self.convolutions = nn.ModuleList(
            ShiftedConvBlock(a, b, kernel_size, r)
            for a, b, r in zip(sizes[:-1], sizes[1:], rights, strict=True)
        )
        self.lookahead = lookahead


@NETWORKS.register("tacotron2_streaming")
class StreamingTacotron2(Tacotron2Gesture):
    """Tacotron2 that reads a bounded number of frames ahead, so it can stream (``realtime``).

    Arguments as :class:`~cospeech.models.Tacotron2Gesture`'s, and:

    Args:
        encoder_lookahead: Frames the encoder's convolutions read ahead (1).
        postnet_lookahead: Frames the postnet reads ahead (0).

    The attention must bound its own look-ahead (``locality_lookahead``; default ``W`` = 30,
    ``A`` = 0). Pose ``t`` needs feature frames up to ``t + lookahead_frames``.
    """

    encoder_class = CausalEncoder
    postnet_class = CausalPostnet

    def __init__(
        self,
        in_dim: int | None = 427,
        out_dim: int | None = 78,
        encoder_dim: int = 512,
        encoder_convolutions: int = 3,
        encoder_kernel: int = 5,
        prenet_dim: int = 256,
        attention_rnn_dim: int = 1024,
        decoder_rnn_dim: int = 1024,
        attention: Callable[[int, int], Attention] = (
            lambda query_dim, memory_dim: LookaheadLocalityAttention(
                query_dim,
                memory_dim,
                attention_dim=128,
                n_filters=32,
                kernel_size=31,
                window=30,
                lookahead=0,
            )
        ),
        postnet_channels: int = 512,
        postnet_convolutions: int = 5,
        postnet_kernel: int = 5,
        p_attention_dropout: float = 0.1,
        p_decoder_dropout: float = 0.1,
        inference_prenet_dropout: bool = False,
        encoder_lookahead: int = 1,
        postnet_lookahead: int = 0,
    ) -> None:
        # Read by make_encoder and make_postnet, which the base constructor calls.
        self.encoder_lookahead, self.postnet_lookahead = encoder_lookahead, postnet_lookahead
        super().__init__(
            in_dim, out_dim, encoder_dim, encoder_convolutions, encoder_kernel, prenet_dim,
            attention_rnn_dim, decoder_rnn_dim, attention, postnet_channels, postnet_convolutions,
            postnet_kernel, p_attention_dropout, p_decoder_dropout, inference_prenet_dropout,
        )  # fmt: skip
        if not isinstance(self.decoder.attention, LocalityConstrainedAttention):
            raise ConfigError(
                f"attention: {type(self.decoder.attention).__name__} reads the whole memory; "
                "a streaming network needs a bounded look-ahead (locality_lookahead)"
            )

    def make_encoder(self, in_dim: int, dim: int, n_convolutions: int, kernel_size: int) -> Encoder:  # noqa: D102
        return CausalEncoder(
            in_dim, dim, n_convolutions, kernel_size, lookahead=self.encoder_lookahead
        )

    def make_postnet(
        self, dim: int, channels: int, n_convolutions: int, kernel_size: int
    ) -> Postnet:
        """A :class:`CausalPostnet` reading ``postnet_lookahead`` frames ahead."""
        return CausalPostnet(
            dim, channels, n_convolutions, kernel_size, lookahead=self.postnet_lookahead
        )

    @property
    def lookahead_frames(self) -> int:
        """Feature frames past pose ``t`` that it waits for: encoder + attention + postnet."""
        attention = self.decoder.attention
        assert isinstance(attention, LocalityConstrainedAttention)
        return self.encoder_lookahead + attention.ahead + self.postnet_lookahead

    def stream(self, prenet_dropout: bool | None = None, **options: Any) -> Tacotron2Stream:
        """A :class:`Tacotron2Stream` of this network (eval mode, no autograd inside).

        Raises:
            GenerationError: With prenet dropout on: its masks are drawn for whole clips, so a
                stream could not give the clip's frames.
        """
        self.check_generation_options(options)
        dropout = self.inference_prenet_dropout if prenet_dropout is None else prenet_dropout
        if dropout:
            raise GenerationError(
                "streaming needs deterministic generation: this network keeps the prenet "
                "dropout on at inference (inference_prenet_dropout); pass prenet_dropout=False"
            )
        return Tacotron2Stream(self)


class ConvStackStream:
    """Shifted convolution layers fed frames as they come, each holding the inputs it still reads.

    A chunk gives each layer a few frames, where ``conv1d`` costs about a millisecond a call
    whatever the length (512 channels, kernel 5, 2 cores): each layer runs instead as one
    product of its folded weights (the convolution and the eval-mode batch norm, one matrix)
    with the unfolded frames, channels-last (equal to the layer to rounding).

    Args:
        blocks: The layers, in order (eval mode: their batch norms' running statistics).
        activate: ``(layer index, output) -> next input``.
        like: A tensor of the dtype and device to run in.
    """

    def __init__(
        self,
        blocks: Iterable[nn.Module],
        activate: Callable[[int, Tensor], Tensor],
        like: Tensor,
    ) -> None:
        given = list(blocks)
        self.blocks = [b for b in given if isinstance(b, ShiftedConvBlock)]
        if len(self.blocks) != len(given):
            raise TypeError("a convolution stream needs ShiftedConvBlock layers")
        self.activate = activate
        self.folded = [b.folded() for b in self.blocks]
        # The zeros before the first frame, as the offline layer pads.
        self.held = [like.new_zeros(1, b.left, b.conv.in_channels) for b in self.blocks]

    def push(self, x: Tensor, final: bool = False) -> Tensor:
        """``(1, n, C_in)`` new frames -> ``(1, m, C_out)`` the outputs they decide.

        With ``final``, the last inputs are followed by each layer's zeros past the end.
        """
        for i, block in enumerate(self.blocks):
            parts = [self.held[i], x]
            if final:
                parts.append(x.new_zeros(1, block.right, x.shape[2]))
            held = torch.cat(parts, 1)
            width = block.conv.kernel_size[0]
            ready = held.shape[1] - width + 1
            if ready <= 0:
                self.held[i] = held
                x = x.new_zeros(1, 0, block.conv.out_channels)
                continue
            self.held[i] = held[:, ready:]
            patches = held.unfold(1, width, 1).reshape(1, ready, -1)  # (1, m, C_in * k)
            weight, bias = self.folded[i]
            x = self.activate(i, F.linear(patches, weight, bias))
        return x


class Tacotron2Stream(NetworkStream):
    """One stream of :class:`StreamingTacotron2`: feature frames in, poses out, state carried.

    Each :meth:`push` runs the encoder over the new frames, the decoder over every step whose
    attention window the encoder has now given, and the postnet over what it can decide.
    """

    def __init__(self, network: StreamingTacotron2) -> None:
        self.network = network.eval()
        self.lookahead_frames = network.lookahead_frames
        like = next(network.parameters())
        self.like = like.new_zeros(())
        encoder, decoder = network.encoder, network.decoder
        attention = decoder.attention
        assert isinstance(attention, LocalityConstrainedAttention)
        self.attention = attention
        self.ahead = attention.ahead
        self.encoder_convs = ConvStackStream(
            encoder.convolutions, lambda i, y: F.relu(y), self.like
        )
        last = len(network.postnet.convolutions) - 1
        self.postnet_convs = ConvStackStream(
            network.postnet.convolutions, lambda i, y: y if i == last else torch.tanh(y), self.like
        )
        self.lstm_state: tuple[Tensor, Tensor] | None = None
        self.frames = 0  # memory frames
        self.capacity = 0
        self.memory = self.like.new_zeros(1, 0, encoder.lstm.hidden_size)
        self.keys = self.like.new_zeros(1, 0, attention.memory.out_features)
        self.state: DecoderState | None = None
        self.cells = decoder.inference_cells(1)
        self.previous = self.like.new_zeros(1, decoder.out_dim)  # the go frame
        self.step = 0
        self.pending = self.like.new_zeros(1, 0, decoder.out_dim)  # decoded, not yet refined
        # The attention's view of the memory buffers: (frames, lengths, WindowedMemory).
        self._window: tuple[int, Tensor, Any] | None = None
        self.finished = False

    @torch.no_grad()
    def push(self, features: Tensor) -> Tensor:  # noqa: D102
        if self.finished:
            raise GenerationError("the stream is finished; start a new one")
        self._encode(features, final=False)
        # Step t reads memory up to t + A.
        return self._decode_and_refine(self.frames - self.ahead, final=False)

    @torch.no_grad()
    def finish(self) -> Tensor:  # noqa: D102
        if self.finished:
            raise GenerationError("the stream is already finished")
        self.finished = True
        self._encode(self.like.new_zeros(0, self.network.in_dim), final=True)
        return self._decode_and_refine(self.frames, final=True)

    def _encode(self, features: Tensor, final: bool) -> None:
        encoder = self.network.encoder
        x = features.to(self.like)[None]
        x = self.encoder_convs.push(encoder.prenet(x, False), final)
        if x.shape[1] == 0:
            return
        self._append(self._lstm(x))

    def _lstm(self, x: Tensor) -> Tensor:
        """The encoder's one-way LSTM over ``(1, n, D)`` new frames, its state carried.

        As its equations: the input's share of the gates in one product for the chunk, then
        one product a frame (``nn.LSTM`` on a few frames cost three times that).
        """
        lstm = self.network.encoder.lstm
        if self.lstm_state is None:
            zeros = x.new_zeros(1, lstm.hidden_size)
            self.lstm_state = (zeros, zeros)
        h, c = self.lstm_state
        w_ih, w_hh, b_ih, b_hh = (
            getattr(lstm, f"{name}_l0") for name in ("weight_ih", "weight_hh", "bias_ih", "bias_hh")
        )
        gates = F.linear(x[0], w_ih, b_ih + b_hh)
        out = []
        for row in gates:
            i, f, g, o = (row + F.linear(h, w_hh)).chunk(4, 1)
            c = torch.sigmoid(f) * c + torch.sigmoid(i) * torch.tanh(g)
            h = torch.sigmoid(o) * torch.tanh(c)
            out.append(h)
        self.lstm_state = (h, c)
        return torch.stack(out, 1)

    def _append(self, memory: Tensor) -> None:
        n = memory.shape[1]
        if self.frames + n > self.capacity:  # grow the buffers (and the state's weights) 2x
            capacity = max(2 * self.capacity, self.frames + n, 64)
            self.memory = _grown(self.memory, capacity)
            self.keys = _grown(self.keys, capacity)
            if self.state is not None:
                old = self.state.attention
                self.state.attention = type(old)(
                    _grown(old.weights, capacity), _grown(old.cumulative, capacity), old.extra
                )
            self.capacity = capacity
        self.memory[:, self.frames : self.frames + n] = memory
        self.keys[:, self.frames : self.frames + n] = self.attention.memory(memory)
        self.frames += n

    def _decode_and_refine(self, until: int, final: bool) -> Tensor:
        decoder = self.network.decoder
        n = self.frames if final else self.capacity  # the attention's sequence
        memory, keys = self.memory[:, :n], self.keys[:, :n]
        if self._window is None or self._window[0] != n:  # built again only when it grows
            lengths = torch.tensor([n], device=memory.device)
            windowed = self.attention.windowed(DeferredRows(keys), DeferredRows(memory))
            self._window = (n, lengths, windowed)
        _, lengths, processed = self._window
        if self.state is None:
            if until <= 0 and not final:
                return self.like.new_zeros(0, decoder.out_dim)
            self.state = decoder.init_state(memory, lengths)
        state = self.state
        if final:  # the clip's length is known: the windows shrink onto its last frames
            state.attention = type(state.attention)(
                state.attention.weights[:, :n], state.attention.cumulative[:, :n],
                state.attention.extra,
            )  # fmt: skip
        project = (lambda frame: frame) if self.cells is None else self.cells[0].project
        decoded = []
        for t in range(self.step, until):
            frame = project(decoder.prenet(self.previous, False))
            self.previous, _, state = decoder.step(
                frame, memory, processed, state, t, lengths, self.cells
            )
            decoded.append(self.previous)
        self.state, self.step = state, max(self.step, until)
        new = torch.stack(decoded, 1) if decoded else self.like.new_zeros(1, 0, decoder.out_dim)
        return self.refine(new, final)

    def refine(self, decoded: Tensor, final: bool) -> Tensor:
        """``(1, n, C)`` new decoded frames -> ``(m, C)`` refined poses (decided ones)."""
        self.pending = torch.cat([self.pending, decoded], 1)
        correction = self.postnet_convs.push(decoded, final)
        m = correction.shape[1]
        out = self.pending[:, :m] + correction
        self.pending = self.pending[:, m:]
        return out[0]


def _grown(x: Tensor, capacity: int) -> Tensor:
    """``x`` ``(1, n, ...)`` or ``(1, n)`` in a zero buffer of ``capacity`` frames."""
    out = x.new_zeros(x.shape[0], capacity, *x.shape[2:])
    out[:, : x.shape[1]] = x
    return out
