"""Forward kinematics: local joint rotations and translations to global positions.

One implementation serves numpy arrays and torch tensors (batched, differentiable on the torch
side): the walk over joints is the same, only the stacking function differs.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, TypeVar, overload

import numpy as np
import torch
from numpy.typing import NDArray

from cospeech.motion.rotations import euler_to_matrix
from cospeech.motion.skeleton import Motion, Skeleton

__all__ = [
    "end_site_positions",
    "forward_kinematics",
    "joint_positions",
    "local_rotations",
    "local_translations",
]

A = TypeVar("A", NDArray[np.float64], torch.Tensor)


def local_rotations(motion: Motion) -> NDArray[np.float64]:
    """``(F, J, 3, 3)`` local rotation of every joint (identity for joints without rotations)."""
    sk = motion.skeleton
    out: NDArray[np.float64] = np.tile(np.eye(3), (motion.n_frames, sk.n_joints, 1, 1))
    # Group joints by rotation order so each group is one vectorised conversion.
    groups: dict[str, list[int]] = {}
    for j in range(sk.n_joints):
        order = sk.rotation_order(j)
        if order:
            groups.setdefault(order, []).append(j)
    for order, joints in groups.items():
        cols = [sk.rotation_columns(j) for j in joints]
        angles = motion.channels[:, cols]  # (F, len(joints), len(order))
        out[:, joints] = euler_to_matrix(angles, order)
    return out


def local_translations(motion: Motion) -> NDArray[np.float64]:
    """``(F, J, 3)`` local translations: position channels where present, else the offset."""
    sk = motion.skeleton
    out: NDArray[np.float64] = np.tile(sk.offsets, (motion.n_frames, 1, 1))
    for j in range(sk.n_joints):
        cols = sk.position_columns(j)
        if cols is not None:
            out[:, j] = motion.channels[:, cols]
    return out


@overload
def forward_kinematics(
    parents: Sequence[int] | NDArray[np.int64],
    rotations: NDArray[np.float64],
    translations: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...
@overload
def forward_kinematics(
    parents: Sequence[int] | NDArray[np.int64], rotations: torch.Tensor, translations: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]: ...
def forward_kinematics(parents: Any, rotations: Any, translations: Any) -> tuple[Any, Any]:
    """Global joint positions and rotations from local ones.

    Args:
        parents: ``(J,)`` parent index per joint, ``-1`` for roots, parents before children.
        rotations: ``(..., J, 3, 3)`` local rotations (numpy array or torch tensor).
        translations: ``(..., J, 3)`` local translations, in the parent's frame.

    Returns:
        ``(positions (..., J, 3), global_rotations (..., J, 3, 3))``, of the input's type.
    """
    stack = torch.stack if isinstance(rotations, torch.Tensor) else np.stack
    g_rot: list[Any] = []
    g_pos: list[Any] = []
    for j, p in enumerate(np.asarray(parents).tolist()):
        if p < 0:
            g_rot.append(rotations[..., j, :, :])
            g_pos.append(translations[..., j, :])
        else:
            g_rot.append(g_rot[p] @ rotations[..., j, :, :])
            g_pos.append((g_rot[p] @ translations[..., j, :, None])[..., 0] + g_pos[p])
    return stack(g_pos, -2), stack(g_rot, -3)


def joint_positions(motion: Motion) -> NDArray[np.float64]:
    """``(F, J, 3)`` global position of every joint, in the file's units."""
    positions, _ = forward_kinematics(
        motion.skeleton.parents, local_rotations(motion), local_translations(motion)
    )
    return positions


def end_site_positions(motion: Motion) -> NDArray[np.float64]:
    """``(F, E, 3)`` global position of every End Site, in :attr:`Skeleton.end_sites` order."""
    sk: Skeleton = motion.skeleton
    positions, rotations = forward_kinematics(
        sk.parents, local_rotations(motion), local_translations(motion)
    )
    if not sk.end_sites:
        return np.zeros((motion.n_frames, 0, 3))
    joints = [j for j, _ in sk.end_sites]
    offsets = np.asarray([off for _, off in sk.end_sites])
    tips = np.einsum("fjab,jb->fja", rotations[:, joints], offsets) + positions[:, joints]
    return np.asarray(tips, dtype=np.float64)
