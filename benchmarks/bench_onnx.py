"""The exported ONNX graphs in ONNX Runtime against PyTorch, at full size, batch one, CPU.

    python benchmarks/bench_onnx.py [--out onnx-bench]

For the preset (``genea2022_fsh``) and ``realtime``, each at its full size after one training
step on synthetic 60-s clips (the weights do not change what a step costs): exports the
checkpoint (``cospeech.onnx.export_onnx``), then generates the network's motion for a 60-s clip
with PyTorch (``Tacotron2Gesture.generate``, its fused inference path) and with
``OnnxGenerator`` (the encoder, 1800 decoder steps, the postnet), both without the prenets'
dropout, best of two after a warm-up, and reports the largest difference on the representation
(exp-map radians and root centimetres, after the motion statistics) and the speed ratio.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch
from bench_stream import checkpoint

from cospeech.generate import Generator, dataset_inputs
from cospeech.onnx import OnnxGenerator, export_onnx


def best(run, repeats: int = 2) -> tuple[float, np.ndarray]:
    out = run()  # warm-up
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        out = run()
        times.append(time.perf_counter() - start)
    return min(times), out


def measure(out: Path, recipe: str) -> dict[str, float]:
    """One recipe's export, both runtimes' times and their largest difference."""
    ckpt = checkpoint(out, [], recipe)
    start = time.perf_counter()
    export_onnx(ckpt, out / f"onnx_{recipe}")
    exported = time.perf_counter() - start
    generator = Generator.from_checkpoint(ckpt, prenet_dropout=False)
    runtime = OnnxGenerator(out / f"onnx_{recipe}", prenet_dropout=False)
    item = dataset_inputs(out / "corpus", "tst")[0][0]
    features = generator.features(generator.clip(item))
    inputs = torch.from_numpy(features)[None]
    cache = generator.cache(1)

    def pytorch() -> np.ndarray:
        with torch.no_grad():
            poses = generator.model.generate(
                inputs, prenet_dropout=False, keep_alignments=False, cache=cache
            )
        values = poses.postnet[0].double().numpy()
        if generator.motion_std is not None:
            values = values * generator.motion_std + generator.motion_mean
        return values

    torch_s, theirs = best(pytorch)
    onnx_s, ours = best(lambda: runtime.values(features))
    return {
        "parameters": sum(p.numel() for p in generator.model.parameters()),
        "frames": len(features),
        "export_s": exported,
        "pytorch_s": torch_s,
        "onnx_s": onnx_s,
        "onnx_vs_pytorch": torch_s / onnx_s,
        "max_difference": float(np.abs(ours - theirs).max()),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="onnx-bench")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results = {}
    for recipe in ("genea2022_fsh", "realtime"):
        results[recipe] = row = measure(out, recipe)
        print(
            f"{recipe}: {row['parameters'] / 1e6:.1f} M parameters, {row['frames']} frames; "
            f"export {row['export_s']:.0f} s; PyTorch {row['pytorch_s']:.2f} s, ONNX Runtime "
            f"{row['onnx_s']:.2f} s ({row['onnx_vs_pytorch']:.2f}x PyTorch's speed); max "
            f"|difference| {row['max_difference']:.2e}"
        )
    (out / "results.json").write_text(json.dumps(results, indent=2))
    print(f"wrote {out / 'results.json'}")


if __name__ == "__main__":
    main()
