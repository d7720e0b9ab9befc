"""CAMP motion dataset: gait table, contact schedule, clip assembly (IK) and the ``.npz`` file format.

File ``resources/robots/go1/camp_dataset.npz`` (written by ``legged_gait.scripts.generate_camp_dataset``),
C clips of F = ``NUM_FRAMES`` = 101 frames at t = 0, 0.02, ..., 2.0 s (``FPS`` = 50; 100 transitions spanning
the paper's 2 s; every clip holds a whole number of gait cycles, so the last frame repeats the first one up to
the forward displacement of the base):

==============  =================  ========================================================================
key             shape / dtype      content
==============  =================  ========================================================================
``states``      (C, F, 30) f32     CAMP state = joint pos (12, absolute, rad, model order), joint vel (12,
                                   rad/s), base linear velocity (3, m/s), base angular velocity (3, rad/s),
                                   both velocities in the base frame (``CAMP_STATE_LAYOUT``, the table the
                                   ``camp_state`` obs is built from)
``base_pos``    (C, F, 3) f32      trunk origin in the world, m (ground plane z = 0)
``base_quat``   (C, F, 4) f32      trunk orientation (w, x, y, z), base -> world
``grf``         (C, F, 4, 3) f32   ground reaction force on each foot (world frame, N) from the optimization
``gait_params`` (C, 5) f32         (phi_2, phi_3, phi_4, phi_stance, f [Hz]), layout of the ``camp_cond`` obs
``gait_names``  (C,) str           gait name per clip
``speed``       (C,) f32           commanded (= average) forward speed, m/s (= ``command[:, 0]``)
``command``     (C, 3) f32         (optional) body twist command (v_x, v_y [m/s], omega_z [rad/s]) of the
                                   trunk origin in the base frame (= its average over the clip)
``base_height`` (C,) f32           (optional) target trunk height of the optimization, m
``paper``       (C,) bool          (optional) the clip is one of the paper's table clips (``--subset paper``)
``source_clip`` (C,) int64         (optional) index of the clip in the trajectory-optimization file it was
                                   tracked from (``legged_gait.motion.tracking``)
``mirrored``    (C,) bool          (optional) the clip is the left-right mirror image of the tracked recording of
                                   ``source_clip`` (:func:`mirror_clips`), not a recording itself
``fps``         () int64           50
``joint_names`` (12,) str          ``legged_gait.robots.go1.JOINT_NAMES``
==============  =================  ========================================================================

Leg phase (paper eq. "leg phase"): phi_1(t) = f t mod 1, phi_i = (phi_1 + varphi_i) mod 1 for the legs
FR, RL, RR; a leg is in stance while its phase is below phi_stance.

Subsets (:func:`select_subset`): ``"all"`` every clip, ``"paper"`` the ten clips of the paper's table (five
gaits x 2 / 4 Hz at 0.5 m/s straight ahead, trunk height 0.30 m; flagged by ``paper``).
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from legged_gait import gaits
from legged_gait.gaits import CAMP_GAITS
from legged_gait.motion.kinematics import inverse_kinematics, joint_limit_margin, joint_velocities, quat_to_rotmat
from legged_gait.robots.go1 import CAMP_DATASET, JOINT_NAMES, MIRROR_JOINT_PERM, MIRROR_JOINT_SIGN, MIRROR_LEGS

CAMP_FREQS = (2.0, 4.0)  # Hz, slow and fast clip per gait
FPS = 50
CLIP_DURATION = 2.0  # s
NUM_FRAMES = int(round(CLIP_DURATION * FPS)) + 1
#: The CAMP state s_t, in order: (quantity, width). The one table of its layout: the dataset's ``states`` columns
#: (`make_clip`) and the env's ``camp_state`` observation group (`legged_gait.envs.mdp.observations`, one term per
#: entry, same names) both read it. Joint quantities in model joint order, velocities in the base frame.
CAMP_STATE_LAYOUT: tuple[tuple[str, int], ...] = (
    ("joint_pos", len(JOINT_NAMES)),  # rad, absolute
    ("joint_vel", len(JOINT_NAMES)),  # rad/s
    ("base_lin_vel", 3),  # m/s
    ("base_ang_vel", 3),  # rad/s
)


def _layout_slices(layout: tuple[tuple[str, int], ...]) -> dict[str, slice]:
    out, start = {}, 0
    for name, width in layout:
        out[name] = slice(start, start + width)
        start += width
    return out


#: {quantity: its columns of the CAMP state}
CAMP_STATE_SLICES: dict[str, slice] = _layout_slices(CAMP_STATE_LAYOUT)
STATE_DIM = sum(width for _, width in CAMP_STATE_LAYOUT)
JOINT_POS = CAMP_STATE_SLICES["joint_pos"]
JOINT_VEL = CAMP_STATE_SLICES["joint_vel"]
BASE_LIN_VEL = CAMP_STATE_SLICES["base_lin_vel"]
BASE_ANG_VEL = CAMP_STATE_SLICES["base_ang_vel"]

REQUIRED_KEYS = ("states", "base_pos", "base_quat", "grf", "gait_params", "gait_names", "speed", "fps", "joint_names")
OPTIONAL_KEYS = ("command", "base_height", "paper", "source_clip", "mirrored")
PER_CLIP_KEYS = ("states", "base_pos", "base_quat", "grf", "gait_params", "gait_names", "speed", *OPTIONAL_KEYS)
DATASET_SUBSETS = ("all", "paper")
PAPER_SPEED = 0.5  # m/s, forward speed of the paper's table clips
PAPER_HEIGHT = 0.30  # m, trunk height of the paper's table clips
# speed check (``command`` present): a clip's mean base-frame planar velocity (v_x, v_y) over its transitions must be
# within SPEED_TOLERANCE x |command_xy|, at least SPEED_FLOOR m/s (clips stepping in place), of the command's
SPEED_TOLERANCE = 0.10
SPEED_FLOOR = 0.05  # m/s
# joint positions may pass the joint range by this much (MuJoCo's soft joint limits in the simulated clips)
LIMIT_TOLERANCE = 0.02  # rad


def gait_params(name: str, freq: float) -> np.ndarray:
    """(5,) gait parameters (phi_2, phi_3, phi_4, phi_stance, f) of a gait of :data:`CAMP_GAITS` (dataset names,
    `legged_gait.gaits`) at ``freq`` Hz."""
    *offsets, stance = CAMP_GAITS[name]
    return gaits.camp_condition(offsets, stance, freq)


def clip_times(duration: float = CLIP_DURATION, fps: int = FPS) -> np.ndarray:
    """(F,) frame times in s, 0 .. duration inclusive at ``fps``."""
    return np.arange(int(round(duration * fps)) + 1, dtype=np.float64) / fps


def leg_phases(t: np.ndarray, params: np.ndarray) -> np.ndarray:
    """Leg phases (..., 4) in [0, 1) at times ``t`` (...) s for gait parameters ``params`` (5,), phi_1(0) = 0."""
    params = np.asarray(params, dtype=np.float64)
    return gaits.leg_phases(np.asarray(t, dtype=np.float64) * params[4], params[:3])


def stance_mask(t: np.ndarray, params: np.ndarray) -> np.ndarray:
    """Scheduled stance (..., 4) bool at times ``t`` (...) s: phase < phi_stance."""
    return leg_phases(t, params) < params[3]


def make_clip(
    name: str,
    params: np.ndarray,
    speed: float,
    samples: dict[str, np.ndarray],
    command: tuple[float, float, float] | None = None,
    base_height: float = PAPER_HEIGHT,
    paper: bool = False,
) -> dict[str, np.ndarray | str | float]:
    """Assemble one clip from a sampled base/foot trajectory by inverse kinematics.

    ``samples`` (F frames) holds ``base_pos`` (F, 3) m, ``base_quat`` (F, 4), ``base_lin_vel`` (F, 3) m/s world
    frame, ``base_ang_vel`` (F, 3) rad/s base frame, ``feet`` (F, 4, 3) m and ``feet_vel`` (F, 4, 3) m/s world
    frame, ``grf`` (F, 4, 3) N (e.g. ``TOSolution.sample``). Joint velocities are the analytic time derivative of
    the IK (:func:`legged_gait.motion.kinematics.joint_velocities`). Returns the per-clip arrays of the file
    format plus ``ik_error`` (F, 4) m (FK residual of the IK). ``command`` (v_x, v_y, omega_z) defaults to
    (``speed``, 0, 0).
    """
    joint_pos, ik_error = inverse_kinematics(samples["base_pos"], samples["base_quat"], samples["feet"])
    joint_vel = joint_velocities(
        joint_pos,
        samples["base_quat"],
        samples["base_lin_vel"],
        samples["base_ang_vel"],
        samples["feet"],
        samples["feet_vel"],
        samples["base_pos"],
    )
    rot = quat_to_rotmat(samples["base_quat"])
    lin_vel_body = np.einsum("fji,fj->fi", rot, samples["base_lin_vel"])
    parts = {
        "joint_pos": joint_pos,
        "joint_vel": joint_vel,
        "base_lin_vel": lin_vel_body,
        "base_ang_vel": samples["base_ang_vel"],
    }
    states = np.concatenate([parts[name] for name, _ in CAMP_STATE_LAYOUT], axis=-1)
    return {
        "name": name,
        "gait_params": np.asarray(params, dtype=np.float64),
        "speed": float(speed),
        "command": np.asarray((speed, 0.0, 0.0) if command is None else command, dtype=np.float64),
        "base_height": float(base_height),
        "paper": bool(paper),
        "states": states,
        "base_pos": samples["base_pos"],
        "base_quat": samples["base_quat"],
        "grf": samples["grf"],
        "ik_error": ik_error,
    }


def stack_clips(clips: list[dict], fps: int = FPS) -> dict[str, np.ndarray]:
    """Dataset dict in the file format (see module docstring) from clips made by :func:`make_clip`."""
    return {
        "states": np.stack([c["states"] for c in clips]).astype(np.float32),
        "base_pos": np.stack([c["base_pos"] for c in clips]).astype(np.float32),
        "base_quat": np.stack([c["base_quat"] for c in clips]).astype(np.float32),
        "grf": np.stack([c["grf"] for c in clips]).astype(np.float32),
        "gait_params": np.stack([c["gait_params"] for c in clips]).astype(np.float32),
        "gait_names": np.array([c["name"] for c in clips]),
        "speed": np.array([c["speed"] for c in clips], dtype=np.float32),
        "command": np.stack([c["command"] for c in clips]).astype(np.float32),
        "base_height": np.array([c["base_height"] for c in clips], dtype=np.float32),
        "paper": np.array([c["paper"] for c in clips], dtype=bool),
        "fps": np.array(fps, dtype=np.int64),
        "joint_names": np.array(JOINT_NAMES),
    }


def speed_errors(data: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Per clip (C,): the distance of the mean base-frame planar velocity (over the transitions' first states) to
    the command's (v_x, v_y) in m/s, and what the speed check allows (``SPEED_TOLERANCE`` x |command_xy|, at least
    ``SPEED_FLOOR``)."""
    states = np.asarray(data["states"], dtype=np.float64)
    mean = states[:, :-1, BASE_LIN_VEL][..., :2].mean(axis=1)
    command = np.asarray(data["command"], dtype=np.float64)[:, :2]
    allowed = np.maximum(SPEED_TOLERANCE * np.linalg.norm(command, axis=1), SPEED_FLOOR)
    return np.linalg.norm(mean - command, axis=1), allowed


def validate_camp_dataset(
    data: dict[str, np.ndarray], limit_tol: float = LIMIT_TOLERANCE, check_speed: bool = True
) -> None:
    """Raise ``ValueError`` listing every problem: missing keys, inconsistent shapes, non-finite values, wrong
    joint names, non-unit quaternions, gait parameters out of range, joint positions outside the limits
    (by more than ``limit_tol`` rad); of the optional keys (:data:`OPTIONAL_KEYS`, checked when present): shapes,
    finite values, ``command[:, 0]`` equal to ``speed``, ``base_height`` in (0, 0.5) m, ``paper`` boolean, and
    (``check_speed``) every clip's base speed within the speed check (:func:`speed_errors`) of its command."""
    missing = [k for k in REQUIRED_KEYS if k not in data]
    if missing:
        raise ValueError(f"CAMP dataset misses keys {missing}")
    problems = []
    states = data["states"]
    if states.ndim != 3 or states.shape[2] != STATE_DIM:
        raise ValueError(f"states must be (clips, frames, {STATE_DIM}), got {states.shape}")
    clips, frames = states.shape[:2]
    expected = {
        "base_pos": (clips, frames, 3),
        "base_quat": (clips, frames, 4),
        "grf": (clips, frames, 4, 3),
        "gait_params": (clips, 5),
        "gait_names": (clips,),
        "speed": (clips,),
        "fps": (),
        "joint_names": (len(JOINT_NAMES),),
    }
    optional = {
        "command": (clips, 3),
        "base_height": (clips,),
        "paper": (clips,),
        "source_clip": (clips,),
        "mirrored": (clips,),
    }
    expected.update({k: s for k, s in optional.items() if k in data})
    problems += [f"{k} has shape {data[k].shape}, expected {s}" for k, s in expected.items() if data[k].shape != s]
    if problems:
        raise ValueError("; ".join(problems))
    for key in ("states", "base_pos", "base_quat", "grf", "gait_params", "speed"):
        if not np.all(np.isfinite(data[key])):
            problems.append(f"{key} has non-finite values")
    if tuple(str(n) for n in data["joint_names"]) != JOINT_NAMES:
        problems.append(f"joint_names {list(data['joint_names'])} differ from the model order {list(JOINT_NAMES)}")
    if int(data["fps"]) != FPS:
        problems.append(f"fps is {int(data['fps'])}, expected {FPS}")
    quat_err = np.abs(np.linalg.norm(data["base_quat"], axis=-1) - 1.0).max(initial=0.0)
    if quat_err > 1e-4:
        problems.append(f"base_quat not unit (max |norm - 1| = {quat_err:.2e})")
    gp = data["gait_params"]
    if np.any((gp[:, :3] < 0) | (gp[:, :3] >= 1)) or np.any((gp[:, 3] <= 0) | (gp[:, 3] >= 1)) or np.any(gp[:, 4] <= 0):
        problems.append("gait_params out of range (offsets in [0, 1), phi_stance in (0, 1), f > 0)")
    if "command" in data:
        if not np.all(np.isfinite(data["command"])):
            problems.append("command has non-finite values")
        elif np.abs(data["command"][:, 0] - data["speed"]).max(initial=0.0) > 1e-5:
            problems.append("command[:, 0] (v_x) differs from speed")
    if "base_height" in data and not np.all((data["base_height"] > 0.0) & (data["base_height"] < 0.5)):
        problems.append("base_height outside (0, 0.5) m")
    for key in ("paper", "mirrored"):
        if key in data and data[key].dtype != np.bool_:
            problems.append(f"{key} must be bool, got {data[key].dtype}")
    margin = joint_limit_margin(states[..., JOINT_POS]).min(initial=np.inf)
    if margin < -limit_tol:
        problems.append(f"joint positions outside the limits by {-margin:.4f} rad")
    if check_speed and "command" in data and not problems:
        err, allowed = speed_errors(data)
        bad = np.flatnonzero(err > allowed)
        if bad.size:
            c = int(bad[0])
            mean = np.asarray(data["states"][c, :-1, BASE_LIN_VEL][:, :2], dtype=np.float64).mean(0)
            which = f"{bad.size} clip(s), first clip {c}: " if len(err) > 1 else ""
            problems.append(
                f"base speed off the command by more than {100 * SPEED_TOLERANCE:g} % (at least {SPEED_FLOOR:g} m/s): "
                f"{which}mean (v_x, v_y) {np.round(mean, 3).tolist()} m/s vs command "
                f"{np.round(np.asarray(data['command'][c, :2], dtype=np.float64), 3).tolist()}"
            )
    if problems:
        raise ValueError("; ".join(problems))


#: feet of ``grf`` (FL, FR, RL, RR) in the mirror image: FL <-> FR, RL <-> RR
MIRROR_FEET = MIRROR_LEGS


def mirrors_onto_itself(gait_params: np.ndarray) -> np.ndarray:
    """(C,) bool: the gait of each (phi_2, phi_3, phi_4, phi_stance, f) row is its own mirror image with leg 1's phase
    unchanged (varphi_2 = 0 and varphi_4 = varphi_3: pronk and bound), so a mirrored clip keeps its contact schedule
    in time (`legged_gait.envs.mirror`: the mirror shifts phi_1 by varphi_2)."""
    gp = np.atleast_2d(np.asarray(gait_params, dtype=np.float64))
    return (np.abs(gp[:, 0]) < 1e-6) & (np.abs(gp[:, 2] - gp[:, 1]) < 1e-6)


def mirror_clips(data: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The left-right mirror images of the clips of ``data`` (per-clip arrays of the file format; the keys present
    are mirrored, the others copied): the reflection about the trunk's x-z plane of `legged_gait.envs.mirror`
    (joints from the mirrored leg, hip abduction negated; lateral velocity and position, roll and yaw negated;
    forces of the swapped feet with y negated; command (v_x, -v_y, -omega_z)), ``mirrored`` set. On a left-right
    symmetric robot (the Go1 model is, up to its trunk's 2 mm centre-of-mass offset) the image of a simulated
    recording is the recording of the mirrored clip. Only gaits that :func:`mirrors_onto_itself` (pronk, bound):
    the others' images start half a cycle later in the gait's phase, which a 50 Hz clip of whole cycles cannot
    hold; ValueError names them."""
    bad = ~mirrors_onto_itself(data["gait_params"])
    if bad.any():
        names = sorted({str(n) for n in np.asarray(data["gait_names"])[bad]})
        raise ValueError(f"mirror_clips: gaits {names} do not mirror onto themselves with phi_1 kept (pronk, bound do)")
    perm, sign = np.array(MIRROR_JOINT_PERM), np.array(MIRROR_JOINT_SIGN)
    out = {k: np.array(v, copy=True) for k, v in data.items()}
    states = np.asarray(data["states"])
    new = states.copy()
    new[..., JOINT_POS] = states[..., JOINT_POS][..., perm] * sign
    new[..., JOINT_VEL] = states[..., JOINT_VEL][..., perm] * sign
    new[..., BASE_LIN_VEL] = states[..., BASE_LIN_VEL] * np.array([1.0, -1.0, 1.0], dtype=states.dtype)
    new[..., BASE_ANG_VEL] = states[..., BASE_ANG_VEL] * np.array([-1.0, 1.0, -1.0], dtype=states.dtype)
    out["states"] = new
    out["base_pos"] = np.asarray(data["base_pos"]) * np.array([1.0, -1.0, 1.0], dtype=np.float32)
    out["base_quat"] = np.asarray(data["base_quat"]) * np.array([1.0, -1.0, 1.0, -1.0], dtype=np.float32)
    out["grf"] = np.asarray(data["grf"])[..., MIRROR_FEET, :] * np.array([1.0, -1.0, 1.0], dtype=np.float32)
    if "command" in data:
        out["command"] = np.asarray(data["command"]) * np.array([1.0, -1.0, -1.0], dtype=np.float32)
    if "paper" in data:
        out["paper"] = np.zeros_like(np.asarray(data["paper"]))
    out["mirrored"] = ~np.asarray(data.get("mirrored", np.zeros(len(states), dtype=bool)))
    return out


def paper_mask(data: dict[str, np.ndarray]) -> np.ndarray:
    """(C,) bool: the paper's table clips. From ``paper`` if stored, else (older files) every clip at a table
    point: table offsets and stance of its gait name, f in :data:`CAMP_FREQS`, speed :data:`PAPER_SPEED`."""
    if "paper" in data:
        return np.asarray(data["paper"], dtype=bool)
    mask = []
    for name, params, speed in zip(data["gait_names"], data["gait_params"], data["speed"]):
        table = CAMP_GAITS.get(str(name))
        mask.append(
            table is not None
            and np.allclose(params[:4], table, atol=1e-6)
            and any(abs(float(params[4]) - f) < 1e-6 for f in CAMP_FREQS)
            and abs(float(speed) - PAPER_SPEED) < 1e-6
        )
    return np.array(mask, dtype=bool)


def select_subset(data: dict[str, np.ndarray], subset: str) -> dict[str, np.ndarray]:
    """The clips of ``subset`` (one of :data:`DATASET_SUBSETS`: ``"all"``, ``"paper"``) of a dataset dict."""
    if subset not in DATASET_SUBSETS:
        raise ValueError(f"dataset subset {subset!r} is not one of {list(DATASET_SUBSETS)}")
    if subset == "all":
        return data
    keep = paper_mask(data)
    if not keep.any():
        raise ValueError("dataset subset 'paper': the file holds none of the paper's table clips")
    return {k: (v[keep] if k in PER_CLIP_KEYS else v) for k, v in data.items()}


def condition_grid(data: dict[str, np.ndarray]) -> dict[str, list[tuple[float, float]]]:
    """Sorted distinct (phi_stance, f [Hz]) conditions per gait (env names, ``ENV_GAIT_NAMES``) of the clips of a
    dataset dict, rounded to 1e-4 (the ``GaitCfg.condition_grid`` that matches the dataset;
    `legged_gait.gaits.condition_grid`)."""
    return gaits.condition_grid(data["gait_names"], data["gait_params"])


def read_condition_grid(path: str | Path = CAMP_DATASET, subset: str = "all") -> dict[str, list[tuple[float, float]]]:
    """:func:`condition_grid` of the clips of ``subset`` (:data:`DATASET_SUBSETS`) of the dataset file ``path``,
    reading only the arrays it needs (no validation of the clips)."""
    keys = ("gait_names", "gait_params", "speed", "paper")
    with np.load(path, allow_pickle=False) as f:
        data = {k: f[k] for k in keys if k in f.files}
    return condition_grid(select_subset(data, subset))


def holdout_split(data: dict[str, np.ndarray], holdout_every: int) -> tuple[np.ndarray, np.ndarray]:
    """Clip indices (train, held out): every ``holdout_every``-th clip (from index 1) is held out."""
    idx = np.arange(len(data["gait_names"]))
    held = (idx % holdout_every) == 1
    return idx[~held], idx[held]


def round_mantissa(values: np.ndarray, bits: int) -> np.ndarray:
    """float32 copy of ``values`` rounded to ``bits`` mantissa bits (relative error <= 2^-(bits+1)); the zeroed
    low bits let the file's compressor store simulated (non-repeating) clips in about half the bytes."""
    out = np.array(values, dtype=np.float32)
    drop = 23 - int(bits)
    if drop > 0:
        raw = out.view(np.uint32)
        raw += np.uint32(1 << (drop - 1))
        raw &= np.uint32((0xFFFFFFFF >> drop) << drop)
    return out


def save_camp_dataset(
    path: str | Path, data: dict[str, np.ndarray], compression: int = zipfile.ZIP_DEFLATED, check_speed: bool = True
) -> None:
    """Validate ``data`` (:func:`validate_camp_dataset`, ``check_speed``) and write it as a compressed ``.npz`` (one
    ``KEY.npy`` entry per array; ``compression`` a ``zipfile`` method, ``np.load`` reads deflate and LZMA alike).

    Zip entries carry a fixed timestamp, so the same arrays always give the same bytes.
    """
    validate_camp_dataset(data, check_speed=check_speed)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    with zipfile.ZipFile(tmp, "w", compression=compression) as zf:
        for key in sorted(data):
            info = zipfile.ZipInfo(f"{key}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = compression
            with zf.open(info, "w", force_zip64=True) as f:
                np.lib.format.write_array(f, np.asarray(data[key]), allow_pickle=False)
    tmp.replace(path)


def load_camp_dataset(path: str | Path = CAMP_DATASET, check_speed: bool = True) -> dict[str, np.ndarray]:
    """Load and validate a CAMP dataset file (``check_speed``: see :func:`validate_camp_dataset`; off for a
    trajectory-optimization source file, whose speeds the tracking stage sets); returns a dict of numpy arrays
    (keys as in the module docstring)."""
    with np.load(path, allow_pickle=False) as f:
        data = {k: f[k] for k in f.files}
    validate_camp_dataset(data, check_speed=check_speed)
    return data
