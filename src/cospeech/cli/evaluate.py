"""``cospeech evaluate``: generated motion scored against natural, and its ``train-fgd``."""

from __future__ import annotations

import argparse
from pathlib import Path

from cospeech.cli.base import Subparsers
from cospeech.errors import UsageError
from cospeech.options import SEED, count, output_file, output_folder, real

__all__ = ["JOINTS", "PROTOCOLS", "add_parser", "run", "run_train_fgd"]

#: ``--joints`` of evaluate and train-fgd (cospeech.metrics.positions.JOINT_SETS, and all).
JOINTS = ("all", "full", "upper")
#: ``--protocol`` of evaluate and train-fgd (cospeech.metrics.positions.PROTOCOLS).
PROTOCOLS = ("default", "genea2022")
# Speed histograms larger than this are a typo in --bin-width or --max-speed.
_MAX_BINS = 10**6


def add_parser(sub: Subparsers) -> None:
    """The ``evaluate`` command and its ``train-fgd`` sub-command."""
    p = sub.add_parser(
        "evaluate",
        help="score generated BVH against natural BVH (jerk, Hellinger, FGD, beats, ...)",
        description="Scores a folder of generated BVH against a folder of natural BVH on global "
        "joint positions: average jerk and acceleration, speed-histogram Hellinger distance, "
        "FGD (with --fgd models from `cospeech evaluate train-fgd`), beat consistency (with "
        "--audio), diversity and, for clips with the same stem, per-joint error. Prints a table "
        "and writes metrics.json and metrics.csv to --out. "
        "Its sub-command `cospeech evaluate train-fgd` trains an FGD model (see its --help).",
    )
    p.add_argument("--generated", help="folder of generated BVH")
    p.add_argument("--natural", help="folder of natural BVH")
    p.add_argument("--audio", help="folder of the speech (<stem>.wav), for beat consistency")
    p.add_argument("--fgd", nargs="+", action="extend", help="FGD model file(s)")
    p.add_argument(
        "--protocol",
        default="default",
        choices=PROTOCOLS,
        help="default: physically correct positions at the files' own rate, any skeleton; "
        "genea2022: GENEA 2022's official scripts (30 fps, their 58 joints and bone convention, "
        "velocity and acceleration histograms, CCA), to compare with GENEA 2022 tables",
    )
    p.add_argument("--joints", choices=JOINTS, help="joint set (default: all; default protocol)")
    p.add_argument("--out", default="evaluation", help="output folder (default: %(default)s)")
    p.add_argument("--plots", action="store_true", help="also speed-histogram, per-joint PNGs")
    p.add_argument(
        "--bin-width",
        type=real(0, 1e6, low_open=True),
        help="speed bin, units/s (default 2.5; default protocol)",
    )
    p.add_argument(
        "--max-speed",
        type=real(0, 1e7, low_open=True),
        help="last edge, units/s (default 250; default protocol)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=run)
    _add_train_fgd(p.add_subparsers(dest="evaluate_command", metavar="[train-fgd]"))


def _add_train_fgd(sub: Subparsers) -> None:
    p = sub.add_parser(
        "train-fgd",
        help="train the motion autoencoder that defines FGD on natural BVH",
        description="Train the motion autoencoder that defines FGD on a folder of natural BVH; "
        "the file it writes carries the window, joints and normalisation, for "
        "`cospeech evaluate --fgd FILE`.",
    )
    p.add_argument("--natural", required=True, help="folder of natural BVH")
    p.add_argument("-o", "--out", required=True, help="the model file to write (e.g. fgd30.pt)")
    p.add_argument(
        "--network",
        default="cospeech",
        choices=("cospeech", "genea2022"),
        help="cospeech's autoencoder, or GENEA 2022's FGD embedding net (FGD/embedding_net.py) "
        "with its loss and optimiser (default: %(default)s)",
    )
    p.add_argument(
        "--protocol",
        default="default",
        choices=PROTOCOLS,
        help="positions to train on; evaluate with the same --protocol (default: %(default)s)",
    )
    p.add_argument("--joints", choices=JOINTS, help="joint set (default: all; default protocol)")
    p.add_argument(
        "--window", type=count(4, 10**4), default=30, help="frames per window (30, 60 or 90)"
    )
    p.add_argument(
        "--stride",
        type=count(1, 10**4),
        help="frames between windows (default 5; window / 2 for the genea2022 network)",
    )
    p.add_argument("--steps", type=count(1, 10**7), default=2000, help="training steps")
    p.add_argument("--batch-size", type=count(1, 2**16), default=64)
    p.add_argument(
        "--lr",
        type=real(0, 10, low_open=True),
        help="learning rate (default 1e-3; 5e-4 for the genea2022 network)",
    )
    p.add_argument("--seed", type=SEED, default=0)
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=run_train_fgd)


def run(args: argparse.Namespace) -> int:
    """Runs ``cospeech evaluate``; returns the exit status."""
    from cospeech.metrics import evaluate_folders

    required = (("--generated", args.generated), ("--natural", args.natural))
    missing = [flag for flag, value in required if not value]
    if missing:
        raise UsageError(
            f"the following arguments are required: {', '.join(missing)} (see cospeech "
            "evaluate --help; cospeech evaluate train-fgd trains an FGD model)",
            prog="cospeech evaluate",
        )

    given = [
        o
        for o, v in (
            ("--joints", args.joints),
            ("--bin-width", args.bin_width),
            ("--max-speed", args.max_speed),
        )
        if v is not None
    ]
    if args.protocol != "default" and given:
        what = (
            "its joints (the 58 of GENEA's bvh2npy.py)"
            if "--joints" in given
            else ("its histograms (calc_histogram.py's 0.05-wide bins up to 49)")
        )
        raise UsageError(
            f"{given[0]}: the {args.protocol} protocol fixes {what}; drop {', '.join(given)}"
        )
    options = {}
    if args.protocol == "default":
        bin_width = 2.5 if args.bin_width is None else args.bin_width
        max_speed = 250.0 if args.max_speed is None else args.max_speed
        if not 2 <= max_speed / bin_width <= _MAX_BINS:
            raise UsageError(
                f"--max-speed {max_speed:g} / --bin-width {bin_width:g} makes "
                f"{max_speed / bin_width:.3g} speed bins; expected 2 to {_MAX_BINS}"
            )
        options = {"bin_width": bin_width, "max_speed": max_speed}
    out = output_folder(args.out, "--out")
    report = evaluate_folders(
        args.generated,
        args.natural,
        audio=args.audio,
        fgd=args.fgd or (),
        joints=args.joints,
        progress=not args.quiet,
        protocol=args.protocol,
        **options,
    )
    print(report.table())
    for used in report.settings["fgd"]:
        seen = used["trained_on"]
        data = (
            f"{seen['clips']} clips of {seen['natural']}"
            if {"clips", "natural"} <= set(seen)
            else "unrecorded data (a file of cospeech 0.x before provenance)"
        )
        print(
            f"FGD {used['file']}: sha256 {used['sha256'][:16]}, {used['network']} network, "
            f"{used['window']}-frame windows, trained on {data} ({used['protocol']} positions)"
        )
    out.mkdir(parents=True, exist_ok=True)
    report.write_json(out / "metrics.json")
    report.write_csv(out / "metrics.csv")
    written = [out / "metrics.json", out / "metrics.csv"]
    if args.plots:
        from cospeech.render import plot_report

        written += plot_report(report, out)
    print(f"wrote {', '.join(str(w) for w in written)}")
    return 0


def run_train_fgd(args: argparse.Namespace) -> int:
    """Runs ``cospeech evaluate train-fgd``; returns the exit status."""
    from cospeech.metrics import load_folder, train_fgd_model

    output_file(args.out, "-o/--out")
    if args.protocol != "default" and args.joints is not None:
        raise UsageError(
            f"--joints: the {args.protocol} protocol fixes its joints (the 58 of GENEA's "
            "bvh2npy.py); drop --joints"
        )
    if args.network == "genea2022" and args.window < 12:
        raise UsageError(f"--window {args.window}: GENEA's FGD network needs 12 frames or more")
    natural = load_folder(
        args.natural, args.joints, progress=not args.quiet, protocol=args.protocol
    )
    model, loss = train_fgd_model(
        [s.positions for s in natural],
        natural[0].joints,
        window=args.window,
        stride=args.stride,
        fps=natural[0].fps,
        steps=args.steps,
        batch_size=args.batch_size,
        lr=args.lr,
        seed=args.seed,
        progress=not args.quiet,
        network=args.network,
        protocol=args.protocol,
        trained_on={
            "natural": str(Path(args.natural).resolve()),
            "clips": len(natural),
            "frames": sum(s.n_frames for s in natural),
        },
    )
    model.save(args.out)
    print(
        f"wrote {args.out}: {args.network} FGD network over {len(natural)} clips, "
        f"{len(model.joints)} joints ({args.protocol} positions), {args.window}-frame windows; "
        f"final training loss (normalised) {loss:.4f}"
    )
    return 0
