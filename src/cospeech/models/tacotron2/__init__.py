"""The Tacotron2 family: the seed's network (the preset), its layers and its checkpoints."""

from cospeech.models.tacotron2.layers import Decoder, Encoder, Postnet
from cospeech.models.tacotron2.network import Tacotron2Gesture
from cospeech.models.tacotron2.prenet import Prenet
from cospeech.models.tacotron2.reference import (
    SeedPaddingTacotron2Gesture,
    from_reference_checkpoint,
)
from cospeech.models.tacotron2.streaming import StreamingTacotron2

__all__ = [
    "Decoder",
    "Encoder",
    "Postnet",
    "Prenet",
    "SeedPaddingTacotron2Gesture",
    "StreamingTacotron2",
    "Tacotron2Gesture",
    "from_reference_checkpoint",
]
