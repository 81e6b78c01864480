"""The flow family: conditional flow matching (rectified flow) over motion sequences."""

from cospeech.models.flow.loss import FlowMatchingLoss
from cospeech.models.flow.network import FlowGesture, FlowOutput, VelocityFlowGesture
from cospeech.models.flow.solvers import SOLVERS, EulerSolver, MidpointSolver, ODESolver
from cospeech.models.flow.transformer import FlowTransformer, LocalSelfAttention

__all__ = [
    "SOLVERS",
    "EulerSolver",
    "FlowGesture",
    "FlowMatchingLoss",
    "FlowOutput",
    "FlowTransformer",
    "LocalSelfAttention",
    "MidpointSolver",
    "ODESolver",
    "VelocityFlowGesture",
]
