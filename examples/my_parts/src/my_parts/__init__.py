"""Parts of one's own: a causal content attention, a jerk loss term and a GRU model family.

Installed (``pip install examples/my_parts``), the package's ``cospeech.parts`` entry point
makes every ``cospeech`` command import this module, so recipes and checkpoints may name
``causal_content``, ``jerk`` and ``gru`` (:mod:`my_parts.gru`).
"""

from __future__ import annotations

import torch

from cospeech.losses import LOSSES, VelocityLoss
from cospeech.models.tacotron2.attention import ATTENTIONS, ContentAttention
from cospeech.nn import length_mask
from my_parts.gru import GRUGesture

__all__ = ["CausalContentAttention", "GRUGesture", "JerkLoss"]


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
