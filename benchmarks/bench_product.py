"""The decoder cells' per-step product in each layout, against ``F.linear``, in one run.

    python benchmarks/bench_product.py [--repeat 200]

For the preset's cell weights (``[W_ih | W_hh]``: 4096 x 2560 for the decoder cell, 4096 x
1792 for the attention cell at inference) and the row counts generation and training bring
(1, 16, 40), the time of ``x W^T + b`` per call: ``F.linear`` on the weight as nn.Linear holds
it (the baseline) and each layout of ``cospeech.execution.product.FixedProduct``, with the largest
deviation from a float64 product. Layouts are timed in turn, round after round, so that the
shared machine's drift falls on all of them alike; the best round counts.
"""

from __future__ import annotations

import argparse
import platform
import time
from collections.abc import Callable
from functools import partial

import torch
from torch import Tensor

from cospeech.execution.product import KINDS, FixedProduct, onednn_available


def per_call(f: Callable[[], Tensor], calls: int) -> float:
    start = time.perf_counter()
    for _ in range(calls):
        f()
    return (time.perf_counter() - start) / calls


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=200, help="calls per round")
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    torch.manual_seed(0)
    print(f"{platform.machine()}, torch {torch.__version__}, {torch.get_num_threads()} threads")
    kinds = [k for k in KINDS if k != "onednn" or onednn_available()]
    header = f"{'weight':>12}{'rows':>6}{'F.linear ms':>13}"
    header += "".join(f"{k + ' ms':>15}" for k in kinds) + "".join(f"{'x ' + k:>14}" for k in kinds)
    print(header + f"{'max dev':>10}")
    for n, k in ((4096, 2560), (4096, 1792)):
        weight, bias = torch.randn(n, k) / k**0.5, torch.randn(n) / k**0.5
        for rows in (1, 16, 40):
            x = torch.randn(rows, k)
            exact = torch.nn.functional.linear(x.double(), weight.double(), bias.double())
            calls: dict[str, Callable[[], Tensor]] = {
                "F.linear": partial(torch.nn.functional.linear, x, weight, bias)
            }
            for kind in kinds:
                calls[kind] = partial(FixedProduct.of(weight, bias, rows, kind), x)
            deviation = max(float((f() - exact).abs().max()) for f in calls.values())
            best = {name: float("inf") for name in calls}
            for _ in range(args.rounds):
                for name, f in calls.items():
                    f()  # warm
                    best[name] = min(best[name], per_call(f, args.repeat))
            base = best["F.linear"]
            line = f"{f'{n}x{k}':>12}{rows:>6}{1e3 * base:>13.3f}"
            line += "".join(f"{1e3 * best[kind]:>15.3f}" for kind in kinds)
            line += "".join(f"{base / best[kind]:>13.2f}x" for kind in kinds)
            print(line + f"{deviation:>10.1e}")


if __name__ == "__main__":
    main()
