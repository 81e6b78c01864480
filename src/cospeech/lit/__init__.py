"""Lightning modules, the LightningCLI and callbacks."""

from cospeech.lit.callbacks import BVHWriter, LastCheckpoint
from cospeech.lit.module import GestureModule

__all__ = ["BVHWriter", "GestureModule", "LastCheckpoint"]
