"""Lightning modules and callbacks."""

from cospeech.lit.module import GestureModule

__all__ = ["GestureModule"]
