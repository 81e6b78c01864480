"""cospeech: co-speech gesture generation from speech, transcript and speaker identity.

The library is a set of swappable parts (feature extractors, attention variants, motion
representations, loss terms) composed through Lightning modules. :class:`Generator` turns a
trained checkpoint and new speech into motion; :mod:`cospeech.motion` has BVH I/O, skeletons,
rotations and motion representations.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("cospeech")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"

__all__ = ["Generator", "__version__"]


def __getattr__(name: str) -> object:
    # Lazy, so that `import cospeech` (and the CLI's --help) does not load torch.
    if name == "Generator":
        from cospeech.generate import Generator

        return Generator
    raise AttributeError(f"module 'cospeech' has no attribute {name!r}")
