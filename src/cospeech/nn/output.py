"""``GestureOutput``: what every network family returns, channels-last."""

from __future__ import annotations

from dataclasses import dataclass

from torch import Tensor

__all__ = ["GestureOutput"]


@dataclass
class GestureOutput:
    """What a network returns, channels-last.

    Args:
        decoder: ``(B, T, C)`` first estimate of the motion, zero past each length (Tacotron2:
            the decoder's output; a flow network: its estimate of the clean motion).
        postnet: ``(B, T, C)`` the final motion, zero past each length (Tacotron2: the decoder
            output plus the postnet's correction).
        alignments: ``(B, T_out, T_in)`` attention weights, or None where there are none.
    """

    decoder: Tensor
    postnet: Tensor
    alignments: Tensor | None
