"""Sim-to-sim: the exported TorchScript policy in native MuJoCo (CPU) with the deploy-time observation pipeline only.

What the policy sees is what the Go1 measures: the IMU orientation (``base_quat`` framequat sensor) turned into the
projected gravity, the IMU gyro (``imu_gyro``, base frame), the joint encoders (positions and velocities of the
12 motors), and the previous action; the gait input comes from :class:`DeployGaitClock`, the paper's phase equation
run by the controller itself. No simulator state besides those sensors enters the policy (base linear velocity,
contacts and heights are never read); the true base velocity is used only to *score* tracking.

Timing: policy at 50 Hz, physics at 200 Hz (4 ``mj_step`` per action), PD inside the model's position actuators
(kp 20, kv 0.5) with ``ctrl = q_nominal + action_scale * action`` (clipped by the actuators' ctrlrange), as in
training; ``action_scale`` is per joint, the trained env's ``control.joint_scale()`` written into ``policy.json``
(default ``go1.ACTION_SCALE``: 0.6 hip, 1.2 thigh, 1.4 calf [rad]).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from legged_gait.envs.mdp.observations import OBSERVATION_GROUPS, HistoryGroup, ObsGroup
from legged_gait.gaits import CAMP_STANCE, GAITS, STANDING_STANCE, WORLD_GAITS, gait_vector, leg_phases
from legged_gait.robots import go1
from legged_gait.utils.math import vec3

DEPLOY_GAITS = (*WORLD_GAITS, "adaptive")


class DeployGaitClock:
    """The controller's gait clock (paper eq. "leg phase compute"): phi_1 <- (phi_1 + f dt) mod 1.

    ``offsets`` (varphi_2, varphi_3, varphi_4), ``freq`` f [Hz] (0: standing), ``stance`` phi_stance, ``height``
    h_b^cmd [m], ``dt`` [s]. :meth:`observation` is g_t of the env's layout; call :meth:`step` once per action.
    """

    def __init__(
        self,
        offsets: tuple[float, float, float],
        freq: float,
        stance: float,
        height: float,
        dt: float = go1.POLICY_DT,
        phi1: float = 0.0,
    ):
        self.offsets = np.asarray(offsets, dtype=np.float64)
        self.freq, self.stance, self.height, self.dt = float(freq), float(stance), float(height), float(dt)
        self.phi1 = float(phi1) % 1.0

    def step(self) -> None:
        self.phi1 = (self.phi1 + self.freq * self.dt) % 1.0

    def phases(self) -> np.ndarray:
        """(4,) phi_1..phi_4 (FL, FR, RL, RR)."""
        return leg_phases(np.asarray(self.phi1), self.offsets)

    def observation(self) -> np.ndarray:
        """(8,) g_t = [sin 2 pi phi_1, cos 2 pi phi_1, varphi_2..4, f, phi_stance, h_b^cmd] (float32)."""
        return gait_vector(self.phi1, self.offsets, self.freq, self.stance, self.height)


def gait_clock_for(
    gait: str, freq: float = 2.0, stance: float | None = None, height: float = 0.3, dt: float = go1.POLICY_DT
) -> tuple[DeployGaitClock, float]:
    """(clock, mode) of a gait name: mode 0 = gait encoder, 1 = gait generator (``"adaptive"``; the clock then
    shows the training's adaptive default, trot at 2 Hz, which the generator does not read)."""
    if gait not in DEPLOY_GAITS:
        raise ValueError(f"gait {gait!r}: choose one of {list(DEPLOY_GAITS)}")
    if gait == "adaptive":
        return DeployGaitClock(GAITS["trot"], 2.0, 0.5, height, dt), 1.0
    if gait == "standing":
        return DeployGaitClock((0.0, 0.0, 0.0), 0.0, STANDING_STANCE, height, dt), 0.0
    if freq <= 0:
        raise ValueError(f"freq must be > 0 Hz for {gait}, got {freq}")
    return DeployGaitClock(GAITS[gait], freq, CAMP_STANCE[gait] if stance is None else stance, height, dt), 0.0


#: The terms of o_t^p the deploy side can build from the robot's sensors (`DeployObservation.proprio`).
DEPLOY_TERMS = ("projected_gravity", "base_ang_vel", "joint_pos_rel", "joint_vel", "last_action")


#: How exports before the observation table named their proprio terms in ``policy.json`` (the shipped GPU policy's
#: export): those descriptions, read as today's term names.
LEGACY_PROPRIO_NAMES = {
    "base_ang_vel, base frame": "base_ang_vel",
    "joint_pos - nominal": "joint_pos_rel",
    "previous_action": "last_action",
}


@dataclass(frozen=True)
class DeployLayout:
    """What the policy was trained to read: the term names of o_t^p in the env's order and the history length.

    From the run's observation table (:meth:`from_groups`, ``tasks.Run.observation_groups``) or from an export's
    ``policy.json`` (:meth:`from_policy_json`); :meth:`default` is the default table's (42 columns, 5 frames)."""

    proprio_terms: tuple[str, ...]
    history_len: int

    @classmethod
    def from_groups(cls, groups: dict, history_group: str = "proprio_history") -> DeployLayout:
        hist = groups[history_group]
        assert isinstance(hist, HistoryGroup)
        proprio = groups[hist.source]
        assert isinstance(proprio, ObsGroup)
        return cls(tuple(proprio.terms), int(hist.length))

    @classmethod
    def default(cls) -> DeployLayout:
        return cls.from_groups(OBSERVATION_GROUPS)

    @classmethod
    def from_policy_json(cls, meta: dict) -> DeployLayout | None:
        """The layout written by ``export_policy`` (``inputs[0]``: ``proprio_layout`` "name (dim)" and the
        history's shape); None if ``meta`` lacks it (an older export: the default table's then)."""
        try:
            (hist,) = [i for i in meta["inputs"] if i.get("name") == "proprio_history"]
            names, dims = [], []
            for entry in hist["proprio_layout"]:
                name, _, dim = str(entry).rpartition(" (")
                names.append(LEGACY_PROPRIO_NAMES.get(name, name))
                dims.append(int(dim.rstrip(")")))
            width = int(hist["shape"][1])
        except (KeyError, TypeError, ValueError, IndexError):
            return None
        if not dims or sum(dims) <= 0 or width % sum(dims):
            return None
        return cls(tuple(names), width // sum(dims))


class DeployObservation:
    """The robot-side proprioception o_t^p and its history from sensors of a native MuJoCo model.

    Layout (``layout``, default the default table's = the env's ``proprio``): projected gravity (3) from the IMU
    quaternion, gyro (3), joint positions minus nominal (12), joint velocities (12), previous action (12), in the
    order and selection of the trained table; 5 frames. The history is filled with the first observation after
    :meth:`reset`, like the env does at an episode start.
    """

    def __init__(self, model, layout: DeployLayout | None = None):
        import mujoco

        def sensor(name: str) -> slice:
            i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
            if i < 0:
                raise KeyError(f"sensor {name!r} is not in the model")
            adr = int(model.sensor_adr[i])
            return slice(adr, adr + int(model.sensor_dim[i]))

        self._quat = sensor("base_quat")
        self._gyro = sensor("imu_gyro")
        jids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in go1.JOINT_NAMES]
        if min(jids) < 0:
            raise KeyError("the model lacks some of the Go1 joints")
        self._qadr = np.array([model.jnt_qposadr[j] for j in jids])
        self._vadr = np.array([model.jnt_dofadr[j] for j in jids])
        self.nominal = np.asarray(go1.NOMINAL_JOINT_POS, dtype=np.float64)
        self.layout = DeployLayout.default() if layout is None else layout
        unknown = [t for t in self.layout.proprio_terms if t not in DEPLOY_TERMS]
        if unknown:
            raise KeyError(f"the deploy side cannot measure the proprio term(s) {unknown}; it builds {DEPLOY_TERMS}")
        self.history: deque[np.ndarray] = deque(maxlen=self.layout.history_len)

    def joint_pos(self, data) -> np.ndarray:
        """(12,) joint encoder positions [rad], model order."""
        return data.qpos[self._qadr].copy()

    def proprio(self, data, last_action: np.ndarray) -> np.ndarray:
        """o_t^p (42 columns in the default layout) from the sensors of ``data`` (after ``mj_forward`` /
        ``mj_step``) and the previous action."""
        w, x, y, z = data.sensordata[self._quat] / np.linalg.norm(data.sensordata[self._quat])
        # third row of R(q) (body -> world) is the world z axis in body coordinates; gravity is -z
        gravity = -np.array([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)])
        gyro = data.sensordata[self._gyro]
        terms = {
            "projected_gravity": gravity,
            "base_ang_vel": gyro,
            "joint_pos_rel": data.qpos[self._qadr] - self.nominal,
            "joint_vel": data.qvel[self._vadr],
            "last_action": last_action,
        }
        return np.concatenate([terms[name] for name in self.layout.proprio_terms]).astype(np.float32)  # the env's

    def reset(self, data, last_action: np.ndarray) -> np.ndarray:
        o = self.proprio(data, last_action)
        self.history.clear()
        for _ in range(self.layout.history_len):
            self.history.append(o)
        return np.concatenate(list(self.history))

    def update(self, data, last_action: np.ndarray) -> np.ndarray:
        """Append the current o_t^p; returns the history (210 columns in the default layout), oldest first."""
        if not self.history:
            return self.reset(data, last_action)
        self.history.append(self.proprio(data, last_action))
        return np.concatenate(list(self.history))


@dataclass
class Sim2SimResult:
    """Outcome of a sim2sim run. Velocities in the base frame: v [m/s], omega_z [rad/s]; RMSE over the steps after
    ``transient_s`` until the end or a fall; NaN if there were none."""

    gait: str
    freq: float
    command: tuple[float, float, float]
    duration_s: float
    stayed_up: bool
    fall_time_s: float | None
    transient_s: float
    rmse_vx: float
    rmse_vy: float
    rmse_wz: float
    mean_vx: float
    mean_vy: float
    mean_wz: float
    mean_base_height: float
    distance_x: float
    steps: int
    video: str | None = None
    # the measured gait after the transient (`legged_gait.analysis.metrics.gait_fidelity`; contact = ||foot force|| >
    # 1 N): duty factor per foot (FL, FR, RL, RR), phase offsets of FR, RL, RR to FL, mean touch-downs per second,
    # and against the commanded gait (None for standing and the gait generator): the largest circular distance of
    # the offsets to the commanded ones [cycles] and the largest |duty - phi_stance|
    duty: list[float] | None = None
    offsets: list[float] | None = None
    step_freq: float | None = None
    offset_error: float | None = None
    duty_error: float | None = None

    def to_dict(self) -> dict:
        """The fields; non-finite numbers (nothing scored) as None: strict JSON (`legged_gait.utils.cli.jsonable`)."""
        from legged_gait.utils.cli import jsonable

        return jsonable(asdict(self))


def load_policy(path: str | Path) -> torch.jit.ScriptModule:
    """The exported TorchScript policy (``export_policy.py``) on the CPU, eval mode."""
    if not Path(path).is_file():
        raise FileNotFoundError(f"policy: no file at {path}")
    policy = torch.jit.load(str(path), map_location="cpu")
    policy.eval()
    return policy


def run_sim2sim(
    policy,
    gait: str = "trot",
    freq: float = 2.0,
    command: tuple[float, float, float] = (1.0, 0.0, 0.0),
    duration_s: float = 10.0,
    stance: float | None = None,
    height: float = 0.3,
    transient_s: float | None = None,
    video_path: str | Path | None = None,
    model=None,
    trunk_contact_force: float = 1.0,
    contact_force: float = 1.0,
    min_base_height: float = 0.05,
    log: Callable[[str], None] | None = None,
    action_scale=None,
    layout: DeployLayout | None = None,
) -> Sim2SimResult:
    """Run ``policy`` (TorchScript, ``(proprio_history, command, gait, mode) -> action``) in native MuJoCo.

    ``model``: default Go1 on an infinite floor (`legged_gait.sim.scene.go1_on_floor`), started from its ``home``
    keyframe. A fall is trunk contact above ``trunk_contact_force`` [N], the base below ``min_base_height`` [m] or a
    non-finite state; the run stops there. A foot is in contact above ``contact_force`` [N] (the measured gait).
    ``transient_s`` (default min(1 s, duration / 2)) is skipped by the RMSE.
    ``action_scale`` (12,): the policy's joint-target scale (its ``policy.json``); default ``go1.ACTION_SCALE``.
    ``layout``: the observation layout the policy was trained on (its ``policy.json``, `DeployLayout`); default the
    default table's.
    """
    import mujoco

    scale = np.asarray(go1.ACTION_SCALE if action_scale is None else action_scale, dtype=np.float64)
    from legged_gait.sim.scene import go1_on_floor

    model = model if model is not None else go1_on_floor()
    model.opt.timestep = go1.PHYSICS_DT
    decimation = int(round(go1.POLICY_DT / model.opt.timestep))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home"))
    obs_pipe = DeployObservation(model, layout)
    data.ctrl[:] = obs_pipe.nominal
    mujoco.mj_forward(model, data)
    clock, mode = gait_clock_for(gait, freq, stance, height)
    cmd = np.zeros(3) if gait == "standing" else np.asarray(command, dtype=np.float64)
    trunk_sensor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, "trunk_contact")
    trunk_adr = int(model.sensor_adr[trunk_sensor])
    foot_adr = [
        int(model.sensor_adr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, f"{foot}_force")])
        for foot in go1.FOOT_NAMES
    ]
    transient = min(1.0, 0.5 * duration_s) if transient_s is None else transient_s

    video = None
    if video_path is not None:
        from legged_gait.analysis.render import VideoRecorder

        video = VideoRecorder(model, video_path, fps=1.0 / go1.POLICY_DT)
    cmd_t = torch.tensor(cmd, dtype=torch.float32).unsqueeze(0)
    mode_t = torch.tensor([[mode]], dtype=torch.float32)
    action = np.zeros(12)
    history = obs_pipe.reset(data, action.astype(np.float32))
    steps = int(round(duration_s / go1.POLICY_DT))
    vel, heights, contacts = [], [], []
    fall_time, k = None, 0
    x0 = float(data.qpos[0])
    try:
        for k in range(steps):
            with torch.inference_mode():
                out = policy(
                    torch.from_numpy(history).unsqueeze(0),
                    cmd_t,
                    torch.from_numpy(clock.observation()).unsqueeze(0),
                    mode_t,
                )
            action = np.clip(out[0].numpy().astype(np.float64), -10.0, 10.0)
            data.ctrl[:] = obs_pipe.nominal + scale * action
            for _ in range(decimation):
                mujoco.mj_step(model, data)
            clock.step()
            history = obs_pipe.update(data, action.astype(np.float32))
            # scoring only (true state; not seen by the policy)
            quat = data.qpos[3:7] / np.linalg.norm(data.qpos[3:7])
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, quat)
            v_base = rot.reshape(3, 3).T @ data.qvel[:3]
            vel.append([v_base[0], v_base[1], data.qvel[5]])
            heights.append(float(data.qpos[2]))
            contacts.append([np.linalg.norm(data.sensordata[a : a + 3]) > contact_force for a in foot_adr])
            if video is not None:
                video.overlay = [
                    ("gait", gait),
                    ("f", "-" if gait in ("standing", "adaptive") else f"{clock.freq:g} Hz"),
                    ("t", f"{(k + 1) * go1.POLICY_DT:.2f} s"),
                    ("cmd", f"vx {cmd[0]:+.2f} vy {cmd[1]:+.2f} wz {cmd[2]:+.2f}"),
                    ("meas", f"vx {v_base[0]:+.2f} vy {v_base[1]:+.2f} wz {data.qvel[5]:+.2f}"),
                ]
                video.frame(data)
            finite = np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all()
            trunk_force = float(np.linalg.norm(data.sensordata[trunk_adr : trunk_adr + 3]))
            if not finite or trunk_force > trunk_contact_force or data.qpos[2] < min_base_height:
                fall_time = (k + 1) * go1.POLICY_DT
                break
    finally:
        if video is not None:
            video.close()
    v = np.array(vel) if vel else np.zeros((0, 3))
    t = (np.arange(len(v)) + 1) * go1.POLICY_DT
    m = t > transient + 1e-9
    err = v[m] - cmd[None, :]
    with np.errstate(invalid="ignore"):
        rmse = np.sqrt((err**2).mean(axis=0)) if m.any() else np.full(3, np.nan)
        mean_v = v[m].mean(axis=0) if m.any() else np.full(3, np.nan)
    fid = _measured_gait(np.array(contacts, dtype=bool), m, gait, clock)
    res = Sim2SimResult(
        gait=gait,
        freq=0.0 if gait == "standing" else clock.freq,
        command=vec3(cmd),
        duration_s=float(duration_s),
        stayed_up=fall_time is None,
        fall_time_s=fall_time,
        transient_s=float(transient),
        rmse_vx=float(rmse[0]),
        rmse_vy=float(rmse[1]),
        rmse_wz=float(rmse[2]),
        mean_vx=float(mean_v[0]),
        mean_vy=float(mean_v[1]),
        mean_wz=float(mean_v[2]),
        mean_base_height=float(np.mean(heights)) if heights else float("nan"),
        distance_x=float(data.qpos[0] - x0),
        steps=len(v),
        video=None if video is None else str(video.path),
        **fid,
    )
    if log is not None:
        log(f"[sim2sim] {gait}: stayed up {res.stayed_up}, RMSE v_x {res.rmse_vx:.3f} m/s after {transient:g} s")
    return res


def _measured_gait(contacts: np.ndarray, scored: np.ndarray, gait: str, clock: DeployGaitClock) -> dict:
    """Sim2SimResult's gait fields from the contacts (T, 4) of the scored steps ``scored (T,)``."""
    from legged_gait.analysis.metrics import gait_fidelity

    empty = {"duty": None, "offsets": None, "step_freq": None, "offset_error": None, "duty_error": None}
    if gait == "standing" or clock.freq <= 0.0 or contacts.shape[0] == 0 or not scored.any():
        return empty
    fid = gait_fidelity(contacts[None], clock.freq, go1.POLICY_DT, valid=scored[None])
    duty, offsets = fid.duty[0], fid.offsets[0]
    out = {
        "duty": [float(x) for x in duty],
        "offsets": [float(x) for x in offsets],
        "step_freq": float(np.nanmean(fid.step_freq[0])) if np.isfinite(fid.step_freq[0]).any() else None,
        "offset_error": None,
        "duty_error": None,
    }
    if gait != "adaptive":  # the gait generator has no commanded pattern
        d = np.abs(offsets - clock.offsets)
        dist = np.minimum(d, 1.0 - d)
        out["offset_error"] = float(np.max(dist)) if np.isfinite(dist).all() else None
        out["duty_error"] = float(np.max(np.abs(duty - clock.stance))) if np.isfinite(duty).all() else None
    return out
