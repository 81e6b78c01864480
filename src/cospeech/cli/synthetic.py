"""``cospeech synthetic``: a small learnable corpus in GENEA's layouts or BEAT2's."""

from __future__ import annotations

import argparse

from cospeech.cli.base import Subparsers
from cospeech.errors import UsageError
from cospeech.options import SEED, count, output_file, output_folder, real

__all__ = ["add_parser", "run"]


def add_parser(sub: Subparsers) -> None:
    """The ``synthetic`` command."""
    p = sub.add_parser(
        "synthetic",
        help="write a small learnable synthetic corpus in the GENEA 2022 layout (or 2023's, or "
        "BEAT2's)",
    )
    p.add_argument(
        "--layout",
        choices=("genea2022", "genea2023", "beat2"),
        default="genea2022",
        help="genea2022 (default); genea2023 (as --dyadic); beat2: SMPL-X npz, 16 kHz WAVs, "
        "TextGrids and train_test_split.csv, with a synthetic SMPL-X model file "
        "(SMPLX_NEUTRAL_2020.npz, SMPL-X's layout, not the licensed one)",
    )
    p.add_argument(
        "--dyadic",
        action="store_true",
        help="GENEA 2023's dyadic layout: a main agent that listens to an interlocutor",
    )
    p.add_argument(
        "--character",
        choices=("genea", "smplx", "mixamo", "biped", "plain", "unreal"),  # EXAMPLE_CHARACTERS
        help="instead of a corpus, write an example character of that naming scheme to --out "
        "(a .bvh file), to try `cospeech retarget` with",
    )
    p.add_argument("--out", required=True, help="destination folder (a .bvh with --character)")
    p.add_argument("--train", type=count(0, 10**4), default=6, help="training clips")
    p.add_argument("--val", type=count(0, 10**4), default=2, help="validation clips")
    p.add_argument(
        "--test",
        type=count(0, 10**4),
        default=1,
        help="test clips (GENEA's layouts: no motion; BEAT2's: with motion)",
    )
    p.add_argument("--seconds", type=real(1, 3600), default=20.0, help="length of each clip, s")
    p.add_argument("--speakers", type=count(1, 1000), default=3, help="number of speakers")
    p.add_argument("--seed", type=SEED, default=0)
    p.add_argument(
        "--fps",
        type=real(1, 1000),
        default=None,
        help="motion frame rate (default: 30; BEAT2's is always 30)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Runs ``cospeech synthetic``; returns the exit status."""
    from cospeech.data.synthetic import write_synthetic_corpus, write_synthetic_dyadic_corpus

    if args.character is not None:
        return _character(args)
    if args.layout == "beat2":
        return _beat2(args)
    output_folder(args.out, "--out")
    args.fps = 30.0 if args.fps is None else args.fps
    args.dyadic = args.dyadic or args.layout == "genea2023"
    clips = {"trn": args.train, "val": args.val, "tst": args.test}
    write = write_synthetic_dyadic_corpus if args.dyadic else write_synthetic_corpus
    root = write(
        args.out,
        {k: v for k, v in clips.items() if v},
        args.seconds,
        args.speakers,
        args.seed,
        fps=args.fps,
    )
    kind = "dyadic recordings (GENEA 2023 layout)" if args.dyadic else "clips"
    print(f"wrote {sum(clips.values())} {kind} of {args.seconds:g} s at {args.fps:g} fps to {root}")
    return 0


def _beat2(args: argparse.Namespace) -> int:
    """``--layout beat2``: refused options first, so that nothing is written for them."""
    from cospeech.data.synthetic_beat2 import MODEL_FILE, write_synthetic_beat2
    from cospeech.metrics.leaderboard.synthetic import write_leaderboard_standins

    if args.dyadic:
        raise UsageError("synthetic: --dyadic is GENEA 2023's layout; BEAT2's has one speaker")
    if args.fps not in (None, 30.0):
        raise UsageError(f"synthetic: --fps {args.fps:g}: BEAT2's motion is at 30 fps")
    output_folder(args.out, "--out")
    clips = {"train": args.train, "val": args.val, "test": args.test}
    root = write_synthetic_beat2(
        args.out, {k: v for k, v in clips.items() if v}, args.seconds,
        tuple(range(1, args.speakers + 1)), args.seed,
    )  # fmt: skip
    standins = write_leaderboard_standins(root)
    print(
        f"wrote {sum(clips.values())} recordings of {args.seconds:g} s in BEAT2's layout to "
        f"{root}, with a synthetic SMPL-X model file ({root / MODEL_FILE}) and stand-ins of the "
        f"leaderboard's evaluator files in {standins} (random: for trials, not for numbers)"
    )
    return 0


def _character(args: argparse.Namespace) -> int:
    """``--character NAME``: an example character's rest pose, one frame, as BVH."""
    from cospeech.motion.retarget.examples import write_example_character

    out = output_file(args.out, "--out")
    if out.suffix.lower() != ".bvh":
        raise UsageError(f"--out {out.name}: --character writes a .bvh file")
    fps = 30.0 if args.fps is None else args.fps
    skeleton = write_example_character(args.character, out, fps)
    print(f"wrote {out}: the {args.character} example character, {skeleton.n_joints} joints")
    return 0
