"""cospeech: co-speech gesture generation from speech, transcript and speaker identity.

The library is a set of swappable parts (feature extractors, attention variants, motion
representations, loss terms) composed through Lightning modules. Start with
:mod:`cospeech.motion` for BVH I/O, skeletons, rotations and motion representations.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("cospeech")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
