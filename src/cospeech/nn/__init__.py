"""Pure-torch pieces every family shares: the network output and the padding mask.

What only one family uses lives in its room under :mod:`cospeech.models` (the Tacotron2
family's attention variants: :mod:`cospeech.models.tacotron2.attention`).
"""

from cospeech.nn.masks import length_mask
from cospeech.nn.output import GestureOutput

__all__ = ["GestureOutput", "length_mask"]
