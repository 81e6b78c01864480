"""The ``cospeech`` command."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from cospeech import __version__
from cospeech.errors import CospeechError


def _registries() -> dict[str, object]:
    from cospeech.motion.representations import REPRESENTATIONS

    return {"representation": REPRESENTATIONS}


def _cmd_list(args: argparse.Namespace) -> int:
    for kind, registry in _registries().items():
        if args.kind in (None, kind):
            print(f"{kind}: {', '.join(registry.names())}")  # type: ignore[attr-defined]
    return 0


def _cmd_bvh_info(args: argparse.Namespace) -> int:
    from cospeech.motion import read_bvh

    for path in args.files:
        m = read_bvh(path)
        sk = m.skeleton
        print(
            f"{path}: {sk.n_joints} joints, {sk.n_channels} channels, {m.n_frames} frames at "
            f"{m.fps:g} fps ({m.duration:.2f} s), root {sk.names[0]!r}"
        )
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``cospeech`` command."""
    parser = argparse.ArgumentParser(
        prog="cospeech",
        description="Co-speech gesture generation: speech audio + transcript + speaker -> BVH.",
    )
    parser.add_argument("--version", action="version", version=f"cospeech {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of input errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    p = sub.add_parser("list", help="list the registered parts of each kind")
    p.add_argument("kind", nargs="?", choices=sorted(_registries()), help="only this kind")
    p.set_defaults(func=_cmd_list)
    p = sub.add_parser("bvh-info", help="read BVH files and summarise them (checks they parse)")
    p.add_argument("files", nargs="+", help="BVH files")
    p.set_defaults(func=_cmd_bvh_info)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    try:
        return int(args.func(args))
    except CospeechError as exc:
        if args.debug:
            raise
        print(f"cospeech: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
