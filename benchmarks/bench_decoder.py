"""Free-running generation at the preset's full size: the sliced locality window against the
seed's way, attention over the whole sequence with the window as a mask rebuilt on the host
each step (``seedway.py``; both run the same fused decoder cells).

    python benchmarks/bench_decoder.py [--frames 1800 18000]
"""

from __future__ import annotations

import argparse
import platform

import torch
from seedway import best_seconds, seed_way

from cospeech.models import Tacotron2Gesture


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, nargs="+", default=[1800, 18000])
    parser.add_argument("--repeat", type=int, default=2, help="runs per length under 10,000")
    args = parser.parse_args()
    torch.manual_seed(0)
    print(f"{platform.machine()}, torch {torch.__version__}, {torch.get_num_threads()} threads")
    ours = Tacotron2Gesture().eval()  # the preset's sizes: 427 -> 78, 512 / 256 / 1024 / 1024
    seed = seed_way(ours, fused_cells=True)  # only the attention differs
    print(f"parameters: {sum(p.numel() for p in ours.parameters()) / 1e6:.1f} M")
    header = ["frames", "cospeech s", "seed way s", "ratio", "max diff", "ms/frame"]
    print("".join(f"{h:>12}" for h in header))
    for model in (ours, seed):  # warm-up: first calls pay for library initialisation
        best_seconds(model, torch.randn(1, 100, 427))
    for frames in args.frames:
        inputs = torch.randn(1, frames, 427)
        repeat = args.repeat if frames < 10_000 else 1
        t_ours, y_ours = best_seconds(ours, inputs, repeat)
        t_seed, y_seed = best_seconds(seed, inputs, repeat)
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
