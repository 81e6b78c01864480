"""Loss terms (``pose_mse``, ``pose_l1``, ``velocity``, ``acceleration``) and their weighted sum."""

from cospeech.losses.base import LOSSES, LossTerm
from cospeech.losses.terms import AccelerationLoss, PoseL1Loss, PoseMSELoss, VelocityLoss
from cospeech.losses.weighted_sum import WeightedSum, preset_loss

__all__ = [
    "LOSSES",
    "AccelerationLoss",
    "LossTerm",
    "PoseL1Loss",
    "PoseMSELoss",
    "VelocityLoss",
    "WeightedSum",
    "preset_loss",
]
