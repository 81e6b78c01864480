"""``cospeech list``: the registered parts of each kind, and the packaged recipes."""

from __future__ import annotations

import argparse
import re

from cospeech.cli.base import Subparsers

__all__ = ["add_parser", "run"]


def add_parser(sub: Subparsers) -> None:
    """The ``list`` command."""
    p = sub.add_parser(
        "list", help="list the registered parts of each kind, and the packaged recipes"
    )
    p.add_argument(
        "kind",
        nargs="?",
        choices=[*sorted(_registries()), "recipes"],
        help="only this kind; `recipes`: each packaged recipe with its one-line summary",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Runs ``cospeech list``; returns the exit status."""
    if args.kind == "recipes":
        _print_recipes()
        return 0
    for kind, registry in _registries().items():
        if args.kind in (None, kind):
            print(f"{kind}: {', '.join(registry.names())}")  # type: ignore[attr-defined]
    if args.kind is None:
        print("recipes: " + ", ".join(_recipe_lines()))
    return 0


def _registries() -> dict[str, object]:
    from cospeech.features import FEATURES
    from cospeech.losses import LOSSES
    from cospeech.models import NETWORKS
    from cospeech.models.flow import SOLVERS
    from cospeech.models.tacotron2.attention import ATTENTIONS
    from cospeech.motion.representations import REPRESENTATIONS
    from cospeech.transcribe import TRANSCRIBERS

    return {
        "attention": ATTENTIONS,
        "feature": FEATURES,
        "loss": LOSSES,
        "network": NETWORKS,
        "representation": REPRESENTATIONS,
        "solver": SOLVERS,
        "transcriber": TRANSCRIBERS,
    }


def _recipe_lines() -> dict[str, str]:
    """``{name: first line of its header comment}`` of the packaged recipes."""
    from cospeech.config import recipe_names, resolve_recipe

    lines = {}
    for name in recipe_names():
        head = []
        for line in resolve_recipe(name).read_text(encoding="utf-8").splitlines():
            if not line.startswith("#"):
                break
            head.append(line.lstrip("# ").strip())
        lines[name] = re.split(r"(?<=\.)\s+", " ".join(head), maxsplit=1)[0]  # first sentence
    return lines


def _print_recipes() -> None:
    lines = _recipe_lines()
    width = max(map(len, lines), default=0)
    for name, line in lines.items():
        print(f"{name.ljust(width)}  {line}")
