"""``cospeech demo``: the built-in default job."""

from __future__ import annotations

import argparse

from cospeech.cli.base import Subparsers
from cospeech.options import count, output_folder

__all__ = ["add_parser", "run"]


def add_parser(sub: Subparsers) -> None:
    """The ``demo`` command."""
    p = sub.add_parser(
        "demo",
        help="train the tiny recipe on a synthetic corpus and generate BVH (no data needed)",
        description="The built-in default job: writes a small synthetic corpus, preprocesses "
        "it, trains the tiny recipe (or --config) on the CPU for a few minutes, generates BVH "
        "for a held-out clip and compares the held-out error with the mean pose's.",
    )
    p.add_argument("--out", default="cospeech-demo", help="output folder (default: %(default)s)")
    p.add_argument(
        "--config",
        default="tiny",
        help="the recipe trained (default: %(default)s; tiny_flow: the flow family)",
    )
    p.add_argument(
        "--steps", type=count(1, 10**7), default=None, help="training steps (default: the recipe's)"
    )
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Runs ``cospeech demo``; returns the exit status."""
    from cospeech.demo import run_demo

    output_folder(args.out, "--out")
    run_demo(args.out, steps=args.steps, progress=not args.quiet, config=args.config)
    return 0
