"""``cospeech fit/validate/test/predict``: Lightning's subcommands (LightningCLI parses them)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cospeech.cli.base import Subparsers
from cospeech.errors import UsageError

__all__ = ["SUBCOMMANDS", "add_parsers", "run"]

#: The subcommands LightningCLI runs, with their help lines.
SUBCOMMANDS = {
    "fit": "train a model (LightningCLI; e.g. --config genea2022_fsh --data.root DIR)",
    "validate": "validation loss of a checkpoint (LightningCLI)",
    "test": "test loss of a checkpoint (LightningCLI)",
    "predict": "run the model over the test split (LightningCLI)",
}


def add_parsers(sub: Subparsers) -> None:
    """Their entries in ``cospeech --help`` (the line goes to LightningCLI whole)."""
    for name, what in SUBCOMMANDS.items():
        sub.add_parser(name, help=what, add_help=False)


def run(argv: list[str]) -> int:
    """Runs ``cospeech fit/validate/test/predict``; returns the exit status."""
    # A recipe's dotted path is found in the current folder too, as `python -m` would.
    if "" not in sys.path and str(Path.cwd()) not in sys.path:
        sys.path.append(str(Path.cwd()))
    from cospeech.lit.aliases import argument_error_message
    from cospeech.lit.cli import run_lightning_cli

    try:
        run_lightning_cli(argv)
    except argparse.ArgumentError as exc:  # an option or config value: a usage error
        raise UsageError(argument_error_message(exc)) from exc
    except SystemExit as exc:
        # Lightning ends an interrupted run (after its clean-up: last.ckpt) with exit(1).
        if isinstance(exc.__context__, KeyboardInterrupt):
            raise KeyboardInterrupt from exc
        raise
    return 0
