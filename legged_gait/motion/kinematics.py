"""Analytic Go1 leg kinematics (forward, inverse, Jacobian) and base-pose helpers, vectorized numpy.

Conventions (see ``docs/architecture.md``): legs in model order FL, FR, RL, RR; per leg the joints are hip
(abduction about x), thigh (about y), calf (knee, about y). Lengths in m, angles in rad, quaternions
(w, x, y, z). Frames: x forward, y left, z up. The "foot" is the centre of the foot sphere (radius
``FOOT_RADIUS``), so a foot standing on flat ground at height 0 has z = ``FOOT_RADIUS``.

Leg chain in the trunk (base) frame, for leg i with side s = +1 (left) / -1 (right)::

    p_foot = hip_i + Rx(q_hip) [ (0, s l1, 0) + Ry(q_thigh) ((0, 0, -l2) + Ry(q_calf) (0, 0, -l3)) ]

with l1 = ``THIGH_OFFSET_Y``, l2 = ``THIGH_LENGTH``, l3 = ``CALF_LENGTH``. Inverse kinematics picks the
knee-backward branch (q_calf < 0), the one of the nominal pose (0, 0.9, -1.8).

Array shapes: any leading batch shape ``(...)``; per-leg functions take/return ``(..., 3)``; whole-robot
functions take ``(..., 4, 3)`` foot arrays and return ``(..., 12)`` joint arrays in model order.
"""

from __future__ import annotations

import math

import numpy as np

from legged_gait.robots.go1 import (
    CALF_LENGTH,
    JOINT_LOWER,
    JOINT_UPPER,
    LEG_SIDE,
    THIGH_LENGTH,
    THIGH_OFFSET_Y,
    hip_positions,
)

HIPS = hip_positions()  # (4, 3) hip-abduction joint positions in the base frame
# m, largest thigh-joint-to-foot distance the calf joint allows (calf at its upper limit, the straightest knee)
MAX_LEG_EXTENSION = float(
    np.sqrt(THIGH_LENGTH**2 + CALF_LENGTH**2 + 2.0 * THIGH_LENGTH * CALF_LENGTH * np.cos(JOINT_UPPER[2]))
)


# ----------------------------------------------------------------------------------------------------------------
# rotations
# ----------------------------------------------------------------------------------------------------------------
def quat_to_rotmat(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) from unit quaternions (..., 4) in (w, x, y, z) order (base -> world)."""
    q = np.asarray(quat, dtype=np.float64)
    if q.shape == (4,):  # one quaternion (the tracker's hot path): the same operations on floats, ~9x faster
        w, x, y, z = (float(v) for v in q)
        n = math.sqrt(w * w + x * x + y * y + z * z)
        w, x, y, z = w / n, x / n, y / n, z / n
        return np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
            ]
        )
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    rot = np.stack(
        [
            1 - 2 * (y * y + z * z),
            2 * (x * y - w * z),
            2 * (x * z + w * y),
            2 * (x * y + w * z),
            1 - 2 * (x * x + z * z),
            2 * (y * z - w * x),
            2 * (x * z - w * y),
            2 * (y * z + w * x),
            1 - 2 * (x * x + y * y),
        ],
        axis=-1,
    )
    return rot.reshape(q.shape[:-1] + (3, 3))


def rpy_to_quat(rpy: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) (w, x, y, z) from roll-pitch-yaw (..., 3), rad, R = Rz(yaw) Ry(pitch) Rx(roll)."""
    half = 0.5 * np.asarray(rpy, dtype=np.float64)
    cr, cp, cy = np.cos(half[..., 0]), np.cos(half[..., 1]), np.cos(half[..., 2])
    sr, sp, sy = np.sin(half[..., 0]), np.sin(half[..., 1]), np.sin(half[..., 2])
    quat = np.stack(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ],
        axis=-1,
    )
    # one hemisphere (w >= 0) so that consecutive frames do not flip sign
    return np.where(quat[..., :1] < 0.0, -quat, quat)


def rpy_rates_to_body_omega(rpy: np.ndarray, rpy_rate: np.ndarray) -> np.ndarray:
    """Body-frame angular velocity (..., 3), rad/s, from roll-pitch-yaw (..., 3) and their rates (..., 3)."""
    roll, pitch = rpy[..., 0], rpy[..., 1]
    dr, dp, dy = rpy_rate[..., 0], rpy_rate[..., 1], rpy_rate[..., 2]
    return np.stack(
        [
            dr - np.sin(pitch) * dy,
            np.cos(roll) * dp + np.sin(roll) * np.cos(pitch) * dy,
            -np.sin(roll) * dp + np.cos(roll) * np.cos(pitch) * dy,
        ],
        axis=-1,
    )


# ----------------------------------------------------------------------------------------------------------------
# one leg, base frame
# ----------------------------------------------------------------------------------------------------------------
def leg_fk(q_leg: np.ndarray, leg: int | np.ndarray) -> np.ndarray:
    """Foot position (..., 3), m, in the base frame from leg joint angles (..., 3) (hip, thigh, calf), rad. ``leg``:
    one leg index, or an int array (...) of one per row (several legs at once, each row as alone)."""
    q = np.asarray(q_leg, dtype=np.float64)
    q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
    x = -THIGH_LENGTH * np.sin(q2) - CALF_LENGTH * np.sin(q2 + q3)
    y = LEG_SIDE[leg] * THIGH_OFFSET_Y * np.ones_like(x)
    z = -THIGH_LENGTH * np.cos(q2) - CALF_LENGTH * np.cos(q2 + q3)
    c1, s1 = np.cos(q1), np.sin(q1)
    return HIPS[leg] + np.stack([x, c1 * y - s1 * z, s1 * y + c1 * z], axis=-1)


def leg_jacobian(q_leg: np.ndarray, leg: int | np.ndarray) -> np.ndarray:
    """Jacobian (..., 3, 3) d p_foot / d q of :func:`leg_fk` (base frame, m/rad); columns hip, thigh, calf. ``leg``:
    as :func:`leg_fk`'s."""
    q = np.asarray(q_leg, dtype=np.float64)
    q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
    c1, s1 = np.cos(q1), np.sin(q1)
    y = LEG_SIDE[leg] * THIGH_OFFSET_Y
    z = -THIGH_LENGTH * np.cos(q2) - CALF_LENGTH * np.cos(q2 + q3)
    dx2 = -THIGH_LENGTH * np.cos(q2) - CALF_LENGTH * np.cos(q2 + q3)
    dz2 = THIGH_LENGTH * np.sin(q2) + CALF_LENGTH * np.sin(q2 + q3)
    dx3 = -CALF_LENGTH * np.cos(q2 + q3)
    dz3 = CALF_LENGTH * np.sin(q2 + q3)
    jac = np.empty(np.shape(q1) + (3, 3))  # [..., row, column]
    jac[..., 0, 0], jac[..., 1, 0], jac[..., 2, 0] = 0.0, -s1 * y - c1 * z, c1 * y - s1 * z
    jac[..., 0, 1], jac[..., 1, 1], jac[..., 2, 1] = dx2, -s1 * dz2, c1 * dz2
    jac[..., 0, 2], jac[..., 1, 2], jac[..., 2, 2] = dx3, -s1 * dz3, c1 * dz3
    return jac


def leg_ik_angles(p_foot: np.ndarray, leg: int | np.ndarray) -> np.ndarray:
    """Leg joint angles (..., 3), rad, that put the foot at ``p_foot`` (..., 3) (base frame, m); knee backward.
    ``leg``: as :func:`leg_fk`'s. Unreachable targets are clamped (straight knee when too far, foot on the thigh
    axis when too close to the abduction axis), so the result is always finite (:func:`leg_ik` adds the error)."""
    p = np.asarray(p_foot, dtype=np.float64)
    rel = p - HIPS[leg]
    px, py, pz = rel[..., 0], rel[..., 1], rel[..., 2]
    side = LEG_SIDE[leg]
    # hip abduction: (py, pz) is (side*l1, z) rotated by q1 in the y-z plane, z < 0 (foot below the thigh axis)
    z = -np.sqrt(np.maximum(py * py + pz * pz - THIGH_OFFSET_Y**2, 0.0))
    q1 = np.arctan2(pz, py) - np.arctan2(z, side * THIGH_OFFSET_Y)
    q1 = (q1 + np.pi) % (2.0 * np.pi) - np.pi
    # knee from the thigh-foot distance (law of cosines), backward branch q3 < 0
    d2 = px * px + z * z
    cos3 = (d2 - THIGH_LENGTH**2 - CALF_LENGTH**2) / (2.0 * THIGH_LENGTH * CALF_LENGTH)
    q3 = -np.arccos(np.clip(cos3, -1.0, 1.0))
    # thigh: angle of (-x, -z) minus the angle of the knee triangle
    q2 = np.arctan2(-px, -z) - np.arctan2(CALF_LENGTH * np.sin(q3), THIGH_LENGTH + CALF_LENGTH * np.cos(q3))
    out = np.empty(q1.shape + (3,))
    out[..., 0], out[..., 1], out[..., 2] = q1, q2, q3
    return out


def leg_ik(p_foot: np.ndarray, leg: int | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`leg_ik_angles` and the error: ``(q_leg (..., 3), error (...))``, ``error`` the distance in m between
    ``leg_fk(q_leg)`` and the target (0 for reachable targets up to rounding)."""
    q_leg = leg_ik_angles(p_foot, leg)
    error = np.linalg.norm(leg_fk(q_leg, leg) - np.asarray(p_foot, dtype=np.float64), axis=-1)
    return q_leg, error


# ----------------------------------------------------------------------------------------------------------------
# whole robot, world frame
# ----------------------------------------------------------------------------------------------------------------
def feet_world_to_base(base_pos: np.ndarray, base_quat: np.ndarray, feet_world: np.ndarray) -> np.ndarray:
    """Foot positions (..., 4, 3) in the base frame from world positions (..., 4, 3); base pos (..., 3), quat (..., 4)
    (w, x, y, z)."""
    rot = quat_to_rotmat(base_quat)
    delta = np.asarray(feet_world, dtype=np.float64) - np.asarray(base_pos, dtype=np.float64)[..., None, :]
    return np.einsum("...ji,...lj->...li", rot, delta)


def forward_kinematics(base_pos: np.ndarray, base_quat: np.ndarray, joint_pos: np.ndarray) -> np.ndarray:
    """World foot positions (..., 4, 3), m, from base pos (..., 3), quat (..., 4) and joint positions (..., 12)."""
    q = np.asarray(joint_pos, dtype=np.float64)
    feet_base = np.stack([leg_fk(q[..., 3 * i : 3 * i + 3], i) for i in range(4)], axis=-2)
    rot = quat_to_rotmat(base_quat)
    return np.asarray(base_pos, dtype=np.float64)[..., None, :] + np.einsum("...ij,...lj->...li", rot, feet_base)


def inverse_kinematics(
    base_pos: np.ndarray, base_quat: np.ndarray, feet_world: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Joint positions (..., 12), rad, model order, placing the feet at ``feet_world`` (..., 4, 3) (m).

    Returns ``(joint_pos, error)``; ``error`` (..., 4) is the per-foot FK residual in m (see :func:`leg_ik`).
    """
    feet_base = feet_world_to_base(base_pos, base_quat, feet_world)
    sols = [leg_ik(feet_base[..., i, :], i) for i in range(4)]
    joint_pos = np.concatenate([s[0] for s in sols], axis=-1)
    error = np.stack([s[1] for s in sols], axis=-1)
    return joint_pos, error


def joint_velocities(
    joint_pos: np.ndarray,
    base_quat: np.ndarray,
    base_lin_vel_world: np.ndarray,
    base_ang_vel_body: np.ndarray,
    feet_world: np.ndarray,
    feet_vel_world: np.ndarray,
    base_pos: np.ndarray,
) -> np.ndarray:
    """Joint velocities (..., 12), rad/s: the time derivative of :func:`inverse_kinematics` along a trajectory.

    Differentiates the foot position in the base frame, p_b = R^T (p_foot - p_base), analytically,
    dp_b/dt = R^T (v_foot - v_base) - omega_b x p_b, and maps it through the inverse leg Jacobian.
    Inputs: joint_pos (..., 12) rad, base_quat (..., 4), base_lin_vel_world (..., 3) m/s, base_ang_vel_body
    (..., 3) rad/s, feet_world (..., 4, 3) m, feet_vel_world (..., 4, 3) m/s, base_pos (..., 3) m.
    """
    rot = quat_to_rotmat(base_quat)
    feet_b = feet_world_to_base(base_pos, base_quat, feet_world)
    dvel = np.asarray(feet_vel_world, dtype=np.float64) - np.asarray(base_lin_vel_world)[..., None, :]
    omega = np.broadcast_to(np.asarray(base_ang_vel_body)[..., None, :], feet_b.shape)
    dp_b = np.einsum("...ji,...lj->...li", rot, dvel) - np.cross(omega, feet_b)
    q = np.asarray(joint_pos, dtype=np.float64)
    qd = [np.linalg.solve(leg_jacobian(q[..., 3 * i : 3 * i + 3], i), dp_b[..., i, :, None])[..., 0] for i in range(4)]
    return np.concatenate(qd, axis=-1)


def joint_limit_margin(joint_pos: np.ndarray) -> np.ndarray:
    """Distance (..., 12), rad, of each joint to its nearer limit (``JOINT_LOWER``/``JOINT_UPPER``); < 0 = violated."""
    q = np.asarray(joint_pos, dtype=np.float64)
    return np.minimum(q - JOINT_LOWER, JOINT_UPPER - q)


def static_joint_torques(joint_pos: np.ndarray, base_quat: np.ndarray, grf_world: np.ndarray) -> np.ndarray:
    """Joint torques (..., 12), N m, that balance the ground reaction forces ``grf_world`` (..., 4, 3) (N, world
    frame, acting on the feet) through massless legs: tau_i = -J_i(q)^T R^T f_i. Joint pos (..., 12), quat (..., 4).
    """
    rot = quat_to_rotmat(base_quat)
    f_base = np.einsum("...ji,...lj->...li", rot, np.asarray(grf_world, dtype=np.float64))
    q = np.asarray(joint_pos, dtype=np.float64)
    tau = [
        -np.einsum("...ji,...j->...i", leg_jacobian(q[..., 3 * i : 3 * i + 3], i), f_base[..., i, :]) for i in range(4)
    ]
    return np.concatenate(tau, axis=-1)
