"""Attention variants for the decoder; add one by subclassing :class:`Attention` and registering it.

Registered: ``content``, ``location_sensitive``, ``locality_constrained`` (the preset).
"""

from cospeech.nn.attention.base import ATTENTIONS, Attention, AttentionState, length_mask
from cospeech.nn.attention.location import (
    ContentAttention,
    LocalityConstrainedAttention,
    LocationSensitiveAttention,
)

__all__ = [
    "ATTENTIONS",
    "Attention",
    "AttentionState",
    "ContentAttention",
    "LocalityConstrainedAttention",
    "LocationSensitiveAttention",
    "length_mask",
]
