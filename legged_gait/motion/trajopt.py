"""Direct-collocation trajectory optimization of one periodic Go1 gait cycle (CasADi + IPOPT).

Model: single rigid body (SRB) of the whole robot (mass and composite inertia of all links at the nominal
joint pose, :func:`composite_rigid_body`), state x = (COM position p (3) m, COM velocity v (3) m/s, roll-pitch-yaw
(3) rad, body-frame angular velocity omega (3) rad/s), inputs = ground reaction forces f_i (world frame, N) at the
four feet::

    dp/dt = v,   dv/dt = sum_i f_i / m + g,   d rpy/dt = E(rpy)^-1 omega,
    I domega/dt = R^T sum_i (p_foot_i - p) x f_i - omega x I omega.

Contact schedule: fixed by the gait parameters (phi_2, phi_3, phi_4, phi_stance, f) (phase convention of
``legged_gait.motion.dataset``). One cycle of period T = 1/f is split into N intervals (:func:`cycle_nodes`);
trapezoidal collocation, forces piecewise linear between nodes. A force is a decision variable only on nodes
whose two adjacent intervals lie inside the foot's stance, so forces are exactly zero in swing (and flight
phases are ballistic: gravity only). Friction pyramid |f_x|, |f_y| <= mu f_z,
``min_normal_force`` <= f_z <= ``max_normal_force`` at the loaded nodes (the touch-down and lift-off nodes of a
stance carry no force variable, so f_z ramps from and to 0 over their interval whatever the lower bound).

Command: a constant planar body twist (v_x, v_y [m/s] of the trunk origin in the base frame, yaw rate omega_z
[rad/s]). Its nominal base frame B(t) = (heading omega_z t, origin o(t) = int_0^t Rz(omega_z s) (v_x, v_y) ds)
gives the cycle map G(p) = Rz(omega_z T) p + o(T) (:func:`planar_pose`), a rigid motion of the ground plane
that takes the robot from one cycle to the next (SRB dynamics are invariant under it).

Feet: a stance foot stays at its foothold on the ground (foot-sphere centre at z = ``FOOT_RADIUS``); the
foothold (x, y) of each leg is a decision variable, the n-th later foothold is G^n of it; a swing foot follows a
fixed smooth profile between footholds (minimum-jerk along the straight line in xy, a 16 s^2 (1-s)^2 bump of
``min(swing_height, swing_height_rate x swing duration)`` in z, zero velocity at lift-off and touch-down).
Kinematic reach at every node: the foot, in the base frame, within a box around its nominal position and within
the knee's reach of the thigh joint.
Periodicity: x(T) = G x(0) (COM position mapped by G, velocity rotated, yaw + omega_z T, roll, pitch and body
angular velocity equal), which also fixes the average twist; for omega_z = 0 (G a translation) the gauge
COM x(0) = 0, mean COM y = 0 removes the free translation; for omega_z != 0 the trunk origin starts at the origin
(on the commanded circle about G's centre).

Cost (per-node means of squared, scaled terms): forces, force changes, base height error, roll/pitch and yaw
error to omega_z t, angular velocity error to (0, 0, omega_z), base-frame trunk velocity error to (v_x, v_y, 0),
foot offset from nominal. The initial guess is fixed (constant
speed, nominal height, weight shared among the loaded feet), perturbed by seeded noise, so a solve is
deterministic for a given seed. casadi is imported lazily (optional extra "motion").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any

import numpy as np

from legged_gait.motion.dataset import leg_phases
from legged_gait.motion.kinematics import (
    HIPS,
    MAX_LEG_EXTENSION,
    leg_fk,
    quat_to_rotmat,
    rpy_rates_to_body_omega,
    rpy_to_quat,
)
from legged_gait.motion.trajopt_nlp import (
    GRAVITY,
    BodyModel,
    CycleProblem,
    CycleSchedule,
    build_problem,
    dynamics_function,
    load_casadi,
    solve_problem,
)
from legged_gait.robots.go1 import FOOT_RADIUS, LEG_FRONT, LEG_SIDE, NOMINAL_JOINT_POS, THIGH_LENGTH, THIGH_OFFSET_Y
from legged_gait.utils.config import ConfigError, Ge, Gt, ensure_checked

# link inertial figures of shared/reference/unitree_go1.md (left-front leg; y mirrored for right legs)
TRUNK_MASS = 5.204
TRUNK_COM = np.array([0.0223, 0.002, -0.0005])
TRUNK_INERTIA_QUAT = np.array([-0.00342088, 0.705204, 0.000106698, 0.708996])
TRUNK_DIAG_INERTIA = np.array([0.0716565, 0.0630105, 0.0168101])
HIP_MASS, THIGH_MASS, CALF_MASS = 0.680, 1.009, 0.195862
HIP_DIAG_INERTIA = np.array([0.000734064, 0.000468438, 0.000398719])
THIGH_DIAG_INERTIA = np.array([0.00478717, 0.00460903, 0.000709268])
CALF_DIAG_INERTIA = np.array([0.00149767, 0.00148468, 3.58427e-05])


def _rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def composite_rigid_body(joint_pos: np.ndarray = NOMINAL_JOINT_POS) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass (kg), COM offset (3,) m in the base frame and inertia (3, 3) kg m^2 about the COM (base axes) of the
    whole robot frozen at ``joint_pos`` (12,) rad, from the link figures of the Go1 reference."""
    bodies = [(TRUNK_MASS, TRUNK_COM, quat_to_rotmat(TRUNK_INERTIA_QUAT), TRUNK_DIAG_INERTIA)]
    for leg in range(4):
        side, front = LEG_SIDE[leg], LEG_FRONT[leg]
        q1, q2, q3 = joint_pos[3 * leg : 3 * leg + 3]
        rot_hip = _rot_x(q1)
        rot_thigh = rot_hip @ _rot_y(q2)
        rot_calf = rot_thigh @ _rot_y(q3)
        pos_thigh = HIPS[leg] + rot_hip @ np.array([0.0, side * THIGH_OFFSET_Y, 0.0])
        pos_calf = pos_thigh + rot_thigh @ np.array([0.0, 0.0, -THIGH_LENGTH])
        hip_com = HIPS[leg] + rot_hip @ np.array([-front * 0.0049166, -side * 0.00762615, -8.865e-05])
        thigh_com = pos_thigh + rot_thigh @ np.array([-0.00304722, -side * 0.019315, -0.0305004])
        calf_com = pos_calf + rot_calf @ np.array([0.00429862, side * 0.000976676, -0.146197])
        bodies += [
            (HIP_MASS, hip_com, rot_hip, HIP_DIAG_INERTIA),
            (THIGH_MASS, thigh_com, rot_thigh, THIGH_DIAG_INERTIA),
            (CALF_MASS, calf_com, rot_calf, CALF_DIAG_INERTIA),
        ]
    mass = sum(b[0] for b in bodies)
    com = sum(b[0] * b[1] for b in bodies) / mass
    inertia = np.zeros((3, 3))
    for m, c, rot, diag in bodies:
        r = c - com
        inertia += rot @ np.diag(diag) @ rot.T + m * (r @ r * np.eye(3) - np.outer(r, r))
    return float(mass), np.asarray(com), inertia


@dataclass(frozen=True)
class TOConfig:
    """Trajectory-optimization settings (SI units)."""

    # s, longest collocation interval; intervals per cycle are a multiple of 4 (see cycle_nodes)
    node_dt: Annotated[float, Gt(0)] = 0.01
    mu: Annotated[float, Gt(0)] = 0.6  # friction coefficient of the linearized cone
    max_normal_force: Annotated[float, Gt(0)] = 160.0  # N per foot
    # N, least normal force of a foot at every loaded node of its scheduled stance (the touch-down and lift-off
    # nodes carry none, so the force still ramps from and to 0 over one interval); 0: no bound (the committed
    # source clips). Keeps the stance feet pressed to the end of their stance (see docs/motion/fidelity_sample.md)
    min_normal_force: Annotated[float, Ge(0)] = 0.0
    swing_height: Annotated[float, Ge(0)] = 0.06  # m, apex of the swing-foot bump above the stance height ...
    # m/s, ... at most this times the swing duration (slows short swings' knees)
    swing_height_rate: Annotated[float, Ge(0)] = 0.5
    base_height: Annotated[float, Gt(0)] = 0.30  # m, target height of the trunk origin above the ground
    # m, half sizes around the nominal foot (base frame)
    reach_box: Annotated[tuple[float, float, float], Ge(0)] = (0.15, 0.07, 0.07)
    max_extension: Annotated[float, Gt(0)] = MAX_LEG_EXTENSION - 0.015  # m, thigh joint to foot distance, with a margin
    # cost weights (each term is a per-node mean of a squared, scaled quantity)
    w_force: Annotated[float, Ge(0)] = 1.0  # (f / m g)^2
    w_force_rate: Annotated[float, Ge(0)] = 1.0  # (delta f / m g)^2 between nodes
    w_height: Annotated[float, Ge(0)] = 1.0  # (base height error / 0.02 m)^2
    w_attitude: Annotated[float, Ge(0)] = 1.0  # (roll, pitch, yaw / 0.1 rad)^2
    w_omega: Annotated[float, Ge(0)] = 0.1  # (omega / 1 rad/s)^2
    w_velocity: Annotated[float, Ge(0)] = 0.1  # (v - v_cmd / 0.1 m/s)^2
    w_foot: Annotated[float, Ge(0)] = 0.1  # (foot xy offset from nominal in the base frame / 0.05 m)^2
    # scale of the seeded perturbation of the initial guess (m, rad, m/s, units of m g)
    init_noise: Annotated[float, Ge(0)] = 1e-3
    max_iter: Annotated[int, Ge(1)] = 1000
    tol: Annotated[float, Gt(0)] = 1e-8

    def validate(self) -> None:
        """Cross-field checks: the normal-force bounds are ordered."""
        if self.min_normal_force >= self.max_normal_force:
            raise ConfigError(
                f"min_normal_force: {self.min_normal_force!r} is not allowed; must be < max_normal_force"
                f" ({self.max_normal_force!r})"
            )


def cycle_nodes(params: np.ndarray, node_dt: float) -> int:
    """Collocation intervals N per cycle: the smallest multiple of 4 with T / N <= ``node_dt`` s (a multiple of 4
    puts every contact switch of the paper's gaits on a node)."""
    return 4 * int(np.ceil(1.0 / (float(params[4]) * node_dt * 4) - 1e-9))


def swing_apex(params: np.ndarray, config: TOConfig) -> float:
    """Swing-foot apex height above the stance height, m, for gait ``params`` (5,)."""
    swing_duration = (1.0 - float(params[3])) / float(params[4])
    return min(config.swing_height, config.swing_height_rate * swing_duration)


def nominal_feet(base_height: float) -> np.ndarray:
    """(4, 3) nominal foot positions in the base frame: xy of the nominal joint pose, z for ``base_height`` m."""
    feet = np.stack([leg_fk(NOMINAL_JOINT_POS[3 * i : 3 * i + 3], i) for i in range(4)])
    feet[:, 2] = FOOT_RADIUS - base_height
    return feet


def planar_pose(t: np.ndarray, command: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """Nominal base frame at times ``t`` (...) s under the constant body twist ``command`` = (v_x, v_y, omega_z)
    (m/s, m/s, rad/s), starting at the origin with heading 0: returns origin (..., 2) m and heading (...) rad."""
    vx, vy, wz = (float(c) for c in command)
    t = np.asarray(t, dtype=np.float64)
    psi = wz * t
    if abs(wz) < 1e-12:
        return np.stack([vx * t, vy * t], axis=-1), psi
    sin, one_minus_cos = np.sin(psi), 1.0 - np.cos(psi)
    return np.stack([(sin * vx - one_minus_cos * vy) / wz, (one_minus_cos * vx + sin * vy) / wz], axis=-1), psi


def _rot2(psi: np.ndarray) -> np.ndarray:
    """(..., 2, 2) planar rotations by ``psi`` (...) rad."""
    c, s = np.cos(psi), np.sin(psi)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


def foothold_maps(n: np.ndarray, period: float, command: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """G^n of the cycle map (see module docstring) for integer arrays ``n`` (...): rotation (..., 2, 2) and
    translation (..., 2), so the n-th foothold after F is rot @ F + shift."""
    origin, psi = planar_pose(np.asarray(n, dtype=np.float64) * period, command)
    return _rot2(psi), origin


def swing_offsets(t: np.ndarray, params: np.ndarray, stride: float, swing_height: float) -> dict[str, np.ndarray]:
    """Foot motion relative to the leg's foothold at times ``t`` (...) s, per leg (..., 4).

    The foot of leg i is at (F_ix + ``dx``, F_iy, ``z``) with F_i the foothold of the stance during which the
    unwrapped leg phase f t + varphi_i lies in [0, phi_stance); the n-th later stance is n ``stride`` m further
    in x (straight-ahead motion; :func:`feet_positions` applies the general cycle map). Returns ``dx`` m,
    ``z`` m (world height of the foot centre), ``vx``, ``vz`` m/s, ``stance`` (bool), the stance index ``n``,
    the swing progress ``sigma`` in [0, 1] (0 in stance) and its time derivative ``dsigma`` 1/s.
    """
    params = np.asarray(params, dtype=np.float64)
    offsets = np.concatenate([[0.0], params[:3]])
    stance_ratio, freq = params[3], params[4]
    total = np.asarray(t, dtype=np.float64)[..., None] * freq + offsets
    n = np.floor(total)
    stance = (total - n) < stance_ratio
    s = np.where(stance, 0.0, (total - n - stance_ratio) / (1.0 - stance_ratio))
    rate = freq / (1.0 - stance_ratio)  # ds/dt, 1/s
    sigma = s**3 * (10.0 - 15.0 * s + 6.0 * s**2)
    dsigma = 30.0 * s**2 * (1.0 - s) ** 2
    bump = 16.0 * s**2 * (1.0 - s) ** 2
    dbump = 32.0 * s * (1.0 - s) * (1.0 - 2.0 * s)
    return {
        "dx": stride * (n + sigma),
        "z": FOOT_RADIUS + swing_height * bump,
        "vx": stride * dsigma * rate,
        "vz": swing_height * dbump * rate,
        "stance": stance,
        "n": n.astype(np.int64),
        "sigma": sigma,
        "dsigma": dsigma * rate,
    }


def feet_positions(
    footholds: np.ndarray, off: dict[str, np.ndarray], period: float, command: tuple[float, float, float]
) -> tuple[np.ndarray, np.ndarray]:
    """World foot positions and velocities (..., 4, 3) from the stance-0 ``footholds`` (4, 2) and
    :func:`swing_offsets` ``off``: a foot of stance index n sits on G^n F, and swings from G^n F to G^{n+1} F."""
    rot0, shift0 = foothold_maps(off["n"], period, command)
    rot1, shift1 = foothold_maps(off["n"] + 1, period, command)
    start = np.einsum("...ij,...j->...i", rot0, np.broadcast_to(footholds, rot0.shape[:-1])) + shift0
    end = np.einsum("...ij,...j->...i", rot1, np.broadcast_to(footholds, rot1.shape[:-1])) + shift1
    sigma = off["sigma"][..., None]
    xy = (1.0 - sigma) * start + sigma * end
    vxy = off["dsigma"][..., None] * (end - start)
    feet = np.concatenate([xy, off["z"][..., None]], axis=-1)
    feet_vel = np.concatenate([vxy, off["vz"][..., None]], axis=-1)
    return feet, feet_vel


def force_nodes(params: np.ndarray, nodes: int) -> np.ndarray:
    """(nodes, 4) bool: True where node k of one cycle may carry a force, i.e. both intervals next to it lie
    inside one stance of the leg (so piecewise-linear forces vanish throughout swing)."""
    params = np.asarray(params, dtype=np.float64)
    span = 2.0 / nodes  # phase covered by the two intervals
    start = leg_phases((np.arange(nodes) - 1.0) / (nodes * params[4]), params)  # phase at t_k - h
    start = np.where(start > 1.0 - 1e-9, start - 1.0, start)
    return start + span <= params[3] + 1e-9


def _hermite(p0, d0, p1, d1, s, h):
    """Cubic Hermite value and derivative on [0, 1] (s (..., 1)), node values p and time derivatives d, step h s."""
    h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
    g00, g10, g01, g11 = 6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1, -6 * s**2 + 6 * s, 3 * s**2 - 2 * s
    value = h00 * p0 + h10 * h * d0 + h01 * p1 + h11 * h * d1
    deriv = (g00 * p0 + g10 * h * d0 + g01 * p1 + g11 * h * d1) / h
    return value, deriv


def _hermite5(p0, v0, a0, p1, v1, a1, s, h):
    """Quintic Hermite value and derivative on [0, 1] (s (..., 1)) through node values p, velocities v and
    accelerations a (time derivatives), step h s; C2 across nodes, exact for polynomials up to degree 5."""
    s2, s3, s4, s5 = s**2, s**3, s**4, s**5
    basis = (
        1 - 10 * s3 + 15 * s4 - 6 * s5,
        h * (s - 6 * s3 + 8 * s4 - 3 * s5),
        h**2 * (s2 - 3 * s3 + 3 * s4 - s5) / 2,
        h**2 * (s3 - 2 * s4 + s5) / 2,
        h * (-4 * s3 + 7 * s4 - 3 * s5),
        10 * s3 - 15 * s4 + 6 * s5,
    )
    dbasis = (
        -30 * s2 + 60 * s3 - 30 * s4,
        h * (1 - 18 * s2 + 32 * s3 - 15 * s4),
        h**2 * (2 * s - 9 * s2 + 12 * s3 - 5 * s4) / 2,
        h**2 * (3 * s2 - 8 * s3 + 5 * s4) / 2,
        h * (-12 * s2 + 28 * s3 - 15 * s4),
        30 * s2 - 60 * s3 + 30 * s4,
    )
    coeffs = (p0, v0, a0, a1, v1, p1)
    value = sum(b * c for b, c in zip(basis, coeffs))
    deriv = sum(b * c for b, c in zip(dbasis, coeffs)) / h
    return value, deriv


def _rot3(rot2: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotations about z from planar rotations (..., 2, 2)."""
    out = np.zeros(rot2.shape[:-2] + (3, 3))
    out[..., :2, :2] = rot2
    out[..., 2, 2] = 1.0
    return out


def _map_state(x: np.ndarray, rot2: np.ndarray, shift2: np.ndarray, dyaw: float) -> np.ndarray:
    """Apply the planar rigid motion (rot2 (2, 2), shift2 (2,), yaw increment ``dyaw``) to SRB states (or their
    time derivatives, with zero shift and yaw increment) (K, 12): position and velocity rotated (+ shift), yaw
    shifted, roll, pitch and body angular velocity unchanged."""
    out = np.array(x, dtype=np.float64, copy=True)
    out[:, 0:2] = x[:, 0:2] @ rot2.T + shift2
    out[:, 3:5] = x[:, 3:5] @ rot2.T
    out[:, 8] = x[:, 8] + dyaw
    return out


@dataclass
class TOSolution:
    """Solved periodic cycle. Node arrays cover one cycle, node k at t = k T / N (k = 0..N-1)."""

    params: np.ndarray  # (5,) gait parameters
    speed: float  # m/s
    config: TOConfig
    state: np.ndarray  # (N, 12) COM pos, COM vel, rpy, body omega
    state_dot: np.ndarray  # (N, 12) time derivative of the state from the dynamics
    forces: np.ndarray  # (N, 4, 3) N, world frame
    footholds: np.ndarray  # (4, 2) m, world xy of each leg's stance at phase [0, phi_stance)
    mass: float
    com_offset: np.ndarray  # (3,) m, COM in the base frame
    inertia: np.ndarray  # (3, 3) kg m^2
    status: str
    success: bool
    iterations: int
    cost: float
    max_violation: float
    solve_time: float  # s
    lateral: float = 0.0  # v_y command, m/s (base frame)
    yaw_rate: float = 0.0  # omega_z command, rad/s

    @property
    def command(self) -> tuple[float, float, float]:
        """(v_x, v_y, omega_z) body twist command (m/s, m/s, rad/s)."""
        return (float(self.speed), float(self.lateral), float(self.yaw_rate))

    @property
    def period(self) -> float:
        """Gait cycle duration T, s."""
        return 1.0 / float(self.params[4])

    @property
    def stride(self) -> float:
        """Forward displacement per cycle, m (v_x T; the cycle map is :func:`foothold_maps`)."""
        return self.speed * self.period

    def sample(self, times: np.ndarray) -> dict[str, np.ndarray]:
        """Evaluate the (tiled) trajectory at ``times`` (F,) s (any t >= 0).

        COM: quintic Hermite between nodes through the node positions, velocities and dynamics accelerations
        (C2, exact for ballistic flight); attitude: cubic Hermite through roll-pitch-yaw and their rates;
        forces linear between nodes (as in the collocation); feet from the schedule.
        Returns ``base_pos`` (F, 3), ``base_quat`` (F, 4), ``base_lin_vel`` (F, 3) world frame,
        ``base_ang_vel`` (F, 3) body frame, ``rpy`` (F, 3), ``com_pos`` (F, 3), ``com_vel`` (F, 3),
        ``feet`` (F, 4, 3), ``feet_vel`` (F, 4, 3), ``grf`` (F, 4, 3) N, ``stance`` (F, 4) bool.
        """
        t = np.asarray(times, dtype=np.float64)
        nodes = self.state.shape[0]
        h = self.period / nodes
        rot1, shift1 = foothold_maps(np.array(1), self.period, self.command)
        state = np.concatenate([self.state, _map_state(self.state[:1], rot1, shift1, self.yaw_rate * self.period)])
        state_dot = np.concatenate([self.state_dot, _map_state(self.state_dot[:1], rot1, 0.0 * shift1, 0.0)])
        forces = np.concatenate([self.forces, self.forces[:1] @ _rot3(rot1).T])
        cycle = np.floor(t / self.period + 1e-9)
        u = (t - cycle * self.period) / h
        k = np.clip(np.floor(u).astype(int), 0, nodes - 1)
        s = (u - k)[:, None]
        i, j = k, k + 1
        com, com_vel = _hermite5(
            state[i, 0:3], state[i, 3:6], state_dot[i, 3:6], state[j, 0:3], state[j, 3:6], state_dot[j, 3:6], s, h
        )
        rpy, rpy_rate = _hermite(state[i, 6:9], state_dot[i, 6:9], state[j, 6:9], state_dot[j, 6:9], s, h)
        grf = (1.0 - s)[:, :, None] * forces[k] + s[:, :, None] * forces[k + 1]
        # map the in-cycle values to cycle c by G^c
        rot_c, shift_c = foothold_maps(cycle.astype(np.int64), self.period, self.command)
        rot_c3 = _rot3(rot_c)
        com = np.einsum("fij,fj->fi", rot_c3, com) + np.concatenate([shift_c, np.zeros((len(t), 1))], axis=-1)
        com_vel = np.einsum("fij,fj->fi", rot_c3, com_vel)
        rpy = rpy + (cycle * self.yaw_rate * self.period)[:, None] * np.array([0.0, 0.0, 1.0])
        grf = np.einsum("fij,flj->fli", rot_c3, grf)
        omega = rpy_rates_to_body_omega(rpy, rpy_rate)
        quat = rpy_to_quat(rpy)
        rot = quat_to_rotmat(quat)
        base_pos = com - rot @ self.com_offset
        base_vel = com_vel - np.einsum("fij,fj->fi", rot, np.cross(omega, self.com_offset))
        off = swing_offsets(t, self.params, self.stride, swing_apex(self.params, self.config))
        feet, feet_vel = feet_positions(self.footholds, off, self.period, self.command)
        return {
            "base_pos": base_pos,
            "base_quat": quat,
            "base_lin_vel": base_vel,
            "base_ang_vel": omega,
            "rpy": rpy,
            "com_pos": com,
            "com_vel": com_vel,
            "feet": feet,
            "feet_vel": feet_vel,
            "grf": grf,
            "stance": off["stance"],
        }


def _schedule(params: np.ndarray, command: tuple[float, float, float], config: TOConfig) -> CycleSchedule:
    """The fixed part of the cycle's problem: nodes, swing profiles, loaded (node, foot) pairs, the linear map from
    the footholds to the swing feet and the cycle map G."""
    nodes = cycle_nodes(params, config.node_dt)
    period = 1.0 / params[4]
    h = period / nodes
    t_nodes = np.arange(nodes) * h
    off = swing_offsets(t_nodes, params, command[0] * period, swing_apex(params, config))  # (N, 4)
    # swing foot xy = A F + b (F the stance-0 foothold): A, b from G^n, G^(n+1) of the cycle map
    rot_n, shift_n = foothold_maps(off["n"], period, command)
    rot_n1, shift_n1 = foothold_maps(off["n"] + 1, period, command)
    sig = off["sigma"][..., None]
    rot_cycle, shift_cycle = foothold_maps(np.array(1), period, command)
    return CycleSchedule(
        nodes=nodes,
        period=period,
        h=h,
        command=command,
        t_nodes=t_nodes,
        swing=off,
        loaded=force_nodes(params, nodes),  # (N, 4)
        feet_nom=nominal_feet(config.base_height),
        lin_a=(1.0 - sig[..., None]) * rot_n + sig[..., None] * rot_n1,  # (N, 4, 2, 2)
        lin_b=(1.0 - sig) * shift_n + sig * shift_n1,  # (N, 4, 2)
        rot_cycle=rot_cycle,
        shift_cycle=shift_cycle,
        turning=abs(command[2]) > 1e-12,
    )


def _initial_guess(
    params: np.ndarray, cycle: CycleSchedule, com_offset: np.ndarray, config: TOConfig, seed: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The fixed initial guess (constant twist at the nominal height, the weight shared among the loaded feet,
    footholds under the nominal feet at mid-stance) plus the seeded perturbation: state (12, N), forces (3, n) in
    units of m g, footholds (2, 4)."""
    command, nodes, turning, loaded = cycle.command, cycle.nodes, cycle.turning, cycle.loaded
    n_loaded = int(loaded.sum())
    rng = np.random.default_rng(seed)
    x0 = np.zeros((12, nodes))
    origin, heading = planar_pose(cycle.t_nodes, command)
    rot_t = _rot2(heading)  # (N, 2, 2)
    base0 = origin - (0.0 if turning else com_offset[:2])  # nominal trunk origin (COM at the origin if straight)
    x0[0:2] = (base0 + rot_t @ com_offset[:2]).T
    x0[2] = config.base_height + com_offset[2]
    x0[3:5] = (rot_t @ np.array(command[:2])).T
    x0[8] = heading
    x0[11] = command[2]
    x0 += config.init_noise * rng.standard_normal(x0.shape)
    share = loaded / np.maximum(loaded.sum(axis=1, keepdims=True), 1)  # (N, 4) fraction of the weight
    f0 = np.zeros((3, max(n_loaded, 1)))
    f0[2, :n_loaded] = share[loaded]
    f0[2, :n_loaded] += config.init_noise * rng.standard_normal(n_loaded)
    mid_stance = (params[3] / 2 - np.concatenate([[0.0], params[:3]])) * cycle.period  # (4,) s, stance 0 mid time
    origin_m, heading_m = planar_pose(mid_stance, command)
    base_m = origin_m - (0.0 if turning else com_offset[:2])
    fh0 = (base_m + np.einsum("lij,lj->li", _rot2(heading_m), cycle.feet_nom[:, :2])).T  # (2, 4)
    return x0, f0, fh0 + config.init_noise * rng.standard_normal(fh0.shape)


def solve_gait(
    params: np.ndarray,
    speed: float,
    config: TOConfig | None = None,
    seed: int = 0,
    lateral: float = 0.0,
    yaw_rate: float = 0.0,
) -> TOSolution:
    """Optimize one periodic cycle of the gait ``params`` (5,) = (phi_2, phi_3, phi_4, phi_stance, f [Hz]) under
    the body twist command (``speed`` = v_x, ``lateral`` = v_y m/s, ``yaw_rate`` = omega_z rad/s; trunk origin,
    base frame) at the base height ``config.base_height``. Deterministic for a given ``seed`` (perturbation of the
    initial guess). Steps: the schedule (`_schedule`), the problem (`trajopt_nlp.build_problem`), the initial
    guess (`_initial_guess`), IPOPT (`trajopt_nlp.solve_problem`), the solution read back (`_solution`)."""
    ca = load_casadi()
    config = ensure_checked(config or TOConfig())
    params = np.asarray(params, dtype=np.float64)
    command = (float(speed), float(lateral), float(yaw_rate))
    mass, com_offset, inertia = composite_rigid_body()
    body = BodyModel(mass, com_offset, inertia, mass * GRAVITY, dynamics_function(ca, mass, inertia))
    cycle = _schedule(params, command, config)
    problem = build_problem(ca, cycle, body, config)
    guess = _initial_guess(params, cycle, com_offset, config, seed)
    sol, solve_time, stats = solve_problem(problem, guess, config)
    return _solution(params, config, cycle, body, problem, sol, solve_time, stats)


def _solution(
    params: np.ndarray,
    config: TOConfig,
    cycle: CycleSchedule,
    body: BodyModel,
    problem: CycleProblem,
    sol: Any,
    solve_time: float,
    stats: dict[str, Any],
) -> TOSolution:
    """The `TOSolution` of a solve: node states, forces (N), footholds, the dynamics' state derivative along the
    solution, the largest constraint violation and IPOPT's figures."""
    opti, nodes, command = problem.opti, cycle.nodes, cycle.command
    g = np.atleast_1d(sol.value(opti.g))
    lbg, ubg = np.atleast_1d(sol.value(opti.lbg)), np.atleast_1d(sol.value(opti.ubg))
    violation = float(max(np.max(lbg - g, initial=0.0), np.max(g - ubg, initial=0.0)))
    x_val = np.asarray(sol.value(problem.state)).reshape(12, nodes)
    fh_val = np.asarray(sol.value(problem.footholds)).reshape(2, 4)
    fv_val = np.asarray(sol.value(problem.force_var)).reshape(3, -1)
    forces = np.zeros((nodes, 4, 3))
    forces[cycle.loaded] = fv_val[:, : problem.n_loaded].T * body.weight
    feet_val, _ = feet_positions(fh_val.T, cycle.swing, cycle.period, command)
    state_dot = np.stack(
        [
            np.asarray(body.dynamics(x_val[:, k], forces[k].reshape(12), feet_val[k].reshape(12))).ravel()
            for k in range(nodes)
        ]
    )
    return TOSolution(
        params=params,
        speed=command[0],
        config=config,
        state=x_val.T.copy(),
        state_dot=state_dot,
        forces=forces,
        footholds=fh_val.T.copy(),
        mass=body.mass,
        com_offset=body.com_offset,
        inertia=body.inertia,
        status=str(stats["return_status"]),
        success=bool(stats["success"]),
        iterations=int(stats["iter_count"]),
        cost=float(sol.value(opti.f)),
        max_violation=violation,
        solve_time=solve_time,
        lateral=command[1],
        yaw_rate=command[2],
    )
