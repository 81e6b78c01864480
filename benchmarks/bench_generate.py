"""Generation at the preset's full size: cospeech against the seed's way, in one run.

    python benchmarks/bench_generate.py [--quick]

Cases: a 60-s clip at batch one (fp32), a 10-minute clip, 40 clips of 60 s in one call, int8
against fp32, and a 1-s clip (an avatar's utterance) with the decoder's cells built once, as
``Generator`` keeps them, against building them per call. The baseline (``seedway.py``)
decodes the seed's way: one clip at a time, nn.LSTMCell as it is, attention over the whole
clip masked with a window rebuilt on the host each step. It handles clips one after the other,
so its throughput on many clips of one length is one clip per its single-clip time, measured
here on one clip. Compared calls alternate, best of 2 to 7 rounds each
(``seedway.interleaved``): the shared machine's speed drifts.
"""

from __future__ import annotations

import argparse
import platform

import roma
import torch
from seedway import best_seconds, interleaved, seed_way, timed_generate
from torch import Tensor

from cospeech.execution.quantize import quantize
from cospeech.models import Tacotron2Gesture

FPS = 30


def joint_angle_deviation(a: Tensor, b: Tensor, joints: int = 25) -> tuple[float, float]:
    """Mean and max rotation angle (degrees) between the exp-map joints of two outputs."""
    ra = roma.rotvec_to_rotmat(a[..., : 3 * joints].reshape(-1, 3).double())
    rb = roma.rotvec_to_rotmat(b[..., : 3 * joints].reshape(-1, 3).double())
    angle = torch.rad2deg(roma.rotmat_geodesic_distance(ra, rb))
    return float(angle.mean()), float(angle.max())


def row(*values: object) -> None:
    print("".join(f"{v!s:>16}" for v in values))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="short clips, to try the script")
    args = parser.parse_args()
    one, long_, clips = (60, 300, 4) if args.quick else (60 * FPS, 600 * FPS, 40)
    torch.manual_seed(0)
    print(f"{platform.machine()}, torch {torch.__version__}, {torch.get_num_threads()} threads")
    ours = Tacotron2Gesture().eval()  # the preset's sizes, random weights
    seed = seed_way(ours)
    int8 = quantize(ours)
    for model in (ours, seed, int8):  # warm-up: first calls pay for library initialisation
        best_seconds(model, torch.randn(1, 50, 427))

    x = torch.randn(1, one, 427)
    timed = interleaved(
        {"ours": lambda: best_seconds(ours, x), "seed": lambda: best_seconds(seed, x)}, rounds=3
    )
    (t_ours, y_ours), (t_seed, y_seed) = timed["ours"], timed["seed"]
    print(f"\n1. one clip of {one} frames, batch of one, fp32")
    row("cospeech s", "seed way s", "ratio", "max diff")
    row(
        f"{t_ours:.2f}",
        f"{t_seed:.2f}",
        f"{t_seed / t_ours:.2f}x",
        f"{(y_ours - y_seed).abs().max():.1e}",
    )

    x_long = torch.randn(1, long_, 427)
    # Alternating too: timed once each, one after the other, the ratio followed the drift
    # (4.95-5.70x over three runs on the same code).
    timed = interleaved(
        {"ours": lambda: best_seconds(ours, x_long), "seed": lambda: best_seconds(seed, x_long)},
        rounds=2,
    )
    t_long, t_long_seed = timed["ours"][0], timed["seed"][0]
    per_frame_one, per_frame_long = t_ours / one, t_long / long_
    print(f"\n2. one clip of {long_} frames")
    row("cospeech s", "seed way s", "ratio", "ms/frame", "vs 1 clip")
    row(
        f"{t_long:.2f}",
        f"{t_long_seed:.2f}",
        f"{t_long_seed / t_long:.2f}x",
        f"{1000 * per_frame_long:.2f}",
        f"{per_frame_long / per_frame_one:.2f}x",
    )

    batch = torch.randn(clips, one, 427)
    # The baseline's single clip timed between cospeech's batched calls, not minutes apart.
    timed = interleaved(
        {"batch": lambda: best_seconds(ours, batch), "seed": lambda: best_seconds(seed, x)},
        rounds=2,
    )
    # Each side's best of the same rounds: a minimum over more runs for one side (the baseline's
    # section-1 runs too) would favour it.
    (t_batch, y_batch), t_seed = timed["batch"], timed["seed"][0]
    _, y_first = best_seconds(ours, batch[:1])
    print(f"\n3. {clips} clips of {one} frames in one call (the baseline loops clips)")
    row("cospeech clips/s", "seed clips/s", "ratio", "item 0 vs alone")
    row(
        f"{clips / t_batch:.3f}",
        f"{1 / t_seed:.3f}",
        f"{t_seed * clips / t_batch:.2f}x",
        f"{(y_batch[:1] - y_first).abs().max():.1e}",
    )

    timed = interleaved(
        {"int8": lambda: best_seconds(int8, x), "fp32": lambda: best_seconds(ours, x)}, rounds=3
    )
    (t_int8, y_int8), t_ours = timed["int8"], timed["fp32"][0]
    mean_deg, max_deg = joint_angle_deviation(y_int8, y_ours)
    print(f"\n4. int8 dynamic quantisation, one clip of {one} frames, batch of one")
    row("int8 s", "fp32 s", "speed-up", "mean dev deg", "max dev deg")
    row(
        f"{t_int8:.2f}",
        f"{t_ours:.2f}",
        f"{t_ours / t_int8:.2f}x",
        f"{mean_deg:.3f}",
        f"{max_deg:.2f}",
    )

    short = torch.randn(1, FPS, 427)
    cells = ours.decoder.inference_cells(1)
    timed = interleaved(
        {
            "once": lambda: timed_generate(ours, short, cells=cells),
            "per call": lambda: timed_generate(ours, short),
            "seed": lambda: best_seconds(seed, short),
        },
        rounds=7,
    )
    t_once, t_call, t_short_seed = (timed[k][0] for k in ("once", "per call", "seed"))
    print(f"\n5. one clip of {FPS} frames (1 s), batch of one, fp32")
    row("cells once ms", "per call ms", "seed way ms", "vs per call", "vs seed way")
    row(
        f"{1000 * t_once:.1f}",
        f"{1000 * t_call:.1f}",
        f"{1000 * t_short_seed:.1f}",
        f"{t_call / t_once:.2f}x",
        f"{t_short_seed / t_once:.2f}x",
    )


if __name__ == "__main__":
    main()
