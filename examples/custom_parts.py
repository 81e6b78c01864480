"""Adding your own parts: an attention variant and a loss term, trained from a recipe.

Run it (no data needed; a synthetic corpus is written to ./custom-parts):

    python examples/custom_parts.py --steps 50

A part is a subclass of the kind's base class. Registering it (``@ATTENTIONS.register``) gives
it a short name; checkpoints name only registered parts, so a model trained with it loads in
``Generator.from_checkpoint`` once this module is imported.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from cospeech.losses import LOSSES, VelocityLoss
from cospeech.nn.attention import ATTENTIONS, ContentAttention, length_mask


@ATTENTIONS.register("causal_content")
class CausalContentAttention(ContentAttention):
    """Content attention over encoder frames up to the current decoder step."""

    def allowed(self, lengths: torch.Tensor, step: int, max_len: int) -> torch.Tensor:
        positions = torch.arange(max_len, device=lengths.device)[None, :]
        last = torch.clamp(lengths - 1, max=step)[:, None]
        return length_mask(lengths, max_len) & (positions <= last)


@LOSSES.register("jerk")
class JerkLoss(VelocityLoss):
    """Mean squared error of third differences over time (penalises jittery motion)."""

    order = 3


def main(argv: list[str] | None = None) -> Path:
    """Trains the tiny recipe with both parts on a synthetic corpus; returns the checkpoint."""
    from cospeech.data.synthetic import write_synthetic_corpus
    from cospeech.lit.cli import run_lightning_cli

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="custom-parts")
    parser.add_argument("--steps", type=int, default=50)
    parser.add_argument("--cache", help="an existing cache instead of a new synthetic corpus")
    args = parser.parse_args(argv)
    out = Path(args.out)
    data = ["--data.cache", args.cache] if args.cache else []
    if not args.cache:
        corpus = write_synthetic_corpus(out / "corpus", {"trn": 4, "val": 1, "tst": 1}, 10.0)
        data = ["--data.root", str(corpus), "--data.word_vectors", str(corpus / "vectors.vec")]
    attention = '{"class_path": "causal_content", "init_args": {"attention_dim": 32}}'
    jerk = '{"class_path": "jerk", "init_args": {"weight": 0.1}}'
    cli_args = ["fit", "--config", "tiny", *data, "--trainer.max_steps", str(args.steps)]
    cli_args += ["--trainer.default_root_dir", str(out), "--trainer.enable_progress_bar", "false"]
    cli_args += ["--model.network.attention", attention, "--model.loss.jerk", jerk]
    cli = run_lightning_cli(cli_args)
    checkpoint = Path(cli.trainer.checkpoint_callback.last_model_path)  # type: ignore[union-attr]
    print(f"trained with {type(cli.model.model.decoder.attention).__name__} and a jerk term")
    print(f"checkpoint: {checkpoint}")
    return checkpoint


if __name__ == "__main__":
    main()
