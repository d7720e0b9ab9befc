"""Go1 leg kinematics: FK against the link offsets and MuJoCo, IK round trips, Jacobian, velocity mapping."""

import mujoco
import numpy as np
import pytest

from legged_gait.motion.kinematics import (
    HIPS,
    MAX_LEG_EXTENSION,
    feet_world_to_base,
    forward_kinematics,
    inverse_kinematics,
    joint_limit_margin,
    joint_velocities,
    leg_fk,
    leg_ik,
    leg_ik_angles,
    leg_jacobian,
    quat_to_rotmat,
    rpy_rates_to_body_omega,
    rpy_to_quat,
    static_joint_torques,
)
from legged_gait.robots.go1 import (
    CALF_LENGTH,
    FOOT_NAMES,
    GO1_XML,
    JOINT_LOWER,
    JOINT_NAMES,
    JOINT_UPPER,
    LEG_SIDE,
    NOMINAL_JOINT_POS,
    THIGH_LENGTH,
    THIGH_OFFSET_Y,
)

RNG_SEED = 7


def random_joint_pos(rng, n):
    """Joint positions (n, 12) inside the limits with the foot below the thigh axis (the IK's branch)."""
    low = np.tile([-0.8, -0.6, -2.7], 4)
    high = np.tile([0.8, 1.5, -0.95], 4)
    q = rng.uniform(low, high, size=(4 * n, 12))
    thigh, calf = q[:, 1::3], q[:, 2::3]
    below = np.all(THIGH_LENGTH * np.cos(thigh) + CALF_LENGTH * np.cos(thigh + calf) > 0.02, axis=1)
    return q[below][:n]


def random_base(rng, n):
    return rng.normal(size=(n, 3)), rng.normal(size=(n, 4))


def test_fk_zero_pose_matches_link_offsets():
    for leg in range(4):
        expected = HIPS[leg] + np.array([0.0, LEG_SIDE[leg] * THIGH_OFFSET_Y, -(THIGH_LENGTH + CALF_LENGTH)])
        np.testing.assert_allclose(leg_fk(np.zeros(3), leg), expected, atol=1e-12)
    # hip at (+-0.1881, +-0.04675, 0): FL front-left, RR rear-right
    np.testing.assert_allclose(HIPS[0], [0.1881, 0.04675, 0.0])
    np.testing.assert_allclose(HIPS[3], [-0.1881, -0.04675, 0.0])


def test_fk_matches_mujoco_model():
    model = mujoco.MjModel.from_xml_path(str(GO1_XML))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(RNG_SEED)
    q = rng.uniform(JOINT_LOWER, np.minimum(JOINT_UPPER, 2.0), size=(20, 12))
    base_pos, base_quat = random_base(rng, 20)
    base_quat /= np.linalg.norm(base_quat, axis=1, keepdims=True)
    adr = [model.jnt_qposadr[model.joint(name).id] for name in JOINT_NAMES]
    feet = forward_kinematics(base_pos, base_quat, q)
    for k in range(20):
        data.qpos[:3], data.qpos[3:7] = base_pos[k], base_quat[k]
        data.qpos[adr] = q[k]
        mujoco.mj_kinematics(model, data)
        mj_feet = np.stack([data.geom_xpos[model.geom(name).id] for name in FOOT_NAMES])
        np.testing.assert_allclose(feet[k], mj_feet, atol=1e-9)


def test_ik_nominal_pose_picks_knee_backward_branch():
    feet = forward_kinematics(np.zeros(3), np.array([1.0, 0, 0, 0]), NOMINAL_JOINT_POS)
    q, err = inverse_kinematics(np.zeros(3), np.array([1.0, 0, 0, 0]), feet)
    np.testing.assert_allclose(q, NOMINAL_JOINT_POS, atol=1e-12)
    assert err.max() < 1e-12
    assert np.all(q[2::3] < 0)


def test_ik_fk_round_trip_joint_space():
    rng = np.random.default_rng(RNG_SEED)
    q = random_joint_pos(rng, 2000)
    base_pos, base_quat = random_base(rng, 2000)
    feet = forward_kinematics(base_pos, base_quat, q)
    q_ik, err = inverse_kinematics(base_pos, base_quat, feet)
    np.testing.assert_allclose(q_ik, q, atol=1e-8)
    assert err.max() < 1e-9


def test_ik_fk_round_trip_random_reachable_points():
    """Points sampled in a box below each hip; the reachable ones are hit to < 1 mm."""
    rng = np.random.default_rng(RNG_SEED)
    for leg in range(4):
        rel = rng.uniform([-0.25, -0.15, -0.40], [0.25, 0.15, -0.10], size=(5000, 3))
        rel[:, 1] += LEG_SIDE[leg] * THIGH_OFFSET_Y
        # reachable: thigh-to-foot distance within the knee's range and not closer to the x axis than l1
        dist2 = np.sum(rel**2, axis=1) - THIGH_OFFSET_Y**2
        ok = (rel[:, 1] ** 2 + rel[:, 2] ** 2 > THIGH_OFFSET_Y**2) & (dist2 < MAX_LEG_EXTENSION**2) & (dist2 > 0.1**2)
        points = HIPS[leg] + rel[ok]
        assert ok.sum() > 1000
        q, err = leg_ik(points, leg)
        assert np.linalg.norm(leg_fk(q, leg) - points, axis=1).max() < 1e-3
        assert err.max() < 1e-3
        assert np.all(q[:, 2] <= 0)


def test_ik_unreachable_target_is_clamped_and_reported():
    far = HIPS[0] + np.array([0.0, THIGH_OFFSET_Y, -1.0])
    q, err = leg_ik(far, 0)
    assert np.all(np.isfinite(q))
    np.testing.assert_allclose(err, 1.0 - THIGH_LENGTH - CALF_LENGTH, atol=1e-9)


def test_leg_jacobian_matches_finite_differences():
    rng = np.random.default_rng(RNG_SEED)
    q = random_joint_pos(rng, 50)
    eps = 1e-6
    for leg in range(4):
        ql = q[:, 3 * leg : 3 * leg + 3]
        numeric = np.stack(
            [(leg_fk(ql + eps * e, leg) - leg_fk(ql - eps * e, leg)) / (2 * eps) for e in np.eye(3)], axis=-1
        )
        np.testing.assert_allclose(leg_jacobian(ql, leg), numeric, atol=1e-8)


def test_rotations_consistent():
    rng = np.random.default_rng(RNG_SEED)
    rpy = rng.uniform(-1.0, 1.0, size=(100, 3))
    rot = quat_to_rotmat(rpy_to_quat(rpy))
    for k in range(100):
        r, p, y = rpy[k]
        rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
        ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
        rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
        np.testing.assert_allclose(rot[k], rz @ ry @ rx, atol=1e-12)
    # body angular velocity: skew(omega) = R^T dR/dt
    rate = rng.normal(size=(100, 3))
    eps = 1e-6
    dr = (quat_to_rotmat(rpy_to_quat(rpy + eps * rate)) - quat_to_rotmat(rpy_to_quat(rpy - eps * rate))) / (2 * eps)
    skew = np.einsum("kji,kjl->kil", rot, dr)
    omega = np.stack([skew[:, 2, 1], skew[:, 0, 2], skew[:, 1, 0]], axis=1)
    np.testing.assert_allclose(rpy_rates_to_body_omega(rpy, rate), omega, atol=1e-7)


def test_joint_velocities_are_the_time_derivative_of_ik():
    """Along a smooth trajectory of base pose and feet, joint_velocities == d/dt inverse_kinematics."""
    rng = np.random.default_rng(RNG_SEED)
    q0 = random_joint_pos(rng, 1)[0]
    feet0 = forward_kinematics(np.zeros(3), np.array([1.0, 0, 0, 0]), q0)
    a_pos, a_rpy, a_feet = rng.normal(size=3) * 0.05, rng.normal(size=3) * 0.1, rng.normal(size=(4, 3)) * 0.03

    def trajectory(t):
        base_pos = a_pos * np.sin(3 * t)
        rpy = a_rpy * np.sin(2 * t)
        feet = feet0 + a_feet * np.sin(4 * t)
        return base_pos, rpy, feet

    t, eps = 0.3, 1e-6
    base_pos, rpy, feet = trajectory(t)
    quat = rpy_to_quat(rpy)
    rpy_rate = a_rpy * 2 * np.cos(2 * t)
    q, err = inverse_kinematics(base_pos, quat, feet)
    assert err.max() < 1e-9
    qd = joint_velocities(
        q,
        quat,
        a_pos * 3 * np.cos(3 * t),
        rpy_rates_to_body_omega(rpy, rpy_rate),
        feet,
        a_feet * 4 * np.cos(4 * t),
        base_pos,
    )
    plus, minus = trajectory(t + eps), trajectory(t - eps)
    q_plus = inverse_kinematics(plus[0], rpy_to_quat(plus[1]), plus[2])[0]
    q_minus = inverse_kinematics(minus[0], rpy_to_quat(minus[1]), minus[2])[0]
    np.testing.assert_allclose(qd, (q_plus - q_minus) / (2 * eps), atol=1e-6)


def test_feet_world_to_base_inverts_forward_kinematics():
    rng = np.random.default_rng(RNG_SEED)
    q = random_joint_pos(rng, 10)
    base_pos, base_quat = random_base(rng, 10)
    feet_b = feet_world_to_base(base_pos, base_quat, forward_kinematics(base_pos, base_quat, q))
    expected = np.stack([leg_fk(q[:, 3 * i : 3 * i + 3], i) for i in range(4)], axis=1)
    np.testing.assert_allclose(feet_b, expected, atol=1e-12)


def test_joint_limit_margin_sign():
    assert np.all(joint_limit_margin(NOMINAL_JOINT_POS) > 0)
    outside = NOMINAL_JOINT_POS.copy()
    outside[2] = JOINT_UPPER[2] + 0.1
    margin = joint_limit_margin(outside)
    assert margin[2] == pytest.approx(-0.1)
    assert np.all(np.delete(margin, 2) > 0)


def test_static_joint_torques_balance_virtual_work():
    """tau . dq = -f . dp for any small joint motion (massless-leg statics)."""
    rng = np.random.default_rng(RNG_SEED)
    q = random_joint_pos(rng, 5)
    base_pos, base_quat = random_base(rng, 5)
    grf = rng.normal(size=(5, 4, 3)) * 50
    tau = static_joint_torques(q, base_quat, grf)
    dq = rng.normal(size=(5, 12)) * 1e-7
    dp = forward_kinematics(base_pos, base_quat, q + dq) - forward_kinematics(base_pos, base_quat, q)
    np.testing.assert_allclose(np.sum(tau * dq, axis=1), -np.sum(grf * dp, axis=(1, 2)), rtol=1e-4, atol=1e-9)


def test_several_legs_at_once_give_each_leg_as_alone():
    """The tracker's batched calls (an array of legs, one per row) are row by row the one-leg functions, bit for
    bit; the one-quaternion path of quat_to_rotmat is the batched formula's."""
    rng = np.random.default_rng(5)
    legs = np.tile(np.arange(4), 50)
    q = np.stack([rng.uniform(-0.5, 0.5, 200), rng.uniform(0.3, 1.2, 200), rng.uniform(-2.5, -1.0, 200)], axis=1)
    feet = leg_fk(q, legs)
    ik = leg_ik_angles(feet, legs)
    jac = leg_jacobian(q, legs)
    for n, leg in enumerate(legs.tolist()):
        np.testing.assert_array_equal(feet[n], leg_fk(q[n], leg))
        np.testing.assert_array_equal(jac[n], leg_jacobian(q[n], leg))
        np.testing.assert_array_equal(ik[n], leg_ik(feet[n], leg)[0])
    np.testing.assert_allclose(ik, q, atol=1e-9)  # and it is the inverse
    quats = rng.normal(size=(100, 4))
    batch = quat_to_rotmat(quats)
    for n in range(len(quats)):
        np.testing.assert_array_equal(quat_to_rotmat(quats[n]), batch[n])
