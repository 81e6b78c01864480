"""Smooth synthetic motion for tests, benchmarks and demos (no data needed)."""

from __future__ import annotations

import numpy as np

from cospeech.motion.skeleton import Motion, Skeleton

__all__ = ["smooth_random_motion"]


def smooth_random_motion(
    skeleton: Skeleton,
    n_frames: int,
    fps: float = 30.0,
    seed: int = 0,
    amplitude: float = 25.0,
    root_travel: float = 10.0,
) -> Motion:
    """Each rotation channel a sum of three slow sinusoids; position channels at their offsets.

    Args:
        skeleton: The hierarchy to animate.
        n_frames: Number of frames.
        fps: Frame rate.
        seed: Random seed; equal seeds give equal motion.
        amplitude: Peak angle of each sinusoid, degrees.
        root_travel: Peak displacement of root joints' position channels, file units.
    """
    rng = np.random.default_rng(seed)
    channels = np.broadcast_to(skeleton.rest_channels(), (n_frames, skeleton.n_channels)).copy()
    t = np.arange(n_frames)[:, None] / fps
    rot_cols = [c for j in range(skeleton.n_joints) for c in skeleton.rotation_columns(j)]
    if rot_cols:
        k = len(rot_cols)
        freq = rng.uniform(0.1, 1.5, (3, k))
        phase = rng.uniform(0, 2 * np.pi, (3, k))
        amp = amplitude * rng.uniform(0.2, 1.0, (3, k)) / 3
        channels[:, rot_cols] += sum(
            amp[i] * np.sin(2 * np.pi * freq[i] * t + phase[i]) for i in range(3)
        )
    for j in np.flatnonzero(skeleton.parents < 0):
        cols = skeleton.position_columns(int(j))
        if cols is not None:
            freq = rng.uniform(0.05, 0.3, 3)
            channels[:, cols] += root_travel * np.sin(2 * np.pi * freq * t + rng.uniform(0, 6.3, 3))
    return Motion(skeleton, channels, 1.0 / fps)
