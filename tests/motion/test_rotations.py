import itertools

import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from cospeech.motion import rotations as rot
from cospeech.motion import rotations_torch as rot_t

ORDERS = ["".join(p) for p in itertools.permutations("XYZ")]
REPS = ["axis_angle", "quaternion", "rot6d"]


@pytest.fixture
def matrices():
    return Rotation.random(200, random_state=1).as_matrix().reshape(10, 20, 3, 3)


@pytest.mark.parametrize("order", ORDERS)
def test_euler_is_intrinsic_bvh_order(order):
    angles = np.array([30.0, -40.0, 75.0])
    single = [
        Rotation.from_euler(axis, a, degrees=True).as_matrix()
        for axis, a in zip(order, angles, strict=True)
    ]
    np.testing.assert_allclose(
        rot.euler_to_matrix(angles, order), single[0] @ single[1] @ single[2], atol=1e-12
    )


@pytest.mark.parametrize("order", ORDERS)
def test_euler_round_trip_numpy_and_torch(order, matrices):
    euler = rot.matrix_to_euler(matrices, order)
    assert euler.shape == (10, 20, 3)
    np.testing.assert_allclose(rot.euler_to_matrix(euler, order), matrices, atol=1e-9)
    t_euler = rot_t.matrix_to_euler(torch.tensor(matrices), order)
    np.testing.assert_allclose(t_euler.numpy(), euler, atol=1e-6)
    np.testing.assert_allclose(rot_t.euler_to_matrix(t_euler, order).numpy(), matrices, atol=1e-9)


@pytest.mark.parametrize("rep", REPS)
def test_representations_agree_with_scipy_and_each_other(rep, matrices):
    to_rep, from_rep = getattr(rot, f"matrix_to_{rep}"), getattr(rot, f"{rep}_to_matrix")
    t_to_rep, t_from_rep = getattr(rot_t, f"matrix_to_{rep}"), getattr(rot_t, f"{rep}_to_matrix")
    values = to_rep(matrices)
    np.testing.assert_allclose(from_rep(values), matrices, atol=1e-9)
    np.testing.assert_allclose(t_to_rep(torch.tensor(matrices)).numpy(), values, atol=1e-6)
    np.testing.assert_allclose(t_from_rep(torch.tensor(values)).numpy(), matrices, atol=1e-6)
    flat = Rotation.from_matrix(matrices.reshape(-1, 3, 3))
    expected = {
        "axis_angle": flat.as_rotvec(),
        "quaternion": flat.as_quat(canonical=True),
        "rot6d": flat.as_matrix()[:, :, :2].reshape(-1, 6),
    }[rep]
    np.testing.assert_allclose(values.reshape(expected.shape), expected, atol=1e-6)


def test_conversion_chain_quaternion_axis_angle_euler(matrices):
    q = rot.matrix_to_quaternion(matrices)
    aa = rot.matrix_to_axis_angle(rot.quaternion_to_matrix(q))
    e = rot.matrix_to_euler(rot.axis_angle_to_matrix(aa), "ZXY")
    np.testing.assert_allclose(rot.euler_to_matrix(e, "ZXY"), matrices, atol=1e-9)


def test_torch_side_is_differentiable():
    angles = torch.tensor([[10.0, 20.0, 30.0]], dtype=torch.float64, requires_grad=True)
    m = rot_t.euler_to_matrix(angles, "ZXY")
    loss = (
        rot_t.matrix_to_rot6d(m).sum()
        + rot_t.matrix_to_axis_angle(m).sum()
        + rot_t.matrix_to_quaternion(m).sum()
    )
    loss.backward()
    assert (
        angles.grad is not None
        and torch.isfinite(angles.grad).all()
        and angles.grad.abs().sum() > 0
    )
    assert torch.autograd.gradcheck(
        lambda a: rot_t.euler_to_matrix(a, "XYZ"), (angles.detach().requires_grad_(),)
    )


def test_rot6d_projects_noisy_input_to_a_rotation():
    noisy = rot.matrix_to_rot6d(Rotation.random(5, random_state=2).as_matrix()) + 0.1
    m = rot.rot6d_to_matrix(noisy)
    np.testing.assert_allclose(
        m @ np.swapaxes(m, -1, -2), np.broadcast_to(np.eye(3), m.shape), atol=1e-12
    )
    np.testing.assert_allclose(np.linalg.det(m), 1.0, atol=1e-12)
    np.testing.assert_allclose(rot_t.rot6d_to_matrix(torch.tensor(noisy)).numpy(), m, atol=1e-9)


def test_exp_map_has_no_jumps_on_a_slowly_rotating_sequence():
    # A joint turning steadily through several full turns about a wobbling axis.
    t = np.linspace(0, 1, 600)
    axis = np.stack([np.sin(2 * t), np.ones_like(t), 0.3 * np.cos(3 * t)], axis=-1)
    axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
    angle = 5 * np.pi * t
    raw = rot.matrix_to_axis_angle(rot.axis_angle_to_matrix(axis * angle[:, None]))
    assert np.abs(np.diff(raw, axis=0)).max() > 1.0  # the canonical form does jump at pi
    smooth = rot.unwrap_axis_angle(raw)
    step = np.linalg.norm(np.diff(smooth, axis=0), axis=-1)
    assert step.max() < 0.05
    np.testing.assert_allclose(
        rot.axis_angle_to_matrix(smooth), rot.axis_angle_to_matrix(raw), atol=1e-9
    )
    np.testing.assert_allclose(smooth, axis * angle[:, None], atol=1e-6)


def test_unwrap_axis_angle_through_zero_and_batched():
    t = np.linspace(-1, 1, 101)
    seq = np.stack(
        [np.stack([t, 0 * t, 0 * t], -1), np.stack([0 * t, t, 0 * t], -1)], axis=1
    )  # (T, 2, 3)
    raw = rot.matrix_to_axis_angle(rot.axis_angle_to_matrix(seq))
    np.testing.assert_allclose(rot.unwrap_axis_angle(raw), seq, atol=1e-9)


def test_unwrap_quaternion_keeps_hemisphere():
    q = rot.matrix_to_quaternion(
        rot.axis_angle_to_matrix(np.linspace(0, 6, 300)[:, None] * [[0, 0, 1.0]])
    )
    fixed = rot.unwrap_quaternion(q)
    assert (np.sum(fixed[1:] * fixed[:-1], axis=-1) > 0).all()
    np.testing.assert_allclose(
        rot.quaternion_to_matrix(fixed), rot.quaternion_to_matrix(q), atol=1e-12
    )


def test_bad_order_is_rejected():
    with pytest.raises(ValueError, match="rotation order"):
        rot.euler_to_matrix(np.zeros(3), "ZQY")
    with pytest.raises(ValueError, match="rotation order"):
        rot_t.euler_to_matrix(torch.zeros(3), "ZZ")
