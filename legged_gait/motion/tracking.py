"""Track CAMP reference clips with the simulated Go1 and record what the robot really does.

The trajectory-optimization clips (``legged_gait.motion.trajopt``: a single rigid body with massless legs) are
not states the PD-actuated multibody necessarily reaches. :func:`track_clip` drives the project's MuJoCo model
(``resources/robots/go1/go1.xml`` on a flat floor, 200 Hz physics) *only* through what a policy can do: a PD
target per joint, held for one policy step (50 Hz, decimation 4), inside the policy's action band
``target = NOMINAL_JOINT_POS + ACTION_SCALE * a`` with ``|a| <= TrackingCfg.action_bound`` (the env's
``_pre_physics`` mapping, then the actuators' ctrlrange, Kp 20 / Kd 0.5 and torque limits of the model).
The recorded states are those of the unassisted robot; a clip is kept only if they follow its reference
within :class:`TrackingCfg`'s tolerances (:func:`tracking_problems`).

Controller (a state feedback at 50 Hz, so "a policy could do it"; the reference is the clip, periodic over its
2 s, its world pose continued by the clip's cycle map):

* feed-forward: whole-body inverse dynamics of the reference (MuJoCo ``mj_inverse`` without contacts, with
  the legs' real masses and the rotors' armature) gives per frame the joint torques ``tau_free`` and the base
  wrench ``w_ff`` the ground must supply; at every step it is distributed (damped least squares, friction
  pyramid) over the supporting feet, those on the ground that are scheduled in stance or touched down early
  (after ``early_touchdown`` of their swing), and enters the joints as ``-J^T f``;
* base feedback: a PD wrench on the whole-body COM position / velocity and the trunk attitude / angular velocity
  errors to the reference (composite inertia of ``trajopt.composite_rigid_body``), added to ``w_ff`` before the
  distribution;
* stance legs: joint targets by inverse kinematics that put the base at its reference height and attitude over
  the foot *where it stands* (no target that asks a planted foot to slide); swing legs: the reference foot path
  in the base frame plus a capture-point step correction ``raibert_gain (v - v_ref) + step_position_gain
  (p - p_ref)`` of the COM, growing over the swing;
* contact-phase-aware options (``TrackingCfg``, off by default, issue 31): ``min_stance_force`` presses every
  supporting foot with at least that force; ``swing_world_height`` flies a swing foot at the reference's height
  above the ground through the trunk's actual pose, ``landing_depth`` lowers its target over the last
  ``landing_window`` of the swing (the soft PD's lag still lands it on time);
* a torque ``tau`` is turned into a PD target as ``q_target = q_des + (tau + Kd qd_des) / Kp`` with ``q_des``,
  ``qd_des`` taken half a policy step ahead (the target is held for the step), then clipped to the band (and
  ``target_limit_margin`` inside the joint range).

The closed loop is sensitive to its settings; `tracking_dataset.track_dataset` tries a clip with the settings of
``TRACKING_VARIANTS``, then with seeded random ones (``random_variant``), and keeps the first recording that passes
(the metrics and checks of a recording, and the shipped dataset: `legged_gait.motion.tracking_dataset`).
The reference's base-frame velocity is shifted so that its mean is the clip's command
(``ClipReference.velocity_offset``): the recording moves at the command, which the dataset's speed check asks.

No external force acts on the robot at any time: the recorded states are what the PD robot does under targets a
policy could send.

Run: ``lead_in_s`` (whole gait cycles, so the recorded window starts at phase 0 of the clip) from the clip's
first frame, then ``record_s`` = 2 s recorded at 50 Hz (101 frames).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from typing import Annotated, Any, cast

import mujoco
import numpy as np

from legged_gait.motion.dataset import (
    BASE_ANG_VEL,
    BASE_LIN_VEL,
    FPS,
    JOINT_POS,
    JOINT_VEL,
    STATE_DIM,
    leg_phases,
    stance_mask,
)
from legged_gait.motion.kinematics import (
    feet_world_to_base,
    leg_fk,
    leg_ik_angles,
    leg_jacobian,
    quat_to_rotmat,
)
from legged_gait.motion.trajopt import GRAVITY, composite_rigid_body
from legged_gait.robots import go1
from legged_gait.sim.scene import add_floor, load_robot_spec
from legged_gait.utils.config import Ge, Gt, Le, ensure_checked

DECIMATION = int(round(go1.POLICY_DT / go1.PHYSICS_DT))  # physics steps per policy step (4)
VELOCITY_LIMITS = np.array([go1.VELOCITY_LIMIT[j] for _ in go1.LEG_NAMES for j in go1.JOINT_TYPES])  # rad/s


#: the joints a knot of ``TrackingCfg.target_offsets`` moves (both legs of a pair alike, each in its own phase; hips
#: not at all: the offsets shape the legs' push and swing, not their stance width)
OFFSET_COLUMNS = ("front thigh", "front calf", "rear thigh", "rear calf")
MAX_TARGET_OFFSET = 1.0  # rad


def target_offset(offsets: np.ndarray, phase: np.ndarray) -> np.ndarray:
    """(12,) PD-target offsets [rad] of the legs at their gait phases ``phase`` (4,) in [0, 1): ``offsets`` (K, 4)
    holds K knots at phases 0, 1/K, ... of (front thigh, front calf, rear thigh, rear calf), interpolated linearly
    and periodically; hips get 0."""
    knots = len(offsets)
    x = np.asarray(phase, dtype=np.float64) * knots
    i0 = np.floor(x).astype(np.int64) % knots
    w = (x - np.floor(x))[:, None]
    pair = np.array([0, 0, 2, 2])  # FL, FR: front columns; RL, RR: rear columns
    leg = (1.0 - w) * offsets[i0[:, None], pair[:, None] + np.arange(2)] + w * offsets[
        ((i0 + 1) % knots)[:, None], pair[:, None] + np.arange(2)
    ]  # (4, 2) thigh, calf
    out = np.zeros((4, 3))
    out[:, 1:] = leg
    return out.reshape(12)


@dataclass(frozen=True)
class TrackingCfg:
    """Tracking controller, run length and acceptance tolerances (SI units)."""

    # policy interface: |a| <= action_bound (the actor's tanh output is in (-1, 1))
    action_bound: Annotated[float, Gt(0)] = 1.0
    target_limit_margin: Annotated[float, Ge(0)] = 0.05  # rad, targets kept this far inside the joint range
    # run
    lead_in_s: Annotated[float, Ge(0)] = 1.0  # s before the recorded window (rounded up to whole cycles)
    record_s: Annotated[float, Gt(0)] = 2.0  # s recorded (101 frames at 50 Hz)
    floor_friction: Annotated[float, Gt(0)] = 0.8
    # perturbation of the start state (uniform, per joint / per axis; 0: the reference's first frame exactly)
    init_joint_noise: Annotated[float, Ge(0)] = 0.0  # rad
    init_velocity_noise: Annotated[float, Ge(0)] = 0.0  # m/s of the trunk, rad/s of the joints / 10
    # base feedback (per unit mass / composite inertia): stiffness 1/s^2, damping 1/s
    kp_height: Annotated[float, Ge(0)] = 300.0
    kd_height: Annotated[float, Ge(0)] = 30.0
    kp_planar: Annotated[float, Ge(0)] = 30.0
    kd_planar: Annotated[float, Ge(0)] = 12.0
    max_planar_error: Annotated[float, Gt(0)] = 0.05  # m, xy position error clipped to this
    kp_attitude: Annotated[float, Ge(0)] = 600.0  # roll, pitch
    kd_attitude: Annotated[float, Ge(0)] = 20.0  # 50 rocks the trunk at 25 Hz (the 50 Hz loop's Nyquist rate)
    kp_yaw: Annotated[float, Ge(0)] = 30.0
    kd_yaw: Annotated[float, Ge(0)] = 8.0
    force_damping: Annotated[float, Gt(0)] = 1e-3  # damped least squares of the force distribution
    friction: Annotated[float, Gt(0)] = 0.6  # friction pyramid of the distributed forces
    max_normal_force: Annotated[float, Gt(0)] = 200.0  # N per foot
    contact_height: Annotated[float, Gt(0)] = 0.01  # m: a foot below this (sphere bottom) counts as on the ground
    raibert_gain: Annotated[float, Ge(0)] = 0.15  # s, step correction per m/s of velocity error
    step_position_gain: Annotated[float, Ge(0)] = 0.5  # step correction per m of COM position error
    max_step_correction: Annotated[float, Ge(0)] = 0.08  # m
    early_touchdown: Annotated[float, Ge(0)] = 0.5  # a foot down after this share of its swing supports (1: never)
    # landing: over the last ``landing_window`` of a swing the foot's target is lowered (base z) by up to
    # ``landing_depth`` at the scheduled touch-down, so that the soft PD's lag still lands it on time (0: off)
    landing_depth: Annotated[float, Ge(0)] = 0.0  # m
    landing_window: Annotated[float, Gt(0), Le(1)] = 0.3  # share of the swing
    # swing feet at the reference's height above the ground (world z, through the trunk's actual pose) instead of
    # the reference's base-frame path: a trunk lower, pitched or rolled against the reference lands no foot early
    swing_world_height: bool = False
    # every supporting foot pushes at least this hard (N): the optimization may leave a stance foot nearly unloaded,
    # which the PD robot turns into a foot that flickers on and off the ground (0: off)
    min_stance_force: Annotated[float, Ge(0)] = 0.0
    stance_ik: bool = True  # stance-leg targets by IK over the planted foot (False: the reference joint angles)
    # the stance IK's base goal: the current pose moved towards the reference by at most this much
    pose_step: Annotated[float, Gt(0)] = 0.02  # m
    pose_rotation_step: Annotated[float, Gt(0)] = 0.1  # rad
    # periodic PD-target offsets [rad] in each leg's own gait phase, added to the controller's band-limited targets
    # and limited to the band again (issue 31's per-clip search, `tracking_dataset.offset_search`): OFFSET_COLUMNS
    # values per knot, knots spread evenly over the cycle from phase 0, linear in between (`target_offset`); ()
    # adds none
    target_offsets: Annotated[tuple[float, ...], Ge(-MAX_TARGET_OFFSET), Le(MAX_TARGET_OFFSET)] = ()
    # acceptance (recorded window vs the reference clip)
    max_joint_rms: Annotated[float, Gt(0)] = 0.15  # rad, RMS joint-position error over joints and frames
    max_height_error: Annotated[float, Gt(0)] = 0.04  # m, mean |trunk height error|
    max_attitude_error: Annotated[float, Gt(0)] = 0.10  # rad, RMS roll / pitch error
    # (the base speed must pass the dataset's speed check, legged_gait.motion.dataset.speed_errors)
    yaw_rate_tolerance: Annotated[float, Gt(0)] = 0.15  # rad/s, or 10 % of omega_z if larger
    min_contact_match: Annotated[float, Ge(0), Le(1)] = 0.8  # fraction of (frame, foot) where contact = schedule
    min_trunk_clearance: Annotated[float, Ge(0)] = 0.03  # m, lowest trunk point above the ground

    def validate(self) -> None:
        if len(self.target_offsets) % len(OFFSET_COLUMNS):
            raise ValueError(
                f"target_offsets: {len(self.target_offsets)} values, not a whole number of knots of"
                f" {len(OFFSET_COLUMNS)} ({', '.join(OFFSET_COLUMNS)})"
            )


@dataclass
class ClipReference:
    """One dataset clip as a tracking reference: MuJoCo ``qpos`` (F, 19), ``qvel`` (F, 18), ``qacc`` (F, 18) of
    its frames (free joint: world position, quaternion, world linear velocity, body angular velocity), the
    gait parameters (5,), command (3,) and base height; frames 0 .. F-1 span whole cycles, frame F-1 is frame 0
    moved by the cycle map G(p) = Rz(``cycle_yaw``) (p - ``cycle_from``) + ``cycle_to``. The base velocity (and the
    path with it) carries ``velocity_offset`` (base frame): the clip's base-frame planar velocity shifted so that
    its mean is the command's."""

    qpos: np.ndarray
    qvel: np.ndarray
    qacc: np.ndarray
    gait_params: np.ndarray
    command: np.ndarray
    base_height: float
    name: str = ""
    cycle_yaw: float = 0.0
    cycle_from: np.ndarray = field(default_factory=lambda: np.zeros(3))
    cycle_to: np.ndarray = field(default_factory=lambda: np.zeros(3))
    velocity_offset: np.ndarray = field(default_factory=lambda: np.zeros(3))  # m/s, base frame
    #: :func:`inverse_dynamics` of this reference per (model, force-distribution settings), filled by
    #: :meth:`feedforward` (a search tracks one clip with many settings that share them)
    feedforward_cache: dict = field(default_factory=dict, repr=False, compare=False)

    def feedforward(self, sim: Go1Sim, cfg: TrackingCfg) -> Feedforward:
        """:func:`inverse_dynamics` of this reference, computed once per model and per the settings it reads (those
        of :func:`distribute_forces`)."""
        key = (sim.fingerprint, cfg.force_damping, cfg.friction, cfg.max_normal_force, cfg.min_stance_force)
        if key not in self.feedforward_cache:
            self.feedforward_cache[key] = inverse_dynamics(sim, self, cfg)
        return self.feedforward_cache[key]

    @property
    def period(self) -> int:
        """Frames per repetition of the clip (F - 1)."""
        return self.qpos.shape[0] - 1

    @classmethod
    def from_dataset(cls, data: dict[str, np.ndarray], clip: int) -> ClipReference:
        """The reference of clip ``clip`` of a dataset dict (``legged_gait.motion.dataset`` format)."""
        states = np.asarray(data["states"][clip], dtype=np.float64)
        base_pos = np.asarray(data["base_pos"][clip], dtype=np.float64)
        base_quat = np.asarray(data["base_quat"][clip], dtype=np.float64)
        base_quat /= np.linalg.norm(base_quat, axis=-1, keepdims=True)
        rot = quat_to_rotmat(base_quat)
        qpos = np.concatenate([base_pos, base_quat, states[:, JOINT_POS]], axis=1)
        vel_w = np.einsum("fij,fj->fi", rot, states[:, BASE_LIN_VEL])
        qvel = np.concatenate([vel_w, states[:, BASE_ANG_VEL], states[:, JOINT_VEL]], axis=1)
        command = data["command"][clip] if "command" in data else np.array([data["speed"][clip], 0.0, 0.0])
        # the base-frame planar velocity shifted so that its mean is the command's (the clip's world path keeps its
        # displacement, but a heading that swings with the sideways velocity can bias the base-frame mean)
        offset = np.zeros(3)
        offset[:2] = np.asarray(command[:2]) - states[:-1, BASE_LIN_VEL][:, :2].mean(0)
        states = states.copy()
        states[:, BASE_LIN_VEL] += offset
        vel_w = np.einsum("fij,fj->fi", rot, states[:, BASE_LIN_VEL])
        shift = np.einsum("fij,j->fi", rot, offset)
        qpos[:, :3] += np.concatenate([np.zeros((1, 3)), np.cumsum(0.5 * (shift[1:] + shift[:-1]), 0) / FPS])
        qvel[:, :3] = vel_w
        qacc = _periodic_acceleration(states, rot)
        height = float(data["base_height"][clip]) if "base_height" in data else float(base_pos[:, 2].mean())
        yaw = _yaw(base_quat)
        return cls(
            qpos=qpos,
            qvel=qvel,
            qacc=qacc,
            gait_params=np.asarray(data["gait_params"][clip], dtype=np.float64),
            command=np.asarray(command, dtype=np.float64),
            base_height=height,
            name=str(data["gait_names"][clip]),
            cycle_yaw=float(yaw[-1] - yaw[0]),
            cycle_from=base_pos[0].copy(),
            cycle_to=qpos[-1, :3].copy(),
            velocity_offset=offset,
        )

    def at(self, step: int) -> tuple[np.ndarray, np.ndarray, int]:
        """(qpos (19,), qvel (18,), frame index) of the reference at policy step ``step`` >= 0 (the clip
        repeated, its world pose moved by the cycle map once per repetition)."""
        reps, frame = divmod(int(step), self.period)
        qpos, qvel = self.qpos[frame].copy(), self.qvel[frame].copy()
        rot = _rot_z(self.cycle_yaw)
        turn = np.array([np.cos(self.cycle_yaw / 2), 0.0, 0.0, np.sin(self.cycle_yaw / 2)])
        for _ in range(reps):  # G(p) = Rz(dpsi) (p - p_0) + p_{F-1}
            qpos[:3] = rot @ (qpos[:3] - self.cycle_from) + self.cycle_to
            qpos[3:7] = _quat_mul(turn, qpos[3:7])
            qvel[:3] = rot @ qvel[:3]
        return qpos, qvel, frame

    def turn(self, step: int) -> np.ndarray:
        """(3, 3) rotation of world vectors of the clip's frames (forces, offsets) at policy step ``step``: the cycle
        map's yaw, once per completed repetition."""
        return _rot_z(self.cycle_yaw * (int(step) // self.period))


def _yaw(quat: np.ndarray) -> np.ndarray:
    w, x, y, z = np.moveaxis(quat, -1, 0)
    return np.unwrap(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


def _rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.empty(4)
    mujoco.mju_mulQuat(out, a, b)
    return out


def _periodic_acceleration(states: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """(F, 18) generalized accelerations of a clip by central differences of its velocities at 50 Hz (the CAMP
    state repeats after F - 1 frames): world linear acceleration d(R v_b)/dt = R (dv_b/dt + omega x v_b), body
    angular and joint accelerations."""
    period = states.shape[0] - 1
    s = states[:period]
    vel = np.concatenate([s[:, BASE_LIN_VEL], s[:, BASE_ANG_VEL], s[:, JOINT_VEL]], axis=1)
    dvel = (np.roll(vel, -1, axis=0) - np.roll(vel, 1, axis=0)) * (FPS / 2.0)
    acc = np.empty_like(vel)
    acc[:, :3] = np.einsum("fij,fj->fi", rot[:period], dvel[:, :3] + np.cross(vel[:, 3:6], vel[:, :3]))
    acc[:, 3:] = dvel[:, 3:]
    return np.concatenate([acc, acc[:1]], axis=0)


class Go1Sim:
    """The Go1 model on a flat floor (``load_robot_spec`` + ``add_floor``), a contact-free copy for inverse
    dynamics, and the ids the tracker reads."""

    def __init__(self, friction: float = 0.8) -> None:
        spec = load_robot_spec()
        add_floor(spec, friction=friction)
        self.model = spec.compile()
        self.inverse_model = spec.compile()
        # identifies the model in the tracking cache: a changed mass, inertia or geometry invalidates it
        self.fingerprint = hashlib.sha1(spec.to_xml().encode()).hexdigest()[:12]
        self.inverse_model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        m = self.model
        self.trunk = m.body("trunk").id
        self.foot_geoms = np.array([m.geom(name).id for name in go1.FOOT_NAMES])
        self.foot_bodies = np.array([m.geom_bodyid[g] for g in self.foot_geoms])
        self.trunk_geoms = np.flatnonzero(m.geom_bodyid == self.trunk)
        self.trunk_aabb_center = m.geom_aabb[self.trunk_geoms, :3].copy()
        self.trunk_aabb_half = m.geom_aabb[self.trunk_geoms, 3:].copy()
        self.foot_force = [m.sensor(f"{name}_force").adr[0] for name in go1.FOOT_NAMES]
        others = [f"{leg}_{part}_contact" for leg in go1.LEG_NAMES for part in ("thigh", "calf")] + ["trunk_contact"]
        self.body_contacts = np.concatenate([m.sensor(name).adr[0] + np.arange(3) for name in others])
        self.mass = float(m.body_subtreemass[self.trunk])
        self.ctrl_low = m.actuator_ctrlrange[:, 0].copy()
        self.ctrl_high = m.actuator_ctrlrange[:, 1].copy()

    def contact_jacobian(self, model: mujoco.MjModel, data: mujoco.MjData, leg: int) -> np.ndarray:
        """(3, nv) translational Jacobian of the bottom point of a foot sphere (the contact point on flat ground)."""
        point = data.geom_xpos[self.foot_geoms[leg]].copy()
        point[2] -= go1.FOOT_RADIUS
        jac = np.zeros((3, model.nv))
        mujoco.mj_jac(model, data, jac, None, point, int(self.foot_bodies[leg]))
        return jac


@dataclass
class Feedforward:
    """Whole-body inverse dynamics of a reference, per frame: joint torques without contact ``tau_free`` (F, 12),
    the base generalized force the ground must supply ``wrench`` (F, 6) (world force, body torque) and its
    distribution over the scheduled stance feet ``forces`` (F, 4, 3) (world, N), ``residual`` (F, 6) the part no
    stance foot can supply (flight, or a moment about a line of two feet)."""

    tau_free: np.ndarray
    wrench: np.ndarray
    forces: np.ndarray
    residual: np.ndarray
    com_offset: np.ndarray  # (F, 3) whole-body COM minus the trunk origin, world frame, m
    com_vel_offset: np.ndarray  # (F, 3) COM velocity minus the trunk origin's, world frame, m/s


def distribute_forces(
    jac_base: np.ndarray, wrench: np.ndarray, prior: np.ndarray, cfg: TrackingCfg
) -> tuple[np.ndarray, np.ndarray]:
    """Foot forces (n, 3) whose generalized base force ``jac_base.T @ f`` (``jac_base`` (3n, 6)) is closest to
    ``wrench`` (6,), damped towards ``prior`` (n, 3), clipped to the friction pyramid and the normal-force
    limit. Returns (forces, residual wrench (6,))."""
    n = prior.shape[0]
    a = jac_base.T  # (6, 3n)
    weight = np.array([1.0, 1.0, 1.0, 10.0, 10.0, 10.0])  # torques (N m) count more than forces (N)
    h = (a.T * weight) @ a + cfg.force_damping * np.eye(3 * n)
    f = np.linalg.solve(h, (a.T * weight) @ wrench + cfg.force_damping * prior.reshape(-1)).reshape(n, 3)
    low = f[:, 2] < cfg.min_stance_force
    if cfg.min_stance_force > 0.0 and low.any():
        # the light feet push the least force allowed, the others share what is left of the wrench
        f[low] = [0.0, 0.0, min(cfg.min_stance_force, cfg.max_normal_force)]
        rest = np.flatnonzero(~low)
        if rest.size:
            cols = (3 * rest[:, None] + np.arange(3)).reshape(-1)
            fixed = np.flatnonzero(low)
            fixed_cols = (3 * fixed[:, None] + np.arange(3)).reshape(-1)
            a_rest = a[:, cols]
            h = (a_rest.T * weight) @ a_rest + cfg.force_damping * np.eye(cols.size)
            rhs = (a_rest.T * weight) @ (wrench - a[:, fixed_cols] @ f[fixed].reshape(-1))
            f[rest] = np.linalg.solve(h, rhs + cfg.force_damping * prior[rest].reshape(-1)).reshape(-1, 3)
            f[rest, 2] = np.maximum(f[rest, 2], cfg.min_stance_force)
    f[:, 2] = np.clip(f[:, 2], 0.0, cfg.max_normal_force)
    tangential = np.linalg.norm(f[:, :2], axis=1)
    limit = cfg.friction * f[:, 2]
    over = tangential > limit
    f[over, :2] *= (limit[over] / tangential[over])[:, None]
    return f, wrench - a @ f.reshape(-1)


def inverse_dynamics(sim: Go1Sim, ref: ClipReference, cfg: TrackingCfg) -> Feedforward:
    """:class:`Feedforward` of ``ref`` (frames of one repetition; the last equals the first)."""
    model = sim.inverse_model
    data = mujoco.MjData(model)
    frames = ref.qpos.shape[0]
    stance = stance_mask(np.arange(frames) / FPS, ref.gait_params)
    tau = np.zeros((frames, 12))
    wrench = np.zeros((frames, 6))
    forces = np.zeros((frames, 4, 3))
    residual = np.zeros((frames, 6))
    com = np.zeros((frames, 3))
    com_vel = np.zeros((frames, 3))
    for k in range(frames):
        data.qpos[:], data.qvel[:], data.qacc[:] = ref.qpos[k], ref.qvel[k], ref.qacc[k]
        mujoco.mj_inverse(model, data)
        mujoco.mj_subtreeVel(model, data)
        com[k] = data.subtree_com[sim.trunk] - ref.qpos[k, :3]
        com_vel[k] = data.subtree_linvel[sim.trunk] - ref.qvel[k, :3]
        qfrc = data.qfrc_inverse.copy()
        wrench[k], tau[k] = qfrc[:6], qfrc[6:]
        legs = np.flatnonzero(stance[k])
        if legs.size == 0:
            residual[k] = qfrc[:6]
            continue
        jac = np.concatenate([sim.contact_jacobian(model, data, int(leg)) for leg in legs])
        prior = np.tile([0.0, 0.0, sim.mass * GRAVITY / legs.size], (legs.size, 1))
        f, residual[k] = distribute_forces(jac[:, :6], qfrc[:6], prior, cfg)
        forces[k, legs] = f
    return Feedforward(tau, wrench, forces, residual, com, com_vel)


def _rotation_error(rot_des: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """World-frame rotation vector e with rot_des = exp(e) rot."""
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, (rot_des @ rot.T).reshape(-1))
    vec = np.empty(3)
    mujoco.mju_quat2Vel(vec, quat, 1.0)
    return vec


def _rotvec_to_mat(vec: np.ndarray) -> np.ndarray:
    angle = math.sqrt(float(vec @ vec))
    quat = np.array([1.0, 0.0, 0.0, 0.0])
    if angle > 1e-12:
        quat = np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * vec / angle])
    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, quat)
    return mat.reshape(3, 3)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross(a, b)`` of a (3,) and rows (n, 3), the same products without its axis handling."""
    out = np.empty_like(b)
    out[:, 0] = a[1] * b[:, 2] - a[2] * b[:, 1]
    out[:, 1] = a[2] * b[:, 0] - a[0] * b[:, 2]
    out[:, 2] = a[0] * b[:, 1] - a[1] * b[:, 0]
    return out


def _clip_norm(vec: np.ndarray, limit: float) -> np.ndarray:
    norm = math.sqrt(float(vec @ vec))
    return vec * (limit / norm) if norm > limit else vec


class TrackingController:
    """PD targets (12,) at each policy step from the simulated state (see the module docstring)."""

    def __init__(self, sim: Go1Sim, ref: ClipReference, cfg: TrackingCfg) -> None:
        self.sim, self.ref, self.cfg = sim, ref, cfg
        self.ff = ref.feedforward(sim, cfg)
        _, _, inertia = composite_rigid_body()
        self.inertia = inertia
        band = cfg.action_bound * go1.ACTION_SCALE
        self.low = np.maximum(go1.NOMINAL_JOINT_POS - band, sim.ctrl_low + cfg.target_limit_margin)
        self.high = np.minimum(go1.NOMINAL_JOINT_POS + band, sim.ctrl_high - cfg.target_limit_margin)
        self.offsets = np.asarray(cfg.target_offsets, dtype=np.float64).reshape(-1, len(OFFSET_COLUMNS))
        self.kp_position = np.array([cfg.kp_planar, cfg.kp_planar, cfg.kp_height])
        self.kd_position = np.array([cfg.kd_planar, cfg.kd_planar, cfg.kd_height])
        self.kp_rotation = np.array([cfg.kp_attitude, cfg.kp_attitude, cfg.kp_yaw])
        self.kd_rotation = np.array([cfg.kd_attitude, cfg.kd_attitude, cfg.kd_yaw])
        self.saturated = 0  # joint-steps whose target hit the band
        self.steps = 0

    def feedback_wrench(
        self,
        data: mujoco.MjData,
        qpos_ref: np.ndarray,
        qvel_ref: np.ndarray,
        com_ref: np.ndarray,
        com_vel_ref: np.ndarray,
    ) -> np.ndarray:
        """(6,) PD wrench (world force, body torque) towards the reference COM position / velocity and the
        reference attitude / body angular velocity."""
        cfg, sim = self.cfg, self.sim
        rot = data.xmat[sim.trunk].reshape(3, 3)
        rot_ref = quat_to_rotmat(qpos_ref[3:7])
        e_pos = com_ref - data.subtree_com[sim.trunk]
        e_pos[:2] = _clip_norm(e_pos[:2], cfg.max_planar_error)
        e_vel = com_vel_ref - data.subtree_linvel[sim.trunk]
        force = sim.mass * (self.kp_position * e_pos + self.kd_position * e_vel)
        e_rot = rot.T @ _rotation_error(rot_ref, rot)  # body frame
        e_omega = qvel_ref[3:6] - data.qvel[3:6]
        torque = self.inertia @ (self.kp_rotation * e_rot + self.kd_rotation * e_omega)
        return np.concatenate([force, torque])

    def targets(self, data: mujoco.MjData, step: int) -> tuple[np.ndarray, np.ndarray]:
        """(PD targets (12,), the base wrench (6,) the feet cannot supply) for policy step ``step`` from the state
        in ``data`` (its ``subtree_com`` / ``subtree_linvel`` current: ``mj_subtreeVel`` after the step)."""
        sim, ref, cfg, ff = self.sim, self.ref, self.cfg, self.ff
        qpos0, qvel0, k0 = ref.at(step)
        qpos1, qvel1, k1 = ref.at(step + 1)
        turn0, turn1 = ref.turn(step), ref.turn(step + 1)
        t_mid = (step + 0.5) / FPS
        # reference half a step ahead (cubic Hermite midpoint of the joints, linear for the base)
        dt = 1.0 / FPS
        q_mid = 0.5 * (qpos0[7:] + qpos1[7:]) + dt / 8.0 * (qvel0[6:] - qvel1[6:])
        qd_mid = 0.5 * (qvel0[6:] + qvel1[6:])
        base_mid = 0.5 * (qpos0[:3] + qpos1[:3])
        rot0 = quat_to_rotmat(qpos0[3:7])
        rot_mid = _rotvec_to_mat(0.5 * _rotation_error(quat_to_rotmat(qpos1[3:7]), rot0)) @ rot0
        vel_mid = 0.5 * (qvel0[:6] + qvel1[:6])
        tau_free = 0.5 * (ff.tau_free[k0] + ff.tau_free[k1])
        wrench_ff = 0.5 * (ff.wrench[k0] + ff.wrench[k1])
        wrench_ff[:3] = 0.5 * (turn0 @ ff.wrench[k0, :3] + turn1 @ ff.wrench[k1, :3])
        prior_all = 0.5 * (ff.forces[k0] @ turn0.T + ff.forces[k1] @ turn1.T)
        com_ref = qpos0[:3] + turn0 @ ff.com_offset[k0]
        com_vel_ref = qvel0[:3] + turn0 @ ff.com_vel_offset[k0]

        wrench_fb = self.feedback_wrench(data, qpos0, qvel0, com_ref, com_vel_ref)
        phase = leg_phases(np.array(t_mid), ref.gait_params)
        stance_ratio = ref.gait_params[3]
        scheduled = phase < stance_ratio  # dataset.stance_mask
        foot_z = data.geom_xpos[sim.foot_geoms, 2] - go1.FOOT_RADIUS
        progress = np.clip((phase - stance_ratio) / (1.0 - stance_ratio), 0.0, 1.0)  # of the swing, 0 in stance
        # support: a scheduled stance foot on the ground, or one that touched down early (second half of its swing)
        late = ~scheduled & (progress > cfg.early_touchdown) if cfg.early_touchdown < 1.0 else np.zeros(4, dtype=bool)
        stance = (scheduled | late) & (foot_z < cfg.contact_height)
        legs = np.flatnonzero(stance)
        tau = tau_free.copy()
        residual = wrench_ff + wrench_fb
        if legs.size:
            jac = np.concatenate([sim.contact_jacobian(sim.model, data, int(leg)) for leg in legs])
            forces, residual = distribute_forces(jac[:, :6], wrench_ff + wrench_fb, prior_all[legs], cfg)
            tau -= jac[:, 6:].T @ forces.reshape(-1)

        q_des, qd_des = q_mid.copy(), qd_mid.copy()
        base_pos, rot = data.qpos[:3].copy(), data.xmat[sim.trunk].reshape(3, 3).copy()
        if cfg.stance_ik and legs.size:
            # the base pose to reach over the planted feet: current pose moved towards the reference (clipped)
            pos_des = base_pos + _clip_norm(base_mid - base_pos, cfg.pose_step)
            rot_des = _rotvec_to_mat(_clip_norm(_rotation_error(rot_mid, rot), cfg.pose_rotation_step)) @ rot
            quat_des = np.empty(4)
            mujoco.mju_mat2Quat(quat_des, rot_des.reshape(-1))
            feet_w = data.geom_xpos[sim.foot_geoms[legs]].copy()
            feet_b = feet_world_to_base(pos_des, quat_des, feet_w)
            v_b = rot_des.T @ vel_mid[:3]
            omega_b = vel_mid[3:6]
            # all stance legs at once (row by row the same operations as one leg at a time)
            cols = (3 * legs[:, None] + np.arange(3)).reshape(-1)
            q_legs = leg_ik_angles(feet_b, legs)
            q_des[cols] = q_legs.reshape(-1)
            # the foot fixed in the world while the base moves with the reference twist
            dp_b = -v_b - _cross(omega_b, feet_b)
            jac = leg_jacobian(q_legs, legs)
            jac_t = jac.transpose(0, 2, 1)
            qd = np.linalg.solve(jac_t @ jac + 1e-6 * np.eye(3), jac_t @ dp_b[:, :, None])
            qd_des[cols] = qd.reshape(-1)
        free = np.flatnonzero(~stance & ~scheduled)  # swing legs flown along the reference path (+ step correction)
        if free.size:
            v_err_b = rot.T @ (data.subtree_linvel[sim.trunk] - com_vel_ref)
            p_err_b = rot.T @ (data.subtree_com[sim.trunk] - com_ref)
            step_fix = cfg.raibert_gain * v_err_b[:2] + cfg.step_position_gain * p_err_b[:2]
            step_fix = _clip_norm(step_fix, cfg.max_step_correction)
            cols = (3 * free[:, None] + np.arange(3)).reshape(-1)
            p = leg_fk(q_mid[cols].reshape(-1, 3), free)
            if cfg.swing_world_height:
                z_ref = (base_mid + (rot_mid @ p[:, :, None])[:, :, 0])[:, 2]
                p_w = base_pos + (rot @ p[:, :, None])[:, :, 0]
                p_w[:, 2] = z_ref
                p = (rot.T @ (p_w - base_pos)[:, :, None])[:, :, 0]
            p[:, :2] += progress[free, None] * step_fix
            if cfg.landing_depth > 0.0:
                ramp = (progress[free] - (1.0 - cfg.landing_window)) / cfg.landing_window
                p[:, 2] -= cfg.landing_depth * np.clip(ramp, 0.0, 1.0)
            q_des[cols] = leg_ik_angles(p, free).reshape(-1)
        target = q_des + (tau + go1.KD * qd_des) / go1.KP
        clipped = np.clip(target, self.low, self.high)
        if len(self.offsets):  # moves the band-limited target, so a saturated joint is moved too
            clipped = np.clip(clipped + target_offset(self.offsets, phase), self.low, self.high)
        self.saturated += int(np.sum(clipped != target))
        self.steps += 1
        return clipped, residual


@dataclass
class TrackedClip:
    """What the simulated robot did in the recorded window: the clip's arrays in the dataset format (F frames)
    plus the tracking figures (:func:`tracking_metrics`)."""

    states: np.ndarray  # (F, 30)
    base_pos: np.ndarray  # (F, 3)
    base_quat: np.ndarray  # (F, 4)
    grf: np.ndarray  # (F, 4, 3) force of the ground on each foot, world frame, N
    contact: np.ndarray  # (F, 4) bool, foot on the ground
    trunk_clearance: float  # m, lowest point of the trunk geoms in the window
    body_contact: bool  # a thigh, calf or the trunk touched the ground in the window
    saturation: float  # fraction of joint targets clipped to the action band (whole run)
    actions: np.ndarray  # (steps, 12) every action a = (target - nominal) / scale sent, lead-in included
    start: int  # policy steps before the recorded window (frame 0 = the state after ``start`` actions)
    metrics: dict = field(default_factory=dict)


def _trunk_lowest(sim: Go1Sim, data: mujoco.MjData) -> float:
    geoms = sim.trunk_geoms
    rot_z = data.geom_xmat[geoms, 6:9]  # the rows of the geoms' rotations that give world z
    center, half = sim.trunk_aabb_center, sim.trunk_aabb_half
    return float(np.min(data.geom_xpos[geoms, 2] + np.sum(rot_z * center, 1) - np.sum(np.abs(rot_z) * half, 1)))


def empty_recording(frames: int) -> dict[str, np.ndarray]:
    """Zeroed arrays of a recorded window of ``frames`` frames (the :class:`TrackedClip` fields filled by
    :func:`record_frame`)."""
    return {
        "states": np.zeros((frames, STATE_DIM)),
        "base_pos": np.zeros((frames, 3)),
        "base_quat": np.zeros((frames, 4)),
        "grf": np.zeros((frames, 4, 3)),
        "contact": np.zeros((frames, 4), dtype=bool),
    }


def record_frame(sim: Go1Sim, data: mujoco.MjData, out: dict[str, np.ndarray], j: int) -> None:
    """Write frame ``j`` of a recording (:func:`empty_recording`) from the simulated state: the CAMP state, the
    trunk pose, the ground's force on each foot (world frame) and the feet in contact (force > 1 N)."""
    rot = data.xmat[sim.trunk].reshape(3, 3)
    out["states"][j, JOINT_POS] = data.qpos[7:]
    out["states"][j, JOINT_VEL] = data.qvel[6:]
    out["states"][j, BASE_LIN_VEL] = rot.T @ data.qvel[:3]
    out["states"][j, BASE_ANG_VEL] = data.qvel[3:6]
    out["base_pos"][j] = data.qpos[:3]
    out["base_quat"][j] = data.qpos[3:7] / np.linalg.norm(data.qpos[3:7])
    grf = np.stack([-data.sensordata[a : a + 3] for a in sim.foot_force])
    out["grf"][j] = grf
    out["contact"][j] = grf[:, 2] > 1.0


def policy_step(sim: Go1Sim, data: mujoco.MjData, watch: bool) -> tuple[float, bool]:
    """One policy step: ``DECIMATION`` physics steps under the PD targets in ``data.ctrl`` (``subtree_com`` /
    ``subtree_linvel`` kept current for the controller). With ``watch``: (lowest trunk point [m], whether a thigh,
    calf or the trunk touched the ground) over its physics steps; else (inf, False)."""
    lowest, touched = np.inf, False
    for _ in range(DECIMATION):
        mujoco.mj_step(sim.model, data)
        if watch:
            lowest = min(lowest, _trunk_lowest(sim, data))
            touched |= bool(np.any(np.abs(data.sensordata[sim.body_contacts]) > 1e-6))
    mujoco.mj_subtreeVel(sim.model, data)  # what the controller reads (mj_step does not need it)
    return lowest, touched


def lead_in_steps(ref: ClipReference, cfg: TrackingCfg) -> int:
    """Policy steps before the recorded window: ``lead_in_s`` rounded up to whole cycles of the gait (so that
    frame j of the window is at the gait phase of the reference's frame j)."""
    cycle = FPS / float(ref.gait_params[4])  # steps per cycle
    cycles = int(np.ceil(cfg.lead_in_s * FPS / cycle - 1e-9))
    return int(round(cycles * cycle))


def track_clip(sim: Go1Sim, ref: ClipReference, cfg: TrackingCfg, seed: int = 0) -> TrackedClip:
    """Simulate the robot tracking ``ref`` from its first frame (perturbed by ``cfg``'s start noise, drawn from
    ``seed``); record ``record_s`` after the lead-in."""
    ensure_checked(cfg)
    model = sim.model
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = ref.qpos[0], ref.qvel[0]
    if cfg.init_joint_noise or cfg.init_velocity_noise:
        rng = np.random.default_rng(seed)
        data.qpos[7:] += rng.uniform(-cfg.init_joint_noise, cfg.init_joint_noise, 12)
        data.qvel[:3] += rng.uniform(-cfg.init_velocity_noise, cfg.init_velocity_noise, 3)
        data.qvel[6:] += rng.uniform(-10 * cfg.init_velocity_noise, 10 * cfg.init_velocity_noise, 12)
    mujoco.mj_forward(model, data)
    mujoco.mj_subtreeVel(model, data)
    controller = TrackingController(sim, ref, cfg)
    start = lead_in_steps(ref, cfg)
    frames = int(round(cfg.record_s * FPS)) + 1
    total = start + frames - 1
    out = empty_recording(frames)
    actions = np.zeros((total, 12))
    clearance, body_contact = np.inf, False

    for step in range(total):
        if step >= start:
            record_frame(sim, data, out, step - start)
        target, _ = controller.targets(data, step)
        data.ctrl[:] = target
        actions[step] = (target - go1.NOMINAL_JOINT_POS) / go1.ACTION_SCALE
        low, touched = policy_step(sim, data, watch=step >= start)
        clearance, body_contact = min(clearance, low), body_contact | touched
    record_frame(sim, data, out, frames - 1)
    return TrackedClip(
        **cast(dict[str, Any], out),
        trunk_clearance=float(clearance),
        body_contact=body_contact,
        saturation=controller.saturated / max(12 * controller.steps, 1),
        actions=actions,
        start=start,
    )
