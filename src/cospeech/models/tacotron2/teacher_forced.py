"""The decoder's teacher-forced training run: the attention side first, then the decoder cell.

Tacotron2's decoder cell reads the attention side's output at each step, the attention cell's
(dropped-out) state and the context, and nothing on the attention side reads the decoder cell's
state. With every step fed its target frame, the attention side's steps are a recurrence of
their own, and so are the decoder cell's. So the attention cell and the attention run first, for
every step; the decoder cell's input share of its gates is then one product for all steps (at
the preset's batch 4800 x 1536 by 1536 x 4096: compute-bound, where 300 products of 16 rows
were not), each step multiplying only its hidden state; the projection is one product after the
loop. Each pass's per-step weights (25 and 16 MB) also fit a 32-MB L3 that both cells' 67 MB
did not. On an AVX2 AMD EPYC the steps' products, forward and backward, took 2.8 s where they
had taken 3.5 (best of five; 2 cores).

The decoder cell's dropout masks are drawn in the attention pass, each where the stepwise run
draws it (after the attention, before the next step's), so both runs draw the same random
numbers; outputs and gradients are
:meth:`~cospeech.models.tacotron2.layers.Decoder.stepwise`'s to rounding
(``tests/models/test_teacher_forced.py``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch
from torch import Tensor

from cospeech.execution.deferred import DeferredLSTMCell
from cospeech.execution.dropout import dropout, dropout_noise

if TYPE_CHECKING:
    from cospeech.models.tacotron2.layers import Decoder

__all__ = ["teacher_forced"]


def teacher_forced(
    decoder: Decoder,
    memory: Tensor,
    lengths: Tensor,
    targets: Tensor,
    prenet_dropout: bool,
    generator: torch.Generator | None,
    keep_alignments: bool,
) -> tuple[Tensor, Tensor | None]:
    """``memory.shape[1]`` teacher-forced steps of ``decoder``, with autograd, in two passes.

    Args:
        decoder: A decoder whose cells are ``nn.LSTMCell`` and whose ``step`` is the base one.
        memory: ``(B, T, D)`` encoder outputs.
        lengths: ``(B,)`` valid frames.
        targets: ``(B, T, out_dim)``, every step fed the previous one.
        prenet_dropout: Apply the prenet's dropout.
        generator: Its random source.
        keep_alignments: Return the attention weights.

    Returns:
        ``(outputs (B, T, out_dim), alignments (B, T, T) or None)``.
    """
    batch, steps = memory.shape[:2]
    processed = decoder.attention.process_memory(memory)
    state = decoder.init_state(memory, lengths)
    attention_rnn, decoder_rnn = decoder.attention_rnn, decoder.decoder_rnn
    attention_cell = DeferredLSTMCell(attention_rnn, steps, batch, decoder.prenet_width)
    go = memory.new_zeros(batch, decoder.out_dim)
    frames = decoder.fed_frames(go, targets, prenet_dropout, generator)
    # unbind: indexing a step out would zero-fill a (B, T, *) gradient per step.
    fed = attention_cell.project(frames).unbind(1)

    h, c, context, attention = (
        state.attention_hidden, state.attention_cell, state.context, state.attention
    )  # fmt: skip
    hidden, contexts, alignments = [], [], []
    noise: list[tuple[Tensor | None, Tensor | None]] = []
    for t in range(steps):
        h, c = attention_cell((fed[t], context), (h, c))
        h = dropout(h, decoder.p_attention_dropout, decoder.training)
        c = dropout(c, decoder.p_attention_dropout, decoder.training)
        context, weights, attention = decoder.attention(h, memory, processed, attention, t, lengths)
        # The decoder cell's masks, drawn where the stepwise run draws them, for its state's
        # shape (its dtype is the attention cell's: the same products compute both).
        like = h.new_empty(batch, decoder_rnn.hidden_size)
        noise.append(
            (
                dropout_noise(like, decoder.p_decoder_dropout, decoder.training),
                dropout_noise(like, decoder.p_decoder_dropout, decoder.training),
            )
        )
        hidden.append(h)
        contexts.append(context)
        if keep_alignments:
            alignments.append(weights)

    contexts_all = torch.stack(contexts, 1)  # (B, T, D)
    decoder_cell = DeferredLSTMCell(decoder_rnn, steps, batch, projected=decoder_rnn.input_size)
    inputs = decoder_cell.project(torch.cat([torch.stack(hidden, 1), contexts_all], -1))
    dh, dc = state.decoder_hidden, state.decoder_cell
    outputs = []
    for gates, (noise_h, noise_c) in zip(inputs.unbind(1), noise, strict=True):
        dh, dc = decoder_cell((gates,), (dh, dc))
        dh = dh if noise_h is None else dh * noise_h
        dc = dc if noise_c is None else dc * noise_c
        outputs.append(dh)
    decoded = decoder.projection(torch.cat([torch.stack(outputs, 1), contexts_all], -1))
    return decoded, torch.stack(alignments, 1) if keep_alignments else None
