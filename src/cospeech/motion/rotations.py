"""Rotation conversions on numpy arrays (through scipy's ``Rotation``), batched over leading axes.

Conventions, shared with :mod:`cospeech.motion.rotations_torch`:

- Euler angles follow BVH: the channel order ``Zrotation Xrotation Yrotation`` is the intrinsic
  order ``"ZXY"``, i.e. ``R = Rz @ Rx @ Ry`` applied to column vectors. Angles are in degrees by
  default, as in BVH files.
- Axis-angle (exponential map) vectors are ``angle * axis`` in radians.
- Quaternions are scalar-last ``(x, y, z, w)``, as scipy and roma use.
- 6D is the first two columns of the matrix, ``(..., 3, 2)`` flattened row-major to ``(..., 6)``
  (Zhou et al. 2019).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

__all__ = [
    "axis_angle_to_matrix",
    "entries_to_euler",
    "euler_to_entries",
    "euler_to_matrix",
    "matrix_to_axis_angle",
    "matrix_to_euler",
    "matrix_to_quaternion",
    "matrix_to_rot6d",
    "quaternion_to_matrix",
    "rot6d_to_matrix",
    "unwrap_axis_angle",
    "unwrap_quaternion",
]

Array = NDArray[np.float64]


def _check_order(order: str) -> str:
    upper = order.upper()
    if not (1 <= len(upper) <= 3) or set(upper) - set("XYZ"):
        raise ValueError(f"rotation order must be 1-3 of the axes X, Y, Z, got {order!r}")
    return upper


def _apply(values: Array, width: int, fn: object) -> Array:
    """Flattens leading axes for scipy, which takes one batch axis."""
    values = np.asarray(values, dtype=np.float64)
    lead = values.shape[: values.ndim - (2 if width == 9 else 1)]
    flat = values.reshape((-1, 3, 3) if width == 9 else (-1, values.shape[-1]))
    out = np.asarray(fn(flat))  # type: ignore[operator]
    return out.reshape(*lead, *out.shape[1:])


# The plane each axis rotates: (first, second) coordinate, in right-handed order.
_PLANES = {"X": (1, 2), "Y": (2, 0), "Z": (0, 1)}


def euler_to_matrix(angles: Array, order: str, degrees: bool = True) -> Array:
    """``(..., k)`` intrinsic Euler angles in ``order`` (k axes) -> ``(..., 3, 3)``.

    Three distinct axes (every BVH order) use the closed form; others are composed from the
    axes' elementary rotations (``R = R1 @ R2 @ R3``). Neither goes through scipy, whose
    ``from_euler`` took a third of the time of reading a BEAT2 recording.
    """
    order = _check_order(order)
    values = np.asarray(angles, dtype=np.float64)
    if values.shape[-1:] != (len(order),):
        raise ValueError(
            f"expected (..., {len(order)}) angles for order {order!r}, got {values.shape}"
        )
    radians = np.radians(values) if degrees else values
    if len(set(order)) == 3:
        return _tait_bryan_matrix(radians, order)
    cos, sin = np.cos(radians), np.sin(radians)
    out: Array | None = None
    for k, axis in enumerate(order):
        i, j = _PLANES[axis]
        elementary = np.zeros((*values.shape[:-1], 3, 3))
        elementary[..., "XYZ".index(axis), "XYZ".index(axis)] = 1.0
        elementary[..., i, i] = elementary[..., j, j] = cos[..., k]
        elementary[..., i, j] = -sin[..., k]
        elementary[..., j, i] = sin[..., k]
        out = elementary if out is None else out @ elementary
    assert out is not None
    return out


def _axes(order: str) -> tuple[list[int], float]:
    """The axes of a three-axis order as indices, and +1 for a cyclic order (XYZ, YZX, ZXY)."""
    axes = ["XYZ".index(a) for a in order]
    return axes, 1.0 if (axes[1] - axes[0]) % 3 == 1 else -1.0


def _tait_bryan_matrix(radians: Array, order: str) -> Array:
    entries = euler_to_entries(np.moveaxis(radians, -1, 0), order, degrees=False)
    return np.ascontiguousarray(np.moveaxis(entries, (0, 1), (-2, -1)))


def euler_to_entries(angles: Array, order: str, degrees: bool = True) -> Array:
    """Angles first ``(3, ...)`` in a three-axis ``order`` -> matrix entries first ``(3, 3, ...)``.

    The layout for batched work on many small rotations: each entry is one contiguous array,
    and products are ``np.einsum("il...,lj...->ij...", a, b)``, several times faster than
    ``matmul`` on stacks of 3x3 matrices. ``Ri(a) @ Rj(b) @ Rk(c)`` is written out as the XYZ
    product with its axes relabelled: a rotation for a cyclic order; for the others a
    reflection, under which each elementary rotation turns the other way, hence the sign.
    """
    axes, sign = _axes(_check_order(order))
    values = np.asarray(angles, dtype=np.float64)
    radians = np.radians(values) if degrees else values
    a, b, c = sign * radians[0], sign * radians[1], sign * radians[2]
    ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    xyz = (
        (cb * cc, -cb * sc, sb),
        (sa * sb * cc + ca * sc, ca * cc - sa * sb * sc, -sa * cb),
        (sa * sc - ca * sb * cc, ca * sb * sc + sa * cc, ca * cb),
    )
    out = np.empty((3, 3, *a.shape))
    for r in range(3):
        for s in range(3):
            out[axes[r], axes[s]] = xyz[r][s]
    return out


def entries_to_euler(entries: Array, order: str, degrees: bool = True) -> Array:
    """Matrix entries first ``(3, 3, ...)`` -> angles first ``(3, ...)`` in a three-axis order.

    The inverse of :func:`euler_to_entries`, with :func:`matrix_to_euler`'s ranges; within
    1e-7 of gimbal lock scipy's decomposition (the last angle zero) is taken.
    """
    (i, j, k), sign = _axes(_check_order(order))
    m = np.asarray(entries, dtype=np.float64)
    middle = np.clip(sign * m[i, k], -1.0, 1.0)
    out = np.stack(
        [
            np.arctan2(-sign * m[j, k], m[k, k]),
            np.arcsin(middle),
            np.arctan2(-sign * m[i, j], m[i, i]),
        ]
    )
    locked = np.abs(middle) > 1 - 1e-7
    if locked.any():
        matrices = np.moveaxis(m[:, :, locked], -1, 0)
        out[:, locked] = _scipy_euler(matrices, order, degrees=False).T
    return np.degrees(out) if degrees else out


def matrix_to_euler(matrix: Array, order: str, degrees: bool = True) -> Array:
    """``(..., 3, 3)`` -> ``(..., 3)`` intrinsic Euler angles in ``order`` (three axes).

    The first and last angles lie in [-180, 180], the middle one in [-90, 90] (Tait-Bryan) or
    [0, 180] (proper Euler orders). Three distinct axes use the closed form, except within
    1e-7 of gimbal lock, where scipy's decomposition (the last angle zero) is taken.
    """
    order = _check_order(order)
    if len(order) != 3:
        raise ValueError(f"matrix_to_euler needs three axes, got {order!r}")
    if len(set(order)) == 3:
        entries = np.moveaxis(np.asarray(matrix, dtype=np.float64), (-2, -1), (0, 1))
        return np.moveaxis(entries_to_euler(entries, order, degrees), 0, -1)
    return _scipy_euler(matrix, order, degrees)


def _scipy_euler(matrix: Array, order: str, degrees: bool) -> Array:
    with np.errstate(invalid="ignore"):
        return _apply(
            matrix,
            9,
            lambda m: _quiet(lambda: Rotation.from_matrix(m).as_euler(order, degrees=degrees)),
        )


def _quiet(fn: object) -> Array:
    # scipy warns about gimbal lock; the angles it returns are still a valid decomposition.
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return fn()  # type: ignore[operator, no-any-return]


def axis_angle_to_matrix(rotvec: Array) -> Array:
    """``(..., 3)`` axis-angle (radians) -> ``(..., 3, 3)``."""
    return _apply(rotvec, 3, lambda v: Rotation.from_rotvec(v).as_matrix())


def matrix_to_axis_angle(matrix: Array) -> Array:
    """``(..., 3, 3)`` -> ``(..., 3)`` axis-angle with angle in [0, pi]."""
    return _apply(matrix, 9, lambda m: Rotation.from_matrix(m).as_rotvec())


def quaternion_to_matrix(quat: Array) -> Array:
    """``(..., 4)`` ``(x, y, z, w)`` quaternion (normalised here) -> ``(..., 3, 3)``."""
    return _apply(quat, 4, lambda q: Rotation.from_quat(q).as_matrix())


def matrix_to_quaternion(matrix: Array) -> Array:
    """``(..., 3, 3)`` -> ``(..., 4)`` ``(x, y, z, w)`` unit quaternion with ``w >= 0``."""
    return _apply(matrix, 9, lambda m: Rotation.from_matrix(m).as_quat(canonical=True))


def matrix_to_rot6d(matrix: Array) -> Array:
    """``(..., 3, 3)`` -> ``(..., 6)``: the first two columns."""
    matrix = np.asarray(matrix, dtype=np.float64)
    return matrix[..., :, :2].reshape(*matrix.shape[:-2], 6)


def rot6d_to_matrix(rot6d: Array) -> Array:
    """``(..., 6)`` -> ``(..., 3, 3)`` by Gram-Schmidt on the two columns."""
    cols = np.asarray(rot6d, dtype=np.float64).reshape(*np.shape(rot6d)[:-1], 3, 2)
    a, b = cols[..., 0], cols[..., 1]
    x = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b - np.sum(x * b, axis=-1, keepdims=True) * x
    y = b / np.linalg.norm(b, axis=-1, keepdims=True)
    z = np.cross(x, y)
    return np.stack([x, y, z], axis=-1)


def unwrap_axis_angle(rotvec: Array, axis: int = 0) -> Array:
    """Removes 2*pi jumps from a sequence of axis-angle vectors.

    A rotation of ``theta`` about ``n`` is also ``(theta + 2*pi*k) * n`` for every integer ``k``;
    each frame takes the ``k`` that lands closest to the previous (already unwrapped) frame, so
    a slowly turning joint gives a continuous curve instead of flipping at ``theta = pi``.

    Args:
        rotvec: ``(..., T, ..., 3)`` axis-angle vectors.
        axis: The time axis.

    Returns:
        Same shape; every vector is the same rotation as its input.
    """
    v = np.moveaxis(np.asarray(rotvec, dtype=np.float64), axis, 0).copy()
    angle = np.linalg.norm(v, axis=-1, keepdims=True)
    unit = np.divide(v, angle, out=np.zeros_like(v), where=angle > 1e-12)
    for t in range(1, v.shape[0]):
        # The best scalar along this frame's axis is the projection of the previous vector.
        along = np.sum(unit[t] * v[t - 1], axis=-1, keepdims=True)
        k = np.round((along - angle[t]) / (2 * np.pi))
        # A zero rotation has no axis; any multiple of 2*pi about the previous axis is it.
        still = angle[t] <= 1e-12
        prev_angle = np.linalg.norm(v[t - 1], axis=-1, keepdims=True)
        prev_unit = np.divide(
            v[t - 1], prev_angle, out=np.zeros_like(v[t - 1]), where=prev_angle > 1e-12
        )
        k_still = np.round(prev_angle / (2 * np.pi))
        v[t] = np.where(
            still, prev_unit * 2 * np.pi * k_still, unit[t] * (angle[t] + 2 * np.pi * k)
        )
    moved: NDArray[np.float64] = np.moveaxis(v, 0, axis)
    return moved


def unwrap_quaternion(quat: Array, axis: int = 0) -> Array:
    """Flips quaternion signs so neighbouring frames lie in the same hemisphere (``dot >= 0``)."""
    q = np.moveaxis(np.asarray(quat, dtype=np.float64), axis, 0)
    dots = np.sum(q[1:] * q[:-1], axis=-1, keepdims=True)
    signs = np.cumprod(np.where(dots < 0, -1.0, 1.0), axis=0)
    out = np.concatenate([q[:1], q[1:] * signs], axis=0)
    return np.moveaxis(out, 0, axis)
