"""Train a recipe on a dataset folder, from Python (the same as ``cospeech fit``).

The folder is the GENEA layout or a plain folder of ``name.wav`` + ``name.bvh`` [+ ``name.tsv``]
(see "Your own data" in the docs). ``--recipe`` repeats as ``--config`` does: later files are
overlays. Word vectors are used when given, or when ``<root>/vectors.vec`` exists; without them
the text columns are zero, as with ``cospeech fit``.

python examples/train_on_folder.py dataset_v1 --word-vectors crawl-300d-2M.vec
python examples/train_on_folder.py corpus --recipe tiny --steps 200   # a synthetic corpus
python examples/train_on_folder.py my_capture --recipe tiny --recipe own_skeleton
"""

from __future__ import annotations

import argparse
from pathlib import Path

from cospeech.lit.cli import run_lightning_cli


def main(argv: list[str] | None = None) -> Path:
    """Preprocesses (once) and trains; returns the last checkpoint."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "root",
        help="dataset root: GENEA's <split>/{wav,tsv,bvh}/ with metadata, or a plain folder "
        "of name.wav + name.bvh",
    )
    parser.add_argument(
        "--recipe",
        action="append",
        help="recipe name or YAML file; repeat for overlays (default: genea2022_fsh)",
    )
    parser.add_argument("--word-vectors", help="fastText .vec/.bin (default: <root>/vectors.vec)")
    parser.add_argument("--steps", type=int, help="training steps (default: the recipe's)")
    parser.add_argument("--out", default="runs", help="logs and checkpoints")
    args = parser.parse_args(argv)

    cli_args = ["fit"]
    for recipe in args.recipe or ["genea2022_fsh"]:
        cli_args += ["--config", recipe]
    cli_args += ["--data.root", args.root, "--trainer.default_root_dir", args.out]
    vectors = args.word_vectors or Path(args.root) / "vectors.vec"
    if args.word_vectors or Path(vectors).is_file():
        cli_args += ["--data.word_vectors", str(vectors)]
    if args.steps is not None:
        cli_args += ["--trainer.max_steps", str(args.steps)]
    cli = run_lightning_cli(cli_args)
    checkpoint = Path(cli.trainer.checkpoint_callback.last_model_path)  # type: ignore[union-attr]
    print(f"last checkpoint: {checkpoint}")
    return checkpoint


if __name__ == "__main__":
    main()
