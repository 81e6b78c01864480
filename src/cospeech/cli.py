"""The ``cospeech`` command."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from cospeech import __version__
from cospeech.errors import CospeechError


def _registries() -> dict[str, object]:
    from cospeech.features import FEATURES
    from cospeech.losses import LOSSES
    from cospeech.motion.representations import REPRESENTATIONS
    from cospeech.nn.attention import ATTENTIONS

    return {
        "attention": ATTENTIONS,
        "feature": FEATURES,
        "loss": LOSSES,
        "representation": REPRESENTATIONS,
    }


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


def _cmd_preprocess(args: argparse.Namespace) -> int:
    from cospeech.data.cache import preprocess

    summary = preprocess(
        args.data,
        args.out,
        recipe=args.recipe,
        word_vectors=args.word_vectors,
        splits=args.splits,
        workers=args.workers,
        max_mismatch=args.max_mismatch,
        progress=not args.quiet,
    )
    print(summary)
    print(f"cache: {args.out}")
    return 1 if args.strict and (summary.failed or summary.problems) else 0


def _cmd_synthetic(args: argparse.Namespace) -> int:
    from cospeech.data.synthetic import write_synthetic_corpus

    clips = {"trn": args.train, "val": args.val, "tst": args.test}
    root = write_synthetic_corpus(
        args.out, {k: v for k, v in clips.items() if v}, args.seconds, args.speakers, args.seed
    )
    print(f"wrote {sum(clips.values())} clips of {args.seconds:g} s to {root}")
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
    p = sub.add_parser(
        "preprocess",
        help="build the feature/motion cache of a GENEA 2022-layout dataset",
        description="Extract features and motion matrices of every clip into a cache folder, "
        "in parallel; a rerun skips clips already cached with the same recipe and finishes an "
        "interrupted run. Bad clips are listed at the end.",
    )
    p.add_argument("--data", required=True, help="dataset root (<split>/{wav,tsv,bvh}/)")
    p.add_argument("--out", required=True, help="cache folder")
    p.add_argument("--recipe", default="genea2022_fsh", help="recipe name or YAML file")
    p.add_argument("--word-vectors", help="fastText .vec or .bin file for the transcript")
    p.add_argument("--splits", nargs="+", help="splits to process (default: all)")
    p.add_argument("--workers", type=int, help="worker processes (default: up to 4)")
    p.add_argument(
        "--max-mismatch", type=float, default=1.0, help="audio/motion length tolerance, s"
    )
    p.add_argument("--strict", action="store_true", help="exit 1 if any clip had a problem")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_preprocess)
    p = sub.add_parser(
        "synthetic",
        help="write a small learnable synthetic corpus in the GENEA 2022 layout",
    )
    p.add_argument("--out", required=True, help="destination folder")
    p.add_argument("--train", type=int, default=6, help="training clips")
    p.add_argument("--val", type=int, default=2, help="validation clips")
    p.add_argument("--test", type=int, default=1, help="test clips (no motion)")
    p.add_argument("--seconds", type=float, default=20.0, help="length of each clip")
    p.add_argument("--speakers", type=int, default=3, help="number of speakers")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=_cmd_synthetic)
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
