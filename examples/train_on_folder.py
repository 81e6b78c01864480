"""Train a recipe on a GENEA 2022-layout folder, from Python (the same as ``cospeech fit``).

python examples/train_on_folder.py dataset_v1 --word-vectors crawl-300d-2M.vec
python examples/train_on_folder.py corpus --recipe tiny --steps 200   # a synthetic corpus
"""

from __future__ import annotations

import argparse
from pathlib import Path

from cospeech.lit.cli import run_lightning_cli


def main(argv: list[str] | None = None) -> Path:
    """Preprocesses (once) and trains; returns the last checkpoint."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", help="dataset root: <split>/{wav,tsv,bvh}/ and metadata")
    parser.add_argument("--recipe", default="genea2022_fsh", help="recipe name or YAML file")
    parser.add_argument("--word-vectors", help="fastText .vec/.bin (default: <root>/vectors.vec)")
    parser.add_argument("--steps", type=int, help="training steps (default: the recipe's)")
    parser.add_argument("--out", default="runs", help="logs and checkpoints")
    args = parser.parse_args(argv)

    vectors = args.word_vectors or str(Path(args.root) / "vectors.vec")
    cli_args = ["fit", "--config", args.recipe, "--data.root", args.root]
    cli_args += ["--data.word_vectors", vectors, "--trainer.default_root_dir", args.out]
    if args.steps is not None:
        cli_args += ["--trainer.max_steps", str(args.steps)]
    cli = run_lightning_cli(cli_args)
    checkpoint = Path(cli.trainer.checkpoint_callback.last_model_path)  # type: ignore[union-attr]
    print(f"last checkpoint: {checkpoint}")
    return checkpoint


if __name__ == "__main__":
    main()
