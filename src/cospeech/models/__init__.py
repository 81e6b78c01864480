"""Models: network families as pure ``nn.Module`` compositions of the parts (no Lightning).

Every family implements :class:`GestureNetwork` (:mod:`cospeech.models.base`) and is picked by
``class_path``: ``tacotron2`` (the preset), ``tacotron2_streaming`` (the ``realtime`` recipe's),
``flow`` or ``flow_velocity``.
"""

from cospeech.models.base import (
    NETWORKS,
    GenerationOption,
    GestureNetwork,
    NetworkStream,
    OnnxGraph,
    OnnxGraphs,
    build_network,
)
from cospeech.models.flow import FlowGesture, VelocityFlowGesture
from cospeech.models.tacotron2.network import Tacotron2Gesture
from cospeech.models.tacotron2.streaming import StreamingTacotron2
from cospeech.nn.output import GestureOutput

__all__ = [
    "NETWORKS",
    "FlowGesture",
    "GenerationOption",
    "GestureNetwork",
    "GestureOutput",
    "NetworkStream",
    "OnnxGraph",
    "OnnxGraphs",
    "StreamingTacotron2",
    "Tacotron2Gesture",
    "VelocityFlowGesture",
    "build_network",
]
