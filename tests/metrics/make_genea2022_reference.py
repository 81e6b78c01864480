"""Records what GENEA's official numerical evaluation scripts give on the test files.

Not a test: it regenerates ``genea2022_reference.json``, which the tests compare cospeech's
``protocol="genea2022"`` with. It runs GENEA's scripts themselves (their functions and command
lines, unmodified) and nothing of cospeech's metrics. Two steps, two environments:

1. With cospeech installed, write the BVH files::

       python tests/metrics/make_genea2022_reference.py files /tmp/g22

2. In an environment with numpy, scipy, pandas, scikit-learn, matplotlib, seaborn,
   transforms3d (what the scripts and pymo import), with a checkout of
   github.com/genea-workshop/genea_numerical_evaluations and the ``pymo/`` package of
   github.com/cjerry1243/Tacotron2-SpeechGesture::

       python tests/metrics/make_genea2022_reference.py official /tmp/g22 \
           --genea GENEA_CHECKOUT --pymo DIR_WITH_PYMO --out tests/metrics/genea2022_reference.json

3. With cospeech, the official numbers next to cospeech's (both protocols)::

       python tests/metrics/make_genea2022_reference.py compare /tmp/g22

The positions step follows ``bvh2npy.py``'s pipeline (pymo's ``DownSampler(tgt_fps=30,
keep_all=False)``, then ``MocapParameterizer('position')``) on one file at a time, and takes the
58 ``target_joints`` afterwards, in the file's joint order: pymo's ``JointSelector`` fails on this
hierarchy (it removes joints whose children the position step still visits), and the column order
of GENEA's published coordinates (the mean vector in ``FGD/train_AE.py``: body_world, b_root,
the spine, the right arm, the left arm, the legs) is the file's order.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

WIDTH = 0.05  # the bin width of the scripts' README (`calc_histogram.py -w 0.05`)


def _files(root: Path) -> None:
    sys.path.insert(0, str(Path(__file__).parent))
    from genea2022_data import write_genea2022_files

    hashes = write_genea2022_files(root)
    (root / "hashes.json").write_text(json.dumps(hashes, indent=1, sort_keys=True))
    print(f"wrote {len(hashes)} files under {root}")


def _positions(bvh: Path, target_joints: list[str]):  # type: ignore[no-untyped-def]
    import numpy as np
    from pymo.parsers import BVHParser
    from pymo.preprocessing import DownSampler, MocapParameterizer

    with contextlib.redirect_stdout(io.StringIO()):  # DownSampler prints its rate
        data = DownSampler(tgt_fps=30, keep_all=False).fit_transform([BVHParser().parse(bvh)])
    track = MocapParameterizer("position").fit_transform(data)[0]
    wanted = set(target_joints)
    joints = [j for j in track.skeleton if j in wanted]  # the parser's (file) order
    assert len(joints) == len(target_joints), sorted(wanted - set(joints))
    columns = [f"{j}_{axis}position" for j in joints for axis in "XYZ"]
    return np.asarray(track.values[columns].values, dtype=np.float64), joints


def _official(root: Path, genea: Path, pymo: Path, out: Path) -> None:
    import numpy as np

    sys.path[:0] = [str(genea), str(pymo)]
    import bvh2npy  # its target_joints
    import calc_histogram
    import calk_jerk_or_acceleration as calk
    from cca import calculate_CCA_score, find_CCA_scaling_vectors

    hashes = json.loads((root / "hashes.json").read_text())
    sets = sorted({k.split("/")[0] for k in hashes})
    work = Path(tempfile.mkdtemp(prefix="genea2022-"))
    coords = work / "coords"
    joints = None
    for name in sets:
        (coords / name).mkdir(parents=True)
        for bvh in sorted((root / name).glob("*.bvh")):
            pos, joints = _positions(bvh, bvh2npy.target_joints)
            np.save(coords / name / f"{bvh.stem}.npy", pos)
        print("positions:", name, flush=True)
    reference: dict[str, object] = {
        "files": hashes,
        "joints": joints,
        "width": WIDTH,
        "positions": {
            "clip_a": np.load(coords / "natural" / "clip_a.npy")[::50].tolist(),
            "clip_a_frames": len(np.load(coords / "natural" / "clip_a.npy")),
        },
        "sets": {},
    }

    cwd = os.getcwd()
    os.chdir(work)  # the scripts write result/ and resulting/ under the working folder
    try:
        for name in sets:
            entry: dict[str, object] = {}
            for measure, key in (("jerk", "aj"), ("acceleration", "aa")):
                with contextlib.redirect_stdout(io.StringIO()) as printed:
                    calk.evaluate_folder(name, str(coords), measure)
                rows = (work / "result" / name / f"{key}.csv").read_text().splitlines()[1:-1]
                per_clip = [np.mean([float(v) for v in r.split(",")[1:]]) for r in rows]
                entry[key] = {
                    "mean": float(np.mean(per_clip)),
                    "std": float(np.std(per_clip)),
                    "printed": printed.getvalue().strip(),
                }
            for measure in ("velocity", "acceleration"):
                with contextlib.redirect_stdout(io.StringIO()):
                    calc_histogram.make_histogram(
                        name, measure, str(coords), "resulting", False, WIDTH
                    )
            reference["sets"][name] = entry  # type: ignore[index]

        for measure in ("vel", "acc"):
            printed = subprocess.run(
                [
                    sys.executable,
                    str(genea / "hellinger_distance.py"),
                    "--original",
                    "resulting/natural",
                    "-p",
                    "resulting/",
                    "-f",
                    f"hmd_{measure}_{WIDTH}.csv",
                    "-o",
                    "results",
                ],
                capture_output=True,
                text=True,
                check=True,
            ).stdout
            for key, value in re.findall(r"^\t(\w+): (\S+)$", printed, flags=re.M):
                reference["sets"][key][f"hellinger_{measure}"] = float(value)  # type: ignore[index]

        # calc_cca.py's evaluate_folder, on the natural set as its ground truth ("UNA").
        for name in sets:
            gen = sorted((coords / name).glob("*.npy"))
            nat = sorted((coords / "natural").glob("*.npy"))
            pairs = []
            for g, n in zip(gen, nat, strict=True):
                a, b = np.load(g), np.load(n)
                k = min(len(a), len(b))
                pairs.append((a[:k].reshape(k, -1), b[:k].reshape(k, -1)))
            all_gen = np.concatenate([a for a, _ in pairs])
            all_nat = np.concatenate([b for _, b in pairs])
            model = find_CCA_scaling_vectors(all_gen, all_nat)
            global_cca = calculate_CCA_score(all_gen, all_nat, model)
            values = [calculate_CCA_score(b, a, model) for a, b in pairs]
            values = [v for v in values if not np.isnan(v)]
            reference["sets"][name]["cca"] = {  # type: ignore[index]
                "mean": float(np.mean(values)),
                "std": float(np.std(values)),
                "global": float(global_cca),
            }
    finally:
        os.chdir(cwd)
    out.write_text(json.dumps(reference, indent=1) + "\n")
    print(f"wrote {out}")


def _compare(root: Path, reference: Path) -> None:
    """Prints the official numbers next to cospeech's, both protocols, with the worst difference."""
    sys.path.insert(0, str(Path(__file__).parent))
    from genea2022_data import CONDITIONS

    from cospeech.errors import InputFileError
    from cospeech.metrics import evaluate_folders

    ref = json.loads(reference.read_text())["sets"]
    rows = [
        ("AJ", "aj", "mean", "jerk (units/s^3)", "mean"),
        ("AJ std", "aj", "std", "jerk (units/s^3)", "std"),
        ("AA", "aa", "mean", "acceleration (units/s^2)", "mean"),
        ("AA std", "aa", "std", "acceleration (units/s^2)", "std"),
        ("HD vel", "hellinger_vel", None, "hellinger (speed)", "mean"),
        ("HD acc", "hellinger_acc", None, "hellinger (acceleration)", "mean"),
        ("CCA", "cca", "mean", "cca", "mean"),
        ("CCA glob", "cca", "global", "cca (global)", "mean"),
    ]
    head = ("set", "metric", "official scripts", "genea2022", "rel diff", "default")
    print("{:10s} {:9s} {:>20s} {:>20s} {:>8s} {:>10s}".format(*head))
    worst = 0.0
    for c in CONDITIONS:
        genea = evaluate_folders(root / c, root / "natural", protocol="genea2022").metrics
        try:
            default = evaluate_folders(root / c, root / "natural").metrics
        except InputFileError as exc:  # the 60-fps set: the default keeps the files' rates
            print(f"{c}: default protocol: {exc}")
            default = {}
        for name, key, field, metric, stat in rows:
            official = ref[c][key] if field is None else ref[c][key][field]
            ours = getattr(genea[metric]["generated"], stat)
            other = (
                getattr(default[metric]["generated"], stat) if metric in default else float("nan")
            )
            rel = abs(ours - official) / abs(official)
            worst = max(worst, rel)
            print(f"{c:10s} {name:9s} {official:20.15g} {ours:20.15g} {rel:8.1e} {other:10.6g}")
    print(f"worst relative difference: {worst:.2g}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="step", required=True)
    sub.add_parser("files").add_argument("root", type=Path)
    off = sub.add_parser("official")
    off.add_argument("root", type=Path)
    off.add_argument("--genea", type=Path, required=True)
    off.add_argument("--pymo", type=Path, required=True)
    off.add_argument("--out", type=Path, required=True)
    cmp = sub.add_parser("compare")
    cmp.add_argument("root", type=Path)
    cmp.add_argument(
        "--reference", type=Path, default=Path(__file__).parent / "genea2022_reference.json"
    )
    args = parser.parse_args()
    if args.step == "files":
        _files(args.root)
    elif args.step == "compare":
        _compare(args.root, args.reference)
    else:
        _official(args.root, args.genea.resolve(), args.pymo.resolve(), args.out.resolve())


if __name__ == "__main__":
    main()
