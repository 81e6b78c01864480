"""``cospeech synthetic``: a small learnable corpus in GENEA's layouts."""

from __future__ import annotations

import argparse

from cospeech.cli.base import Subparsers
from cospeech.options import SEED, count, output_folder, real

__all__ = ["add_parser", "run"]


def add_parser(sub: Subparsers) -> None:
    """The ``synthetic`` command."""
    p = sub.add_parser(
        "synthetic",
        help="write a small learnable synthetic corpus in the GENEA 2022 layout (or 2023's)",
    )
    p.add_argument(
        "--dyadic",
        action="store_true",
        help="GENEA 2023's dyadic layout: a main agent that listens to an interlocutor",
    )
    p.add_argument("--out", required=True, help="destination folder")
    p.add_argument("--train", type=count(0, 10**4), default=6, help="training clips")
    p.add_argument("--val", type=count(0, 10**4), default=2, help="validation clips")
    p.add_argument("--test", type=count(0, 10**4), default=1, help="test clips (no motion)")
    p.add_argument("--seconds", type=real(1, 3600), default=20.0, help="length of each clip, s")
    p.add_argument("--speakers", type=count(1, 1000), default=3, help="number of speakers")
    p.add_argument("--seed", type=SEED, default=0)
    p.add_argument(
        "--fps", type=real(1, 1000), default=30.0, help="motion frame rate (default: %(default)s)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Runs ``cospeech synthetic``; returns the exit status."""
    from cospeech.data.synthetic import write_synthetic_corpus, write_synthetic_dyadic_corpus

    output_folder(args.out, "--out")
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
