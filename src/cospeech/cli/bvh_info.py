"""``cospeech bvh-info``: read BVH files and summarise them."""

from __future__ import annotations

import argparse

from cospeech.cli.base import Subparsers

__all__ = ["add_parser", "run"]


def add_parser(sub: Subparsers) -> None:
    """The ``bvh-info`` command."""
    p = sub.add_parser("bvh-info", help="read BVH files and summarise them (checks they parse)")
    p.add_argument("files", nargs="+", help="BVH files")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Runs ``cospeech bvh-info``; returns the exit status."""
    from cospeech.motion import read_bvh

    for path in args.files:
        m = read_bvh(path)
        sk = m.skeleton
        print(
            f"{path}: {sk.n_joints} joints, {sk.n_channels} channels, {m.n_frames} frames at "
            f"{m.fps:g} fps ({m.duration:.2f} s), root {sk.names[0]!r}"
        )
    return 0
