"""The two model families side by side: the same corpus, features and step budget, in one run.

    python benchmarks/bench_families.py [--steps 600] [--out families-bench] [--seconds 20]

Trains the ``tiny`` (Tacotron2) and ``tiny_flow`` recipes, the latter also with its network
predicting the velocity (``flow_velocity``), on one synthetic corpus for the same number of
steps and reports, for each:

- the held-out metrics of ``cospeech evaluate`` against the natural motion (FGD with a network
  trained on the training split, jerk and acceleration, the velocity histogram's Hellinger
  distance, beat consistency, L1 diversity) and the joint error against the mean pose's;
- the median wall time of a training step (Lightning's loop, data loading included);
- the time to generate a 60-s clip at batch one, at the tiny sizes (through ``Generator``) and
  at full size (the preset's network against ``genea2022_flow``'s, random weights, 427 features,
  each family's default generation options), best of two after a warm-up.

For the flow runs also: whether the speech drives the motion (held-out clips generated from
their own speech against another clip's and against the training mean pose, mean joint error
over 4 seeds), whether guidance 0 and 1 differ, and the jerk where one window hands over to the
next against the clip's mean jerk, with the same frames generated in one pass as control.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import torch
from lightning.pytorch.callbacks import Callback

from cospeech.cli import main
from cospeech.data.cache import preprocess
from cospeech.data.datamodule import GestureDataModule
from cospeech.data.synthetic import write_synthetic_corpus
from cospeech.generate import GenerationInput, Generator, dataset_inputs
from cospeech.lit.cli import run_lightning_cli
from cospeech.metrics import evaluate_folders
from cospeech.models import FlowGesture, Tacotron2Gesture

# name: (recipe, overrides); the flow family in both of its forms.
RUNS = {
    "tiny": ("tiny", []),
    "tiny_flow": ("tiny_flow", []),
    "tiny_flow, flow_velocity": ("tiny_flow", ["--model.network.class_path", "flow_velocity"]),
}
CLIPS = {"trn": 8, "val": 4, "tst": 1}


class StepTimer(Callback):
    """Wall time of each training step, from batch start to batch end."""

    def __init__(self) -> None:
        self.seconds: list[float] = []
        self._start = 0.0

    def on_train_batch_start(self, *args: Any) -> None:
        self._start = time.perf_counter()

    def on_train_batch_end(self, *args: Any) -> None:
        self.seconds.append(time.perf_counter() - self._start)


def train(
    recipe: str, overrides: list[str], cache: Path, root: Path, steps: int
) -> tuple[Path, float]:
    timer = StepTimer()
    args = ["fit", "--config", recipe, *overrides, "--data.cache", str(cache)]
    args += ["--trainer.max_steps", str(steps), "--trainer.default_root_dir", str(root)]
    args += ["--trainer.enable_progress_bar", "false", "--trainer.enable_model_summary", "false"]
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", module="lightning")
        cli = run_lightning_cli(args, trainer_defaults={"callbacks": [timer]})
    checkpoint = Path(cli.trainer.checkpoint_callback.last_model_path)
    return checkpoint, statistics.median(timer.seconds[5:] or timer.seconds)


def joint_error(generator: Generator, motion: Any, natural: np.ndarray) -> float:
    rep = generator.representation
    joints = slice(0, rep.dim - (3 if rep.root_slice is not None else 0))
    n = min(len(natural), motion.n_frames)
    return float(np.mean(np.abs(rep.encode(motion)[:n, joints] - natural[:n, joints])))


def speech_drives_motion(checkpoint: Path, corpus: Path, cache: Path) -> dict[str, Any]:
    """Own speech against another clip's, and the mean pose, on the held-out clips (4 seeds)."""
    data = GestureDataModule(str(cache), train_splits=["trn"], val_splits=["val"], normalize=False)
    data.setup()
    train_motion = np.concatenate([c.motion for c in data.clips["trn"] if c.motion is not None])
    natural = {c.name: c.motion for c in data.clips["val"] if c.motion is not None}
    items = [i for i in dataset_inputs(corpus, "val")[0] if i.label in natural]
    own, other = [], []
    for seed in range(4):
        generator = Generator.from_checkpoint(checkpoint, seed=seed, smoothing=None)
        for k, item in enumerate(items):
            swap = items[(k + 1) % len(items)]
            target = natural[item.label]
            own.append(joint_error(generator, generator.generate_many([item])[0], target))
            moved = GenerationInput(swap.wav, swap.tsv, swap.speaker, item.label)
            other.append(joint_error(generator, generator.generate_many([moved])[0], target))
    rep = Generator.from_checkpoint(checkpoint).representation
    joints = slice(0, rep.dim - (3 if rep.root_slice is not None else 0))
    mean_pose = train_motion.mean(axis=0)
    baseline = [float(np.mean(np.abs(m[:, joints] - mean_pose[joints]))) for m in natural.values()]
    g = {
        x: Generator.from_checkpoint(checkpoint, smoothing=None, options={"guidance": x})
        for x in (0.0, 1.0)
    }
    a, b = (g[x].generate_many(items[:1])[0].channels for x in (0.0, 1.0))
    return {
        "own speech": float(np.mean(own)),
        "another clip's speech": float(np.mean(other)),
        "mean pose": float(np.mean(baseline)),
        "guidance 0 vs 1, max channel difference": float(np.abs(a - b).max()),
    }


def seams(
    checkpoint: Path, corpus: Path, window: int = 90, overlap: int = 15, seeds: int = 4
) -> dict[str, Any]:
    """Jerk where one window hands over to the next, against the clip's mean jerk.

    A window after the first starts ``overlap`` frames before the end of the one before; the
    handover is every jerk value (four frames) that touches those frames. Per boundary its mean
    and its peak, over ``seeds`` samples of each held-out clip, on the exp-map channels. Two
    controls, since the jerk of any motion varies along it: the same frames generated in one
    pass (no boundary there), and as many frames mid-window. Also the jerk into the first frame
    past the overlap alone. Raw network output (no smoothing) and the smoothed output a user
    gets.
    """
    out: dict[str, Any] = {"window": window, "overlap": overlap, "seeds": seeds}
    items = dataset_inputs(corpus, "val")[0]
    stride = window - overlap
    for name, smoothing in (("raw", None), ("smoothed", "recipe")):
        found: dict[str, list[tuple[float, float, float]]] = {}  # kind of place: values
        for seed in range(seeds):
            for options in ({"window": window, "overlap": overlap}, {}):
                generator = Generator.from_checkpoint(
                    checkpoint, seed=seed, options=options,
                    **({} if smoothing == "recipe" else {"smoothing": None}),
                )  # fmt: skip
                for item in items:
                    values = generator.representation.encode(generator.generate_many([item])[0])
                    jerk = np.linalg.norm(np.diff(values, n=3, axis=0), axis=1)  # t..t+3
                    jerk /= jerk.mean()
                    starts = list(range(stride, len(jerk) - overlap, stride))
                    spans = (
                        {"windowed": starts, "mid-window": [s + stride // 2 for s in starts]}
                        if options
                        else {"one pass, same frames": starts}
                    )
                    for kind, at in spans.items():
                        regions = [jerk[s - 3 : s + overlap] for s in at if s + overlap < len(jerk)]
                        found.setdefault(kind, []).extend(
                            (r.mean(), r.max(), r[overlap : overlap + 3].mean()) for r in regions
                        )
        out[name] = {
            statistic: {kind: float(np.mean([v[i] for v in rows])) for kind, rows in found.items()}
            for i, statistic in enumerate(
                ("mean jerk over a handover", "peak jerk in a handover",
                 "jerk into the first frame past the overlap")
            )
        }  # fmt: skip
    return out


def generation_seconds(run: Any, repeat: int = 2) -> float:
    run()  # warm-up
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - start)
    return best


def full_size_generation(frames: int = 1800) -> dict[str, float]:
    """60 s at batch one, full-size networks with random weights, default options."""
    torch.manual_seed(0)
    features = torch.randn(1, frames, 427)
    tacotron2, flow = Tacotron2Gesture().eval(), FlowGesture().eval()
    cells = tacotron2.generation_cache(1)
    with torch.no_grad():
        return {
            "tacotron2 (genea2022_fsh)": generation_seconds(
                lambda: tacotron2.generate(features, seed=0, keep_alignments=False, cache=cells)
            ),
            "flow (genea2022_flow)": generation_seconds(lambda: flow.generate(features, seed=0)),
        }


def main_(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=600, help="training steps of each recipe")
    parser.add_argument("--out", default="families-bench", help="working folder")
    parser.add_argument("--seconds", type=float, default=20.0, help="length of each clip")
    args = parser.parse_args(argv)
    torch.set_num_threads(torch.get_num_threads())
    out = Path(args.out)
    corpus = write_synthetic_corpus(out / "corpus", CLIPS, seconds=args.seconds)
    cache = out / "cache"
    preprocess(corpus, cache, recipe="tiny", word_vectors=corpus / "vectors.vec", progress=False)
    long = write_synthetic_corpus(out / "long", {"tst": 1}, seconds=60.0)
    long_clip = GenerationInput(next((long / "tst" / "wav").glob("*.wav")), speaker=0)
    fgd = out / "fgd.pt"
    assert main(["evaluate", "train-fgd", "--natural", str(corpus / "trn" / "bvh"), "-o", str(fgd),
                 "--quiet"]) == 0  # fmt: skip
    results: dict[str, Any] = {
        "machine": f"{platform.machine()}, {torch.get_num_threads()} threads, torch "
        f"{torch.__version__}",
        "steps": args.steps,
        "families": {},
    }
    for name, (recipe, overrides) in RUNS.items():
        folder = out / name.replace(", ", "_")
        checkpoint, step = train(recipe, overrides, cache, folder, args.steps)
        generator = Generator.from_checkpoint(checkpoint)
        generated = folder / "val"
        generator.generate_to_folder(dataset_inputs(corpus, "val")[0], generated, progress=False)
        report = evaluate_folders(
            generated, corpus / "val" / "bvh", corpus / "val" / "wav", fgd=[fgd]
        )
        family: dict[str, Any] = {
            "training step (median, s)": step,
            "metrics": {m: sides["generated"].mean for m, sides in report.metrics.items()},
            "natural": {
                m: sides["natural"].mean
                for m, sides in report.metrics.items()
                if "natural" in sides
            },
            "generate a 60-s clip (s)": generation_seconds(
                lambda g=generator: g.generate_many([long_clip])
            ),
        }
        if recipe == "tiny_flow":
            family["speech drives the motion (mean joint error, rad)"] = speech_drives_motion(
                checkpoint, corpus, cache
            )
            family["seams"] = seams(checkpoint, corpus)
        results["families"][name] = family
        print(json.dumps({name: family}, indent=2))
    results["full size, 60-s clip at batch one (s)"] = full_size_generation()
    print(json.dumps(results["full size, 60-s clip at batch one (s)"], indent=2))
    (out / "results.json").write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main_()
