"""Changing a motion's frame rate: rotations interpolated as rotations, translations linearly.

A joint's three rotation channels are turned into one quaternion per frame and interpolated by
spherical linear interpolation (slerp) on the shorter arc, then written back as Euler angles in
the joint's own channel order, each angle moved by whole turns to stay next to its neighbours
(so a channel that ran past 180 degrees in the file keeps running). Position channels, and
joints with fewer than three rotation channels, are interpolated channel by channel.

Frame ``k`` of the result is at ``k / fps``; the count keeps the duration,
``round(n_frames * fps / motion.fps)``, and a time past the source's last frame holds that
frame. An output frame that falls on a source frame (every frame of an integer downsampling,
60 to 30 fps) is that frame's channels, copied exactly.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from cospeech.errors import MotionError
from cospeech.motion import rotations
from cospeech.motion.skeleton import Motion

__all__ = ["MAX_FPS", "check_fps", "resample", "same_rate"]

Array = NDArray[np.float64]

#: Highest frame rate a motion is resampled to (a guard against a rate given in the wrong unit).
MAX_FPS = 1000.0
# Fractions of a frame this close to a source frame are that frame.
_ON_FRAME = 1e-6


def check_fps(fps: float, what: str = "fps") -> float:
    """``fps`` as a float, or a MotionError naming ``what`` when it is not a usable rate."""
    try:
        value = float(fps)
    except (TypeError, ValueError):
        raise MotionError(
            f"{what}: expected a frame rate in frames per second, got {fps!r}"
        ) from None
    if not (math.isfinite(value) and 0 < value <= MAX_FPS):
        raise MotionError(
            f"{what}: expected a frame rate above 0 and at most {MAX_FPS:g} fps, got {fps!r}"
        )
    return value


def same_rate(a: float, b: float) -> bool:
    """Whether two frame rates are the same (to the precision a BVH ``Frame Time`` keeps).

    A frame time written with six decimals (``0.033333``) is 30 fps.
    """
    return abs(a - b) <= 1e-6 * max(a, b) or abs(1 / a - 1 / b) <= 5e-7


def resample(motion: Motion, fps: float) -> Motion:
    """``motion`` at ``fps`` frames per second (itself, copied, when already at that rate).

    Raises:
        MotionError: If ``fps`` is not a rate above 0 and at most :data:`MAX_FPS`.
    """
    fps = check_fps(fps)
    if same_rate(fps, motion.fps):
        return Motion(motion.skeleton, motion.channels.copy(), 1.0 / fps, _copy(motion.expressions))
    n_in = motion.n_frames
    n_out = round(n_in * fps / motion.fps)
    if n_in == 0 or n_out == 0:
        face = None if motion.expressions is None else motion.expressions[:0].copy()
        return Motion(motion.skeleton, np.zeros((0, motion.skeleton.n_channels)), 1.0 / fps, face)
    where = np.clip(np.arange(n_out) * (motion.fps / fps), 0, n_in - 1)
    before = np.floor(where).astype(np.int64)
    weight = where - before
    snap_up = weight > 1 - _ON_FRAME
    before[snap_up] += 1
    weight[snap_up | (weight < _ON_FRAME)] = 0.0
    after = np.minimum(before + 1, n_in - 1)
    src = motion.channels
    w = weight[:, None]
    out = (1 - w) * src[before] + w * src[after]  # positions and short rotation joints
    skeleton = motion.skeleton
    groups: dict[str, list[list[int]]] = {}
    for j in range(skeleton.n_joints):
        order = skeleton.rotation_order(j)
        turn = skeleton.rotation_columns(j)
        # A joint that holds still (a retargeted character's unpaired ones) stays as it is.
        if len(order) == 3 and np.ptp(src[:, turn], axis=0).any():
            groups.setdefault(order, []).append(turn)
    between = weight > 0
    if between.any():
        for order, columns in groups.items():
            cols = np.asarray(columns)  # (J, 3)
            a, b = src[before[between]][:, cols], src[after[between]][:, cols]  # (N, J, 3)
            qa = rotations.matrix_to_quaternion(rotations.euler_to_matrix(a, order))
            qb = rotations.matrix_to_quaternion(rotations.euler_to_matrix(b, order))
            q = _slerp(qa, qb, weight[between][:, None])
            euler = rotations.matrix_to_euler(rotations.quaternion_to_matrix(q), order)
            near = out[between][:, cols]  # the channels' own interpolation, for the turns
            euler += 360.0 * np.round((near - euler) / 360.0)
            rows = np.flatnonzero(between)
            out[rows[:, None, None], cols[None]] = euler
    exact = ~between
    out[exact] = src[before[exact]]
    face = motion.expressions
    if face is not None:  # coefficients: interpolated as numbers
        face = (1 - w) * face[before] + w * face[after]
    return Motion(skeleton, out, 1.0 / fps, face)


def _copy(values: Array | None) -> Array | None:
    return None if values is None else values.copy()


def _slerp(qa: Array, qb: Array, t: Array) -> Array:
    """Slerp of unit quaternions ``(N, J, 4)`` at fractions ``t`` ``(N, 1)``, shorter arc.

    Written here rather than with scipy's ``Slerp``, which takes one time series of single
    rotations per call: this is every joint of every frame at once.
    """
    dot = np.sum(qa * qb, axis=-1, keepdims=True)
    qb = np.where(dot < 0, -qb, qb)
    dot = np.clip(np.abs(dot), 0.0, 1.0)
    t = t[..., None]
    angle = np.arccos(dot)
    sin = np.sin(angle)
    close = sin < 1e-6  # nearly equal: the linear blend is exact to rounding
    safe = np.where(close, 1.0, sin)
    wa = np.where(close, 1 - t, np.sin((1 - t) * angle) / safe)
    wb = np.where(close, t, np.sin(t * angle) / safe)
    q: Array = wa * qa + wb * qb
    return q / np.linalg.norm(q, axis=-1, keepdims=True)  # type: ignore[no-any-return]
