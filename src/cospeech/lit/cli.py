"""``cospeech fit|validate|test|predict``: LightningCLI over GestureModule and GestureDataModule.

Every Trainer, model and data argument is settable from a recipe or the command line
(``--trainer.max_steps 100``, ``--model.lr 3e-4``, ``--data.root DIR``); ``--print_config``
shows the merged config. ``--config`` takes a packaged recipe's name as well as a YAML path.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from lightning.pytorch.cli import LightningCLI

from cospeech.config import resolve_recipe
from cospeech.data.datamodule import GestureDataModule
from cospeech.features.audio import preload_librosa
from cospeech.lit.module import GestureModule

__all__ = ["SUBCOMMANDS", "GestureCLI", "resolve_config_args", "run_lightning_cli"]

SUBCOMMANDS = ("fit", "validate", "test", "predict")


def resolve_config_args(args: Sequence[str]) -> list[str]:
    """Replaces ``--config NAME`` (or ``--config=NAME``) of a packaged recipe by its path."""

    def resolved(value: str) -> str:
        if Path(value).is_file() or "\n" in value or ":" in value:
            return value  # a file, or inline YAML
        return str(resolve_recipe(value))

    out: list[str] = []
    it = iter(args)
    for arg in it:
        if arg == "--config":
            out += [arg, resolved(next(it, ""))]
        elif arg.startswith("--config="):
            out.append("--config=" + resolved(arg.split("=", 1)[1]))
        else:
            out.append(arg)
    return out


class GestureCLI(LightningCLI):
    """The LightningCLI of cospeech: omegaconf parsing, recipes by name, the recipe in the ckpt."""

    def before_fit(self) -> None:
        """Keeps the merged config, so checkpoints carry the recipe they were trained with."""
        if isinstance(self.model, GestureModule):
            parser = self._parser(self.subcommand)
            config = self.config[self.subcommand] if self.subcommand else self.config
            self.model.recipe = parser.dump(config, skip_check=True)


def run_lightning_cli(args: Sequence[str], **kwargs: Any) -> GestureCLI:
    """Runs one subcommand (``["fit", "--config", "tiny", ...]``) and returns the CLI object."""
    preload_librosa()  # before DDP or preprocessing start other processes
    with warnings.catch_warnings():
        # LightningCLI warns when args are given while sys.argv has some: ours are sys.argv's.
        warnings.filterwarnings("ignore", message=".*args parameter is intended.*")
        return GestureCLI(
            GestureModule,
            GestureDataModule,
            parser_kwargs={"parser_mode": "omegaconf"},
            save_config_kwargs={"overwrite": True},
            args=resolve_config_args(args),
            **kwargs,
        )
