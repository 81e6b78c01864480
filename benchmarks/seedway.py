"""The seed's way of generating, written here as the benchmarks' baseline (and their timer).

The seed's code (cjerry1243/Tacotron2-SpeechGesture) decodes one clip at a time, computes
location-sensitive attention over the whole clip at every step and masks it with a window it
rebuilds item by item in Python (``get_mask_from_lengths_window_and_time_step``), and runs
``nn.LSTMCell`` as it is. These classes do the same with cospeech's modules, so the weights (and
so the outputs) are shared with the model measured against them.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, TypeVar

import torch
from torch import Tensor

from cospeech.execution.deferred import DeferredLSTMCell
from cospeech.execution.fused import CellRun
from cospeech.models import Tacotron2Gesture
from cospeech.models.tacotron2.attention import (
    AttentionState,
    ContentAttention,
    LocalityConstrainedAttention,
)
from cospeech.models.tacotron2.layers import Conv1dBlock, Decoder, Encoder, Postnet

Output = TypeVar("Output")


class SeedMaskedAttention(LocalityConstrainedAttention):
    """Full-length energies and location convolution, then the window as a host-built mask."""

    def process_memory(self, memory: Tensor) -> Tensor:
        return ContentAttention.process_memory(self, memory)

    def forward(
        self,
        query: Tensor,
        memory: Tensor,
        processed_memory: Tensor,
        state: AttentionState,
        step: int,
        lengths: Tensor,
    ) -> tuple[Tensor, Tensor, AttentionState]:
        return ContentAttention.forward(self, query, memory, processed_memory, state, step, lengths)

    def allowed(self, lengths: Tensor, step: int, max_len: int) -> Tensor:
        mask = torch.zeros(len(lengths), max_len, dtype=torch.bool)
        for i, n in enumerate(lengths.tolist()):
            first = min(max(0, step - self.window), n - 1)
            last = min(step + self.window, n - 1)
            mask[i, first : last + 1] = True
        return mask


class SeedDecoder(Decoder):
    """Runs ``nn.LSTMCell`` as it is (two products per cell and step), as the seed does."""

    def inference_cells(self, batch_size: int = 1) -> tuple[CellRun, CellRun] | None:
        return None

    def training_cells(
        self, steps: int, batch_size: int
    ) -> tuple[DeferredLSTMCell, DeferredLSTMCell] | None:
        return None


class SeedEncoder(Encoder):
    """Convolutions as the seed runs them: ``Conv1d`` on ``(B, C, T)``."""

    block = Conv1dBlock


class SeedPostnet(Postnet):
    """Convolutions as the seed runs them: ``Conv1d`` on ``(B, C, T)``."""

    block = Conv1dBlock


class SeedWayTacotron2(Tacotron2Gesture):
    """The seed's decoding: unfused cells (and, given ``SeedMaskedAttention``, masked attention),
    ``Conv1d`` as it is."""

    encoder_class = SeedEncoder
    decoder_class = SeedDecoder
    postnet_class = SeedPostnet


def seed_way(model: Tacotron2Gesture, fused_cells: bool = False) -> Tacotron2Gesture:
    """The same weights decoded the seed's way (``fused_cells`` keeps cospeech's cells)."""
    cls = Tacotron2Gesture if fused_cells else SeedWayTacotron2
    attention = model.decoder.attention
    baseline = cls(
        in_dim=model.encoder.in_dim,
        out_dim=model.decoder.out_dim,
        attention=SeedMaskedAttention(
            model.decoder.attention_rnn.hidden_size,
            model.decoder.decoder_rnn.input_size - model.decoder.attention_rnn.hidden_size,
            attention.query.out_features,
            attention.location_conv.out_channels,
            attention.location_conv.kernel_size[0],
            attention.window,
        ),
    ).eval()
    baseline.load_state_dict(model.state_dict())
    return baseline


def timed_generate(model: Tacotron2Gesture, inputs: Tensor, **options: Any) -> tuple[float, Tensor]:
    """One free-running run's seconds and postnet output (dropout off, no alignments)."""
    start = time.perf_counter()
    out = model.generate(inputs, prenet_dropout=False, keep_alignments=False, **options).postnet
    return time.perf_counter() - start, out


def best_seconds(model: Tacotron2Gesture, inputs: Tensor, repeat: int = 1) -> tuple[float, Tensor]:
    """Best of ``repeat`` free-running runs, and the postnet output (dropout off, no alignments).

    The machine is shared: the minimum is the least disturbed run.
    """
    runs = [timed_generate(model, inputs) for _ in range(repeat)]
    return min(seconds for seconds, _ in runs), runs[-1][1]


def interleaved(
    calls: dict[str, Callable[[], tuple[float, Output]]], rounds: int
) -> dict[str, tuple[float, Output]]:
    """Each call's best time over ``rounds`` rounds, and its last output.

    The calls alternate within a round (in reverse order every other round), so a drift in the
    shared machine's speed reaches all of them alike instead of whichever ran last.
    """
    times: dict[str, list[float]] = {name: [] for name in calls}
    outputs: dict[str, Output] = {}
    for r in range(rounds):
        for name in list(calls) if r % 2 == 0 else list(reversed(calls)):
            seconds, outputs[name] = calls[name]()
            times[name].append(seconds)
    return {name: (min(times[name]), outputs[name]) for name in calls}
