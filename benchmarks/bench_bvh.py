"""BVH read/write speed: cospeech against a straightforward per-line, per-joint Python parser.

A 60-s, 30-fps clip of the 83-joint GENEA-like skeleton, 6 channels on every joint (the GENEA
2022 layout), every value jittered so that none prints short, written three ways: at float32's
full precision (about 14 MB), at float64's (shortest round-trip text, about 18 MB) and with 6
decimals as pymo writes the GENEA data (about 9 MB).

    python benchmarks/bench_bvh.py [--seconds 60] [--repeat 3]
"""

from __future__ import annotations

import argparse
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from cospeech.motion import (
    Motion,
    format_bvh,
    genea_skeleton,
    read_bvh,
    smooth_random_motion,
    write_bvh,
)


def baseline_read(path: Path) -> tuple[list[str], np.ndarray]:
    """The straightforward way: walk the hierarchy, then per line, per joint, per value."""
    joints: list[tuple[str, list[str]]] = []
    frames: dict[str, list[list[float]]] = {}
    with open(path) as f:
        lines = f.read().splitlines()
    i = 0
    while lines[i].strip() != "MOTION":
        tokens = lines[i].split()
        if tokens and tokens[0] in ("ROOT", "JOINT"):
            joints.append((tokens[1], []))
        elif tokens and tokens[0] == "CHANNELS":
            joints[-1][1].extend(tokens[2:])
        i += 1
    n_frames = int(lines[i + 1].split(":")[1])
    for name, _ in joints:
        frames[name] = []
    for line in lines[i + 3 : i + 3 + n_frames]:
        values = line.split()
        k = 0
        for name, channels in joints:
            row = []
            for _ in channels:
                row.append(float(values[k]))
                k += 1
            frames[name].append(row)
    values = np.concatenate([np.asarray(frames[n]) for n, _ in joints], axis=1)
    return [n for n, _ in joints], values


def baseline_write(names_channels: list[tuple[str, int]], values: np.ndarray) -> str:
    """Per frame, per joint, per value string formatting."""
    out = []
    for row in values:
        parts = []
        k = 0
        for _, n in names_channels:
            for _ in range(n):
                parts.append(f"{row[k]:.6f}")
                k += 1
        out.append(" ".join(parts))
    return "\n".join(out)


def best_of(repeat: int, fn) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def write_file(motion: Motion, precision: int | str | None, path: Path) -> None:
    """``precision``: decimals, None for float64's shortest repr, or a %-format such as "%.9g"."""
    if isinstance(precision, str):
        text = format_bvh(motion)
        header = text[: text.index("Frame Time:")]
        header += text[len(header) :].split("\n", 1)[0] + "\n"
        fmt = " ".join([precision] * motion.channels.shape[1])
        path.write_text(header + "\n".join(fmt % tuple(r) for r in motion.channels.tolist()) + "\n")
    else:
        write_bvh(motion, path, precision=precision)


def bench_file(motion, precision: int | str | None, repeat: int, tmp: Path) -> dict[str, float]:
    path = tmp / "clip.bvh"
    write_file(motion, precision, path)
    read = best_of(repeat, lambda: read_bvh(path))
    base_read = best_of(repeat, lambda: baseline_read(path))
    names, values = baseline_read(path)
    assert names == list(motion.skeleton.names)
    assert np.array_equal(values, read_bvh(path).channels), "parsers disagree"
    return {"MB": path.stat().st_size / 1e6, "read": read, "baseline": base_read}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    motion = smooth_random_motion(genea_skeleton(), int(args.seconds * 30), seed=0)
    # Captured data is never exactly at the offsets: jitter every channel so that every value
    # is printed at full precision.
    motion.channels += np.random.default_rng(0).normal(scale=1e-3, size=motion.channels.shape)
    print(f"{platform.machine()}, Python {platform.python_version()}, numpy {np.__version__}")
    print(f"clip: {motion.n_frames} frames x {motion.skeleton.n_channels} channels")
    print(f"{'':50}{'MB':>6}{'seconds':>10}{'vs baseline':>13}")

    def row(label: str, seconds: float, baseline: float, mb: float | None = None) -> None:
        size = "" if mb is None else f"{mb:.1f}"
        print(f"{label:50}{size:>6}{seconds:10.3f}{baseline / seconds:12.1f}x")

    files = (
        ("%.9g", "float32 precision (9 digits)"),
        (None, "float64 precision (17 digits)"),
        (6, "6 decimals (pymo / GENEA export)"),
    )
    with tempfile.TemporaryDirectory() as tmp:
        for precision, label in files:
            r = bench_file(motion, precision, args.repeat, Path(tmp))
            row(f"read  cospeech, {label}", r["read"], r["baseline"], r["MB"])
            row(f"read  baseline, {label}", r["baseline"], r["baseline"], r["MB"])
        out = Path(tmp) / "out.bvh"
        write6 = best_of(args.repeat, lambda: write_bvh(motion, out))
        write_exact = best_of(args.repeat, lambda: write_bvh(motion, out, precision=None))
        sk = motion.skeleton
        layout = [(n, len(c)) for n, c in zip(sk.names, sk.channels, strict=True)]
        base_write = best_of(args.repeat, lambda: baseline_write(layout, motion.channels))
        tail = baseline_write(layout, motion.channels)[-200:]
        assert format_bvh(motion).endswith(tail + "\n"), "writers disagree"
    row("write cospeech, 6 decimals", write6, base_write)
    row("write cospeech, full precision", write_exact, base_write)
    row("write baseline, 6 decimals", base_write, base_write)


if __name__ == "__main__":
    main()
