"""``cospeech preprocess``: the feature and motion cache of a dataset."""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

from cospeech.cli.base import Subparsers
from cospeech.cli.transcribe import add_transcribe_options, transcriber_of
from cospeech.options import count, output_folder, real

__all__ = ["add_parser", "run"]


def add_parser(sub: Subparsers) -> None:
    """The ``preprocess`` command."""
    p = sub.add_parser(
        "preprocess",
        help="build the feature/motion cache of a dataset (GENEA layouts or a plain folder)",
        description="Extract features and motion matrices of every clip into a cache folder, "
        "in parallel; a rerun skips clips already cached with the same recipe and finishes an "
        "interrupted run. Bad clips are listed at the end.",
    )
    p.add_argument(
        "--data",
        required=True,
        help="dataset root (GENEA 2022 or 2023 layout, a BEAT2 language folder, or a plain "
        "folder of name.wav + name.bvh)",
    )
    p.add_argument(
        "--out",
        help="cache folder (default: the one `cospeech fit --data.root` uses, "
        "<data>/.cospeech_cache/<key of features, representation and frame rate>)",
    )
    p.add_argument(
        "--recipe",
        "--config",
        dest="recipe",
        action="append",
        help="recipe name or YAML file; repeat to overlay (later ones win), as fit's --config "
        "(default: genea2022_fsh)",
    )
    p.add_argument("--word-vectors", help="fastText .vec or .bin file for the transcript")
    p.add_argument("--splits", nargs="+", help="splits to process (default: all)")
    p.add_argument(
        "--smplx-model",
        metavar="FILE",
        help="SMPL-X model file, for an SMPL-X dataset's skeleton offsets (default: the "
        "recipe's data.smplx_model, else $COSPEECH_SMPLX_MODEL; rotations need none)",
    )
    p.add_argument(
        "--workers", type=count(0, 256), help="worker processes (default: up to 4; 0: none)"
    )
    p.add_argument(
        "--max-mismatch", type=real(0, 1e6), default=1.0, help="audio/motion length tolerance, s"
    )
    add_transcribe_options(p)
    p.add_argument("--strict", action="store_true", help="exit 1 if any clip had a problem")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Runs ``cospeech preprocess``; returns the exit status."""
    from cospeech.config import load_config, recipe_section
    from cospeech.data.cache import default_cache, preprocess
    from cospeech.errors import ConfigError

    recipe = load_config(*(args.recipe or ["genea2022_fsh"]))
    if args.smplx_model is None:
        with contextlib.suppress(ConfigError):  # the recipe names none
            args.smplx_model = recipe_section(recipe, "smplx_model")
    if args.out is None:
        args.out = default_cache(Path(args.data), recipe)
    output_folder(args.out, "--out")
    summary = preprocess(
        args.data,
        args.out,
        recipe=recipe,
        word_vectors=args.word_vectors,
        splits=args.splits,
        workers=args.workers,
        max_mismatch=args.max_mismatch,
        progress=not args.quiet,
        smplx_model=args.smplx_model,
        transcribe=None
        if args.transcribe is None
        else transcriber_of(args.transcribe, args.transcribe_model),
    )
    print(summary)
    if not summary.usable:
        print(f"cospeech preprocess: no clip made it into the cache {args.out}", file=sys.stderr)
        return 1
    print(f"cache: {args.out}")
    return 1 if args.strict and (summary.failed or summary.problems or summary.no_transcript) else 0
