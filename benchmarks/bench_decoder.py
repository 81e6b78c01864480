"""Free-running generation at the preset's full size: the sliced locality window against the
seed's way, attention over the whole sequence with the window as a mask rebuilt on the host
each step.

    python benchmarks/bench_decoder.py [--frames 1800 18000]
"""

from __future__ import annotations

import argparse
import platform
import time

import torch
from torch import Tensor

from cospeech.models import Tacotron2Gesture
from cospeech.nn.attention import AttentionState, ContentAttention, LocalityConstrainedAttention


class SeedMaskedAttention(LocalityConstrainedAttention):
    """The seed's computation: full-length energies and convolution, then a window mask built
    item by item in Python (``get_mask_from_lengths_window_and_time_step``)."""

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


def generate_seconds(
    model: Tacotron2Gesture, inputs: Tensor, repeat: int = 1
) -> tuple[float, Tensor]:
    """Best of ``repeat`` runs (the machine is shared: the minimum is the least disturbed)."""
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        out = model.generate(inputs, prenet_dropout=False, keep_alignments=False)
        best = min(best, time.perf_counter() - start)
    return best, out.postnet


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, nargs="+", default=[1800, 18000])
    parser.add_argument("--repeat", type=int, default=2, help="runs per length under 10,000")
    args = parser.parse_args()
    torch.manual_seed(0)
    print(f"{platform.machine()}, torch {torch.__version__}, {torch.get_num_threads()} threads")
    ours = Tacotron2Gesture().eval()  # the preset's sizes: 427 -> 78, 512 / 256 / 1024 / 1024
    seed = Tacotron2Gesture(attention=SeedMaskedAttention(1024, 512)).eval()
    seed.load_state_dict(ours.state_dict())
    print(f"parameters: {sum(p.numel() for p in ours.parameters()) / 1e6:.1f} M")
    header = ["frames", "cospeech s", "seed way s", "ratio", "max diff", "ms/frame"]
    print("".join(f"{h:>12}" for h in header))
    for model in (ours, seed):  # warm-up: first calls pay for library initialisation
        generate_seconds(model, torch.randn(1, 100, 427))
    for frames in args.frames:
        inputs = torch.randn(1, frames, 427)
        repeat = args.repeat if frames < 10_000 else 1
        t_ours, y_ours = generate_seconds(ours, inputs, repeat)
        t_seed, y_seed = generate_seconds(seed, inputs, repeat)
        diff = (y_ours - y_seed).abs().max().item()
        row = [
            f"{frames}",
            f"{t_ours:.2f}",
            f"{t_seed:.2f}",
            f"{t_seed / t_ours:.2f}",
            f"{diff:.1e}",
        ]
        print("".join(f"{v:>12}" for v in [*row, f"{1000 * t_ours / frames:.2f}"]))


if __name__ == "__main__":
    main()
