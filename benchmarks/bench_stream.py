"""Streaming generation at the ``realtime`` recipe's full size: latency, compute, equality.

    python benchmarks/bench_stream.py [--out stream-bench] [--checkpoint CKPT]

Trains the ``realtime`` recipe (the preset's sizes, audio-only features, bounded look-ahead)
for one step on a synthetic corpus of 60-s clips, unless given a checkpoint: the weights do not
change what a step costs. Then, at batch one on this CPU:

- for chunks of 20, 50 and 100 ms fed through ``Generator.open_stream`` (features, network,
  decoding to BVH channels: everything `cospeech stream` does per chunk), the wall time of each
  chunk's push over a 60-s clip: p50, p99 and the largest, the real-time factor (p99 / chunk)
  and the algorithmic latency (the stream's look-ahead + a chunk);
- as the baseline measured in the same run, the whole clip generated at once
  (``Generator.generate``, features included), and what streaming's total costs against it;
- the largest difference between streamed and whole-clip motion, on the network's output
  (normalised representation units) and on the BVH channels (degrees), for 10-ms, 100-ms and
  random chunks.
"""

from __future__ import annotations

import argparse
import gc
import json
import platform
import time
from pathlib import Path

import numpy as np
import torch

from cospeech.data.synthetic import write_synthetic_corpus
from cospeech.features import FeatureStream
from cospeech.generate import Generator, dataset_inputs
from cospeech.lit.cli import run_lightning_cli

RATE = 44100


def checkpoint(out: Path, overrides: list[str], recipe: str = "realtime") -> Path:
    """A checkpoint of ``recipe`` at its full size after one step on 60-s synthetic clips."""
    corpus = out / "corpus"
    if not corpus.is_dir():
        write_synthetic_corpus(corpus, {"trn": 2, "val": 1, "tst": 1}, seconds=60.0)
    cli = run_lightning_cli([
        "fit", "--config", recipe, "--data.root", str(corpus), "--data.cache",
        str(out / f"cache_{recipe}"), "--data.word_vectors", str(corpus / "vectors.vec"),
        "--data.batch_size", "2", "--data.crop_frames", "30",
        "--trainer.max_steps", "1", "--trainer.limit_val_batches", "0",
        "--trainer.enable_progress_bar", "false", "--trainer.default_root_dir",
        str(out / f"training_{recipe}"), *overrides,
    ])  # fmt: skip
    return Path(cli.trainer.checkpoint_callback.last_model_path)


def chunks_of(audio: np.ndarray, kind: str) -> list[np.ndarray]:
    if kind == "random":
        cuts = np.cumsum(np.random.default_rng(0).integers(1, 9000, size=len(audio) // 1000))
        return np.split(audio, cuts[cuts < len(audio)])
    size = round(float(kind.removesuffix("ms")) / 1000 * RATE)
    return [audio[i : i + size] for i in range(0, len(audio), size)]


def stream_poses(generator: Generator, audio: np.ndarray, kind: str, speaker: int):
    """Network outputs and BVH channels of the clip streamed in ``kind`` chunks."""
    features = FeatureStream(generator.pipeline, generator.stats, RATE, speaker)
    network = generator.model.stream()
    poses = []
    with torch.no_grad():
        for chunk in [*chunks_of(audio, kind), None]:
            frames = features.finish() if chunk is None else features.push(chunk)
            if len(frames):
                poses.append(network.push(torch.from_numpy(frames)))
        poses.append(network.finish())
    pieces = generator.stream(chunks_of(audio, kind), speaker)
    return torch.cat(poses).numpy(), np.concatenate([p.channels for p in pieces])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="stream-bench")
    parser.add_argument("--checkpoint")
    parser.add_argument(
        "overrides",
        nargs="*",
        help="recipe options, e.g. --model.network.init_args.decoder_rnn_dim=1024",
    )
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    ckpt = Path(args.checkpoint) if args.checkpoint else checkpoint(out, args.overrides)
    corpus = out / "corpus"
    if not corpus.is_dir():
        corpus = write_synthetic_corpus(corpus, {"trn": 2, "val": 1, "tst": 1}, seconds=60.0)
    generator = Generator.from_checkpoint(ckpt)
    item = dataset_inputs(corpus, "tst")[0][0]
    clip = generator.clip(item)
    speaker = clip.speaker or 0
    net = generator.model
    sizes = {name: sum(p.numel() for p in getattr(net, name).parameters())
             for name in ("encoder", "decoder", "postnet")}  # fmt: skip
    print(f"realtime network: {sum(sizes.values()) / 1e6:.1f} M parameters {sizes}; "
          f"{clip.duration:.1f}-s clip, {clip.n_frames} frames; torch threads "
          f"{torch.get_num_threads()}")  # fmt: skip

    gc.freeze()  # as `cospeech stream` does: no full collection of the loaded objects in a chunk
    # Baseline: the whole clip at once (best of 2 after a warm-up).
    generator.generate(clip)
    offline = []
    for _ in range(2):
        start = time.perf_counter()
        whole = generator.generate(clip)
        offline.append(time.perf_counter() - start)
    whole_poses = (
        generator.model.generate(
            torch.from_numpy(generator.features(clip))[None], keep_alignments=False
        )
        .postnet[0]
        .numpy()
    )
    print(
        f"whole clip at once: {min(offline):.2f} s ({min(offline) / clip.duration:.3f} x real time)"
    )

    latencies: dict[str, dict[str, float]] = {}
    equality: dict[str, dict[str, float]] = {}
    results = {
        "machine": platform.processor() or platform.machine(),
        "offline_s": min(offline),
        "latency": latencies,
        "equality": equality,
    }
    print(
        "\nchunk | algorithmic latency | p50 | p99 | max | real-time factor (p99) | total vs whole"
    )
    for chunk_ms in (20, 50, 100):
        chunks = chunks_of(clip.audio, f"{chunk_ms}ms")
        for _ in range(2):  # a warm-up pass, then the measured one
            stream = generator.open_stream(speaker)
            times = []
            for chunk in chunks:
                start = time.perf_counter()
                stream.push(chunk)
                times.append(time.perf_counter() - start)
            stream.finish()
        ms = 1000 * np.asarray(times)
        p50, p99 = np.percentile(ms, [50, 99])
        latency = 1000 * stream.lookahead_seconds + chunk_ms
        total = ms.sum() / 1000
        latencies[f"{chunk_ms} ms"] = {
            "latency_ms": latency,
            "p50_ms": p50,
            "p99_ms": p99,
            "max_ms": ms.max(),
            "rtf_p99": p99 / chunk_ms,
            "total_s": total,
            "vs_whole": total / min(offline),
        }
        print(f"{chunk_ms:>3} ms | {latency:.0f} ms | {p50:.1f} ms | {p99:.1f} ms | "
              f"{ms.max():.1f} ms | {p99 / chunk_ms:.3f} | {total:.2f} s = "
              f"{total / min(offline):.2f}x")  # fmt: skip

    print("\nstreamed vs whole clip (max |difference|): network output | BVH channels (degrees)")
    for kind in ("10ms", "100ms", "random"):
        poses, channels = stream_poses(generator, clip.audio, kind, speaker)
        d_poses = float(np.abs(poses - whole_poses).max())
        d_channels = float(np.abs(channels - whole.channels).max())
        equality[kind] = {"poses": d_poses, "channels_deg": d_channels}
        print(f"{kind:>6} chunks: {d_poses:.2e} | {d_channels:.2e} ({len(poses)} frames)")
    (out / "results.json").write_text(json.dumps(results, indent=2, default=float))
    print(f"\nwrote {out / 'results.json'}")


if __name__ == "__main__":
    main()
