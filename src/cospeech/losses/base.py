"""The ``LossTerm`` contract and its registry."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence

import torch
from torch import Tensor, nn

from cospeech.nn.masks import length_mask
from cospeech.nn.output import GestureOutput
from cospeech.parts import Part
from cospeech.registry import Registry

__all__ = ["LOSSES", "LossTerm"]

OUTPUTS = ("decoder", "postnet")


class LossTerm(Part, nn.Module, ABC):
    """One weighted term of the training loss.

    ``term(prediction, target, lengths)`` is a scalar that ignores padded frames and is zero when
    the prediction equals the target. :class:`~cospeech.losses.WeightedSum` applies a term to each
    model output it names and adds them, times ``weight``.

    Args:
        weight: Factor of the term in the sum.
        outputs: Model outputs it applies to: ``"decoder"``, ``"postnet"`` or both (the seed's).
        channels: ``[start, stop]`` of the channels it looks at (Python slice bounds, ``None``
            open); default all. The preset's root translation is ``[-3, None]``.
    """

    def __init__(
        self,
        weight: float = 1.0,
        outputs: Sequence[str] = OUTPUTS,
        channels: Sequence[int | None] | None = None,
    ) -> None:
        super().__init__()
        unknown = set(outputs) - set(OUTPUTS)
        if unknown or not outputs:
            raise ValueError(f"outputs must be some of {OUTPUTS}, got {list(outputs)}")
        self.weight = float(weight)
        self.outputs = tuple(outputs)
        self.channels = slice(*channels) if channels is not None else slice(None)

    def forward(self, prediction: Tensor, target: Tensor, lengths: Tensor) -> Tensor:
        """``(B, T, C)`` prediction and target, ``(B,)`` lengths -> scalar (unweighted)."""
        valid = length_mask(lengths, prediction.shape[1])
        return self.compute(prediction[..., self.channels], target[..., self.channels], valid)

    def of(self, output: GestureOutput, target: Tensor, lengths: Tensor) -> Tensor:
        """The term on a network's output: summed over the outputs it names (unweighted).

        A term that looks at something else of the output (a flow's velocities) overrides it.
        """
        return torch.stack([self(getattr(output, o), target, lengths) for o in self.outputs]).sum()

    @abstractmethod
    def compute(self, prediction: Tensor, target: Tensor, valid: Tensor) -> Tensor:
        """The term on the selected channels; ``valid`` is ``(B, T)``."""

    @staticmethod
    def masked_mean(values: Tensor, valid: Tensor) -> Tensor:
        """Mean of ``(B, T, C)`` values over valid frames and all channels."""
        count = valid.sum() * values.shape[-1]
        return (values * valid[..., None]).sum() / torch.clamp(count, min=1)

    def extra_repr(self) -> str:  # noqa: D102
        return f"weight={self.weight}, outputs={self.outputs}, channels={self.channels}"


LOSSES: Registry[LossTerm] = Registry("loss term", LossTerm)
