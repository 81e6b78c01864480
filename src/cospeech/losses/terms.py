"""Loss terms on poses and their time derivatives."""

from __future__ import annotations

from torch import Tensor

from cospeech.losses.base import LOSSES, LossTerm

__all__ = ["AccelerationLoss", "PoseL1Loss", "PoseMSELoss", "VelocityLoss"]


def _differences(x: Tensor, valid: Tensor, order: int) -> tuple[Tensor, Tensor]:
    """``order``-th forward differences over time, and where all frames involved are valid."""
    for _ in range(order):
        x = x[:, 1:] - x[:, :-1]
        valid = valid[:, 1:] & valid[:, :-1]
    return x, valid


@LOSSES.register("pose_mse")
class PoseMSELoss(LossTerm):
    """Mean squared error of the channels (the paper's eq. 6)."""

    def compute(self, prediction: Tensor, target: Tensor, valid: Tensor) -> Tensor:  # noqa: D102
        return self.masked_mean((prediction - target) ** 2, valid)


@LOSSES.register("pose_l1")
class PoseL1Loss(LossTerm):
    """Mean absolute error of the channels."""

    def compute(self, prediction: Tensor, target: Tensor, valid: Tensor) -> Tensor:  # noqa: D102
        return self.masked_mean((prediction - target).abs(), valid)


@LOSSES.register("velocity")
class VelocityLoss(LossTerm):
    """Mean squared error of first differences over time (the paper's eq. 7)."""

    order = 1

    def compute(self, prediction: Tensor, target: Tensor, valid: Tensor) -> Tensor:  # noqa: D102
        p, mask = _differences(prediction, valid, self.order)
        t, _ = _differences(target, valid, self.order)
        return self.masked_mean((p - t) ** 2, mask)


@LOSSES.register("acceleration")
class AccelerationLoss(VelocityLoss):
    """Mean squared error of second differences over time."""

    order = 2
