"""Attention variants for the decoder; add one by subclassing :class:`Attention` and registering it.

Registered: ``content``, ``location_sensitive``, ``locality_constrained`` (the preset),
``locality_lookahead`` (its window with a bounded look-ahead, for streaming), ``forward``,
``stepwise_monotonic``.
"""

from cospeech.models.tacotron2.attention.base import ATTENTIONS, Attention, AttentionState
from cospeech.models.tacotron2.attention.location import (
    ContentAttention,
    LocalityConstrainedAttention,
    LocationSensitiveAttention,
    LookaheadLocalityAttention,
)
from cospeech.models.tacotron2.attention.monotonic import (
    ForwardAttention,
    StepwiseMonotonicAttention,
)

__all__ = [
    "ATTENTIONS",
    "Attention",
    "AttentionState",
    "ContentAttention",
    "ForwardAttention",
    "LocalityConstrainedAttention",
    "LocationSensitiveAttention",
    "LookaheadLocalityAttention",
    "StepwiseMonotonicAttention",
]
