"""The flow family: conditional flow matching (rectified flow) over motion sequences."""

from cospeech.models.flow.loss import FlowMatchingLoss
from cospeech.models.flow.network import FlowGesture, FlowOutput
from cospeech.models.flow.solvers import SOLVERS, EulerSolver, MidpointSolver, ODESolver
from cospeech.models.flow.velocity import LocalSelfAttention, VelocityTransformer

__all__ = [
    "SOLVERS",
    "EulerSolver",
    "FlowGesture",
    "FlowMatchingLoss",
    "FlowOutput",
    "LocalSelfAttention",
    "MidpointSolver",
    "ODESolver",
    "VelocityTransformer",
]
