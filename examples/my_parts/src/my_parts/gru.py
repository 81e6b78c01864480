"""A model family of one's own: a GRU from speech features to motion, registered as ``gru``.

It implements the model protocol (:class:`cospeech.models.GestureNetwork`): ``forward`` for
training, ``generate`` with one option of its own (``amplitude``: the motion around each clip's
mean pose, scaled), and ``default_loss``. Its ``generate`` leaves the no-grad to cospeech, as a
family may. ``cospeech.testing.check_network`` checks it as it checks cospeech's own families.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import Tensor, nn

from cospeech.errors import ConfigError
from cospeech.losses import WeightedSum
from cospeech.models import NETWORKS, GenerationOption, GestureNetwork, GestureOutput
from cospeech.nn import length_mask
from cospeech.options import real

__all__ = ["GRUGesture"]


@NETWORKS.register("gru")
class GRUGesture(GestureNetwork):
    """A bidirectional GRU over the features, a linear layer to the motion.

    Args:
        in_dim: Feature columns per frame (null in a recipe: from the data).
        out_dim: Motion channels per frame (null: from the data).
        hidden: GRU units each way.
        layers: GRU layers.
    """

    generation_option_specs = (
        GenerationOption(
            "amplitude", real(0, 10), "the motion around each clip's mean pose, scaled (1)"
        ),
    )

    def __init__(
        self, in_dim: int | None = 427, out_dim: int | None = 78, hidden: int = 64, layers: int = 1
    ) -> None:
        super().__init__()
        # A ConfigError is shown to the user as one line naming the field; other errors as
        # tracebacks.
        if in_dim is None or out_dim is None:
            raise ConfigError("in_dim and out_dim must be given (cospeech fit fills in nulls)")
        if hidden < 1 or layers < 1:
            raise ConfigError(f"hidden and layers: expected 1 or more, got {hidden} and {layers}")
        self.in_dim, self.out_dim = in_dim, out_dim
        self.gru = nn.GRU(in_dim, hidden, layers, batch_first=True, bidirectional=True)
        self.projection = nn.Linear(2 * hidden, out_dim)

    @classmethod
    def example_args(cls) -> dict[str, Any]:
        """A small one, for the contract checks."""
        return {"in_dim": 12, "out_dim": 9, "hidden": 8}

    def _motion(self, inputs: Tensor, lengths: Tensor | None) -> Tensor:
        if lengths is None:
            return self.projection(self.gru(inputs)[0])
        # Packed, so that the backward direction starts at each clip's own end, not in the
        # padding: an item of a padded batch then gets what it gets alone.
        packed = nn.utils.rnn.pack_padded_sequence(
            inputs, lengths.cpu(), batch_first=True, enforce_sorted=False
        )
        hidden, _ = nn.utils.rnn.pad_packed_sequence(
            self.gru(packed)[0], batch_first=True, total_length=inputs.shape[1]
        )
        out = self.projection(hidden)
        return out * length_mask(lengths, inputs.shape[1])[..., None].to(out.dtype)

    def forward(
        self,
        inputs: Tensor,
        lengths: Tensor,
        targets: Tensor,
        teacher_forcing: float = 1.0,
        generator: torch.Generator | None = None,
    ) -> GestureOutput:
        """The training pass: ``(B, T, in_dim)`` -> ``(B, T, out_dim)``, zero past each length.

        ``teacher_forcing`` (the share of decoder steps fed the true previous pose) is for
        families with a decoder; this one has none and ignores it.
        """
        motion = self._motion(inputs, lengths)
        return GestureOutput(motion, motion, None)

    def generate(
        self,
        inputs: Tensor,
        lengths: Tensor | None = None,
        *,
        seed: int | None = None,
        keep_alignments: bool = True,
        cache: Any = None,
        amplitude: float = 1.0,
        **options: Any,
    ) -> GestureOutput:
        """Motion for ``(B, T, in_dim)`` features, scaled by ``amplitude`` around its mean."""
        motion = self._motion(inputs, lengths)
        valid = (
            torch.ones(motion.shape[:2], dtype=torch.bool, device=motion.device)
            if lengths is None
            else length_mask(lengths, motion.shape[1])
        )[..., None].to(motion.dtype)
        mean = (motion * valid).sum(1, keepdim=True) / valid.sum(1, keepdim=True).clamp(min=1)
        motion = (mean + amplitude * (motion - mean)) * valid
        return GestureOutput(motion, motion, None)

    def default_loss(self, root_channels: int) -> WeightedSum:
        """The motion's MSE."""
        from cospeech.losses import PoseMSELoss

        return WeightedSum({"pose_mse": PoseMSELoss()})
