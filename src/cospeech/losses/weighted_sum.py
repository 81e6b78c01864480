"""``WeightedSum``: the training loss as a weighted sum of terms over the model's outputs."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import torch
from torch import Tensor, nn

from cospeech.config import instantiate
from cospeech.losses.base import LOSSES, LossTerm
from cospeech.nn.output import GestureOutput

__all__ = ["WeightedSum", "preset_loss"]


class WeightedSum(nn.Module):
    """``sum_k weight_k * sum_{output in term_k.outputs} term_k(output, target, lengths)``.

    Args:
        terms: :class:`LossTerm` objects or ``{class_path, init_args}`` specs, or a mapping of
            names to either (the names label the logged parts).
    """

    def __init__(self, terms: Sequence[LossTerm | dict[str, Any]] | Mapping[str, Any]) -> None:
        super().__init__()
        items = terms.items() if isinstance(terms, Mapping) else ((None, t) for t in terms)
        built: dict[str, LossTerm] = {}
        for k, (name, term) in enumerate(items):
            if not isinstance(term, LossTerm):
                term = instantiate(term, LOSSES, field=f"loss.terms[{name or k}]")
            label = name or f"{LOSSES.alias_of(type(term)) or type(term).__name__}_{k}"
            built[label] = term
        self.terms = nn.ModuleDict(built)

    def forward(
        self, output: GestureOutput, target: Tensor, lengths: Tensor
    ) -> tuple[Tensor, dict[str, Tensor]]:
        """``(total, {term name: its weighted value})``."""
        parts: dict[str, Tensor] = {}
        for name, term in self.terms.items():
            assert isinstance(term, LossTerm)
            parts[name] = term.weight * term.of(output, target, lengths)
        total = torch.stack(list(parts.values())).sum()
        return total, parts


def preset_loss(root_channels: int = 3, root_weight: float = 0.01) -> WeightedSum:
    """The paper's eqs. 6-8 (the seed's loss).

    MSE and velocity MSE of the decoder and postnet outputs; the root translation (the last
    ``root_channels``, 0 for the upper body) as separate terms weighted ``root_weight``.
    """
    if root_channels == 0:
        return WeightedSum({"pose": LOSSES.get("pose_mse")(), "velocity": LOSSES.get("velocity")()})
    body = [None, -root_channels]
    root = [-root_channels, None]
    return WeightedSum(
        {
            "pose": LOSSES.get("pose_mse")(channels=body),
            "velocity": LOSSES.get("velocity")(channels=body),
            "root_pose": LOSSES.get("pose_mse")(weight=root_weight, channels=root),
            "root_velocity": LOSSES.get("velocity")(weight=root_weight, channels=root),
        }
    )
