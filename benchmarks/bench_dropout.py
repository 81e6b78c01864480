"""Dropout at a training step's shapes: ``cospeech.execution.dropout`` against ``F.dropout``.

    python benchmarks/bench_dropout.py [--rounds 7]

For each tensor a full-size training step drops out (16 x 300 frames: the prenets' layers,
the convolutions' channels, the decoder cells' states), the time of one call of each, best of
``--rounds`` alternating rounds, and whether both gave the same output from the same seed (they
must, bit for bit: the masks are ``F.dropout``'s). The last line weighs each shape by the calls a
training step makes of it.
"""

from __future__ import annotations

import argparse
import platform
import time
from collections.abc import Callable

import torch
import torch.nn.functional as F
from torch import Tensor

from cospeech.execution.dropout import dropout, uniform_draws_bernoulli

# (name, shape, p, calls per training step of the preset at batch 16 x 300 frames)
SHAPES = [
    ("encoder prenet layer", (16, 300, 512), 0.5, 2),
    ("decoder prenet layer", (16, 300, 256), 0.5, 2),
    ("convolution (B, C, T)", (16, 512, 300), 0.5, 7),
    ("last postnet layer", (16, 78, 300), 0.5, 1),
    ("decoder cell state", (16, 1024), 0.1, 1200),
]


def seconds(f: Callable[[], Tensor]) -> float:
    start = time.perf_counter()
    f()
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7)
    args = parser.parse_args()
    print(f"{platform.machine()}, torch {torch.__version__}, {torch.get_num_threads()} threads")
    print(f"uniform draw is bernoulli_'s here: {uniform_draws_bernoulli('cpu', torch.float32)}")
    print(f"{'tensor':>24}{'p':>5}{'F.dropout ms':>14}{'cospeech ms':>13}{'ratio':>7}  same")
    total = {"F.dropout": 0.0, "cospeech": 0.0}
    for name, shape, p, calls in SHAPES:
        x = torch.randn(shape)
        torch.manual_seed(1)
        expected = F.dropout(x, p, True)
        torch.manual_seed(1)
        same = torch.equal(dropout(x, p, True), expected)
        runs: dict[str, Callable[[], Tensor]] = {
            "F.dropout": lambda x=x, p=p: F.dropout(x, p, True),
            "cospeech": lambda x=x, p=p: dropout(x, p, True),
        }
        # Small tensors: many calls a round, so a round is not one timer tick.
        repeat = max(1, 2_000_000 // x.numel())
        best = dict.fromkeys(runs, float("inf"))
        for _ in range(args.rounds):
            for key, f in runs.items():
                best[key] = min(best[key], sum(seconds(f) for _ in range(repeat)) / repeat)
        for key in total:
            total[key] += best[key] * calls
        print(f"{name:>24}{p:>5}{best['F.dropout'] * 1e3:>14.3f}{best['cospeech'] * 1e3:>13.3f}"
              f"{best['F.dropout'] / best['cospeech']:>7.2f}  {same}")  # fmt: skip
    theirs, ours = total["F.dropout"], total["cospeech"]
    print(f"{'a training step':>24}{'':>5}{theirs * 1e3:>14.1f}{ours * 1e3:>13.1f}"
          f"{theirs / ours:>7.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
