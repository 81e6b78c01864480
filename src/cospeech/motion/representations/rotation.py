"""Representations that model each joint's local rotation: exp-map, Euler, quaternion, 6D."""

from __future__ import annotations

from abc import abstractmethod
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from cospeech.errors import MotionError
from cospeech.motion import rotations
from cospeech.motion.representations.base import REPRESENTATIONS, MotionRepresentation
from cospeech.motion.skeleton import Motion, Skeleton

__all__ = [
    "EulerRepresentation",
    "ExpMapRepresentation",
    "JointRotationRepresentation",
    "MatrixRotationRepresentation",
    "PymoExpMapRepresentation",
    "QuaternionRepresentation",
    "Rot6DRepresentation",
]

Array = NDArray[np.float64]


class JointRotationRepresentation(MotionRepresentation):
    """``width`` numbers per joint describing its local rotation (joints need 3 rotation channels).

    Subclasses set ``suffixes`` (column name endings, one per number) and implement
    :meth:`from_matrix` / :meth:`to_matrix`; conversions are grouped by Euler order so each group
    is one vectorised call.
    """

    suffixes: ClassVar[tuple[str, ...]]

    @property
    def width(self) -> int:
        """Numbers per joint."""
        return len(self.suffixes)

    def joint_channel_names(self, joint: str) -> list[str]:  # noqa: D102
        return [f"{joint}_{s}" for s in self.suffixes]

    def _check_joints(self, skeleton: Skeleton, joints: list[int]) -> None:
        for j in joints:
            if len(skeleton.rotation_order(j)) != 3:
                raise MotionError(
                    f"{type(self).__name__}: joint {skeleton.names[j]!r} has rotation channels "
                    f"{skeleton.rotation_order(j) or 'none'}; three are needed"
                )

    def _groups(self) -> dict[str, tuple[list[int], list[list[int]]]]:
        """Euler order -> (positions in the joint list, rotation columns of those joints)."""
        groups: dict[str, tuple[list[int], list[list[int]]]] = {}
        for k, j in enumerate(self._joint_index):
            pos, cols = groups.setdefault(self.skeleton.rotation_order(j), ([], []))
            pos.append(k)
            cols.append(self.skeleton.rotation_columns(j))
        return groups

    def _encode(self, motion: Motion) -> Array:
        out = np.zeros((motion.n_frames, len(self._joint_index), self.width))
        for order, (pos, cols) in self._groups().items():
            out[:, pos] = self.from_euler(motion.channels[:, cols], order)
        return out.reshape(motion.n_frames, -1)

    def _decode(self, values: Array, channels: Array) -> None:
        per_joint = values.reshape(len(values), len(self._joint_index), self.width)
        for order, (pos, cols) in self._groups().items():
            channels[:, cols] = self.to_euler(per_joint[:, pos], order)

    @abstractmethod
    def from_euler(self, euler: Array, order: str) -> Array:
        """``(T, J, 3)`` BVH Euler angles (degrees, channel order) -> ``(T, J, width)``."""

    @abstractmethod
    def to_euler(self, values: Array, order: str) -> Array:
        """``(T, J, width)`` -> ``(T, J, 3)`` BVH Euler angles (degrees)."""


class MatrixRotationRepresentation(JointRotationRepresentation):
    """A rotation representation converted through rotation matrices.

    Subclasses implement :meth:`from_matrix` and :meth:`to_matrix`; :meth:`euler_to_matrix`
    fixes how channel angles are read (intrinsic, as BVH means them).
    """

    def from_euler(self, euler: Array, order: str) -> Array:  # noqa: D102
        return self.from_matrix(self.euler_to_matrix(euler, order))

    def to_euler(self, values: Array, order: str) -> Array:  # noqa: D102
        return self.matrix_to_euler(self.to_matrix(values), order)

    def euler_to_matrix(self, euler: Array, order: str) -> Array:
        """``(T, J, 3)`` channel angles -> ``(T, J, 3, 3)``, intrinsic as BVH defines them."""
        return rotations.euler_to_matrix(euler, order)

    def matrix_to_euler(self, matrix: Array, order: str) -> Array:
        """Inverse of :meth:`euler_to_matrix`."""
        return rotations.matrix_to_euler(matrix, order)

    @abstractmethod
    def from_matrix(self, matrix: Array) -> Array:
        """``(T, J, 3, 3)`` -> ``(T, J, width)``; time is axis 0 (for continuity fixes)."""

    @abstractmethod
    def to_matrix(self, values: Array) -> Array:
        """``(T, J, width)`` -> ``(T, J, 3, 3)``."""


@REPRESENTATIONS.register("expmap")
class ExpMapRepresentation(MatrixRotationRepresentation):
    """Exponential map (axis * angle, radians), 3 per joint, unwrapped over time (the preset)."""

    suffixes = ("expmap_x", "expmap_y", "expmap_z")

    def from_matrix(self, matrix: Array) -> Array:  # noqa: D102
        return rotations.unwrap_axis_angle(rotations.matrix_to_axis_angle(matrix), axis=0)

    def to_matrix(self, values: Array) -> Array:  # noqa: D102
        return rotations.axis_angle_to_matrix(values)


@REPRESENTATIONS.register("expmap_pymo")
class PymoExpMapRepresentation(ExpMapRepresentation):
    """Exp-map of the rotation pymo derives from BVH angles, as the seed's data pipeline did.

    pymo (used by the GENEA baselines and the seed) converts channel angles with scipy's
    *extrinsic* order (``"zxy"`` for ``Zrotation Xrotation Yrotation``), which is a different
    rotation from the intrinsic one BVH means. Models trained on the seed's features predict
    these values, so loading their checkpoints needs this variant. (pymo also repairs 2*pi flips
    with its own rule; here the same unwrapping as :class:`ExpMapRepresentation` applies, which
    agrees wherever pymo's data had no flips.)
    """

    # Extrinsic (a, b, c) about axes "zxy" equals intrinsic (c, b, a) about "YXZ".
    def euler_to_matrix(self, euler: Array, order: str) -> Array:  # noqa: D102
        return rotations.euler_to_matrix(euler[..., ::-1], order[::-1])

    def matrix_to_euler(self, matrix: Array, order: str) -> Array:  # noqa: D102
        return rotations.matrix_to_euler(matrix, order[::-1])[..., ::-1]


@REPRESENTATIONS.register("euler")
class EulerRepresentation(JointRotationRepresentation):
    """The BVH channel angles themselves, in radians (channel order of each joint)."""

    suffixes = ("euler_1", "euler_2", "euler_3")

    def joint_channel_names(self, joint: str) -> list[str]:  # noqa: D102
        j = self.skeleton.index(joint)
        return [f"{joint}_{c}" for c in self.skeleton.channels[j] if c.endswith("rotation")]

    def from_euler(self, euler: Array, order: str) -> Array:  # noqa: D102
        return np.radians(euler)

    def to_euler(self, values: Array, order: str) -> Array:  # noqa: D102
        return np.degrees(values)


@REPRESENTATIONS.register("quaternion")
class QuaternionRepresentation(MatrixRotationRepresentation):
    """Unit quaternions ``(x, y, z, w)``, 4 per joint, signs kept continuous over time."""

    suffixes = ("quat_x", "quat_y", "quat_z", "quat_w")

    def from_matrix(self, matrix: Array) -> Array:  # noqa: D102
        return rotations.unwrap_quaternion(rotations.matrix_to_quaternion(matrix), axis=0)

    def to_matrix(self, values: Array) -> Array:  # noqa: D102
        return rotations.quaternion_to_matrix(values)


@REPRESENTATIONS.register("rot6d")
class Rot6DRepresentation(MatrixRotationRepresentation):
    """The continuous 6D rotation representation of Zhou et al. (2019), 6 per joint."""

    suffixes = ("r6d_00", "r6d_01", "r6d_10", "r6d_11", "r6d_20", "r6d_21")

    def from_matrix(self, matrix: Array) -> Array:  # noqa: D102
        return rotations.matrix_to_rot6d(matrix)

    def to_matrix(self, values: Array) -> Array:  # noqa: D102
        return rotations.rot6d_to_matrix(values)
