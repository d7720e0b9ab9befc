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
phases are ballistic: gravity only). Friction pyramid |f_x|, |f_y| <= mu f_z, 0 <= f_z <= ``max_normal_force``.

Feet: a stance foot stays at its foothold on the ground (foot-sphere centre at z = ``FOOT_RADIUS``); the
foothold (x, y) of each leg is a decision variable, successive footholds are one stride (speed x T) apart; a
swing foot follows a fixed smooth profile between footholds (minimum-jerk in x, a 16 s^2 (1-s)^2 bump of
``min(swing_height, swing_height_rate x swing duration)`` in z, zero velocity at lift-off and touch-down).
Kinematic reach at every node: the foot, in the base frame, within a box around its nominal position and within
the knee's reach of the thigh joint.
Periodicity: x(T) = x(0) shifted by speed x T in world x, which also fixes the average forward speed.

Cost (per-node means of squared, scaled terms): forces, force changes, base height error, roll/pitch/yaw,
angular velocity, velocity error to the command, foot offset from nominal. The initial guess is fixed (constant
speed, nominal height, weight shared among the loaded feet), perturbed by seeded noise, so a solve is
deterministic for a given seed. casadi is imported lazily (optional extra "motion").
"""

from __future__ import annotations

import time
from dataclasses import dataclass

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
from legged_gait.robots.go1 import FOOT_RADIUS, LEG_FRONT, LEG_SIDE, NOMINAL_JOINT_POS, THIGH_LENGTH, THIGH_OFFSET_Y

GRAVITY = 9.81  # m/s^2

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
    return float(mass), com, inertia


@dataclass(frozen=True)
class TOConfig:
    """Trajectory-optimization settings (SI units)."""

    node_dt: float = 0.01  # s, longest collocation interval; intervals per cycle are a multiple of 4 (see cycle_nodes)
    mu: float = 0.6  # friction coefficient of the linearized cone
    max_normal_force: float = 160.0  # N per foot
    swing_height: float = 0.06  # m, apex of the swing-foot bump above the stance height ...
    swing_height_rate: float = 0.5  # m/s, ... at most this times the swing duration (slows short swings' knees)
    base_height: float = 0.30  # m, target height of the trunk origin above the ground
    reach_box: tuple[float, float, float] = (0.15, 0.07, 0.07)  # m, half sizes around the nominal foot (base frame)
    max_extension: float = MAX_LEG_EXTENSION - 0.015  # m, thigh joint to foot distance, with a margin
    # cost weights (each term is a per-node mean of a squared, scaled quantity)
    w_force: float = 1.0  # (f / m g)^2
    w_force_rate: float = 1.0  # (delta f / m g)^2 between nodes
    w_height: float = 1.0  # (base height error / 0.02 m)^2
    w_attitude: float = 1.0  # (roll, pitch, yaw / 0.1 rad)^2
    w_omega: float = 0.1  # (omega / 1 rad/s)^2
    w_velocity: float = 0.1  # (v - v_cmd / 0.1 m/s)^2
    w_foot: float = 0.1  # (foot xy offset from nominal in the base frame / 0.05 m)^2
    init_noise: float = 1e-3  # scale of the seeded perturbation of the initial guess (m, rad, m/s, units of m g)
    max_iter: int = 1000
    tol: float = 1e-8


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


def swing_offsets(t: np.ndarray, params: np.ndarray, stride: float, swing_height: float) -> dict[str, np.ndarray]:
    """Foot motion relative to the leg's foothold at times ``t`` (...) s, per leg (..., 4).

    The foot of leg i is at (F_ix + ``dx``, F_iy, ``z``) with F_i the foothold of the stance during which the
    unwrapped leg phase f t + varphi_i lies in [0, phi_stance); the n-th later stance is n ``stride`` m further
    in x. Returns ``dx`` m,
    ``z`` m (world height of the foot centre), ``vx``, ``vz`` m/s and ``stance`` (bool).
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
    }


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

    @property
    def period(self) -> float:
        """Gait cycle duration T, s."""
        return 1.0 / float(self.params[4])

    @property
    def stride(self) -> float:
        """Forward displacement per cycle, m."""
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
        shift = np.zeros(12)
        shift[0] = self.stride
        state = np.concatenate([self.state, self.state[:1] + shift])
        state_dot = np.concatenate([self.state_dot, self.state_dot[:1]])
        forces = np.concatenate([self.forces, self.forces[:1]])
        cycle = np.floor(t / self.period + 1e-9)
        u = (t - cycle * self.period) / h
        k = np.clip(np.floor(u).astype(int), 0, nodes - 1)
        s = (u - k)[:, None]
        i, j = k, k + 1
        com, com_vel = _hermite5(
            state[i, 0:3], state[i, 3:6], state_dot[i, 3:6], state[j, 0:3], state[j, 3:6], state_dot[j, 3:6], s, h
        )
        com = com + (cycle * self.stride)[:, None] * np.array([1.0, 0.0, 0.0])
        rpy, rpy_rate = _hermite(state[i, 6:9], state_dot[i, 6:9], state[j, 6:9], state_dot[j, 6:9], s, h)
        omega = rpy_rates_to_body_omega(rpy, rpy_rate)
        quat = rpy_to_quat(rpy)
        rot = quat_to_rotmat(quat)
        base_pos = com - rot @ self.com_offset
        base_vel = com_vel - np.einsum("fij,fj->fi", rot, np.cross(omega, self.com_offset))
        off = swing_offsets(t, self.params, self.stride, swing_apex(self.params, self.config))
        feet = np.stack(
            [self.footholds[:, 0] + off["dx"], np.broadcast_to(self.footholds[:, 1], off["dx"].shape), off["z"]], -1
        )
        feet_vel = np.stack([off["vx"], np.zeros_like(off["vx"]), off["vz"]], axis=-1)
        grf = (1.0 - s)[:, :, None] * forces[k] + s[:, :, None] * forces[k + 1]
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


def _casadi():
    try:
        import casadi
    except ImportError as err:  # optional extra
        raise ImportError("trajectory optimization needs casadi: pip install 'legged_gait[motion]'") from err
    return casadi


def _rpy_rotation(ca, rpy):
    """Symbolic R = Rz(yaw) Ry(pitch) Rx(roll) (3, 3)."""
    cr, sr = ca.cos(rpy[0]), ca.sin(rpy[0])
    cp, sp = ca.cos(rpy[1]), ca.sin(rpy[1])
    cy, sy = ca.cos(rpy[2]), ca.sin(rpy[2])
    return ca.vertcat(
        ca.horzcat(cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
        ca.horzcat(sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
        ca.horzcat(-sp, cp * sr, cp * cr),
    )


def _dynamics_function(ca, mass: float, inertia: np.ndarray):
    """CasADi function xdot = F(x (12), forces (12, world N, leg-major), feet (12, world m))."""
    x = ca.SX.sym("x", 12)
    forces = ca.SX.sym("f", 12)
    feet = ca.SX.sym("p", 12)
    pos, vel, rpy, omega = x[0:3], x[3:6], x[6:9], x[9:12]
    rot = _rpy_rotation(ca, rpy)
    total_force = ca.DM.zeros(3)
    torque = ca.DM.zeros(3)
    for i in range(4):
        fi = forces[3 * i : 3 * i + 3]
        total_force = total_force + fi
        torque = torque + ca.cross(feet[3 * i : 3 * i + 3] - pos, fi)
    acc = total_force / mass + ca.DM([0.0, 0.0, -GRAVITY])
    roll, pitch = rpy[0], rpy[1]
    rpy_rate = ca.vertcat(
        omega[0] + ca.tan(pitch) * (ca.sin(roll) * omega[1] + ca.cos(roll) * omega[2]),
        ca.cos(roll) * omega[1] - ca.sin(roll) * omega[2],
        (ca.sin(roll) * omega[1] + ca.cos(roll) * omega[2]) / ca.cos(pitch),
    )
    inertia_dm = ca.DM(inertia)
    domega = ca.solve(inertia_dm, rot.T @ torque - ca.cross(omega, inertia_dm @ omega))
    return ca.Function("srb", [x, forces, feet], [ca.vertcat(vel, acc, rpy_rate, domega)])


def solve_gait(params: np.ndarray, speed: float, config: TOConfig | None = None, seed: int = 0) -> TOSolution:
    """Optimize one periodic cycle of the gait ``params`` (5,) = (phi_2, phi_3, phi_4, phi_stance, f [Hz]) at the
    average forward speed ``speed`` m/s. Deterministic for a given ``seed`` (perturbation of the initial guess)."""
    ca = _casadi()
    config = config or TOConfig()
    params = np.asarray(params, dtype=np.float64)
    nodes = cycle_nodes(params, config.node_dt)
    period = 1.0 / params[4]
    h = period / nodes
    stride = speed * period
    mass, com_offset, inertia = composite_rigid_body()
    weight = mass * GRAVITY
    dynamics = _dynamics_function(ca, mass, inertia)

    t_nodes = np.arange(nodes) * h
    off = swing_offsets(t_nodes, params, stride, swing_apex(params, config))  # (N, 4)
    loaded = force_nodes(params, nodes)  # (N, 4)
    feet_nom = nominal_feet(config.base_height)

    opti = ca.Opti()
    state = opti.variable(12, nodes)
    footholds = opti.variable(2, 4)
    n_loaded = int(loaded.sum())
    force_var = opti.variable(3, max(n_loaded, 1))  # units of m g
    index = -np.ones((nodes, 4), dtype=int)
    index[loaded] = np.arange(n_loaded)

    def force(k: int, i: int):
        return force_var[:, index[k, i]] * weight if index[k, i] >= 0 else ca.DM.zeros(3)

    def feet_at(k: int):
        return [ca.vertcat(footholds[0, i] + off["dx"][k, i], footholds[1, i], off["z"][k, i]) for i in range(4)]

    shift = ca.DM([stride, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0])
    xdot = [
        dynamics(state[:, k], ca.vertcat(*[force(k, i) for i in range(4)]), ca.vertcat(*feet_at(k)))
        for k in range(nodes)
    ]
    cost = 0
    for k in range(nodes):
        k1 = (k + 1) % nodes
        x_next = state[:, k1] + (shift if k1 == 0 else 0)
        opti.subject_to(x_next - state[:, k] == 0.5 * h * (xdot[k] + xdot[k1]))
        pos, vel, rpy, omega = state[0:3, k], state[3:6, k], state[6:9, k], state[9:12, k]
        rot = _rpy_rotation(ca, rpy)
        base_z = pos[2] - (rot @ ca.DM(com_offset))[2]
        feet = feet_at(k)
        for i in range(4):
            rel = rot.T @ (feet[i] - pos) + ca.DM(com_offset) - ca.DM(HIPS[i])  # foot w.r.t. hip, base frame
            box = ca.DM(list(config.reach_box))
            nominal = ca.DM(feet_nom[i] - HIPS[i])
            opti.subject_to(opti.bounded(nominal - box, rel, nominal + box))
            opti.subject_to(ca.sumsqr(rel) - THIGH_OFFSET_Y**2 <= config.max_extension**2)
            cost += config.w_foot * ca.sumsqr((rel[0:2] - nominal[0:2]) / 0.05)
            if index[k, i] >= 0:
                fk = force_var[:, index[k, i]]
                opti.subject_to(opti.bounded(0, fk[2], config.max_normal_force / weight))
                opti.subject_to(opti.bounded(-config.mu * fk[2], fk[0:2], config.mu * fk[2]))
                cost += config.w_force * ca.sumsqr(fk)
            df = force(k1, i) - force(k, i)
            cost += config.w_force_rate * ca.sumsqr(df / weight)
        cost += config.w_height * ((base_z - config.base_height) / 0.02) ** 2
        cost += config.w_attitude * ca.sumsqr(rpy / 0.1)
        cost += config.w_omega * ca.sumsqr(omega)
        cost += config.w_velocity * ca.sumsqr((vel - ca.DM([speed, 0.0, 0.0])) / 0.1)
    opti.subject_to(state[0, 0] == 0)  # gauge: x(0) = 0
    opti.subject_to(ca.sum2(state[1, :]) == 0)  # gauge: mean lateral position 0
    opti.minimize(cost / nodes)

    # fixed initial guess + seeded perturbation
    rng = np.random.default_rng(seed)
    x0 = np.zeros((12, nodes))
    x0[0] = speed * t_nodes
    x0[2] = config.base_height + com_offset[2]
    x0[3] = speed
    x0 += config.init_noise * rng.standard_normal(x0.shape)
    share = loaded / np.maximum(loaded.sum(axis=1, keepdims=True), 1)  # (N, 4) fraction of the weight
    f0 = np.zeros((3, max(n_loaded, 1)))
    f0[2, :n_loaded] = share[loaded]
    f0[2, :n_loaded] += config.init_noise * rng.standard_normal(n_loaded)
    mid_stance = (params[3] / 2 - np.concatenate([[0.0], params[:3]])) * period  # (4,) s, stance 0 mid time
    fh0 = np.stack([speed * mid_stance + feet_nom[:, 0] - com_offset[0], feet_nom[:, 1]])
    opti.set_initial(state, x0)
    opti.set_initial(force_var, f0)
    opti.set_initial(footholds, fh0 + config.init_noise * rng.standard_normal(fh0.shape))
    opti.solver(
        "ipopt",
        {"expand": True, "print_time": False, "error_on_fail": False},
        {"print_level": 0, "sb": "yes", "max_iter": config.max_iter, "tol": config.tol},
    )
    start = time.perf_counter()
    sol = opti.solve()
    solve_time = time.perf_counter() - start
    stats = sol.stats()

    g = np.atleast_1d(sol.value(opti.g))
    lbg, ubg = np.atleast_1d(sol.value(opti.lbg)), np.atleast_1d(sol.value(opti.ubg))
    violation = float(max(np.max(lbg - g, initial=0.0), np.max(g - ubg, initial=0.0)))
    x_val = np.asarray(sol.value(state)).reshape(12, nodes)
    fh_val = np.asarray(sol.value(footholds)).reshape(2, 4)
    fv_val = np.asarray(sol.value(force_var)).reshape(3, -1)
    forces = np.zeros((nodes, 4, 3))
    forces[loaded] = fv_val[:, :n_loaded].T * weight
    feet_val = np.stack([fh_val[0] + off["dx"], np.broadcast_to(fh_val[1], (nodes, 4)), off["z"]], axis=-1)
    state_dot = np.stack(
        [
            np.asarray(dynamics(x_val[:, k], forces[k].reshape(12), feet_val[k].reshape(12))).ravel()
            for k in range(nodes)
        ]
    )
    return TOSolution(
        params=params,
        speed=float(speed),
        config=config,
        state=x_val.T.copy(),
        state_dot=state_dot,
        forces=forces,
        footholds=fh_val.T.copy(),
        mass=mass,
        com_offset=com_offset,
        inertia=inertia,
        status=str(stats["return_status"]),
        success=bool(stats["success"]),
        iterations=int(stats["iter_count"]),
        cost=float(sol.value(opti.f)),
        max_violation=violation,
        solve_time=solve_time,
    )
