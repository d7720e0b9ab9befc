"""Tracking of a whole CAMP source dataset (`legged_gait.motion.tracking` tracks one clip): the per-clip metrics and
checks, the controller variants tried per clip, and the tracked dataset that ships
(``legged_gait.scripts.track_camp_dataset``).
"""

from __future__ import annotations

import hashlib
import pickle
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from legged_gait.motion.dataset import (
    BASE_LIN_VEL,
    FPS,
    JOINT_POS,
    JOINT_VEL,
    LIMIT_TOLERANCE,
    SPEED_TOLERANCE,
    STATE_DIM,
    speed_errors,
    stance_mask,
)
from legged_gait.motion.dataset_fidelity import PATTERN_TOLERANCE, clip_fidelity, contact_flags, cycle_touchdowns
from legged_gait.motion.kinematics import joint_limit_margin, quat_to_rotmat
from legged_gait.motion.tracking import (
    VELOCITY_LIMITS,
    ClipReference,
    Go1Sim,
    TrackedClip,
    TrackingCfg,
    track_clip,
)
from legged_gait.robots import go1

DEFAULT_TRACKING = TrackingCfg()  # the default of track_dataset (one instance, as a default argument is)


def _roll_pitch(quat: np.ndarray) -> np.ndarray:
    rot = quat_to_rotmat(quat)
    return np.stack([np.arctan2(rot[..., 2, 1], rot[..., 2, 2]), -np.arcsin(np.clip(rot[..., 2, 0], -1, 1))], -1)


def tracking_metrics(tracked: TrackedClip, ref: ClipReference) -> dict[str, float]:
    """Errors of the recorded window against the reference's frames at the same phase (frame j <-> j)."""
    frames = tracked.states.shape[0]
    idx = np.arange(frames) % ref.period
    q_ref = ref.qpos[idx, 7:]
    err_q = tracked.states[:, JOINT_POS] - q_ref
    err_h = tracked.base_pos[:, 2] - ref.qpos[idx, 2]
    err_rp = _roll_pitch(tracked.base_quat) - _roll_pitch(ref.qpos[idx, 3:7])
    mean_v = tracked.states[:-1, BASE_LIN_VEL].mean(0)
    mean_wz = float(tracked.states[:-1, 29].mean())
    schedule = stance_mask(np.arange(frames) / FPS, ref.gait_params)
    cmd = ref.command
    return {
        "joint_rms": float(np.sqrt(np.mean(err_q**2))),
        "height_error": float(np.abs(err_h).mean()),
        "attitude_error": float(np.sqrt(np.mean(err_rp**2))),
        "mean_vx": float(mean_v[0]),
        "mean_vy": float(mean_v[1]),
        "mean_wz": mean_wz,
        "speed_error": float(np.linalg.norm(mean_v[:2] - cmd[:2])),
        "yaw_rate_error": float(abs(mean_wz - cmd[2])),
        "contact_match": contact_match(tracked.contact, schedule),
        "trunk_clearance": tracked.trunk_clearance,
        "body_contact": tracked.body_contact,
        "joint_margin": float(joint_limit_margin(tracked.states[:, JOINT_POS]).min()),
        "max_action": float(np.abs(tracked.actions[tracked.start :]).max()),
        "joint_speed": float(np.max(np.abs(tracked.states[:, JOINT_VEL]) / VELOCITY_LIMITS)),
        "saturation": tracked.saturation,
    }


def contact_match(contact: np.ndarray, schedule: np.ndarray) -> float:
    """Fraction of (frame, foot) where the foot's contact (F, 4) is the schedule's (F, 4), over the frames that are
    not next to a scheduled touch-down or lift-off of that foot (at 50 Hz a transition is only known to a frame)."""
    steady = np.ones_like(schedule)
    steady[1:] &= schedule[1:] == schedule[:-1]
    steady[:-1] &= schedule[:-1] == schedule[1:]
    return float(np.mean(contact[steady] == schedule[steady]))


def _planar_state(mean_v: np.ndarray) -> np.ndarray:
    """(C, 2, 30) two-frame states whose first frame carries the planar velocities ``mean_v`` (C, 2)."""
    states = np.zeros((mean_v.shape[0], 2, STATE_DIM))
    states[:, 0, BASE_LIN_VEL.start : BASE_LIN_VEL.start + 2] = mean_v
    return states


def tracking_problems(metrics: dict[str, float], ref: ClipReference, cfg: TrackingCfg) -> list[str]:
    """Why a tracked clip is rejected (empty: kept)."""
    out = []
    checks = [
        (metrics["trunk_clearance"] >= cfg.min_trunk_clearance, f"trunk {metrics['trunk_clearance']:.3f} m high"),
        (not metrics["body_contact"], "a thigh, calf or the trunk touched the ground"),
        (metrics["joint_rms"] <= cfg.max_joint_rms, f"joint RMS error {metrics['joint_rms']:.3f} rad"),
        (metrics["height_error"] <= cfg.max_height_error, f"height error {metrics['height_error']:.3f} m"),
        (metrics["attitude_error"] <= cfg.max_attitude_error, f"roll/pitch error {metrics['attitude_error']:.3f} rad"),
        (metrics["contact_match"] >= cfg.min_contact_match, f"contact schedule match {metrics['contact_match']:.2f}"),
        (metrics["joint_margin"] >= -LIMIT_TOLERANCE, f"joint limit exceeded by {-metrics['joint_margin']:.3f} rad"),
        (metrics["joint_speed"] <= 1.0, f"joint speed {metrics['joint_speed']:.2f} x the motor's limit"),
    ]
    out += [msg for ok, msg in checks if not ok]
    mean_v = np.array([[metrics["mean_vx"], metrics["mean_vy"]]])
    err, allowed = speed_errors({"states": _planar_state(mean_v), "command": ref.command[None]})
    if err[0] > allowed[0]:
        out.append(
            f"base speed ({metrics['mean_vx']:+.3f}, {metrics['mean_vy']:+.3f}) m/s off the command "
            f"({ref.command[0]:+.3f}, {ref.command[1]:+.3f}) by {err[0]:.3f} m/s (> {allowed[0]:.3f})"
        )
    allowed_wz = max(cfg.yaw_rate_tolerance, SPEED_TOLERANCE * abs(float(ref.command[2])))
    if metrics["yaw_rate_error"] > allowed_wz:
        out.append(f"yaw rate {metrics['mean_wz']:+.3f} rad/s off the command {ref.command[2]:+.3f}")
    return out


def fidelity_cost(tracked: TrackedClip, ref: ClipReference, tolerance: float = PATTERN_TOLERANCE) -> float:
    """How far a recording is from showing its gait (`legged_gait.motion.dataset_fidelity`, from its own foot
    forces; 0 is best): 10 if it misses the pattern target, plus the touch-downs off one per whole step cycle (per
    cycle, summed over the feet), the largest offset error and the largest |duty error| in units of ``tolerance``,
    and the base roll- and pitch-rate std in rad/s (jitter)."""
    clip = {
        "grf": tracked.grf[None],
        "states": tracked.states[None],
        "gait_params": ref.gait_params[None],
        "fps": np.array(FPS),
    }
    fid = clip_fidelity(clip, tolerance=tolerance)
    counts, whole = cycle_touchdowns(contact_flags(clip["grf"]), clip["gait_params"], FPS)
    off_cycles = np.where(whole, np.abs(counts - 1), 0).sum(axis=2) / np.maximum(whole.sum(axis=2), 1)
    offset = np.nan_to_num(fid.offset_error, nan=0.5).max() / tolerance
    duty = np.abs(fid.duty_error).max() / tolerance
    jitter = float(fid.roll_rate_std[0] + fid.pitch_rate_std[0])
    return float(10.0 * (not fid.pattern_ok[0]) + off_cycles.sum() + offset + duty + jitter)


#: Controller settings tried in turn for a clip until one passes :func:`tracking_problems` (overrides of
#: :class:`TrackingCfg`; the closed loop is sensitive to them, so a clip that one setting loses another may keep).
TRACKING_VARIANTS: tuple[dict, ...] = (
    {},
    {"kp_attitude": 300.0, "kd_attitude": 30.0},
    {"early_touchdown": 0.3},
    {"target_limit_margin": 0.02},
    {"step_position_gain": 0.3, "raibert_gain": 0.2},
    {"stance_ik": False},
    {"kp_attitude": 300.0, "kd_attitude": 30.0, "target_limit_margin": 0.02, "lead_in_s": 1.5},
)


#: ranges of the seeded random controller settings tried after :data:`TRACKING_VARIANTS` (``track_dataset``'s
#: ``random_tries``): gains scaled log-uniformly by 1/2 .. 2 from the defaults, the rest uniform in these bounds
RANDOM_GAINS = ("kp_height", "kd_height", "kp_planar", "kd_planar", "kp_attitude", "kd_attitude", "kp_yaw", "kd_yaw")
RANDOM_RANGES = {
    "raibert_gain": (0.0, 0.3),
    "step_position_gain": (0.0, 1.0),
    "early_touchdown": (0.2, 0.8),
    "target_limit_margin": (0.0, 0.08),
    "lead_in_s": (0.5, 2.0),
    "max_step_correction": (0.04, 0.14),
}


#: the random settings a dataset run tries after the variants (``track_camp_dataset --random-tries``, motion_gap)
RANDOM_TRIES = 12


def _clip_seed(ref: ClipReference) -> int:
    """Seed of a clip's random settings from its condition, command and height (not its index in a file)."""
    key = np.concatenate([ref.gait_params, ref.command, [ref.base_height]]).astype(np.float32).tobytes()
    return int.from_bytes(hashlib.sha1(key).digest()[:8], "little")


def random_variant(rng: np.random.Generator, cfg: TrackingCfg) -> dict:
    """One random controller setting (overrides of ``cfg``) from :data:`RANDOM_GAINS` / :data:`RANDOM_RANGES`."""
    out: dict = {k: float(getattr(cfg, k) * 2.0 ** rng.uniform(-1.0, 1.0)) for k in RANDOM_GAINS}
    out.update({k: float(rng.uniform(*bounds)) for k, bounds in RANDOM_RANGES.items()})
    out["stance_ik"] = bool(rng.random() < 0.7)
    return out


@dataclass
class TrackingRow:
    """The outcome for one source clip: its index, the variant that was kept (or the last one tried), metrics
    and problems (empty: kept)."""

    clip: int
    name: str
    gait_params: np.ndarray
    command: np.ndarray
    base_height: float
    paper: bool
    variant: int  # index into the settings tried: TRACKING_VARIANTS, then the random ones
    setting: dict  # the overrides of that setting
    metrics: dict
    problems: list[str]
    tracked: TrackedClip | None = None


def track_dataset(
    data: dict[str, np.ndarray],
    cfg: TrackingCfg = DEFAULT_TRACKING,
    variants: tuple[dict, ...] = TRACKING_VARIANTS,
    clips: np.ndarray | None = None,
    log=None,
    random_tries: int = 0,
    cache: Path | None = None,
    select: str = "first",
) -> list[TrackingRow]:
    """Track every clip of ``data`` (or the indices ``clips``) with ``cfg`` and, if rejected, each of
    ``variants`` (overrides of ``cfg``) in turn, then up to ``random_tries`` settings of :func:`random_variant`
    (seeded by the clip's condition, command and height, so a run is reproducible); one :class:`TrackingRow` per
    clip (``tracked`` set for kept clips). ``cache``: a folder keeping each (clip, setting) outcome, keyed by
    the clip's arrays, the setting and the robot model, so an interrupted or extended run resumes (delete it after
    changing the controller's code). ``select``: ``"first"`` keeps the first setting that passes (the shipped
    dataset's rule); ``"fidelity"`` tries every setting and keeps, of those that pass, the one of least
    :func:`fidelity_cost` (the recording that best shows its gait)."""
    from dataclasses import replace

    if select not in ("first", "fidelity"):
        raise ValueError(f"track_dataset: select must be 'first' or 'fidelity', got {select!r}")

    sim = Go1Sim(cfg.floor_friction)
    rows = []
    idx = np.arange(len(data["gait_names"])) if clips is None else np.asarray(clips)
    for n, c in enumerate(idx):
        ref = ClipReference.from_dataset(data, int(c))
        rng = np.random.default_rng(_clip_seed(ref))
        tries = list(variants or ({},)) + [random_variant(rng, cfg) for _ in range(random_tries)]
        best: tuple | None = None  # (cost, index, overrides, metrics, problems, tracked) of select="fidelity"
        for k, overrides in enumerate(tries):
            chosen = k
            setting = replace(cfg, **overrides)
            path = None
            if cache is not None:
                key = hashlib.sha1(
                    ref.qpos.tobytes() + ref.qvel.tobytes() + repr(setting).encode() + sim.fingerprint.encode()
                ).hexdigest()[:20]
                path = Path(cache) / f"{key}.pkl"
            if path is not None and path.is_file():
                tracked = pickle.loads(path.read_bytes())[0]
            else:
                tracked = track_clip(sim, ref, setting)
                if path is not None:
                    path.parent.mkdir(parents=True, exist_ok=True)
                    path.write_bytes(pickle.dumps((tracked,)))
            metrics = tracking_metrics(tracked, ref)
            problems = tracking_problems(metrics, ref, setting)
            if select == "first":
                if not problems:
                    break
                continue
            cost = fidelity_cost(tracked, ref) if not problems else np.inf
            if best is None or cost < best[0] or (best[0] == np.inf and k == len(tries) - 1):
                best = (cost, k, overrides, metrics, problems, tracked)
        if select == "fidelity" and best is not None:
            _, chosen, overrides, metrics, problems, tracked = best
        paper = bool(data["paper"][c]) if "paper" in data else False
        rows.append(
            TrackingRow(
                int(c),
                ref.name,
                ref.gait_params,
                ref.command,
                ref.base_height,
                paper,
                chosen,
                overrides,
                metrics,
                problems,
                None if problems else tracked,
            )
        )
        if log is not None:
            log(
                f"clip {n + 1}/{len(idx)} ({c}, {ref.name}): "
                f"{'kept' if not problems else problems[0]} (variant {chosen})"
            )
    return rows


#: mantissa bits kept per stored array (``legged_gait.motion.dataset.round_mantissa``): relative error 1.2e-4 of
#: the CAMP state, 7.6e-6 of the trunk position (0.04 mm at 5 m), 3e-5 of the quaternion, 2e-3 of the forces
STORED_MANTISSA_BITS = {"states": 12, "base_pos": 16, "base_quat": 14, "grf": 8}


def tracked_dataset(rows: list[TrackingRow], source: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The kept clips of ``rows`` (in order) as a dataset dict in the file format (``legged_gait.motion.dataset``):
    simulated states, trunk pose and foot forces (rounded, :data:`STORED_MANTISSA_BITS`), the source clip's gait
    parameters, name, command, trunk height and paper flag, and ``source_clip``."""
    from legged_gait.motion.dataset import round_mantissa

    kept = [r for r in rows if r.tracked is not None]
    if not kept:
        raise ValueError("tracked_dataset: no clip was kept")
    arrays = {k: np.stack([getattr(r.tracked, k) for r in kept]) for k in STORED_MANTISSA_BITS}
    arrays = {k: round_mantissa(v, STORED_MANTISSA_BITS[k]) for k, v in arrays.items()}
    quat = arrays["base_quat"].astype(np.float64)
    arrays["base_quat"] = round_mantissa(quat / np.linalg.norm(quat, axis=-1, keepdims=True), 14)
    return {
        **arrays,
        "gait_params": np.stack([r.gait_params for r in kept]).astype(np.float32),
        "gait_names": np.array([r.name for r in kept]),
        "speed": np.array([r.command[0] for r in kept], dtype=np.float32),
        "command": np.stack([r.command for r in kept]).astype(np.float32),
        "base_height": np.array([r.base_height for r in kept], dtype=np.float32),
        "paper": np.array([r.paper for r in kept], dtype=bool),
        "source_clip": np.array([r.clip for r in kept], dtype=np.int64),
        "fps": np.array(FPS, dtype=np.int64),
        "joint_names": np.array(go1.JOINT_NAMES),
    }
