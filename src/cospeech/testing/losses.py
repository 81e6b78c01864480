"""The contract of a loss term (:class:`cospeech.losses.LossTerm`)."""

from __future__ import annotations

import torch

from cospeech.losses import LOSSES, LossTerm
from cospeech.testing.examples import example, expect, spec_round_trip

__all__ = ["check_loss_term"]


def check_loss_term(part: type[LossTerm] | LossTerm) -> None:
    """Checks a loss term on ``(B, T, C)`` motion with a padded batch.

    - zero when the prediction is the target, a positive scalar when it is not;
    - values on padded frames change nothing;
    - its spec rebuilds it.

    Args:
        part: The class (built with its :meth:`~cospeech.parts.Part.example_args`) or a term.

    Raises:
        ContractError: Naming the rule it breaks.
    """
    term = example(part)
    name = type(term).__name__
    generator = torch.Generator().manual_seed(0)
    target = torch.randn(3, 20, 6, generator=generator)
    lengths = torch.tensor([20, 12, 5])
    expect(float(term(target, target, lengths)) == 0, f"{name}: not 0 when prediction = target")
    prediction = target + torch.randn(target.shape, generator=generator)
    value = term(prediction, target, lengths)
    expect(value.ndim == 0 and float(value) > 0, f"{name}: {value!r}; expected a scalar above 0")
    garbage = prediction.clone()
    garbage[1, 12:] = 1e6
    garbage[2, 5:] = -1e6
    expect(
        torch.allclose(term(garbage, target, lengths), value),
        f"{name}: values on padded frames change the loss",
    )
    spec_round_trip(term, LOSSES)
