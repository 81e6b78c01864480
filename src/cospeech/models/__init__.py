"""Models: pure ``nn.Module`` compositions of the parts (never importing Lightning)."""

from cospeech.models.tacotron2_gesture import (
    NETWORKS,
    GestureOutput,
    Tacotron2Gesture,
    build_network,
)

__all__ = ["NETWORKS", "GestureOutput", "Tacotron2Gesture", "build_network"]
