"""Training steps at the preset's full size: cospeech against the seed's way, in one run.

    python benchmarks/bench_train.py [--batch 16] [--frames 300] [--repeat 3] [--device cpu]
        [--no-bf16]

A step is a teacher-forced forward pass, the loss (MSE of the decoder and postnet outputs),
the backward pass and an Adam update (cospeech's fused, as its training builds it; the
baseline's plain, as the seed's), on a batch of random features and motion (all items of
``--frames``, as training crops are). The baseline (``seedway.py``) trains the seed's way:
``nn.LSTMCell`` as it is under autograd (a weight-gradient product and accumulation per cell
and step), attention over the whole clip masked with a window rebuilt on the host each step.
Both share the weights and run with dropout on from the same seed, so they draw the same masks:
their losses and gradients are compared before anything is timed. The two are then timed
alternately, a step of each per round, best of ``--repeat`` rounds. Then cospeech under
bfloat16 autocast (``--precision bf16-mixed`` in ``cospeech fit``), with its deviation from fp32.
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import torch
from seedway import interleaved, seed_way
from torch import Tensor

from cospeech.lit.module import adam
from cospeech.models import Tacotron2Gesture


def loss_of(model: Tacotron2Gesture, batch: tuple[Tensor, Tensor, Tensor]) -> Tensor:
    inputs, lengths, targets = batch
    out = model(inputs, lengths, targets)
    return ((out.decoder.float() - targets) ** 2).mean() + (
        (out.postnet.float() - targets) ** 2
    ).mean()


def gradients(
    model: Tacotron2Gesture, batch: tuple[Tensor, Tensor, Tensor], bf16: bool = False
) -> tuple[float, dict[str, Tensor]]:
    torch.manual_seed(1)  # the same dropout masks in both models
    model.zero_grad(set_to_none=True)
    with torch.autocast(batch[0].device.type, torch.bfloat16, enabled=bf16):
        loss = loss_of(model, batch)
    loss.backward()
    return loss.item(), {n: p.grad.detach().clone() for n, p in model.named_parameters()}


def step_seconds(
    model: Tacotron2Gesture,
    batch: tuple[Tensor, Tensor, Tensor],
    repeat: int,
    bf16: bool = False,
    optimizer: torch.optim.Optimizer | None = None,
) -> float:
    """Best of ``repeat`` full training steps (the machine is shared: the least disturbed).

    ``optimizer``: default plain Adam, as the seed's code trains.
    """
    if optimizer is None:
        optimizer = torch.optim.Adam(model.parameters(), lr=1e-9)  # tiny: the weights stay put
    best = float("inf")
    for _ in range(repeat):
        sync(batch[0])
        start = time.perf_counter()
        optimizer.zero_grad(set_to_none=True)
        with torch.autocast(batch[0].device.type, torch.bfloat16, enabled=bf16):
            loss = loss_of(model, batch)
        loss.backward()
        optimizer.step()
        sync(batch[0])
        best = min(best, time.perf_counter() - start)
    return best


def cpu_name() -> str:
    try:
        lines = Path("/proc/cpuinfo").read_text().splitlines()
    except OSError:
        return platform.processor()
    names = [line.split(":", 1)[1].strip() for line in lines if line.startswith("model name")]
    return names[0] if names else platform.processor()


def sync(x: Tensor) -> None:
    if x.is_cuda:
        torch.cuda.synchronize()


def deviation(a: dict[str, Tensor], b: dict[str, Tensor]) -> tuple[float, float, float]:
    """Max absolute gradient difference, the largest gradient, and the worst relative norm.

    The relative norm leaves out gradients under 1e-4 of the largest norm: the biases of the
    convolutions before BatchNorm, whose gradient is zero in exact arithmetic.
    """
    diff = max(float((a[n] - b[n]).abs().max()) for n in a)
    scale = max(float(b[n].abs().max()) for n in b)
    norms = {n: float(b[n].norm()) for n in b}
    floor = 1e-4 * max(norms.values())
    relative = max(float((a[n] - b[n]).norm()) / v for n, v in norms.items() if v > floor)
    return diff, scale, relative


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=16)
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--device", default="cpu")
    parser.add_argument(
        "--bf16",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="also time bfloat16 autocast (on a CPU without bf16 instructions, minutes a step)",
    )
    args = parser.parse_args()
    device = torch.device(args.device)
    torch.manual_seed(0)
    name = torch.cuda.get_device_name() if device.type == "cuda" else cpu_name()
    print(
        f"{platform.machine()} {name}, torch {torch.__version__}, {torch.get_num_threads()} threads"
    )
    ours = Tacotron2Gesture().to(device).train()  # the preset's sizes, random weights
    seed = seed_way(ours).to(device).train()
    shape = (args.batch, args.frames)
    batch = (
        torch.randn(*shape, 427, device=device),
        torch.full((args.batch,), args.frames, device=device),
        torch.randn(*shape, 78, device=device),
    )
    short = tuple(t[:2, :30] if t.dim() > 1 else t[:2].clamp(max=30) for t in batch)
    # cospeech's Adam as its training builds it (fused), the seed's way plain.
    ours_adam = adam(ours.parameters(), lr=1e-9, weight_decay=0.0)
    for model, optimizer in ((ours, ours_adam), (seed, None)):  # warm-up: library initialisation
        step_seconds(model, short, 1, optimizer=optimizer)  # type: ignore[arg-type]
    # The warm-up's Adam steps (lr 1e-9) move each copy by about 1e-9, the weights whose
    # gradient is rounding noise (the convolution biases before BatchNorm) in random directions:
    # over 300 recurrent steps that grew to 3.6e-4 in the gradients (AMD EPYC). Same weights again.
    seed.load_state_dict(ours.state_dict())

    loss_ours, grads_ours = gradients(ours, batch)
    loss_seed, grads_seed = gradients(seed, batch)
    diff, scale, relative = deviation(grads_ours, grads_seed)
    print(f"\nsame weights, batch and dropout masks, {args.batch} x {args.frames} frames, fp32")
    print(f"  loss: cospeech {loss_ours:.8f}, seed's way {loss_seed:.8f}, "
          f"difference {abs(loss_ours - loss_seed):.2e}")  # fmt: skip
    print(f"  gradients: max abs difference {diff:.2e} (largest gradient {scale:.2e}), "
          f"worst relative norm {relative:.2e}")  # fmt: skip

    # Alternating, a step of each per round: the shared machine's speed drifts by a third
    # within an hour, and timed one after the other the ratio followed it (1.42-2.17x).
    timed = interleaved(
        {
            "ours": lambda: (step_seconds(ours, batch, 1, optimizer=ours_adam), None),
            "seed": lambda: (step_seconds(seed, batch, 1), None),
        },
        rounds=args.repeat,
    )
    t_ours, t_seed = timed["ours"][0], timed["seed"][0]
    frames = args.batch * args.frames
    print(f"\ntraining step, best of {args.repeat} alternating rounds")
    print(f"{'':>24}{'seconds':>10}{'frames/s':>10}{'ratio':>8}")
    print(f"{'seed way, fp32':>24}{t_seed:>10.2f}{frames / t_seed:>10.0f}{1:>8.2f}")
    print(f"{'cospeech, fp32':>24}{t_ours:>10.2f}{frames / t_ours:>10.0f}{t_seed / t_ours:>8.2f}")

    if not args.bf16:
        return
    bf16_adam = adam(ours.parameters(), lr=1e-9, weight_decay=0.0, mixed=True)  # as training's
    t_bf16 = step_seconds(ours, batch, args.repeat, bf16=True, optimizer=bf16_adam)
    loss_bf16, grads_bf16 = gradients(ours, batch, bf16=True)
    _, _, relative_bf16 = deviation(grads_bf16, grads_ours)
    print(f"{'cospeech, bf16 autocast':>24}{t_bf16:>10.2f}{frames / t_bf16:>10.0f}"
          f"{t_seed / t_bf16:>8.2f}")  # fmt: skip
    print(f"  bf16 against fp32: loss {loss_bf16:.6f} vs {loss_ours:.6f}, "
          f"worst relative gradient norm {relative_bf16:.3f}")  # fmt: skip


if __name__ == "__main__":
    main()
