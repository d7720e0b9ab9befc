"""Native MuJoCo CPU backend (``make_sim(..., backend="mujoco")``): ``num_envs`` worlds stepped by `mujoco.rollout`
on a thread pool.

Warp's CPU device runs each kernel on one thread; native MuJoCo steps a Go1 ~10x faster per thread and
`mujoco.rollout.Rollout` steps a batch of worlds on a persistent C++ thread pool (the GIL is released while
it runs). `NativeBatchSim` keeps the batch state in numpy arrays and exposes them as torch tensors that share
their memory (``torch.from_numpy``), with the same names, shapes and dtype (float32) as the Warp backend:
``sim.ctrl[:] = targets`` is the actuation path here too.

Design:

* **State of record**: float32 arrays ``qpos (N, nq)``, ``qvel (N, nv)``, ``act (N, na)``, ``ctrl (N, nu)``,
  ``xfrc_applied (N, nbody, 6)``. `step()` packs them into the float64 ``mjSTATE_FULLPHYSICS`` /
  ``mjSTATE_CTRL | mjSTATE_XFRC_APPLIED`` buffers of one rollout of ``decimation`` steps, then unpacks the
  last state. Time, mocap and the other full-physics components stay float64 between steps.
* **Threads**: one `Rollout` pool with one thread (and one scratch `mujoco.MjData`) per usable core
  (``os.sched_getaffinity``), created once and reused by every `step()`.
* **Per-world model fields** (domain randomization): a pool of ``P`` `mujoco.MjModel` copies, ``P = min(N,
  model_pool_bytes // model size)``, default 512 MiB (``go1_gaits_flat``: 44 kB a copy, so every world has its
  own copy up to ~12 k worlds; ``go1_gaits`` with its 321x801 height field: 1.4 MB a copy, 385 copies).
  Worlds are stepped in chunks of ``P`` (one rollout each); world ``w`` uses pool copy ``w % P`` during its
  chunk. Before each chunk the rows of ``model_fields`` that differ from what the copy holds are written into
  it (vectorised compare; a Python loop over the changed rows only). With ``P >= N`` a copy is rewritten only
  when the env changes its world's values, i.e. at that world's reset; with ``P < N`` (the terrain task at
  1024 worlds: 3 chunks) every copy is rewritten per chunk, ~12 ms per step at 1024 worlds. Without
  randomized fields all worlds share one model and one rollout. MuJoCo's collision bounding volumes
  (``bvh_aabb``) are stored in each body's inertial frame, so a write of ``body_ipos`` also moves them
  (mujoco-warp's collision does not use them): without that a shifted trunk COM would miss trunk contacts.
* **Warnings -> overflow**: `mujoco.rollout` clears a world's warning counters at the start of each rollout
  and freezes the world (time stops) at its first warning. A world whose time did not advance by
  ``decimation * timestep`` is replayed on a scratch `MjData` to read which `mjtWarning` fired; the
  warnings map to bits of the same ``overflow`` int32 bitmask as the Warp backend (see `WARNING_BITS`).
  ``nconmax``/``njmax`` do not apply: native MuJoCo takes contacts and constraint rows from each mjData's
  arena (``<size memory>``) and warns (CONTACTFULL / CNSTRFULL) when it is full.
* **Derived quantities**: ``sensordata`` is the rollout's (MuJoCo's own sensors, computed at the start of the
  last substep, as in `mj_step` and mujoco-warp). ``actuator_force`` is evaluated from the state at the start
  of the last substep (joint transmission, no activation dynamics, fixed gain, none/affine bias: position,
  velocity and motor actuators). ``qacc`` is the acceleration that advanced ``qvel`` over the last substep
  (``(qvel_T - qvel_{T-1}) / timestep``; MuJoCo's ``qacc`` for the Euler integrator) and seeds the solver's
  warm start of the next step. ``xpos``, ``xquat``, ``site_xpos`` are the forward kinematics of the current
  ``qpos``, evaluated on access. `forward()` runs ``mj_forward`` per world (not a hot path).
"""

from __future__ import annotations

import copy
import os

import mujoco
import numpy as np
import torch
from mujoco import rollout as mj_rollout

from legged_gait.sim.base import BACKENDS, RANDOMIZABLE_FIELDS, SimArgs, SimBase, resolve_backend

__all__ = ["BACKENDS", "RANDOMIZABLE_FIELDS", "NativeBatchSim", "resolve_backend"]

# Overflow bits of MuJoCo warnings, in the bit layout of `mujoco_warp.OverflowType` where one fits
# (NEFC = 1: constraint rows lost; NARROWPHASE = 8: contacts lost); bits 12+ are native-only.
_W = mujoco.mjtWarning
WARNING_BITS: dict[int, int] = {
    int(_W.mjWARN_CNSTRFULL): 1,  # OverflowType.NEFC
    int(_W.mjWARN_CONTACTFULL): 8,  # OverflowType.NARROWPHASE
    int(_W.mjWARN_INERTIA): 1 << 12,
    int(_W.mjWARN_BADQPOS): 1 << 13,
    int(_W.mjWARN_BADQVEL): 1 << 14,
    int(_W.mjWARN_BADQACC): 1 << 15,
    int(_W.mjWARN_BADCTRL): 1 << 16,
}
STALLED_BIT = 1 << 17  # the world stopped inside a rollout but the replay raised no warning
# Every native warning freezes the world for the rest of the rollout: all of them mean lost data. Bits of
# the Warp backend's lost-data set (written by hand, e.g. in tests) count too.
NATIVE_LOST_DATA = (
    1 | 2 | 4 | 8 | 16 | 32 | 64 | 128 | 256 | sum(WARNING_BITS.values()) | STALLED_BIT
)  # NEFC..EPA_HORIZON of mujoco_warp.OverflowType + native bits

_FULL = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
_CONTROL = int(mujoco.mjtState.mjSTATE_CTRL) | int(mujoco.mjtState.mjSTATE_XFRC_APPLIED)


def default_nthread() -> int:
    """Usable CPU cores of this process (affinity mask where the OS has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # macOS, Windows
        return max(1, os.cpu_count() or 1)


def _state_slice(m: mujoco.MjModel, bit: mujoco.mjtState) -> slice:
    """Columns of one component in a ``mjSTATE_FULLPHYSICS`` vector."""
    b = int(bit)
    start = mujoco.mj_stateSize(m, _FULL & (b - 1))
    return slice(start, start + mujoco.mj_stateSize(m, b))


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of (..., 4) quaternions (w, x, y, z)."""
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def _quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate (..., 3) vectors by unit (..., 4) quaternions."""
    w, u = q[..., :1], q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


class NativeBatchSim(SimBase):
    """`num_envs` copies of one MuJoCo model stepped with native MuJoCo on a CPU thread pool.

    Made by ``make_sim(..., backend="mujoco")`` (the default on ``device="cpu"``); same arguments (`SimArgs`),
    views and methods as the Warp `BatchSim` (`SimBase`). Of `SimArgs` it reads ``decimation``,
    ``randomized_fields``, ``nthread`` and ``model_pool_bytes``; ``nconmax``, ``njmax`` and ``use_graph`` are
    ignored (see the module docstring).
    """

    backend = "mujoco"
    is_cuda = False

    def __init__(
        self,
        mjm: mujoco.MjModel,
        num_envs: int,
        device: str,
        args: SimArgs,
    ) -> None:
        resolve_backend("mujoco", device)  # ValueError off the CPU
        args.check(num_envs)
        decimation, nconmax, njmax, nthread = args.decimation, args.nconmax, args.njmax, args.nthread
        randomized_fields, model_pool_bytes = args.randomized_fields, args.model_pool_bytes
        self._check_actuators(mjm)
        self.mjm = mjm
        self.num_envs = n = num_envs
        self.decimation = decimation
        self.torch_device = torch.device("cpu")
        self.nconmax, self.njmax = nconmax, njmax
        self.use_graph = False
        self.randomized_fields = tuple(randomized_fields)
        self.nthread = min(nthread or default_nthread(), n)
        self.timestep = float(mjm.opt.timestep)

        # ---------------------------------------------------------------- state and control buffers
        self._nstate = mujoco.mj_stateSize(mjm, _FULL)
        self._ncontrol = mujoco.mj_stateSize(mjm, _CONTROL)
        self._sl_qpos = _state_slice(mjm, mujoco.mjtState.mjSTATE_QPOS)
        self._sl_qvel = _state_slice(mjm, mujoco.mjtState.mjSTATE_QVEL)
        self._sl_act = _state_slice(mjm, mujoco.mjtState.mjSTATE_ACT)
        scratch = mujoco.MjData(mjm)
        self._reset_state = np.empty(self._nstate)  # mj_resetData's state: qpos0, zero velocity, time 0
        mujoco.mj_getState(mjm, scratch, self._reset_state, _FULL)
        self._state64 = np.tile(self._reset_state, (n, 1))  # (N, nstate) rollout input
        self._state0 = np.empty_like(self._state64)  # the input of the last step (for warning replays)
        self._out_state = np.empty((n, decimation, self._nstate))
        self._out_sensor = np.empty((n, decimation, mjm.nsensordata))
        self._control64 = np.zeros((n, decimation, self._ncontrol))

        f32 = np.float32
        self._np = {
            "qpos": np.tile(mjm.qpos0.astype(f32), (n, 1)),
            "qvel": np.zeros((n, mjm.nv), f32),
            "act": np.zeros((n, mjm.na), f32),
            "qacc": np.zeros((n, mjm.nv), f32),
            "ctrl": np.zeros((n, mjm.nu), f32),
            "actuator_force": np.zeros((n, mjm.nu), f32),
            "sensordata": np.zeros((n, mjm.nsensordata), f32),
            "xfrc_applied": np.zeros((n, mjm.nbody, 6), f32),
            "xpos": np.zeros((n, mjm.nbody, 3), f32),
            "xquat": np.zeros((n, mjm.nbody, 4), f32),
            "site_xpos": np.zeros((n, mjm.nsite, 3), f32),
            "overflow": np.zeros(n, np.int32),
        }
        self._warmstart = np.zeros((n, mjm.nv))
        t = {k: torch.from_numpy(v) for k, v in self._np.items()}
        self.qpos, self.qvel, self.act, self.qacc = t["qpos"], t["qvel"], t["act"], t["qacc"]
        self.ctrl, self.actuator_force, self.sensordata = t["ctrl"], t["actuator_force"], t["sensordata"]
        self.xfrc_applied, self.overflow = t["xfrc_applied"], t["overflow"]
        self._xpos_t, self._xquat_t, self._site_xpos_t = t["xpos"], t["xquat"], t["site_xpos"]

        # ---------------------------------------------------------------- per-world model fields
        self._fields_np = {
            f: np.tile(getattr(mjm, f).astype(f32), (n,) + (1,) * getattr(mjm, f).ndim) for f in self.randomized_fields
        }
        self.model_fields = {f: torch.from_numpy(v) for f, v in self._fields_np.items()}
        self.default_fields = {f: v.clone() for f, v in self.model_fields.items()}
        if self.randomized_fields:
            size = max(int(mjm.nbuffer), 1)
            self.pool_size = int(min(n, max(self.nthread, model_pool_bytes // size)))
        else:
            self.pool_size = 1
        self._models = [copy.copy(mjm) for _ in range(self.pool_size)]
        if "body_ipos" in self.randomized_fields:
            # MuJoCo's collision bounding volumes (bvh_aabb) live in each body's inertial frame: moving body_ipos
            # must move their centres by -R(body_iquat)^T (ipos - ipos0), or contacts of that body are missed
            node_body = np.repeat(np.arange(mjm.nbody), mjm.body_bvhnum)  # (nbvh,) body of each BVH node
            self._bvh_body = node_body
            self._bvh_center0 = mjm.bvh_aabb[:, :3].copy()
            rot = np.zeros((mjm.nbody, 9))
            for b in range(mjm.nbody):  # model-constant, once
                mujoco.mju_quat2Mat(rot[b], mjm.body_iquat[b])
            self._bvh_rot_t = rot.reshape(-1, 3, 3).transpose(0, 2, 1)[node_body]  # (nbvh, 3, 3) R^T
            self._ipos0 = mjm.body_ipos.copy()
        self._model_views = [self._views_of(m) for m in self._models]
        # values each pool copy holds (float32, as compared with model_fields): starts as the defaults
        self._pool_fields = {
            f: np.tile(v[:1], (self.pool_size,) + (1,) * (v.ndim - 1)) for f, v in self._fields_np.items()
        }
        chunk = self.pool_size if self.randomized_fields else n  # without per-world fields: one rollout
        self._chunks = [(s, min(s + chunk, n)) for s in range(0, n, chunk)]
        if not self.randomized_fields:
            self._chunk_models = [[self._models[0]] * (e - s) for s, e in self._chunks]
        else:
            self._chunk_models = [self._models[: e - s] for s, e in self._chunks]

        # ---------------------------------------------------------------- thread pool
        self._datas = [mujoco.MjData(mjm) for _ in range(self.nthread)]
        self._pool = mj_rollout.Rollout(nthread=self.nthread if self.nthread > 1 else 0)
        self._replay_model = copy.copy(mjm)
        self._replay_data = scratch

        # actuator force: force = gain0 * ctrl + bias0 + bias1 * gear * q + bias2 * gear * qd (clamped)
        jnt = mjm.actuator_trnid[:, 0]
        self._act_qadr = mjm.jnt_qposadr[jnt]
        self._act_dadr = mjm.jnt_dofadr[jnt]
        self._act_gear = mjm.actuator_gear[:, 0].astype(f32)

    # names -> indices, sensor() and sensor_slices(): `SimBase`

    # ------------------------------------------------------------------ kinematics on access
    @property
    def xpos(self) -> torch.Tensor:
        """``(N, nbody, 3)`` body frame origins of the current ``qpos`` (world frame)."""
        self._kinematics()
        return self._xpos_t

    @property
    def xquat(self) -> torch.Tensor:
        """``(N, nbody, 4)`` body orientations (w, x, y, z) of the current ``qpos``."""
        self._kinematics()
        return self._xquat_t

    @property
    def site_xpos(self) -> torch.Tensor:
        """``(N, nsite, 3)`` site positions of the current ``qpos``."""
        self._kinematics()
        return self._site_xpos_t

    def _kinematics(self) -> None:
        """Forward kinematics of all worlds (MuJoCo's mj_kinematics for free/ball/slide/hinge joints)."""
        m, n = self.mjm, self.num_envs
        qpos = self._np["qpos"].astype(np.float64)
        xpos = np.zeros((n, m.nbody, 3))
        xquat = np.zeros((n, m.nbody, 4))
        xquat[:, 0, 0] = 1.0
        for b in range(1, m.nbody):  # loop over bodies (tree order), vectorised over worlds
            p = m.body_parentid[b]
            pos = xpos[:, p] + _quat_rotate(xquat[:, p], np.broadcast_to(m.body_pos[b], (n, 3)))
            quat = _quat_mul(xquat[:, p], np.broadcast_to(m.body_quat[b], (n, 4)))
            for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b]):
                adr, typ = m.jnt_qposadr[j], int(m.jnt_type[j])
                if typ == int(mujoco.mjtJoint.mjJNT_FREE):
                    pos = qpos[:, adr : adr + 3].copy()
                    quat = qpos[:, adr + 3 : adr + 7]
                    continue
                anchor = pos + _quat_rotate(quat, np.broadcast_to(m.jnt_pos[j], (n, 3)))
                if typ == int(mujoco.mjtJoint.mjJNT_BALL):
                    quat = _quat_mul(quat, qpos[:, adr : adr + 4])
                elif typ == int(mujoco.mjtJoint.mjJNT_HINGE):
                    half = 0.5 * (qpos[:, adr] - m.qpos0[adr])
                    rot = np.concatenate([np.cos(half)[:, None], np.sin(half)[:, None] * m.jnt_axis[j]], axis=1)
                    quat = _quat_mul(quat, rot)
                else:  # slide
                    pos = pos + _quat_rotate(quat, np.broadcast_to(m.jnt_axis[j], (n, 3))) * (
                        qpos[:, adr : adr + 1] - m.qpos0[adr]
                    )
                    continue
                quat = quat / np.linalg.norm(quat, axis=-1, keepdims=True)
                pos = anchor - _quat_rotate(quat, np.broadcast_to(m.jnt_pos[j], (n, 3)))
            xpos[:, b] = pos
            xquat[:, b] = quat / np.linalg.norm(quat, axis=-1, keepdims=True)
        self._np["xpos"][:] = xpos
        self._np["xquat"][:] = xquat
        if m.nsite:
            sb = m.site_bodyid
            site_pos = np.broadcast_to(m.site_pos, (n, m.nsite, 3))
            self._np["site_xpos"][:] = xpos[:, sb] + _quat_rotate(xquat[:, sb], site_pos)

    # ------------------------------------------------------------------ stepping
    @staticmethod
    def _check_actuators(mjm: mujoco.MjModel) -> None:
        """The native backend evaluates ``actuator_force`` for joint actuators with fixed gain, affine bias."""
        for i in range(mjm.nu):
            jt = int(mjm.jnt_type[mjm.actuator_trnid[i, 0]])
            ok = (
                int(mjm.actuator_trntype[i]) in (int(mujoco.mjtTrn.mjTRN_JOINT), int(mujoco.mjtTrn.mjTRN_JOINTINPARENT))
                and int(mjm.actuator_dyntype[i]) == int(mujoco.mjtDyn.mjDYN_NONE)
                and int(mjm.actuator_gaintype[i]) == int(mujoco.mjtGain.mjGAIN_FIXED)
                and int(mjm.actuator_biastype[i])
                in (int(mujoco.mjtBias.mjBIAS_NONE), int(mujoco.mjtBias.mjBIAS_AFFINE))
                and jt in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
            )
            if not ok:
                name = mujoco.mj_id2name(mjm, mujoco.mjtObj.mjOBJ_ACTUATOR, i)
                raise ValueError(
                    f"backend: 'mujoco' supports hinge/slide joint actuators with fixed gain and none/affine bias "
                    f"(position, velocity, motor); actuator {name!r} is not one; use backend 'warp'"
                )

    def _views_of(self, model: mujoco.MjModel) -> dict[str, np.ndarray]:
        """numpy views into ``model`` of the randomized fields (and of ``bvh_aabb`` when body_ipos is one)."""
        views = {f: getattr(model, f) for f in self.randomized_fields}
        if "body_ipos" in self.randomized_fields:
            views["bvh_aabb"] = model.bvh_aabb
        return views

    def _write_world(self, views: dict[str, np.ndarray], w: int) -> None:
        """Write world ``w``'s randomized field values into one model copy (through its ``views``)."""
        for f, v in self._fields_np.items():
            views[f][...] = v[w]
        if "bvh_aabb" in views:
            delta = (views["body_ipos"] - self._ipos0)[self._bvh_body]  # (nbvh, 3) in the body frame
            views["bvh_aabb"][:, :3] = self._bvh_center0 - np.einsum("nij,nj->ni", self._bvh_rot_t, delta)

    def _sync_models(self, start: int, end: int) -> None:
        """Write the per-world field rows of worlds ``[start, end)`` that differ from their pool copies."""
        if not self.randomized_fields:
            return
        k = end - start
        changed = np.zeros(k, dtype=bool)
        for f, v in self._fields_np.items():
            diff = v[start:end] != self._pool_fields[f][:k]
            changed |= diff.reshape(k, -1).any(axis=1)
        for i in np.flatnonzero(changed):  # only worlds whose dynamics changed (resets) or a new chunk
            self._write_world(self._model_views[i], start + int(i))
        for f, v in self._fields_np.items():
            self._pool_fields[f][:k] = v[start:end]

    def step(self) -> None:
        """Advance every world by ``decimation`` physics steps with the current ``ctrl`` and ``xfrc_applied``."""
        a, dec, dt = self._np, self.decimation, self.timestep
        s = self._state64
        s[:, self._sl_qpos] = a["qpos"]
        s[:, self._sl_qvel] = a["qvel"]
        s[:, self._sl_act] = a["act"]
        np.copyto(self._state0, s)
        nu = self.mjm.nu
        self._control64[:, :, :nu] = a["ctrl"][:, None, :]
        self._control64[:, :, nu:] = a["xfrc_applied"].reshape(self.num_envs, 1, -1)
        for (start, end), models in zip(self._chunks, self._chunk_models, strict=True):
            self._sync_models(start, end)
            self._pool.rollout(
                models,
                self._datas,
                s[start:end],
                self._control64[start:end],
                control_spec=_CONTROL,
                skip_checks=True,
                nstep=dec,
                initial_warmstart=self._warmstart[start:end],
                state=self._out_state[start:end],
                sensordata=self._out_sensor[start:end],
                chunk_size=None,
            )
        out = self._out_state
        prev = out[:, -2] if dec > 1 else self._state0
        last = out[:, -1]
        # derived quantities of the last substep
        qd_prev = prev[:, self._sl_qvel]
        acc = (last[:, self._sl_qvel] - qd_prev) / dt
        self._warmstart[:] = acc
        a["qacc"][:] = acc
        self._actuator_force(prev)
        a["sensordata"][:] = self._out_sensor[:, -1]
        np.copyto(s, last)
        a["qpos"][:] = s[:, self._sl_qpos]
        a["qvel"][:] = s[:, self._sl_qvel]
        a["act"][:] = s[:, self._sl_act]
        stalled = s[:, 0] < self._state0[:, 0] + (dec - 0.5) * dt  # rollout stops a world at its first warning
        if stalled.any():
            self._classify_warnings(np.flatnonzero(stalled))

    def _actuator_force(self, state: np.ndarray) -> None:
        """``actuator_force (N, nu)`` at ``state (N, nstate)`` (the start of the last substep) and ``ctrl``."""
        m, a = self.mjm, self._np
        gain = self._fields_np.get("actuator_gainprm")
        bias = self._fields_np.get("actuator_biasprm")
        g = gain[:, :, :3] if gain is not None else m.actuator_gainprm[None, :, :3]
        b = bias[:, :, :3] if bias is not None else m.actuator_biasprm[None, :, :3]
        ctrl = a["ctrl"]
        if m.nu:
            ctrl = np.where(
                m.actuator_ctrllimited, np.clip(ctrl, m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]), ctrl
            )
            length = state[:, 1 + self._act_qadr] * self._act_gear  # time is column 0, qpos follows
            velocity = state[:, self._sl_qvel.start + self._act_dadr] * self._act_gear
            force = g[..., 0] * ctrl + b[..., 0] + b[..., 1] * length + b[..., 2] * velocity
            lo, hi = m.actuator_forcerange[:, 0], m.actuator_forcerange[:, 1]
            a["actuator_force"][:] = np.where(m.actuator_forcelimited, np.clip(force, lo, hi), force)

    def _classify_warnings(self, worlds: np.ndarray) -> None:
        """Replay the last step of the stalled ``worlds`` on a scratch mjData; OR the warnings into ``overflow``."""
        m, d, a = self._replay_model, self._replay_data, self._np
        views = self._views_of(m)
        for w in worlds:  # rare: only worlds that raised a MuJoCo warning
            self._write_world(views, w)
            mujoco.mj_setState(m, d, self._state0[w], _FULL)
            bits = 0
            for _ in range(self.decimation):
                mujoco.mj_setState(m, d, self._control64[w, 0], _CONTROL)
                for wi in range(int(_W.mjNWARNING)):
                    d.warning[wi].number = 0
                mujoco.mj_step(m, d)
                for wi, bit in WARNING_BITS.items():
                    if d.warning[wi].number:
                        bits |= bit
                if bits:
                    break
            a["overflow"][w] |= bits or STALLED_BIT

    def forward(self, mask: torch.Tensor | None = None) -> None:
        """Recompute sensors, actuator forces and accelerations from the current state of the worlds in
        ``mask (N,)`` (all if None); the other worlds are left as they are. One ``mj_forward`` per world on the
        calling thread (the env calls it for the worlds it just reset: a few per step)."""
        m, d, a = self._replay_model, self._replay_data, self._np
        views = self._views_of(m)
        worlds = range(self.num_envs) if mask is None else np.flatnonzero(mask.cpu().numpy())
        for w in worlds:
            w = int(w)
            self._write_world(views, w)
            d.time = self._state64[w, 0]
            d.qpos[:], d.qvel[:], d.act[:] = a["qpos"][w], a["qvel"][w], a["act"][w]
            d.ctrl[:] = a["ctrl"][w]
            d.xfrc_applied[:] = a["xfrc_applied"][w]
            mujoco.mj_forward(m, d)
            a["sensordata"][w] = d.sensordata
            a["actuator_force"][w] = d.actuator_force
            a["qacc"][w] = d.qacc

    # ------------------------------------------------------------------ resets
    def _clear(self, mask: np.ndarray) -> None:
        """mj_resetData of the worlds in ``mask (N,)`` (time, state, inputs, derived values, overflow)."""
        a = self._np
        self._state64[mask] = self._reset_state
        a["qpos"][mask] = self.mjm.qpos0
        for k in ("qvel", "act", "qacc", "ctrl", "actuator_force", "sensordata", "xfrc_applied", "overflow"):
            a[k][mask] = 0
        self._warmstart[mask] = 0.0

    def reset_where(
        self, mask: torch.Tensor, qpos: torch.Tensor, qvel: torch.Tensor, ctrl: torch.Tensor | None = None
    ) -> None:
        """Reset the worlds where ``mask (N,)`` is True to ``qpos (N, nq)``, ``qvel (N, nv)`` and ``ctrl (N, nu)``
        (rows of other worlds are ignored), leaving every other world untouched. Clears the worlds' time, warm
        start, applied forces, ctrl and overflow flags. Sensors of those worlds are refreshed by `forward(mask)`
        or the next `step()`. Vectorised over worlds."""
        mask_np = mask.cpu().numpy().astype(bool, copy=False)
        if not mask_np.any():
            return
        self._clear(mask_np)
        m = mask.unsqueeze(-1)
        self.qpos.copy_(torch.where(m, qpos, self.qpos))
        self.qvel.copy_(torch.where(m, qvel, self.qvel))
        if ctrl is not None:
            self.ctrl.copy_(torch.where(m, ctrl, self.ctrl))

    def overflowed(self) -> torch.Tensor:
        """``(N,)`` bool: worlds that raised a MuJoCo warning (lost contacts/constraints, bad state) since their
        last reset: each froze the world for the rest of its step, so its physics is wrong until reset."""
        return (self.overflow & NATIVE_LOST_DATA) != 0

    def close(self) -> None:
        """Stop the thread pool (also done when the object is collected)."""
        if getattr(self, "_pool", None) is not None:
            self._pool.close()
            self._pool = None

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown
            pass
