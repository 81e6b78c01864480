import numpy as np
import torch

from cospeech.motion import (
    Motion,
    Skeleton,
    end_site_positions,
    forward_kinematics,
    genea_skeleton,
    joint_positions,
    local_rotations,
    local_translations,
    smooth_random_motion,
)
from cospeech.motion.rotations_torch import euler_to_matrix

ZXY = ("Zrotation", "Xrotation", "Yrotation")


def three_joint_chain() -> Motion:
    sk = Skeleton(
        names=("root", "child", "tip"),
        parents=np.array([-1, 0, 1]),
        offsets=np.array([[0.0, 0, 0], [0, 10, 0], [0, 0, 5]]),
        channels=(("Xposition", "Yposition", "Zposition", *ZXY), ZXY, ZXY),
        end_sites=((2, (0.0, 2.0, 0.0)),),
    )
    # root at (1, 2, 3) turned 90 deg about Z; child turned 90 deg about X; tip not turned.
    frame = [1, 2, 3, 90, 0, 0, 0, 90, 0, 0, 0, 0]
    return Motion(sk, np.array([frame, [0] * 12], dtype=float))


def test_hand_computed_three_joint_chain():
    pos = joint_positions(three_joint_chain())
    # Rz(90) takes +y to -x: the child sits 10 along -x from the root.
    # Rz(90) Rx(90) takes +z to +x: the tip sits 5 along +x from the child.
    np.testing.assert_allclose(pos[0], [[1, 2, 3], [-9, 2, 3], [-4, 2, 3]], atol=1e-12)
    # rest frame: offsets add up; root position channels are 0 and replace the zero offset.
    np.testing.assert_allclose(pos[1], [[0, 0, 0], [0, 10, 0], [0, 10, 5]], atol=1e-12)
    # End Site (0, 2, 0) under Rz Rx points along +z.
    np.testing.assert_allclose(end_site_positions(three_joint_chain())[0], [[-4, 2, 5]], atol=1e-12)


def test_torch_fk_matches_numpy_and_is_differentiable():
    m = smooth_random_motion(genea_skeleton(), 12, seed=4)
    expected = joint_positions(m)
    sk = m.skeleton
    cols = [sk.rotation_columns(j) for j in range(sk.n_joints)]
    angles = torch.tensor(m.channels[:, cols], requires_grad=True)  # all joints are ZXY
    rot = euler_to_matrix(angles, "ZXY")
    pos, _ = forward_kinematics(sk.parents, rot, torch.tensor(local_translations(m)))
    np.testing.assert_allclose(pos.detach().numpy(), expected, atol=1e-9)
    pos[:, -1].sum().backward()
    assert angles.grad is not None and angles.grad.abs().sum() > 0


def test_batched_leading_axes():
    m = smooth_random_motion(genea_skeleton(), 6, seed=5)
    rot, trans = local_rotations(m), local_translations(m)
    batched, _ = forward_kinematics(
        m.skeleton.parents, np.stack([rot, rot]), np.stack([trans, trans])
    )
    assert batched.shape == (2, 6, 83, 3)
    np.testing.assert_allclose(batched[1], joint_positions(m))
