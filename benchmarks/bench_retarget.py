"""Retargeting: a 10-minute clip onto each example character, and what it adds to a stream.

    python benchmarks/bench_retarget.py [--out retarget-bench] [--checkpoint CKPT] [BVH ...]

Offline, on 2 cores: a 10-minute clip on GENEA's 83-joint skeleton (30 fps, 18,000 frames) is
retargeted onto each example character (`cospeech synthetic --character`) and onto any BVH
files given, best of 3. The baseline measured in the same run is one forward-kinematics pass of
the same clip (``cospeech.motion.joint_positions``), which any use of the motion costs anyway;
writing the retargeted BVH is timed too.

Streaming: the ``realtime`` recipe at its full size (one training step, as
``bench_stream.py``; or ``--checkpoint``) streams a 60-s clip in 100-ms chunks through
``MotionStream``, without a character and with the Mixamo example, each chunk pushed to both
in turn; the difference of a chunk's two times is what retargeting adds to it. The
retargeting step alone (``RetargetStream.push`` on each chunk's frames) is timed too.
"""

from __future__ import annotations

import argparse
import gc
import json
import sys
import time
from pathlib import Path

import numpy as np

from cospeech.data.synthetic import write_synthetic_corpus
from cospeech.generate import Generator, dataset_inputs
from cospeech.motion import genea_skeleton, joint_positions, smooth_random_motion
from cospeech.motion.retarget import Character, Retargeter
from cospeech.motion.retarget.examples import EXAMPLE_CHARACTERS, write_example_character
from cospeech.stream import MotionStream

sys.path.insert(0, str(Path(__file__).parent))
from bench_stream import checkpoint, chunks_of

MINUTES = 10


def best(fn, n: int = 3) -> float:
    times = []
    for _ in range(n):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def offline(out: Path, extra: list[str]) -> dict[str, dict[str, float]]:
    motion = smooth_random_motion(genea_skeleton(), MINUTES * 60 * 30, seed=1)
    fk = best(lambda: joint_positions(motion))
    print(
        f"{MINUTES}-minute clip, {motion.n_frames} frames of {motion.skeleton.n_joints} joints; "
        f"baseline: forward kinematics {fk:.3f} s"
    )
    print("character | joints (paired) | retarget | vs FK | BVH write | bones | branches")
    files = {}
    for name in EXAMPLE_CHARACTERS:
        files[name] = out / f"{name}.bvh"
        write_example_character(name, files[name])
    files |= {Path(f).stem: Path(f) for f in extra}
    rows = {}
    for name, path in files.items():
        retarget = Retargeter(motion.skeleton, Character.read(path), fps=0)
        retarget(motion.slice_frames(slice(0, 30)))  # warm
        seconds = best(lambda r=retarget: r(motion))
        result = retarget(motion)
        write = best(lambda r=result: r.to_bvh(out / "out.bvh"), 1)
        agreement = retarget.agreement(
            motion.slice_frames(slice(0, 3000)), result.slice_frames(slice(0, 3000))
        )
        rows[name] = {
            "seconds": seconds,
            "vs_fk": seconds / fk,
            "write_s": write,
            "bones": agreement.mean,
            "branches": agreement.branches_mean,
        }
        joints = f"{result.skeleton.n_joints} ({len(retarget.map.pairs)})"
        print(
            f"{name} | {joints} | {seconds:.3f} s | "
            f"{seconds / fk:.2f}x | {write:.2f} s | {agreement.mean:.4f} | "
            f"{agreement.branches_mean:.3f}"
        )
    return rows


def streaming(out: Path, ckpt: Path | None) -> dict[str, float]:
    ckpt = ckpt or checkpoint(out, [])
    corpus = out / "corpus"
    if not corpus.is_dir():
        write_synthetic_corpus(corpus, {"trn": 2, "val": 1, "tst": 1}, seconds=60.0)
    character = out / "mixamo.bvh"
    generator = Generator.from_checkpoint(ckpt)
    item = dataset_inputs(corpus, "tst")[0][0]
    clip = generator.clip(item)
    speaker = clip.speaker or 0
    chunks = chunks_of(clip.audio, "100ms")
    gc.freeze()
    times: dict[str, list[float]] = {"plain": [], "character": []}
    for _ in range(2):  # a warm pass, then the measured one
        # Both streams get each chunk in turn (the order alternating), so both see the same
        # machine from chunk to chunk.
        streams = {
            kind: MotionStream(
                generator.codec,
                generator.model.stream(**generator.options),
                speaker,
                character=character if kind == "character" else None,
            )
            for kind in ("plain", "character")
        }
        times = {kind: [] for kind in streams}
        for k, chunk in enumerate(chunks):
            for kind in list(streams)[:: 1 if k % 2 else -1]:
                start = time.perf_counter()
                streams[kind].push(chunk)
                times[kind].append(time.perf_counter() - start)
    plain, with_character = (1000 * np.asarray(times[k]) for k in ("plain", "character"))
    added = with_character - plain
    # The retargeting step alone, on each chunk's frames.
    whole = generator.generate(clip)
    retarget = Retargeter(whole.skeleton, Character.read(character), fps=0).stream()
    frames_per_chunk = max(1, round(0.1 * whole.fps))
    step = []
    for _ in range(2):
        step = []
        for start in range(0, whole.n_frames, frames_per_chunk):
            piece = whole.slice_frames(slice(start, start + frames_per_chunk))
            t = time.perf_counter()
            retarget.push(piece)
            step.append(time.perf_counter() - t)
    step_ms = 1000 * np.asarray(step)
    result = {
        "chunk_p50_ms": float(np.percentile(plain, 50)),
        "chunk_p50_character_ms": float(np.percentile(with_character, 50)),
        "added_p50_ms": float(np.percentile(added, 50)),
        "added_mean_ms": float(added.mean()),
        "retarget_push_p50_ms": float(np.percentile(step_ms, 50)),
        "retarget_push_p99_ms": float(np.percentile(step_ms, 99)),
    }
    print(f"\n60-s clip in 100-ms chunks ({len(chunks)}), realtime at full size, Mixamo example:")
    print(
        f"chunk p50 {result['chunk_p50_ms']:.2f} ms without a character, "
        f"{result['chunk_p50_character_ms']:.2f} ms with; added per chunk: p50 "
        f"{result['added_p50_ms']:.2f} ms, mean {result['added_mean_ms']:.2f} ms"
    )
    p50, p99 = result["retarget_push_p50_ms"], result["retarget_push_p99_ms"]
    print(
        f"RetargetStream.push of a chunk's {frames_per_chunk} frames: p50 {p50:.2f} ms, "
        f"p99 {p99:.2f} ms"
    )
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="retarget-bench")
    parser.add_argument("--checkpoint", help="a realtime checkpoint (default: one step trained)")
    parser.add_argument("--no-stream", action="store_true", help="only the offline part")
    parser.add_argument("characters", nargs="*", help="more character BVH files")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results: dict[str, object] = {"offline": offline(out, args.characters)}
    if not args.no_stream:
        results["stream"] = streaming(out, Path(args.checkpoint) if args.checkpoint else None)
    (out / "results.json").write_text(json.dumps(results, indent=2))
    print(f"\nwrote {out / 'results.json'}")


if __name__ == "__main__":
    main()
