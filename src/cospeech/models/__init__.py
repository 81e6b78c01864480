"""Models: pure ``nn.Module`` compositions of the parts (never importing Lightning)."""

from cospeech.models.tacotron2_gesture import GestureOutput, Tacotron2Gesture

__all__ = ["GestureOutput", "Tacotron2Gesture"]
