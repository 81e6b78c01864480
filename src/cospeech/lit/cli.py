"""``cospeech fit|validate|test|predict``: LightningCLI over GestureModule and GestureDataModule.

Every part is an argument typed with its base class, so jsonargparse builds it from a
``{class_path, init_args}`` entry, checks the arguments against its signature and shows them
(``--model.network.attention.help locality_constrained``). ``class_path`` takes a registered
alias (``locality_constrained``) as well as any dotted path of a subclass. Nested options merge
with the recipe (``--model.network.attention.init_args.window 20``), and ``--print_config``
prints every value a run uses. ``--config`` takes a packaged recipe's name as well as a YAML
path.
"""

from __future__ import annotations

import sys
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from lightning.pytorch.callbacks import ModelCheckpoint
from lightning.pytorch.cli import LightningCLI

from cospeech.config import resolve_recipe
from cospeech.data.datamodule import GestureDataModule
from cospeech.features.audio import preload_librosa
from cospeech.lit.aliases import install_aliases
from cospeech.lit.callbacks import LastCheckpoint
from cospeech.lit.module import GestureModule
from cospeech.parts import unregistered

__all__ = ["SUBCOMMANDS", "GestureCLI", "fit_summary", "resolve_config_args", "run_lightning_cli"]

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
    """The LightningCLI of cospeech: typed parts, recipes by name, the recipe in the ckpt."""

    def before_fit(self) -> None:
        """Keeps the merged config in checkpoints; makes sure ``last.ckpt`` is the last step."""
        if isinstance(self.model, GestureModule):
            parser = self._parser(self.subcommand)
            config = self.config[self.subcommand] if self.subcommand else self.config
            self.model.recipe = parser.dump(config, skip_check=True)
        callbacks = self.trainer.callbacks  # type: ignore[attr-defined]
        if not any(isinstance(c, LastCheckpoint) for c in callbacks):
            callbacks.append(LastCheckpoint())
        specs = [dict(self.model.hparams), dict(getattr(self.datamodule, "hparams", {}))]
        for path in sorted({p for spec in specs for p in unregistered(spec)}):
            print(
                f"cospeech fit: warning: {path} is not registered: this run trains, but its "
                "checkpoints will not generate until the class is registered in its module",
                file=sys.stderr,
            )

    def after_fit(self) -> None:
        """Says what the run produced: checkpoint, step, logs, metrics."""
        if self.trainer.global_rank == 0:
            print(fit_summary(self.trainer), file=sys.stderr)


def fit_summary(trainer: Any) -> str:
    """Lines naming a finished fit's last checkpoint, its step, log folder and losses."""
    lines = [f"cospeech fit: finished at step {trainer.global_step}"]
    for callback in trainer.checkpoint_callbacks:
        if isinstance(callback, ModelCheckpoint) and callback.last_model_path:
            lines.append(f"  last checkpoint  {callback.last_model_path}")
        if isinstance(callback, ModelCheckpoint) and callback.monitor and callback.best_model_path:
            score = callback.best_model_score
            value = "" if score is None else f" ({callback.monitor} {float(score):.6g})"
            lines.append(f"  best checkpoint  {callback.best_model_path}{value}")
    # The logger's folder as Trainer.log_dir finds it, without its broadcast (this runs on
    # rank zero alone).
    logger = trainer.logger
    logs = getattr(logger, "log_dir", None) or getattr(logger, "save_dir", None)
    lines.append(f"  logs             {logs or trainer.default_root_dir}")
    for name in ("train/loss", "val/loss"):
        value = trainer.callback_metrics.get(name)
        if value is not None:
            lines.append(f"  {name:<16} {float(value):.6g} (last logged)")
    return "\n".join(lines)


def run_lightning_cli(args: Sequence[str], **kwargs: Any) -> GestureCLI:
    """Runs one subcommand (``["fit", "--config", "tiny", ...]``) and returns the CLI object."""
    preload_librosa()  # before DDP or preprocessing start other processes
    install_aliases()
    with warnings.catch_warnings():
        # LightningCLI warns when args are given while sys.argv has some: ours are sys.argv's.
        warnings.filterwarnings("ignore", message=".*args parameter is intended.*")
        return GestureCLI(
            GestureModule,
            GestureDataModule,
            # Errors raised, not printed with the whole usage: cli.main prints one line.
            parser_kwargs={"parser_mode": "omegaconf", "exit_on_error": False},
            save_config_kwargs={"overwrite": True},
            # The module builds its own Adam from model.lr and model.weight_decay (the paper's);
            # Lightning's --optimizer options would print as null and could not replace it.
            auto_configure_optimizers=False,
            args=resolve_config_args(args),
            **kwargs,
        )
