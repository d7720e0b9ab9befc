"""The CasADi side of the trajectory optimization (`trajopt.solve_gait`): the SRB dynamics as a CasADi function,
the collocation problem of one cycle and its IPOPT solve. Inputs are plain arrays (`CycleSchedule`: the contact
schedule, swing profiles and cycle map that ``trajopt`` computes); the problem, its cost and the constraints
are those of the ``trajopt`` module docstring. casadi is imported lazily (`load_casadi`; optional extra
"motion")."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from legged_gait.motion.kinematics import HIPS
from legged_gait.robots.go1 import THIGH_OFFSET_Y

if TYPE_CHECKING:
    from legged_gait.motion.trajopt import TOConfig

GRAVITY = 9.81  # m/s^2


def load_casadi():
    try:
        import casadi
    except ImportError as err:  # optional extra
        raise ImportError("trajectory optimization needs casadi: pip install 'legged_gait[motion]'") from err
    return casadi


def rpy_rotation(ca, rpy):
    """Symbolic R = Rz(yaw) Ry(pitch) Rx(roll) (3, 3)."""
    cr, sr = ca.cos(rpy[0]), ca.sin(rpy[0])
    cp, sp = ca.cos(rpy[1]), ca.sin(rpy[1])
    cy, sy = ca.cos(rpy[2]), ca.sin(rpy[2])
    return ca.vertcat(
        ca.horzcat(cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
        ca.horzcat(sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
        ca.horzcat(-sp, cp * sr, cp * cr),
    )


def dynamics_function(ca, mass: float, inertia: np.ndarray):
    """CasADi function xdot = F(x (12), forces (12, world N, leg-major), feet (12, world m))."""
    x = ca.SX.sym("x", 12)
    forces = ca.SX.sym("f", 12)
    feet = ca.SX.sym("p", 12)
    pos, vel, rpy, omega = x[0:3], x[3:6], x[6:9], x[9:12]
    rot = rpy_rotation(ca, rpy)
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


@dataclass
class CycleSchedule:
    """The fixed (numeric) part of one cycle's problem: N nodes of spacing ``h`` over the period, the command,
    the swing profiles, which (node, foot) carry a force, the nominal feet and the cycle map G."""

    nodes: int
    period: float  # s
    h: float  # s, node spacing
    command: tuple[float, float, float]  # (v_x, v_y, omega_z)
    t_nodes: np.ndarray  # (N,) s
    swing: dict[str, np.ndarray]  # `trajopt.swing_offsets` at the nodes ("n", "sigma", "z", "stance", ...)
    loaded: np.ndarray  # (N, 4) bool: the foot carries a force variable at the node
    feet_nom: np.ndarray  # (4, 3) nominal feet, base frame
    lin_a: np.ndarray  # (N, 4, 2, 2) swing foot xy = lin_a @ foothold + lin_b
    lin_b: np.ndarray  # (N, 4, 2)
    rot_cycle: np.ndarray  # (2, 2) G's rotation
    shift_cycle: np.ndarray  # (2,) G's translation
    turning: bool  # omega_z != 0 (G a rotation)


@dataclass
class BodyModel:
    """The single rigid body: mass (kg), COM offset (3,) in the base frame, inertia (3, 3), its weight (N) and the
    CasADi dynamics (`dynamics_function`)."""

    mass: float
    com_offset: np.ndarray
    inertia: np.ndarray
    weight: float
    dynamics: Any


@dataclass
class CycleProblem:
    """The collocation problem: ``opti`` and its decision variables; ``index[k, i]`` the column of ``force_var``
    of foot i at node k (-1: no force)."""

    opti: Any
    state: Any  # (12, N)
    footholds: Any  # (2, 4)
    force_var: Any  # (3, max(n_loaded, 1)), units of m g
    index: np.ndarray  # (N, 4)
    n_loaded: int


def build_problem(ca, cycle: CycleSchedule, body: BodyModel, config: TOConfig) -> CycleProblem:
    """Variables, the periodic trapezoidal collocation, reach, friction-cone and force-bound constraints
    (``min_normal_force`` <= f_z <= ``max_normal_force`` at the loaded nodes), the
    gauge and the cost (per-node mean) of the ``trajopt`` docstring, in one fixed order (the solve is
    deterministic)."""
    nodes, h, command, period = cycle.nodes, cycle.h, cycle.command, cycle.period
    weight, com_offset, dynamics = body.weight, body.com_offset, body.dynamics
    opti = ca.Opti()
    state = opti.variable(12, nodes)
    footholds = opti.variable(2, 4)
    n_loaded = int(cycle.loaded.sum())
    force_var = opti.variable(3, max(n_loaded, 1))  # units of m g
    index = -np.ones((nodes, 4), dtype=int)
    index[cycle.loaded] = np.arange(n_loaded)
    # least normal force (units of m g) at every loaded node: a loaded node lies inside its scheduled stance (both
    # intervals next to it); the touch-down / lift-off nodes carry no force variable and stay at 0
    f_min = config.min_normal_force / weight

    def force(k: int, i: int):
        return force_var[:, index[k, i]] * weight if index[k, i] >= 0 else ca.DM.zeros(3)

    def feet_at(k: int):
        return [
            ca.vertcat(ca.DM(cycle.lin_a[k, i]) @ footholds[:, i] + ca.DM(cycle.lin_b[k, i]), cycle.swing["z"][k, i])
            for i in range(4)
        ]

    def mapped_rate(xd):  # G applied to a symbolic state derivative (12,): velocity and acceleration rotated
        rot = ca.DM(cycle.rot_cycle)
        return ca.vertcat(rot @ xd[0:2], xd[2], rot @ xd[3:5], xd[5:12])

    def mapped(x):  # G applied to a symbolic state (12,)
        rot = ca.DM(cycle.rot_cycle)
        return ca.vertcat(
            rot @ x[0:2] + ca.DM(cycle.shift_cycle),
            x[2],
            rot @ x[3:5],
            x[5],
            x[6:8],
            x[8] + command[2] * period,
            x[9:12],
        )

    xdot = [
        dynamics(state[:, k], ca.vertcat(*[force(k, i) for i in range(4)]), ca.vertcat(*feet_at(k)))
        for k in range(nodes)
    ]
    cost = 0
    for k in range(nodes):
        k1 = (k + 1) % nodes
        x_next = mapped(state[:, 0]) if k1 == 0 else state[:, k1]
        xdot_next = mapped_rate(xdot[0]) if k1 == 0 else xdot[k1]
        opti.subject_to(x_next - state[:, k] == 0.5 * h * (xdot[k] + xdot_next))
        pos, vel, rpy, omega = state[0:3, k], state[3:6, k], state[6:9, k], state[9:12, k]
        rot = rpy_rotation(ca, rpy)
        base_z = pos[2] - (rot @ ca.DM(com_offset))[2]
        feet = feet_at(k)
        for i in range(4):
            rel = rot.T @ (feet[i] - pos) + ca.DM(com_offset) - ca.DM(HIPS[i])  # foot w.r.t. hip, base frame
            box = ca.DM(list(config.reach_box))
            nominal = ca.DM(cycle.feet_nom[i] - HIPS[i])
            opti.subject_to(opti.bounded(nominal - box, rel, nominal + box))
            opti.subject_to(ca.sumsqr(rel) - THIGH_OFFSET_Y**2 <= config.max_extension**2)
            cost += config.w_foot * ca.sumsqr((rel[0:2] - nominal[0:2]) / 0.05)
            if index[k, i] >= 0:
                fk = force_var[:, index[k, i]]
                opti.subject_to(opti.bounded(f_min, fk[2], config.max_normal_force / weight))
                opti.subject_to(opti.bounded(-config.mu * fk[2], fk[0:2], config.mu * fk[2]))
                cost += config.w_force * ca.sumsqr(fk)
            df = force(k1, i) - force(k, i)
            cost += config.w_force_rate * ca.sumsqr(df / weight)
        cost += config.w_height * ((base_z - config.base_height) / 0.02) ** 2
        cost += config.w_attitude * ca.sumsqr((rpy - ca.DM([0.0, 0.0, command[2] * cycle.t_nodes[k]])) / 0.1)
        cost += config.w_omega * ca.sumsqr(omega - ca.DM([0.0, 0.0, command[2]]))
        base_vel = rot.T @ vel - ca.cross(omega, ca.DM(com_offset))  # trunk-origin velocity, base frame
        cost += config.w_velocity * ca.sumsqr((base_vel - ca.DM([command[0], command[1], 0.0])) / 0.1)
    if not cycle.turning:  # G is a translation: fix the free one
        opti.subject_to(state[0, 0] == 0)  # gauge: x(0) = 0
        opti.subject_to(ca.sum2(state[1, :]) == 0)  # gauge: mean lateral position 0
    else:  # G is a rotation about a point: put the trunk origin on the commanded circle (exact average twist)
        opti.subject_to(state[0:2, 0] - (rpy_rotation(ca, state[6:9, 0]) @ ca.DM(com_offset))[0:2] == 0)
    opti.minimize(cost / nodes)
    return CycleProblem(opti, state, footholds, force_var, index, n_loaded)


def solve_problem(problem: CycleProblem, guess: tuple[np.ndarray, np.ndarray, np.ndarray], config: TOConfig):
    """IPOPT from the initial ``guess`` (state (12, N), forces (3, n), footholds (2, 4)); returns the solution (the
    last iterate if IPOPT gave up, e.g. infeasible), the solve time (s) and IPOPT's stats."""
    opti = problem.opti
    opti.set_initial(problem.state, guess[0])
    opti.set_initial(problem.force_var, guess[1])
    opti.set_initial(problem.footholds, guess[2])
    opti.solver(
        "ipopt",
        {"expand": True, "print_time": False, "error_on_fail": False},
        {"print_level": 0, "sb": "yes", "max_iter": config.max_iter, "tol": config.tol},
    )
    start = time.perf_counter()
    try:
        sol = opti.solve()
    except RuntimeError:  # IPOPT gave up (e.g. infeasible): keep the last iterate, success = False
        sol = opti.debug
    return sol, time.perf_counter() - start, opti.stats()
