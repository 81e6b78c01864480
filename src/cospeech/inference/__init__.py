"""The inference core: a checkpoint read once, and the one codec between clips and motion.

- :class:`InferenceCheckpoint`: the network's spec and weights, the inference bundle, the
  motion statistics, smoothing and rates of a checkpoint, read and checked once.
- :class:`MotionCodec`: clip -> normalised features, network values -> :class:`Motion`
  (unnormalised, checked finite, smoothed, decoded, resampled), for every backend.
- :class:`CodecBackend`: what every backend shows of its codec (parts, rates, the steps).
- :class:`GenerationInput`, :func:`speech_inputs` and :func:`dataset_inputs`: what generation
  is asked for (files, folders by stem, a dataset's split).

The backends build on it: :class:`~cospeech.generate.Generator` (PyTorch, batched),
:class:`~cospeech.stream.MotionStream` (a network's stream), :func:`~cospeech.onnx.export_onnx`
and :class:`~cospeech.onnx.OnnxGenerator` (ONNX Runtime). Nothing here imports Lightning.
"""

from cospeech.inference.backend import CodecBackend
from cospeech.inference.checkpoint import InferenceCheckpoint
from cospeech.inference.codec import MotionCodec, decode_output
from cospeech.inference.inputs import GenerationInput, Interlocutor, dataset_inputs, speech_inputs

__all__ = [
    "CodecBackend",
    "GenerationInput",
    "InferenceCheckpoint",
    "Interlocutor",
    "MotionCodec",
    "dataset_inputs",
    "decode_output",
    "speech_inputs",
]
