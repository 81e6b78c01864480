"""Global joint positions as a representation, decoded back to rotations by inverse kinematics."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cospeech.errors import MotionError
from cospeech.motion import rotations
from cospeech.motion.kinematics import (
    forward_kinematics,
    joint_positions,
    local_rotations,
    local_translations,
)
from cospeech.motion.representations.base import REPRESENTATIONS, MotionRepresentation
from cospeech.motion.skeleton import Motion, Skeleton

__all__ = ["JointPositionRepresentation"]

Array = NDArray[np.float64]


@REPRESENTATIONS.register("positions")
class JointPositionRepresentation(MotionRepresentation):
    """Global positions of the chosen joints (3 per joint, the file's units).

    :meth:`decode` solves each modelled joint's rotation from where its nearest modelled
    descendants must be: with two or more of them (e.g. the chest and its neck and shoulders) the
    best rigid rotation (Kabsch), with one the smallest rotation that points the bone at it (the
    twist about the bone is not observable in positions and stays at the fill pose). The topmost
    modelled joints are placed through their own position channels where they have them. Bone
    lengths come from the fitted skeleton, so ``encode(decode(encode(m)))`` equals ``encode(m)``
    for motions of that skeleton whose unmodelled joints are at the fill pose (an unmodelled
    joint inside a modelled chain, such as a foot twist joint, moves its descendants in ``m``
    but stays at the fill pose in the decoded motion).
    """

    def joint_channel_names(self, joint: str) -> list[str]:  # noqa: D102
        return [f"{joint}_pos_{axis}" for axis in "xyz"]

    def _check_joints(self, skeleton: Skeleton, joints: list[int]) -> None:
        selected = set(joints)
        self._targets: dict[int, list[int]] = {j: [] for j in joints}
        self._tops: set[int] = set()
        for j in joints:
            p = int(skeleton.parents[j])
            while p >= 0 and p not in selected:
                p = int(skeleton.parents[p])
            if p >= 0:
                self._targets[p].append(j)
            else:
                self._tops.add(j)
        for j, descendants in self._targets.items():
            if descendants and len(skeleton.rotation_order(j)) != 3:
                raise MotionError(
                    f"positions: joint {skeleton.names[j]!r} needs three rotation channels to be "
                    "solved from its descendants' positions"
                )

    def _encode(self, motion: Motion) -> Array:
        return joint_positions(motion)[:, self._joint_index].reshape(motion.n_frames, -1)

    def _decode(self, values: Array, channels: Array) -> None:
        sk = self.skeleton
        n = len(values)
        target = dict(
            zip(self._joint_index, np.moveaxis(values.reshape(n, -1, 3), 1, 0), strict=True)
        )
        fill = Motion(sk, self.fill_channels[None])
        fill_pos, fill_grot = (
            a[0]
            for a in forward_kinematics(sk.parents, local_rotations(fill), local_translations(fill))
        )
        # Unmodelled joints keep what ``channels`` holds: the fill pose, and the root block.
        current = Motion(sk, channels)
        cur_rot, cur_trans = local_rotations(current), local_translations(current)
        g_rot: list[Array] = []
        g_pos: list[Array] = []
        eye, origin = np.broadcast_to(np.eye(3), (n, 3, 3)), np.zeros((n, 3))
        for j, p in enumerate(sk.parents.tolist()):
            parent_rot, parent_pos = (eye, origin) if p < 0 else (g_rot[p], g_pos[p])
            cols = sk.position_columns(j)
            if j in self._tops and cols is not None:
                # The topmost modelled joints are placed by their own translation channels.
                pos = target[j]
                channels[:, cols] = np.einsum("nba,nb->na", parent_rot, pos - parent_pos)
            else:
                pos = parent_pos + np.einsum("nab,nb->na", parent_rot, cur_trans[:, j])
            rot = parent_rot @ cur_rot[:, j]
            descendants = self._targets.get(j, [])
            if descendants:
                # Where the descendants sit in this joint's own frame, from the fill pose.
                rest = np.stack([fill_grot[j].T @ (fill_pos[d] - fill_pos[j]) for d in descendants])
                wanted = np.stack([target[d] - pos for d in descendants], axis=1)  # (n, k, 3)
                if len(descendants) >= 2:
                    rot = _kabsch(rest, wanted)
                else:
                    rot = _align(rot @ rest[0], wanted[:, 0]) @ rot
                local = np.swapaxes(parent_rot, -1, -2) @ rot
                channels[:, sk.rotation_columns(j)] = rotations.matrix_to_euler(
                    local, sk.rotation_order(j)
                )
            g_rot.append(rot)
            g_pos.append(pos)


def _kabsch(rest: Array, wanted: Array) -> Array:
    """``(n, 3, 3)`` rotations best taking ``rest`` ``(k, 3)`` onto ``wanted`` ``(n, k, 3)``."""
    h = np.einsum("ka,nkb->nab", rest, wanted)
    u, _, vt = np.linalg.svd(h)
    d = np.sign(np.linalg.det(np.swapaxes(vt, -1, -2) @ np.swapaxes(u, -1, -2)))
    fix = np.broadcast_to(np.eye(3), h.shape).copy()
    fix[:, 2, 2] = np.where(d == 0, 1.0, d)
    rot: Array = np.swapaxes(vt, -1, -2) @ fix @ np.swapaxes(u, -1, -2)
    return rot


def _align(a: Array, b: Array) -> Array:
    """``(n, 3, 3)`` smallest rotations turning directions ``a`` ``(n, 3)`` towards ``b``."""
    a = a / np.maximum(np.linalg.norm(a, axis=-1, keepdims=True), 1e-12)
    b = b / np.maximum(np.linalg.norm(b, axis=-1, keepdims=True), 1e-12)
    axis = np.cross(a, b)
    sin = np.linalg.norm(axis, axis=-1, keepdims=True)
    cos = np.sum(a * b, axis=-1, keepdims=True)
    # Opposite directions: turn half way round any axis perpendicular to a.
    other = np.where(np.abs(a[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    perp = np.cross(a, other)
    perp /= np.linalg.norm(perp, axis=-1, keepdims=True)
    unit = np.where(sin > 1e-12, axis / np.maximum(sin, 1e-12), perp)
    return rotations.axis_angle_to_matrix(unit * np.arctan2(sin, cos))
