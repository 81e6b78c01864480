"""The decoder's free run at inference: every step's tensors allocated once per sequence.

Generation at batch one is bound by the cells' weights streaming through the caches and, for the
rest, by some fifty small operations per step, each costing about as much in overhead (allocating
its result, viewing its inputs) as in arithmetic. Here a step makes almost no tensors: one row per
item holds every cell's input, laid out so that each cell reads a slice of it and writes its new
hidden state where the next reader expects it; the cells' gates
(:class:`~cospeech.execution.gates.GateBuffer`) and the attention's state
(:meth:`~cospeech.models.tacotron2.attention.Attention.inference_run`) live in buffers of their own.
Where the cells and the attention allow it (batch one, the locality attention), the cells take the
context's share of their gates from the memory's projection instead of their context weights
(:mod:`cospeech.execution.context_split`). The outputs are
:meth:`~cospeech.models.tacotron2.layers.Decoder.stepwise`'s, to rounding
(``tests/models/test_free_run.py``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch
from torch import Tensor

from cospeech.execution.context_split import ContextSplit, Splittable, projected
from cospeech.execution.fused import InferenceCell
from cospeech.execution.gates import GateBuffer
from cospeech.execution.product import linear_run
from cospeech.models.tacotron2.attention.run import WeightedRun

if TYPE_CHECKING:
    from cospeech.models.tacotron2.layers import Decoder

__all__ = ["free_run"]


def free_run(
    decoder: Decoder,
    memory: Tensor,
    lengths: Tensor,
    prenet_dropout: bool,
    generator: torch.Generator | None,
    keep_alignments: bool,
    cells: tuple[InferenceCell, InferenceCell],
) -> tuple[Tensor, Tensor | None]:
    """``memory.shape[1]`` free-running steps of an eval-mode ``decoder``, without autograd.

    Args:
        decoder: The decoder (its dropout on the cells' states, a training thing, is off).
        memory: ``(B, T, D)`` encoder outputs.
        lengths: ``(B,)`` valid frames.
        prenet_dropout: Apply the prenet's dropout.
        generator: Its random source.
        keep_alignments: Return the attention weights.
        cells: :meth:`~cospeech.models.tacotron2.layers.Decoder.inference_cells`.

    Returns:
        ``(outputs (B, T, out_dim), alignments (B, T, T) or None)``.
    """
    batch, steps, dim = memory.shape
    attention_size = decoder.attention_rnn.hidden_size
    decoder_size = decoder.decoder_rnn.hidden_size
    frame_size = decoder.attention_rnn.input_size - dim
    attention_cell = memory.new_zeros(batch, attention_size)
    decoder_cell = memory.new_zeros(batch, decoder_size)
    gates = GateBuffer(batch, attention_size, memory), GateBuffer(batch, decoder_size, memory)
    attention = decoder.attention.inference_run(memory, lengths)
    outputs = memory.new_empty(batch, steps, decoder.out_dim)
    into = outputs.unbind(1)  # each step's output row, a view made once
    alignments = memory.new_zeros(batch, steps, steps) if keep_alignments else None
    previous = memory.new_zeros(batch, decoder.out_dim)  # the go frame
    prenet = decoder.prenet.inference_run(batch, memory)
    projection = linear_run(decoder.projection, batch)
    splits = (
        split(cells[0], frame_size, frame_size + dim),
        split(cells[1], attention_size, attention_size + dim),
    )
    if splits[0] is not None and splits[1] is not None and isinstance(attention, WeightedRun):
        # [prenet frame | attention h | decoder h | context]: the attention cell reads the
        # first two, the decoder cell the next two, the projection the last two; the cells'
        # share of the context comes from the memory's projection (execution.context_split).
        row = memory.new_zeros(batch, frame_size + attention_size + decoder_size + dim)
        attention_input = row[:, : frame_size + attention_size]
        decoder_input = row[:, frame_size : frame_size + attention_size + decoder_size]
        frame, query = row[:, :frame_size], attention_input[:, frame_size:]
        hidden = decoder_input[:, attention_size:]
        context, projection_input = row[:, -dim:], row[:, frame_size + attention_size :]
        shares = [projected(s.bias, memory, s.context) for s in (splits[0], splits[1])]
        gates[0].all.copy_(splits[0].bias)  # the first step's context is zero
        for t in range(steps):
            prenet(previous, frame, prenet_dropout, generator)
            splits[0].advance(attention_input, attention_cell, query, gates[0])
            attention(query, t, context, None if alignments is None else alignments[:, t])
            attention.attend(shares[1], gates[1].all)
            splits[1].advance(decoder_input, decoder_cell, hidden, gates[1])
            attention.attend(shares[0], gates[0].all)  # the next step's
            previous = projection(projection_input, into[t])
        return outputs, alignments
    # [prenet frame | previous context | attention h | context | decoder h]: the attention
    # cell reads the first three, the decoder cell the last three.
    row = memory.new_zeros(batch, frame_size + 2 * dim + attention_size + decoder_size)
    attention_input, decoder_input = row[:, : -dim - decoder_size], row[:, frame_size + dim :]
    frame = row[:, :frame_size]
    previous_context = row[:, frame_size : frame_size + dim]
    query = row[:, frame_size + dim : frame_size + dim + attention_size]
    context = row[:, -dim - decoder_size : -decoder_size]
    hidden = row[:, -decoder_size:]
    for t in range(steps):
        prenet(previous, frame, prenet_dropout, generator)
        cells[0].advance(attention_input, attention_cell, query, gates[0])
        attention(query, t, context, None if alignments is None else alignments[:, t])
        cells[1].advance(decoder_input, decoder_cell, hidden, gates[1])
        previous = projection(torch.cat([hidden, context], -1), into[t])
        previous_context.copy_(context)
    return outputs, alignments


def split(cell: InferenceCell, start: int, stop: int) -> ContextSplit | None:
    """``cell`` with its input columns ``start:stop`` (the context) taken out, where it can."""
    return cell.split_context(start, stop) if isinstance(cell, Splittable) else None
