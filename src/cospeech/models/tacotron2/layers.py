"""Tacotron2 for gestures, in pure torch and channels-last: encoder, decoder, postnet.

The same network as the seed's (the preset's table on the docs' "The preset and the seed"
page) with every size a constructor argument. The decoder's state is a value passed into and out
of each step; no tensors are kept on ``self`` but parameters. One output frame per input frame;
no stop token.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from cospeech.execution.deferred import DeferredLSTMCell
from cospeech.execution.dropout import dropout
from cospeech.execution.fused import CellRun, InferenceCell, fused_run
from cospeech.models.tacotron2.attention.base import Attention, AttentionState
from cospeech.models.tacotron2.free_run import free_run
from cospeech.models.tacotron2.prenet import Prenet
from cospeech.models.tacotron2.teacher_forced import teacher_forced
from cospeech.nn.masks import length_mask

__all__ = [
    "Conv1dBlock",
    "ConvBlock",
    "Decoder",
    "DecoderState",
    "Encoder",
    "PaddingMasked",
    "Postnet",
]


class ConvBlock(nn.Module):
    """Conv1d (same padding) + BatchNorm over ``(B, C, T)``.

    In eval mode both run on the ``(B, C, 1, T)`` view of the input, in its memory layout: the
    stacks hand over transposed ``(B, T, C)`` tensors, channels-last in memory, and there
    oneDNN's channels-last 2-D kernel is faster than ``Conv1d``, which first copies such an
    input to ``(B, C, T)`` (the timings: ``benchmarks/RESULTS.md``, "Measurements behind the
    code"). The result equals ``Conv1d``'s to rounding
    (about 1e-6 relative). Training keeps ``Conv1d``'s layout: its dropout masks, drawn in
    memory order, are then the seed's.
    """

    def __init__(self, in_channels: int, out_channels: int, kernel_size: int) -> None:
        super().__init__()
        self.padding = kernel_size // 2
        self.conv = nn.Conv1d(in_channels, out_channels, kernel_size, padding=self.padding)
        self.norm = nn.BatchNorm1d(out_channels)

    def forward(self, x: Tensor) -> Tensor:
        """``(B, C_in, T)`` -> ``(B, C_out, T)``."""
        if self.training or self.norm.running_mean is None:
            return self.norm(self.conv(x))
        conv, norm = self.conv, self.norm
        y = F.conv2d(x[:, :, None], conv.weight[:, :, None], conv.bias, padding=(0, self.padding))
        y = F.batch_norm(
            y, norm.running_mean, norm.running_var, norm.weight, norm.bias, False, 0.0, norm.eps
        )
        return y[:, :, 0]


class Conv1dBlock(ConvBlock):
    """:class:`ConvBlock` running ``Conv1d`` and ``BatchNorm1d`` as they are, in eval mode too.

    The seed's way (the benchmarks' baseline).
    """

    def forward(self, x: Tensor) -> Tensor:
        """``(B, C_in, T)`` -> ``(B, C_out, T)``."""
        return self.norm(self.conv(x))


class PaddingMasked(nn.Module):
    """Convolution stacks that zero the frames past each length before every convolution.

    Subclasses override :meth:`mask_padding` to compute padded batches differently (the seed's
    arithmetic: ``cospeech.models.tacotron2.reference``), and :attr:`block` to build their layers.
    """

    block: type[ConvBlock] = ConvBlock
    """The class of the stack's convolution layers."""

    def mask_padding(self, x: Tensor, valid: Tensor) -> Tensor:
        """``(B, C, T)`` zeroed where ``valid`` ``(B, 1, T)`` is False, before a convolution."""
        return x * valid


class Encoder(PaddingMasked):
    """Input prenet, convolutions with BatchNorm/ReLU/dropout, and a BiLSTM (packed by length).

    Frames past each length are zeroed before every convolution (:meth:`mask_padding`), so an
    item's encoding does not depend on what it is padded with: batched equals alone.

    Args:
        in_dim: Input features per frame (427 in the preset).
        dim: Width of the prenet, convolutions and BiLSTM output (512).
        n_convolutions: Convolution layers (3).
        kernel_size: Their width (5).
        dropout: Dropout after each convolution, in training (0.5).
    """

    def __init__(
        self,
        in_dim: int,
        dim: int = 512,
        n_convolutions: int = 3,
        kernel_size: int = 5,
        dropout: float = 0.5,
    ) -> None:
        super().__init__()
        self.in_dim = in_dim
        self.prenet = Prenet(in_dim, [dim, dim])
        self.convolutions = nn.ModuleList(
            self.block(dim, dim, kernel_size) for _ in range(n_convolutions)
        )
        self.lstm = nn.LSTM(dim, dim // 2, batch_first=True, bidirectional=True)
        self.dropout = dropout

    def forward(
        self,
        inputs: Tensor,
        lengths: Tensor,
        prenet_dropout: bool,
        generator: torch.Generator | None = None,
    ) -> Tensor:
        """``(B, T, in_dim)``, ``(B,)`` -> ``(B, T, dim)`` (zero past each length)."""
        valid = length_mask(lengths.to(inputs.device), inputs.shape[1])[:, None]
        x = self.prenet(inputs, prenet_dropout, generator).transpose(1, 2)
        for conv in self.convolutions:
            x = dropout(F.relu(conv(self.mask_padding(x, valid))), self.dropout, self.training)
        packed = nn.utils.rnn.pack_padded_sequence(
            x.transpose(1, 2), lengths.cpu(), batch_first=True, enforce_sorted=False
        )
        outputs, _ = self.lstm(packed)
        padded, _ = nn.utils.rnn.pad_packed_sequence(
            outputs, batch_first=True, total_length=inputs.shape[1]
        )
        return padded


class Postnet(PaddingMasked):
    """Convolutions refining the decoder output; the model adds the result (residual).

    Args:
        dim: Motion channels.
        channels: Hidden channels (512).
        n_convolutions: Layers (5); tanh after all but the last.
        kernel_size: Width (5).
        dropout: After every layer, in training (0.5).
    """

    def __init__(
        self,
        dim: int,
        channels: int = 512,
        n_convolutions: int = 5,
        kernel_size: int = 5,
        dropout: float = 0.5,
    ) -> None:
        super().__init__()
        sizes = [dim] + [channels] * (n_convolutions - 1) + [dim]
        self.convolutions = nn.ModuleList(
            self.block(a, b, kernel_size) for a, b in itertools.pairwise(sizes)
        )
        self.dropout = dropout

    def forward(self, x: Tensor, lengths: Tensor | None = None) -> Tensor:
        """``(B, T, dim)`` -> ``(B, T, dim)`` correction.

        With ``lengths``, frames past each length are zeroed before every convolution
        (:meth:`mask_padding`), so a padded item gets what it gets alone.
        """
        valid = None if lengths is None else length_mask(lengths, x.shape[1])[:, None]
        y = x.transpose(1, 2)
        for i, conv in enumerate(self.convolutions):
            y = conv(y if valid is None else self.mask_padding(y, valid))
            if i < len(self.convolutions) - 1:
                y = torch.tanh(y)
            y = dropout(y, self.dropout, self.training)
        return y.transpose(1, 2)


@dataclass
class DecoderState:
    """Everything one decoder step hands to the next."""

    attention_hidden: Tensor
    attention_cell: Tensor
    decoder_hidden: Tensor
    decoder_cell: Tensor
    context: Tensor
    attention: AttentionState


class Decoder(nn.Module):
    """Autoregressive decoder: prenet, attention LSTMCell, attention, decoder LSTMCell, projection.

    Args:
        out_dim: Motion channels (78 full body).
        memory_dim: Encoder output size (512).
        attention: The attention variant (the decoder knows only the base class).
        prenet_dim: Decoder prenet width (256, two layers).
        attention_rnn_dim: Attention LSTMCell size (1024).
        decoder_rnn_dim: Decoder LSTMCell size (1024).
        p_attention_dropout: Dropout on the attention cell's states, in training (0.1).
        p_decoder_dropout: Dropout on the decoder cell's states, in training (0.1).
    """

    def __init__(
        self,
        out_dim: int,
        memory_dim: int,
        attention: Attention,
        prenet_dim: int = 256,
        attention_rnn_dim: int = 1024,
        decoder_rnn_dim: int = 1024,
        p_attention_dropout: float = 0.1,
        p_decoder_dropout: float = 0.1,
    ) -> None:
        super().__init__()
        self.out_dim = out_dim
        self.prenet = Prenet(out_dim, [prenet_dim, prenet_dim])
        self.attention_rnn = nn.LSTMCell(prenet_dim + memory_dim, attention_rnn_dim)
        self.attention = attention
        self.decoder_rnn = nn.LSTMCell(attention_rnn_dim + memory_dim, decoder_rnn_dim)
        self.projection = nn.Linear(decoder_rnn_dim + memory_dim, out_dim)
        self.p_attention_dropout = p_attention_dropout
        self.p_decoder_dropout = p_decoder_dropout

    def init_state(self, memory: Tensor, lengths: Tensor) -> DecoderState:
        """Zero states and context before the first step."""
        batch = memory.shape[0]
        a = memory.new_zeros(batch, self.attention_rnn.hidden_size)
        d = memory.new_zeros(batch, self.decoder_rnn.hidden_size)
        return DecoderState(
            a,
            a,
            d,
            d,
            memory.new_zeros(batch, memory.shape[2]),
            self.attention.init_state(memory, lengths),
        )

    def inference_cells(self, batch_size: int = 1) -> tuple[InferenceCell, InferenceCell] | None:
        """The cells as inference runs them: fused, or None to call the cell modules.

        Fused: one product per cell and step (:func:`cospeech.execution.fused.fused_run`; the int8
        cells of :mod:`cospeech.execution.quantize` too). Other cells run as they are.
        """
        runs = (fused_run(self.attention_rnn, batch_size), fused_run(self.decoder_rnn, batch_size))
        return None if runs[0] is None or runs[1] is None else (runs[0], runs[1])

    def training_cells(
        self, steps: int, batch_size: int
    ) -> tuple[DeferredLSTMCell, DeferredLSTMCell] | None:
        """The cells as a sequence with autograd runs them, or None to call the cell modules.

        Their weight gradients are one product per sequence, and the attention cell takes the
        prenet frames' share of its gates precomputed (:mod:`cospeech.execution.deferred`).
        Cells that are not ``nn.LSTMCell`` run as they are.
        """
        if not self.plain_cells:
            return None
        return (
            DeferredLSTMCell(self.attention_rnn, steps, batch_size, projected=self.prenet_width),
            DeferredLSTMCell(self.decoder_rnn, steps, batch_size),
        )

    @property
    def plain_cells(self) -> bool:
        """Whether both cells are ``nn.LSTMCell`` itself (what the deferred runs take apart)."""
        return all(type(cell) is nn.LSTMCell for cell in (self.attention_rnn, self.decoder_rnn))

    @property
    def prenet_width(self) -> int:
        """The prenet frame's share of the attention cell's input (its input: frame + context)."""
        return (
            self.attention_rnn.input_size
            - self.decoder_rnn.input_size
            + self.attention_rnn.hidden_size
        )

    def fed_frames(
        self, go: Tensor, targets: Tensor, prenet_dropout: bool, generator: torch.Generator | None
    ) -> Tensor:
        """``(B, T, prenet_dim)``: the prenet of the frames teacher forcing feeds steps 0..T-1.

        The go frame ``go`` ``(B, out_dim)``, then ``targets`` ``(B, T, out_dim)`` shifted by one.
        """
        return self.prenet(torch.cat([go[:, None], targets[:, :-1]], 1), prenet_dropout, generator)

    @property
    def two_passes(self) -> bool:
        """Whether teacher forcing runs in two passes (:mod:`.teacher_forced` here).

        For the base class's step and training cells over plain ``nn.LSTMCell`` cells; a
        subclass that changes either runs :meth:`step` by step.
        """
        base = type(self).step is Decoder.step
        return base and type(self).training_cells is Decoder.training_cells and self.plain_cells

    def step(
        self,
        frame: Tensor,
        memory: Tensor,
        processed_memory: Any,
        state: DecoderState,
        step: int,
        lengths: Tensor,
        cells: tuple[CellRun, CellRun] | None = None,
    ) -> tuple[Tensor, Tensor, DecoderState]:
        """One decoder step from the prenet output of the previous frame.

        Args:
            frame: ``(B, prenet_dim)`` the previous output frame after the prenet, passed
                through ``cells[0].project`` when ``cells`` are given.
            memory: ``(B, T_in, D)`` encoder outputs.
            processed_memory: The attention's processed memory.
            state: The previous step's state.
            step: Zero-based step index.
            lengths: ``(B,)`` valid encoder frames.
            cells: :meth:`inference_cells` or :meth:`training_cells`, or None to call the
                cell modules.

        Returns:
            ``(output (B, out_dim), attention weights (B, T_in), new state)``.
        """
        if cells is None:
            h, c = self.attention_rnn(
                torch.cat([frame, state.context], -1),
                (state.attention_hidden, state.attention_cell),
            )
        else:
            h, c = cells[0]((frame, state.context), (state.attention_hidden, state.attention_cell))
        h = dropout(h, self.p_attention_dropout, self.training)
        c = dropout(c, self.p_attention_dropout, self.training)
        context, weights, attention = self.attention(
            h, memory, processed_memory, state.attention, step, lengths
        )
        if cells is None:
            dh, dc = self.decoder_rnn(
                torch.cat([h, context], -1), (state.decoder_hidden, state.decoder_cell)
            )
        else:
            dh, dc = cells[1]((h, context), (state.decoder_hidden, state.decoder_cell))
        dh = dropout(dh, self.p_decoder_dropout, self.training)
        dc = dropout(dc, self.p_decoder_dropout, self.training)
        output = self.projection(torch.cat([dh, context], -1))
        return output, weights, DecoderState(h, c, dh, dc, context, attention)

    def forward(
        self,
        memory: Tensor,
        lengths: Tensor,
        targets: Tensor | None,
        prenet_dropout: bool,
        teacher_forcing: float = 1.0,
        generator: torch.Generator | None = None,
        keep_alignments: bool = True,
        cells: tuple[InferenceCell, InferenceCell] | None = None,
    ) -> tuple[Tensor, Tensor | None]:
        """Runs ``memory.shape[1]`` steps, teacher-forced from ``targets`` or free-running.

        Free-running in eval mode without autograd (generation), with cells that step in
        place, it is :func:`~cospeech.models.tacotron2.free_run.free_run`: the same outputs,
        every step's tensors allocated once. Otherwise :meth:`stepwise`. Arguments as
        :meth:`stepwise`'s.
        """
        if targets is None and not self.training and not torch.is_grad_enabled():
            if cells is None:
                cells = self.inference_cells(memory.shape[0])
            if cells is not None:
                return free_run(
                    self, memory, lengths, prenet_dropout, generator, keep_alignments, cells
                )
        return self.stepwise(
            memory, lengths, targets, prenet_dropout, teacher_forcing, generator, keep_alignments,
            cells,
        )  # fmt: skip

    def stepwise(
        self,
        memory: Tensor,
        lengths: Tensor,
        targets: Tensor | None,
        prenet_dropout: bool,
        teacher_forcing: float = 1.0,
        generator: torch.Generator | None = None,
        keep_alignments: bool = True,
        cells: tuple[CellRun, CellRun] | None = None,
    ) -> tuple[Tensor, Tensor | None]:
        """Runs ``memory.shape[1]`` calls of :meth:`step`, teacher-forced or free-running.

        With autograd on and every step fed its target, the same steps run as the two passes of
        :func:`~cospeech.models.tacotron2.teacher_forced.teacher_forced` where
        :attr:`two_passes` allows (equal to rounding, the same random numbers drawn).

        Args:
            memory: ``(B, T, D)`` encoder outputs.
            lengths: ``(B,)`` valid frames.
            targets: ``(B, T, out_dim)`` for teacher forcing, or None to feed back the outputs.
            prenet_dropout: Apply the prenet's dropout.
            teacher_forcing: Probability that a step is fed the target rather than the previous
                output (scheduled sampling below 1; ignored without targets).
            generator: Random source for prenet dropout and scheduled sampling.
            keep_alignments: Return the ``(B, T, T)`` attention weights.
            cells: Without autograd, the cells to run, from :meth:`inference_cells` (default:
                built for this call). Building them copies the cells' weights (a good part of
                a short clip's time), so callers generating many short clips build them once;
                they are a copy: rebuild after the weights change.

        Returns:
            ``(outputs (B, T, out_dim), alignments (B, T, T) or None)``.

        Raises:
            ValueError: ``cells`` given with autograd on (training builds its own).
        """
        batch, steps = memory.shape[:2]
        processed = self.attention.process_memory(memory)
        state = self.init_state(memory, lengths)
        go = memory.new_zeros(batch, self.out_dim)
        training = torch.is_grad_enabled()  # autograd on: the training cells, no buffer
        if training and cells is not None:
            raise ValueError("cells are for inference: with autograd on, training builds its own")
        if training and targets is not None and teacher_forcing >= 1.0 and self.two_passes:
            return teacher_forced(
                self, memory, lengths, targets, prenet_dropout, generator, keep_alignments
            )
        if training:
            cells = self.training_cells(steps, batch)
        elif cells is None:
            cells = self.inference_cells(batch)
        project = (lambda frame: frame) if cells is None else cells[0].project
        if targets is not None:
            # Their prenet (and in training their share of the attention cell's gates) runs
            # once for all steps, outside the loop.
            # unbind: indexing a step out would zero-fill a (B, T, *) gradient per step.
            fed = project(self.fed_frames(go, targets, prenet_dropout, generator)).unbind(1)
        outputs: list[Tensor] = []
        alignments: list[Tensor] = []
        # Without autograd, frames go into one preallocated tensor: thousands of small
        # long-lived tensors between the steps' large temporaries fragment the allocator's heap
        # (gigabytes over a 10-minute clip).
        buffer = None if training else memory.new_empty(batch, steps, self.out_dim)
        previous = go
        # Which steps are fed the target, drawn once: no host sync inside the loop.
        feed = [targets is not None] * steps
        if targets is not None and teacher_forcing < 1.0:
            device = memory.device if generator is None else generator.device
            feed = (
                torch.rand(steps, generator=generator, device=device) < teacher_forcing
            ).tolist()
            feed[0] = True  # the go frame
        for t in range(steps):
            frame = fed[t] if feed[t] else project(self.prenet(previous, prenet_dropout, generator))
            previous, weights, state = self.step(frame, memory, processed, state, t, lengths, cells)
            if buffer is None:
                outputs.append(previous)
            else:
                buffer[:, t] = previous
            if keep_alignments:
                alignments.append(weights)
        decoded = torch.stack(outputs, 1) if buffer is None else buffer
        return decoded, torch.stack(alignments, 1) if keep_alignments else None
