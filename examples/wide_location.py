"""A part in a plain module (no package): ``cospeech --import examples/wide_location.py ...``."""

from __future__ import annotations

from cospeech.models.tacotron2.attention import ATTENTIONS, LocationSensitiveAttention


@ATTENTIONS.register("wide_location")
class WideLocationAttention(LocationSensitiveAttention):
    """Location-sensitive attention whose location kernel spans two seconds by default."""

    def __init__(
        self,
        query_dim: int,
        memory_dim: int,
        attention_dim: int = 32,
        n_filters: int = 8,
        kernel_size: int = 61,
    ) -> None:
        super().__init__(query_dim, memory_dim, attention_dim, n_filters, kernel_size)
