"""Feature extraction and word-vector loading speed, against the seed's ways in the same run.

1. The preset's 427 features of a 60-s, 44.1-kHz clip on one core; and the sampling of Praat's
   pitch and intensity, the seed's way (one getter call per 1/300 s) against the vectorised one.
2. Loading a 200k-word x 300 ``.vec`` the second time (memory-mapped) against parsing it line by
   line into a dict of numpy arrays, as the seed's ``load_wordvectors`` does.

    OMP_NUM_THREADS=1 python benchmarks/bench_features.py [--words 200000]
"""

from __future__ import annotations

import os

# One core, as the issue asks; before numpy starts its thread pools.
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")
os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import argparse
import platform
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from cospeech.data import Clip
from cospeech.data.synthetic import SyntheticSpeaker, synthesize_clip
from cospeech.features import FeaturePipeline, WordVectors


def prosody_sampling(clip: Clip) -> tuple[float, float, float]:
    """Seconds of Praat's analyses, of sampling them the seed's way and of sampling them here."""
    import parselmouth

    from cospeech.features.prosody import intensity_at, pitch_at

    step = 1 / 300
    sound = parselmouth.Sound(clip.audio.astype(np.float64), clip.sample_rate)
    times = np.arange(0, sound.get_total_duration() - step, step)
    start = time.perf_counter()
    pitch, intensity = sound.to_pitch(time_step=step), sound.to_intensity(time_step=step)
    analysis = time.perf_counter() - start
    start = time.perf_counter()
    # The seed's compute_prosody: one Praat getter call per time step.
    f0 = np.nan_to_num(np.asarray([pitch.get_value_at_time(t) for t in times]))
    db = np.nan_to_num(np.asarray([intensity.get_value(t) for t in times]))
    loop = time.perf_counter() - start
    start = time.perf_counter()
    ours_f0 = pitch_at(
        pitch.selected_array["frequency"], pitch.x1, pitch.dx, pitch.xmin, pitch.xmax, times
    )
    ours_db = intensity_at(intensity.values[0], intensity.x1, intensity.dx, times)
    vectorised = time.perf_counter() - start
    assert np.allclose(np.nan_to_num(ours_f0), f0) and np.allclose(np.nan_to_num(ours_db), db)
    return analysis, loop, vectorised


def seed_load_wordvectors(path: Path) -> dict[str, np.ndarray]:
    """The seed's load_wordvectors: a dict of float64 arrays, parsed per line and value."""
    data = {}
    with open(path, encoding="utf-8", newline="\n", errors="ignore") as fin:
        fin.readline()
        for line in fin:
            tokens = line.rstrip().split(" ")
            data[tokens[0]] = np.array([float(v) for v in tokens[1:]])
    return data


def timed(fn, repeat: int = 3) -> float:
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--words", type=int, default=200_000)
    parser.add_argument("--seconds", type=float, default=60.0)
    args = parser.parse_args()
    torch.set_num_threads(1)
    print(
        f"{platform.machine()}, Python {platform.python_version()}, "
        f"OMP_NUM_THREADS={os.environ['OMP_NUM_THREADS']}"
    )

    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        audio, rows, _ = synthesize_clip(args.seconds, SyntheticSpeaker.make(0, 1), seed=0)
        from cospeech.data.transcript import Word

        clip = Clip(audio, 44100, words=[Word(*r) for r in rows], speaker=0, name="bench")
        rng = np.random.default_rng(0)
        vec = tmp_path / "words.vec"
        with open(vec, "w", encoding="utf-8") as f:
            f.write(f"{args.words} 300\n")
            for i in range(args.words):
                f.write(f"w{i} " + " ".join(f"{v:.4f}" for v in rng.normal(size=300)) + "\n")
        first = timed(lambda: WordVectors.load(vec), repeat=1)  # converts once
        pipeline = FeaturePipeline.from_recipe("genea2022_fsh", word_vectors=vec)
        pipeline.extract(clip)  # warm-up (librosa's first call compiles)
        features = timed(lambda: pipeline.extract(clip))
        by_group = {e.group: timed(lambda e=e: e(clip)) for e in pipeline.extractors}
        analysis, loop, vectorised = prosody_sampling(clip)
        mmap_load = timed(lambda: WordVectors.load(vec))
        seed_load = timed(lambda: seed_load_wordvectors(vec), repeat=1)

    print(f"\n60-s clip, {clip.n_frames} frames x {pipeline.dim} features")
    print(f"  all features, cospeech:            {features:8.3f} s")
    for group, seconds in by_group.items():
        print(f"    {group:8}                          {seconds:8.3f} s")
    print(f"  prosody: Praat's analyses           {analysis:8.3f} s")
    print(f"  prosody: sampling, seed's loop      {loop:8.3f} s")
    ratio = loop / vectorised
    print(f"  prosody: sampling, vectorised       {vectorised:8.3f} s  ({ratio:.0f}x faster)")
    print(f"\n{args.words}-word x 300 .vec")
    print(f"  first load (gensim parse + convert): {first:8.3f} s")
    print(f"  second load, memory-mapped:          {mmap_load:8.3f} s")
    print(
        f"  seed's line-by-line dict parse:      {seed_load:8.3f} s  "
        f"({seed_load / mmap_load:.0f}x slower)"
    )


if __name__ == "__main__":
    main()
