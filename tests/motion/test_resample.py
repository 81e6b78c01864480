"""cospeech.motion.resample: rotations by slerp, positions linearly, frames on frames copied.

The reference for the rotations is scipy's own ``Slerp`` run joint by joint, which the module
does not call.
"""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from cospeech.errors import MotionError
from cospeech.motion import Motion, Skeleton
from cospeech.motion.resample import resample

POS = ("Xposition", "Yposition", "Zposition")


def two_joints() -> Skeleton:
    return Skeleton(
        names=("root", "arm"),
        parents=np.array([-1, 0]),
        offsets=np.array([[0.0, 90.0, 0.0], [10.0, 0.0, 0.0]]),
        channels=(
            (*POS, "Zrotation", "Xrotation", "Yrotation"),
            ("Yrotation", "Xrotation", "Zrotation"),
        ),
    )


def random_motion(n: int, fps: float, seed: int = 0) -> Motion:
    rng = np.random.default_rng(seed)
    channels = np.cumsum(rng.normal(0, 8, (n, 9)), axis=0)  # a wandering walk, degrees and cm
    return Motion(two_joints(), channels, 1.0 / fps)


def test_the_same_rate_is_a_copy():
    motion = random_motion(10, 30)
    out = resample(motion, 30)
    np.testing.assert_array_equal(out.channels, motion.channels)
    assert out.channels is not motion.channels


def test_halving_the_rate_keeps_every_other_frame_exactly():
    motion = random_motion(20, 60)
    out = resample(motion, 30)
    assert out.fps == 30 and out.n_frames == 10
    np.testing.assert_array_equal(out.channels, motion.channels[::2])


def test_between_frames_rotations_are_slerped_and_positions_linear():
    motion = random_motion(12, 30, seed=1)
    out = resample(motion, 75)  # 2.5x: most output frames fall between source frames
    assert out.n_frames == 30
    t_in, t_out = np.arange(12) / 30, np.arange(30) / 75
    sk = motion.skeleton
    for j, order in ((0, "ZXY"), (1, "YXZ")):
        cols = sk.rotation_columns(j)
        source = Rotation.from_euler(order, motion.channels[:, cols], degrees=True)
        inside = t_out <= t_in[-1]
        expected = Slerp(t_in, source)(t_out[inside])
        got = Rotation.from_euler(order, out.channels[inside][:, cols], degrees=True)
        angle = (expected.inv() * got).magnitude()
        assert angle.max() < 1e-9
    positions = sk.position_columns(0)
    for c in positions:
        expected = np.interp(t_out, t_in, motion.channels[:, c])
        np.testing.assert_allclose(out.channels[:, c], expected, atol=1e-9)


def test_a_channel_past_180_degrees_keeps_running():
    channels = np.zeros((4, 9))
    channels[:, 3] = [150.0, 170.0, 190.0, 210.0]  # the root's Zrotation, past 180
    out = resample(Motion(two_joints(), channels, 1 / 30), 60)
    np.testing.assert_allclose(out.channels[:7, 3], [150, 160, 170, 180, 190, 200, 210], atol=1e-6)


def test_the_count_keeps_the_duration_and_the_end_holds():
    assert resample(random_motion(10, 24), 30).n_frames == round(10 * 30 / 24)
    motion = random_motion(10, 30)
    out = resample(motion, 60)  # frame 19 is at 19/60 s, past the source's last (9/30 s)
    assert out.n_frames == 20
    np.testing.assert_array_equal(out.channels[-1], motion.channels[-1])


@pytest.mark.parametrize("fps", [0, -30, float("nan"), 5000, "fast"])
def test_a_rate_that_is_not_one_is_refused_by_name(fps):
    with pytest.raises(MotionError, match="fps: expected a frame rate"):
        resample(random_motion(4, 30), fps)
