"""``flow_matching``: the flow family's loss, the MSE of the predicted velocity."""

from __future__ import annotations

from collections.abc import Sequence

from torch import Tensor

from cospeech.errors import ConfigError
from cospeech.losses.base import LOSSES, LossTerm
from cospeech.nn.output import GestureOutput

__all__ = ["FlowMatchingLoss"]


@LOSSES.register("flow_matching")
class FlowMatchingLoss(LossTerm):
    """``mean |v - (x1 - x0)|^2`` over valid frames: the conditional flow-matching objective.

    Applies to the velocities of a network that predicts them (``flow_velocity``), not to a
    motion output; motion-space terms (``velocity``, ``pose_l1``, ...) may be added beside it,
    on the flow's motion estimate. ``flow`` predicts the motion: its loss is ``pose_mse``.

    Args:
        weight: Factor of the term in the sum.
        channels: ``[start, stop]`` of the channels it looks at; default all.
    """

    def __init__(self, weight: float = 1.0, channels: Sequence[int | None] | None = None) -> None:
        super().__init__(weight, channels=channels)

    def of(self, output: GestureOutput, target: Tensor, lengths: Tensor) -> Tensor:
        """The term on a flow network's velocities (``target``, the motion, is not used)."""
        velocity = getattr(output, "velocity", None)
        wanted = getattr(output, "velocity_target", None)
        if velocity is None or wanted is None:
            raise ConfigError(
                "model.loss: the flow_matching term needs a network that predicts the flow's "
                "velocity (model.network: flow_velocity); this network's output has no "
                "velocities (for flow, which predicts the motion, use pose_mse)"
            )
        return self(velocity, wanted, lengths)

    def compute(self, prediction: Tensor, target: Tensor, valid: Tensor) -> Tensor:  # noqa: D102
        return self.masked_mean((prediction - target) ** 2, valid)
