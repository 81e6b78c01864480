"""Rotation conversions on torch tensors (through roma), batched and differentiable.

Same names and conventions as :mod:`cospeech.motion.rotations` (intrinsic BVH Euler orders,
scalar-last quaternions, 6D = first two matrix columns), so losses and networks can work on the
rotations the data pipeline produced.
"""

from __future__ import annotations

import roma
import torch
from torch import Tensor

__all__ = [
    "axis_angle_to_matrix",
    "euler_to_matrix",
    "matrix_to_axis_angle",
    "matrix_to_euler",
    "matrix_to_quaternion",
    "matrix_to_rot6d",
    "quaternion_to_matrix",
    "rot6d_to_matrix",
]


def _order(order: str) -> str:
    upper = order.upper()
    if len(upper) != 3 or set(upper) - set("XYZ"):
        raise ValueError(f"rotation order must be three of the axes X, Y, Z, got {order!r}")
    return upper


def euler_to_matrix(angles: Tensor, order: str, degrees: bool = True) -> Tensor:
    """``(..., 3)`` intrinsic Euler angles -> ``(..., 3, 3)``."""
    return roma.euler_to_rotmat(_order(order), angles, degrees=degrees)  # type: ignore[no-any-return]


def matrix_to_euler(matrix: Tensor, order: str, degrees: bool = True) -> Tensor:
    """``(..., 3, 3)`` -> ``(..., 3)`` intrinsic Euler angles (same ranges as scipy)."""
    return roma.rotmat_to_euler(_order(order), matrix, degrees=degrees)  # type: ignore[no-any-return]


def axis_angle_to_matrix(rotvec: Tensor) -> Tensor:
    """``(..., 3)`` axis-angle (radians) -> ``(..., 3, 3)``; smooth at zero."""
    return roma.rotvec_to_rotmat(rotvec)  # type: ignore[no-any-return]


def matrix_to_axis_angle(matrix: Tensor) -> Tensor:
    """``(..., 3, 3)`` -> ``(..., 3)`` axis-angle with angle in [0, pi]."""
    return roma.rotmat_to_rotvec(matrix)  # type: ignore[no-any-return]


def quaternion_to_matrix(quat: Tensor) -> Tensor:
    """``(..., 4)`` ``(x, y, z, w)`` quaternion (normalised here) -> ``(..., 3, 3)``."""
    return roma.unitquat_to_rotmat(quat / quat.norm(dim=-1, keepdim=True))  # type: ignore[no-any-return]


def matrix_to_quaternion(matrix: Tensor) -> Tensor:
    """``(..., 3, 3)`` -> ``(..., 4)`` ``(x, y, z, w)`` unit quaternion with ``w >= 0``."""
    quat = roma.rotmat_to_unitquat(matrix)
    return torch.where(quat[..., 3:] < 0, -quat, quat)


def matrix_to_rot6d(matrix: Tensor) -> Tensor:
    """``(..., 3, 3)`` -> ``(..., 6)``: the first two columns."""
    return matrix[..., :, :2].reshape(*matrix.shape[:-2], 6)


def rot6d_to_matrix(rot6d: Tensor) -> Tensor:
    """``(..., 6)`` -> ``(..., 3, 3)`` by Gram-Schmidt on the two columns."""
    return roma.special_gramschmidt(rot6d.reshape(*rot6d.shape[:-1], 3, 2))  # type: ignore[no-any-return]
