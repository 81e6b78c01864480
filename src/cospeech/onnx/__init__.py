"""ONNX export of Tacotron2-family checkpoints, and a generator that runs the exported files.

``cospeech export --checkpoint X --format onnx -o DIR`` (:func:`export_onnx`) writes the
encoder, one decoder step (its state in, its state out) and the postnet as ONNX graphs, and
beside them, as plain JSON and NPZ, what the checkpoint knows besides its weights: the feature
pipeline and statistics, the motion representation, the skeleton, the attention window's
rule. :class:`OnnxGenerator` (the ``[onnx]`` extra: ``onnx``, ``onnxruntime``) runs them with
ONNX Runtime and gives :class:`~cospeech.generate.Generator`'s motion; a game engine's runtime
(Unity Sentis, Unreal NNE) loads the same graphs (``docs/avatars.md``).
"""

from cospeech.onnx.export import FORMAT, export_onnx
from cospeech.onnx.runtime import OnnxGenerator

__all__ = ["FORMAT", "OnnxGenerator", "export_onnx"]
