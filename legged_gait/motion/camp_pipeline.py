"""The CAMP motion-dataset pipeline: trajectory optimization of every clip (paper Table "Motion dataset of CAMP",
extended). The command line is ``legged_gait.scripts.generate_camp_dataset`` (options :class:`GenerateOptions`).

For every clip: solve one periodic cycle (``legged_gait.motion.trajopt``) under its gait parameters, body twist
command (v_x, v_y, omega_z) and trunk height, tile it to 2 s, sample at 50 Hz, retarget to joint positions /
velocities by inverse kinematics, check it (:func:`clip_problems`: solver convergence and constraint violation,
IK residual, joint-limit margin, joint speed and quasi-static torque within the Go1 limits, no geom but the feet
below the ground), then write the ``.npz`` (``legged_gait.motion.dataset``), the summary (stdout and
``trajopt_summary.md``) and gait diagrams.

These clips are the *source* of the shipped dataset, not the dataset itself: the optimization's single rigid body
with massless legs is not the PD-actuated robot, so ``legged_gait.scripts.track_camp_dataset`` tracks every clip
with the simulated Go1 and ships what the robot did. The default output is ``build/camp_trajopt.npz`` (plots and
summary in ``build/camp_trajopt/``); the file is written without the dataset's speed check (the tracking sets the
speeds; three optimized clips are off their command's base-frame speed by more than 10 %).

Subsets (``--subset``):

* ``paper``: the paper's ten table clips (five gaits x 2 / 4 Hz, 0.5 m/s straight ahead, trunk 0.30 m);
* ``grid``: for each gait of the table x f in ``GRID_FREQS`` x phi_stance in ``GRID_STANCE`` (a *condition*
  g^p), the clips of :func:`condition_specs`: stepping in place, the fastest forward and backward speeds that
  pass the checks (:func:`search_speed`), half speed turning left / right, sideways left / right, and trunk
  heights 0.15 ... 0.35 m; commands the gait cannot do (checks fail even after backing off) are left out;
* ``full`` (default): ``paper`` + ``grid``, the committed dataset;
* ``small``: the grid of trotting at 4 Hz, phi_stance 0.5 only (tests).

``--gaits`` / ``--freqs`` / ``--stances`` (``GenerateOptions.gaits`` / ``freqs`` / ``stances``) filter any subset.
``--min-normal-force N`` (``GenerateOptions.min_normal_force``, ``TOConfig.min_normal_force``) keeps every stance
foot pressed with at least N newtons at the loaded nodes of its scheduled stance (default 0: no bound, the
committed clips; 10 N removes the optimization clips' own contact-pattern misses, docs/motion/fidelity_sample.md).
``--workers N`` (``GenerateOptions.workers``) solves the grid's conditions in N processes, one condition per task
(the same file: each solve depends only on its clip, config and seed); on the 2-core dev machine the 1126-clip
source took 27.4 min in two processes (docs/motion/trajopt_summary.md).
Examples::

    python -m legged_gait.scripts.generate_camp_dataset --workers 2           # the tracking's source
    python -m legged_gait.scripts.generate_camp_dataset --subset paper        # the paper's ten clips
    python -m legged_gait.scripts.generate_camp_dataset --subset grid --gaits trotting --freqs 3 \\
        --out /tmp/my_dataset.npz --plots /tmp/my_plots

A gait is a name of the paper's table (walking, trotting, pacing, pronking, bounding) or
``NAME:phi_2,phi_3,phi_4,phi_stance`` (the stance ratio is used by the paper subset; the grid uses its own).
"""

from __future__ import annotations

import argparse
import hashlib
import multiprocessing
import pickle
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from legged_gait.motion.camp_report import (  # noqa: E402
    condition_table,
    display_path,
    format_table,
    plot_coverage,
    plot_gait_diagram,
)
from legged_gait.motion.dataset import (
    CAMP_FREQS,
    CAMP_GAITS,
    FPS,
    JOINT_POS,
    JOINT_VEL,
    PAPER_HEIGHT,
    PAPER_SPEED,
    clip_times,
    make_clip,
    save_camp_dataset,
    stack_clips,
)
from legged_gait.motion.kinematics import joint_limit_margin, static_joint_torques
from legged_gait.motion.trajopt import TOConfig, solve_gait
from legged_gait.robots.go1 import (
    FOOT_NAMES,
    GO1_XML,
    JOINT_NAMES,
    REPO_ROOT,
    TORQUE_LIMITS,
    VELOCITY_LIMIT,
)

TRAJOPT_DATASET = REPO_ROOT / "build" / "camp_trajopt.npz"  # the source of scripts/track_camp_dataset
TRAJOPT_PLOTS = REPO_ROOT / "build" / "camp_trajopt"
VELOCITY_LIMITS = np.array([VELOCITY_LIMIT[j] for j in ("hip", "thigh", "calf")] * 4)
SUBSETS = ("full", "paper", "grid", "small")
GRID_FREQS = (1.0, 2.0, 3.0, 4.0)  # Hz; every one puts a whole number of cycles in the 2 s clip
GRID_STANCE = (0.25, 0.375, 0.5, 0.625, 0.75)  # phi_stance
# acceptance thresholds of clip_problems
MAX_VIOLATION = 1e-6
MAX_IK_ERROR = 1e-6  # m
MIN_LIMIT_MARGIN = 0.02  # rad
MAX_QD_RATIO = 0.95  # joint speed / Go1 limit
MAX_TAU_RATIO = 1.0  # quasi-static torque / Go1 limit
MIN_CLEARANCE = 0.0  # m, lowest point of any non-foot geom above the ground
MIN_TRUNK_CLEARANCE = 0.03  # m, lowest point of the trunk geoms above the ground
# command limits of the speed search (m/s, rad/s); the env commands v_x in [-2, 4.5], v_y in [-0.6, 0.6]
MAX_SEARCH_SPEED = 4.5
MAX_LATERAL = 0.5
MAX_YAW_RATE = 1.5
SEARCH_BACKOFF = 0.75  # command scale per failed try
SEARCH_TRIES = 3


def parse_gait(text: str) -> tuple[str, tuple[float, float, float, float]]:
    """``NAME`` of :data:`CAMP_GAITS` or ``NAME:phi_2,phi_3,phi_4,phi_stance`` -> (name, offsets + stance)."""
    if ":" not in text:
        if text not in CAMP_GAITS:
            known = ", ".join(CAMP_GAITS)
            raise argparse.ArgumentTypeError(f"unknown gait {text!r}; known: {known} or NAME:p2,p3,p4,ps")
        return text, CAMP_GAITS[text]
    name, values = text.split(":", 1)
    numbers = tuple(float(v) for v in values.split(","))
    if len(numbers) != 4 or not all(0.0 <= v < 1.0 for v in numbers[:3]) or not 0.0 < numbers[3] < 1.0:
        raise argparse.ArgumentTypeError(f"{text!r}: need 4 values phi_2,phi_3,phi_4 in [0, 1), phi_stance in (0, 1)")
    return name, numbers


@dataclass
class GenerateOptions:
    """What :func:`generate` makes (the command-line options of ``scripts/generate_camp_dataset``, same names)."""

    subset: str = "full"  # one of SUBSETS
    gaits: list[tuple[str, tuple[float, ...]]] | None = None  # parse_gait results; None: the paper's five gaits
    freqs: list[float] | None = None  # Hz (filter)
    stances: list[float] | None = None  # grid stance ratios (filter)
    speed: float = PAPER_SPEED  # forward speed of the paper clips, m/s
    swing_height: float = TOConfig.swing_height  # swing apex, m
    min_normal_force: float = TOConfig.min_normal_force  # N, least stance-foot normal force (TOConfig)
    seed: int = 0  # seed of the initial-guess perturbation
    max_iter: int = 150  # IPOPT iterations per solve
    cache: Path | None = None  # folder caching solved clips (resumable runs)
    workers: int = 1  # processes solving the grid conditions (one condition per task); the same output
    out: Path = TRAJOPT_DATASET  # output .npz
    plots: Path = TRAJOPT_PLOTS  # folder for gait diagrams and trajopt_summary.md


@dataclass(frozen=True)
class ClipSpec:
    """One clip to optimize: gait name, parameters (phi_2, phi_3, phi_4, phi_stance, f), command, trunk height."""

    name: str
    params: tuple[float, float, float, float, float]
    vx: float = 0.0  # m/s
    vy: float = 0.0  # m/s
    wz: float = 0.0  # rad/s
    height: float = PAPER_HEIGHT  # m
    paper: bool = False
    role: str = ""  # which clip of the condition (summary only)

    def scaled(self, factor: float) -> ClipSpec:
        """The same clip with the command scaled by ``factor``."""
        return replace(self, vx=self.vx * factor, vy=self.vy * factor, wz=self.wz * factor)


def kinematic_speed_limits(stance: float, freq: float, config: TOConfig) -> tuple[float, float, float]:
    """First guesses (v_x, v_y, omega_z) of the largest commands: a stance foot travels v phi_stance / f relative to
    the trunk, which the reach box allows twice its half size (80 % used); the swing foot's peak speed grows like
    v / (1 - phi_stance) (joint speeds ~ 0.27 v / (1 - phi_stance) of the Go1 limits, fitted on solved clips); a
    turning foot at ~0.23 m from the centre moves laterally."""
    box_x, box_y, _ = config.reach_box
    travel = freq / stance  # 1/s
    vx = min(0.8 * 2 * box_x * travel, 0.9 * (1.0 - stance) / 0.27, MAX_SEARCH_SPEED)
    vy = min(0.8 * 2 * box_y * travel, MAX_LATERAL)
    wz = min(0.8 * 2 * box_y * travel / 0.23, MAX_YAW_RATE)
    return vx, vy, wz


def condition_specs(
    name: str,
    offsets: tuple[float, float, float],
    stance: float,
    freq: float,
    vmax: float,
    vback: float,
    config: TOConfig,
) -> list[ClipSpec]:
    """The clips of one condition given the fastest forward / backward speeds ``vmax`` / ``vback`` (>= 0, m/s)
    found by :func:`search_speed` (those two and stepping in place are added by the caller)."""
    params = (*offsets, stance, freq)
    _, vy, wz = kinematic_speed_limits(stance, freq, config)
    spec = ClipSpec(name, params)
    return [
        replace(spec, vx=0.5 * vmax, role="half speed"),
        replace(spec, vx=0.5 * vmax, wz=wz, height=0.25, role="turn left"),
        replace(spec, vx=0.5 * vmax, wz=-wz, height=0.35, role="turn right"),
        replace(spec, vx=0.25 * vmax, vy=vy, role="sideways left"),
        replace(spec, vx=-0.25 * vback, vy=-vy, height=0.20, role="sideways right"),
        replace(spec, vx=0.3 * vmax, height=0.15, role="low"),
        # each turn and sideways direction at the other side's trunk height too (issue 31: the tracker fails the
        # taller and lower trunks more often, so one direction per height left a side without a clip that shows
        # the gait; walking, trotting and pacing cannot be mirrored in time)
        replace(spec, vx=0.5 * vmax, wz=wz, height=0.35, role="turn left 0.35 m"),
        replace(spec, vx=0.5 * vmax, wz=-wz, height=0.25, role="turn right 0.25 m"),
        replace(spec, vx=-0.25 * vback, vy=vy, height=0.20, role="sideways left 0.20 m"),
        replace(spec, vx=0.25 * vmax, vy=-vy, role="sideways right 0.30 m"),
    ]


def paper_specs(gaits: list[tuple[str, tuple[float, ...]]], freqs: list[float], speed: float) -> list[ClipSpec]:
    """The paper's table clips (or the ``--gaits`` x ``--freqs`` given) at ``speed`` m/s, trunk 0.30 m."""
    return [
        ClipSpec(name, (table[0], table[1], table[2], table[3], freq), vx=speed, paper=True, role="paper")
        for name, table in gaits
        for freq in freqs
    ]


_MUJOCO: dict = {}
_CACHE_DIR: Path | None = None  # --cache: solved clips by spec hash (resumes an interrupted run)


def ground_clearance(clip: dict) -> tuple[float, float]:
    """(lowest point of any non-foot geom, lowest point of the trunk geoms) above the ground over the clip, m,
    from a MuJoCo kinematic replay of its base pose and joint positions (geom bounding boxes)."""
    import mujoco

    if not _MUJOCO:
        model = mujoco.MjModel.from_xml_path(str(GO1_XML))
        feet = np.array([model.geom(n).id for n in FOOT_NAMES])
        _MUJOCO.update(
            model=model,
            data=mujoco.MjData(model),
            adr=np.array([model.jnt_qposadr[model.joint(n).id] for n in JOINT_NAMES]),
            others=np.setdiff1d(np.arange(model.ngeom), feet),
            trunk=np.flatnonzero(model.geom_bodyid == model.body("trunk").id),
        )
    m, d = _MUJOCO["model"], _MUJOCO["data"]
    lowest = np.empty((clip["states"].shape[0], m.ngeom))
    for f in range(clip["states"].shape[0]):
        d.qpos[:3], d.qpos[3:7] = clip["base_pos"][f], clip["base_quat"][f]
        d.qpos[_MUJOCO["adr"]] = clip["states"][f, JOINT_POS]
        mujoco.mj_kinematics(m, d)
        rot_z = d.geom_xmat.reshape(-1, 3, 3)[:, 2, :]
        center, half = m.geom_aabb[:, :3], m.geom_aabb[:, 3:]
        lowest[f] = d.geom_xpos[:, 2] + np.sum(rot_z * center, 1) - np.sum(np.abs(rot_z) * half, 1)
    return float(lowest[:, _MUJOCO["others"]].min()), float(lowest[:, _MUJOCO["trunk"]].min())


def tile_cycles(clip: dict, fps: int) -> dict:
    """Make the clip's repetition bit-exact (the file then compresses about 2x): the CAMP state (base frame) is
    invariant under the cycle map, so frame i + k equals frame i for the smallest k frames spanning whole cycles;
    copy them block by block. For straight clips (omega_z = 0) the cycle map is a translation, so the world-frame
    ``grf`` and ``base_quat`` repeat too. The copied values equal the sampled ones up to float rounding."""
    frames = clip["states"].shape[0]
    cycles = np.arange(1, frames) * float(clip["gait_params"][4]) / fps
    whole = np.flatnonzero((np.abs(cycles - np.round(cycles)) < 1e-9) & (np.round(cycles) >= 1))
    if whole.size == 0:
        return clip
    k = int(whole[0]) + 1
    keys = ["states"] + (["grf", "base_quat"] if float(clip["command"][2]) == 0.0 else [])
    for key in keys:
        arr = clip[key]
        for start in range(k, frames, k):
            stop = min(start + k, frames)
            arr[start:stop] = arr[start - k : stop - k]
    return clip


def clip_problems(row: dict) -> list[str]:
    """Why a clip (its :func:`clip_metrics` row) is rejected; empty = accepted."""
    checks = [
        (row["status"] == "Solve_Succeeded", f"IPOPT {row['status']}"),
        (row["max viol."] <= MAX_VIOLATION, f"constraint violation {row['max viol.']:.1e}"),
        (row["IK err [mm]"] <= 1e3 * MAX_IK_ERROR, f"IK error {row['IK err [mm]']:.1e} mm"),
        (row["limit margin [rad]"] >= MIN_LIMIT_MARGIN, f"joint-limit margin {row['limit margin [rad]']:.3f} rad"),
        (row["max qd/limit"] <= MAX_QD_RATIO, f"joint speed {row['max qd/limit']:.2f} x limit"),
        (row["max tau/limit"] <= MAX_TAU_RATIO, f"torque {row['max tau/limit']:.2f} x limit"),
        (row["clearance [m]"] >= MIN_CLEARANCE, f"geom {row['clearance [m]']:.3f} m below the ground"),
        (row["trunk clearance [m]"] >= MIN_TRUNK_CLEARANCE, f"trunk {row['trunk clearance [m]']:.3f} m high"),
    ]
    return [msg for ok, msg in checks if not ok]


def solve_clip(spec: ClipSpec, config: TOConfig, seed: int) -> tuple[dict | None, dict]:
    """Optimize, sample and retarget one clip; returns (clip, summary row with ``problems``)."""
    params = np.array(spec.params, dtype=np.float64)
    cfg = replace(config, base_height=spec.height)
    key = hashlib.sha1(repr((spec, cfg, seed)).encode()).hexdigest()[:16]
    cached = _CACHE_DIR / f"{key}.pkl" if _CACHE_DIR is not None else None
    if cached is not None and cached.is_file():
        return pickle.loads(cached.read_bytes())
    solution = solve_gait(params, spec.vx, cfg, seed=seed, lateral=spec.vy, yaw_rate=spec.wz)
    command = (spec.vx, spec.vy, spec.wz)
    try:
        samples = solution.sample(clip_times())
        clip = make_clip(spec.name, params, spec.vx, samples, command, spec.height, spec.paper)
        clip["role"] = spec.role
        row = clip_metrics(solution, clip)
        row["problems"] = clip_problems(row)
    except (np.linalg.LinAlgError, ValueError, FloatingPointError) as err:  # a diverged solve: IK/Jacobian fail
        clip = None
        row = {"status": solution.status, "vx": spec.vx, "problems": [f"retargeting failed ({solution.status}: {err})"]}
    if cached is not None:
        cached.parent.mkdir(parents=True, exist_ok=True)
        cached.write_bytes(pickle.dumps((clip, row)))
    return clip, row


def search_speed(spec: ClipSpec, direction: float, v_start: float, config: TOConfig, seed: int):
    """Fastest straight clip in ``direction`` (+1 forward, -1 backward): try ``v_start``, back off by
    ``SEARCH_BACKOFF`` until the checks pass (at most ``SEARCH_TRIES`` tries). Returns (clip, row, tries) with
    clip None if none passed; ``tries`` lists the (speed, problems) of every try."""
    tries = []
    v = v_start
    for _ in range(SEARCH_TRIES):
        clip, row = solve_clip(replace(spec, vx=direction * v), config, seed)
        tries.append((direction * v, row["problems"]))
        if not row["problems"]:
            return clip, row, tries
        v *= SEARCH_BACKOFF
    return None, None, tries


def clip_metrics(solution, clip: dict) -> dict:
    """Summary row of one clip: solver figures, IK residual, joint-limit margin, velocity/torque use, peak GRF."""
    q = clip["states"][:, JOINT_POS]
    tau = static_joint_torques(q, clip["base_quat"], clip["grf"])
    clearance, trunk_clearance = ground_clearance(clip)
    cmd = clip["command"]
    return {
        "gait": clip["name"],
        "f [Hz]": float(clip["gait_params"][4]),
        "stance": float(clip["gait_params"][3]),
        "vx": float(cmd[0]),
        "vy": float(cmd[1]),
        "wz": float(cmd[2]),
        "height": float(clip["base_height"]),
        "clearance [m]": clearance,
        "trunk clearance [m]": trunk_clearance,
        "status": solution.status,
        "iter": solution.iterations,
        "cost": solution.cost,
        "max viol.": solution.max_violation,
        "IK err [mm]": 1e3 * float(clip["ik_error"].max()),
        "limit margin [rad]": float(joint_limit_margin(q).min()),
        "max qd/limit": float(np.max(np.abs(clip["states"][:, JOINT_VEL]) / VELOCITY_LIMITS)),
        "max tau/limit": float(np.max(np.abs(tau) / TORQUE_LIMITS)),
        "max GRF [N]": float(np.linalg.norm(clip["grf"], axis=-1).max()),
        "solve [s]": solution.solve_time,
    }


def grid_conditions(args: GenerateOptions) -> list[tuple[str, tuple[float, float, float], float, float]]:
    """(name, offsets, phi_stance, f) of the grid conditions of ``args.subset`` after the filters."""
    if args.subset == "small":
        return [("trotting", CAMP_GAITS["trotting"][:3], 0.5, 4.0)]
    gaits = args.gaits or [(g, CAMP_GAITS[g]) for g in CAMP_GAITS]
    freqs = args.freqs or GRID_FREQS
    stances = args.stances or GRID_STANCE
    return [(name, (table[0], table[1], table[2]), st, f) for name, table in gaits for f in freqs for st in stances]


def run_condition(name, offsets, stance, freq, config: TOConfig, seed: int, log) -> tuple[list, list, list]:
    """Clips of one grid condition: speed searches, then :func:`condition_specs` (each retried once at 60 % of
    its command if rejected). Returns (clips, rows, rejected) with rejected = [(role, command, problems)]."""
    base = ClipSpec(name, (*offsets, stance, freq))
    vx0, _, _ = kinematic_speed_limits(stance, freq, config)
    clips, rows, rejected = [], [], []
    found = {}
    # stepping in place first: the easiest clip; if it fails, the gait cannot hold this condition at all
    clip, row = solve_clip(replace(base, role="in place"), config, seed)
    if row["problems"]:
        log(f"{name} f={freq:g} stance={stance:g}: infeasible in place ({row['problems'][0]})")
        return [], [], [("in place", (0.0, 0.0, 0.0), row["problems"])]
    clips.append(clip)
    rows.append(row)
    for direction, start, role in ((1.0, vx0, "fastest forward"), (-1.0, 0.7 * vx0, "fastest backward")):
        clip, row, tries = search_speed(replace(base, role=role), direction, start, config, seed)
        found[role] = abs(row["vx"]) if row else 0.0
        if clip is None:
            rejected.append((role, (tries[-1][0], 0.0, 0.0), tries[-1][1]))
        else:
            clip["role"] = role
            clips.append(clip)
            rows.append(row)
    for spec in condition_specs(
        name, offsets, stance, freq, found["fastest forward"], found["fastest backward"], config
    ):
        for attempt in (spec, spec.scaled(0.6)):
            clip, row = solve_clip(attempt, config, seed)
            if not row["problems"]:
                clips.append(clip)
                rows.append(row)
                break
            if attempt.vx == attempt.vy == attempt.wz == 0.0:
                break
        else:
            attempt = spec.scaled(0.6)
        if row["problems"]:
            rejected.append((spec.role, (attempt.vx, attempt.vy, attempt.wz), row["problems"]))
    log(
        f"{name} f={freq:g} stance={stance:g}: {len(clips)} clips, v_x in [{-found['fastest backward']:.2f}, "
        f"{found['fastest forward']:.2f}], {len(rejected)} rejected"
    )
    return clips, rows, rejected


def _condition_task(job: tuple) -> tuple[tuple[list, list, list], list[str]]:
    """:func:`run_condition` in a worker process of ``generate(workers > 1)``: returns its result and its log lines
    (printed by the parent in the grid's order)."""
    global _CACHE_DIR
    name, offsets, stance, freq, config, seed, cache = job
    _CACHE_DIR = cache
    lines: list[str] = []
    return run_condition(name, offsets, stance, freq, config, seed, lines.append), lines


def solve_conditions(args: GenerateOptions, config: TOConfig, log) -> list[tuple[str, float, float, tuple]]:
    """(name, freq, stance, run_condition result) of every grid condition of ``args``, in the grid's order, over
    ``args.workers`` processes (each solve depends only on its clip, seed and config: the same clips as one process)."""
    grid = grid_conditions(args)
    if args.workers <= 1 or len(grid) <= 1:
        return [(n, f, st, run_condition(n, off, st, f, config, args.seed, log)) for n, off, st, f in grid]
    jobs = [(n, off, st, f, config, args.seed, args.cache) for n, off, st, f in grid]
    log(f"{len(grid)} grid conditions in {min(args.workers, len(grid))} processes")
    out = []
    with multiprocessing.Pool(min(args.workers, len(grid))) as pool:
        for (n, _, st, f), (result, lines) in zip(grid, pool.imap(_condition_task, jobs)):
            for line in lines:
                log(line)
            out.append((n, f, st, result))
    return out


def generate(args: GenerateOptions, command: str = "python -m legged_gait.scripts.generate_camp_dataset") -> int:
    """Generate, check and write the dataset, the summary and the gait diagrams; returns the exit code (1 if a
    paper clip is rejected or no clip passed). ``command``: how the run was started (written to the summary)."""
    if args.workers < 1:  # before any solve
        raise ValueError(f"GenerateOptions.workers must be >= 1, got {args.workers}")
    global _CACHE_DIR
    _CACHE_DIR = args.cache
    config = replace(
        TOConfig(), swing_height=args.swing_height, max_iter=args.max_iter, min_normal_force=args.min_normal_force
    )
    start = time.perf_counter()

    def log(msg: str) -> None:
        print(f"[{time.perf_counter() - start:7.1f} s] {msg}", file=sys.stderr, flush=True)

    clips: list[dict] = []
    paper_rows: list[dict] = []
    conditions: list[dict[str, Any]] = []
    paper_failed: list[str] = []
    if args.subset in ("full", "paper"):
        gaits = args.gaits or [(g, CAMP_GAITS[g]) for g in CAMP_GAITS]
        for spec in paper_specs(gaits, args.freqs or list(CAMP_FREQS), args.speed):
            clip, row = solve_clip(spec, config, args.seed)
            if clip is None:
                paper_failed.append(f"{spec.name} {spec.params[4]:g} Hz: {row['problems'][0]}")
                continue
            clips.append(clip)
            paper_rows.append(row)
            log(f"paper {spec.name} {spec.params[4]:g} Hz: {row['status']}; problems: {row['problems'] or 'none'}")
    if args.subset in ("full", "grid", "small"):
        for name, freq, stance, (c_clips, c_rows, rejected) in solve_conditions(args, config, log):
            clips += c_clips
            conditions.append(
                {"name": name, "freq": freq, "stance": stance, "rows": c_rows, "rejected": rejected, "clips": c_clips}
            )
    elapsed = time.perf_counter() - start
    if not clips:
        print("no clip passed the checks", file=sys.stderr)
        return 1
    clips = [tile_cycles(clip, FPS) for clip in clips]
    data = stack_clips(clips)
    save_camp_dataset(args.out, data, check_speed=False)
    fps = int(data["fps"])
    diagrams = []
    for clip in clips[: len(paper_rows)]:
        diagrams.append(f"{clip['name']}_{clip['gait_params'][4]:g}hz.png")
        plot_gait_diagram(clip, fps, args.plots / diagrams[-1])
    for c in conditions:  # grid examples per gait: fastest forward and turning left at 2 Hz, stance 0.5
        if not ((c["freq"] == 2.0 and c["stance"] == 0.5) or args.subset == "small"):
            continue
        for role, tag in (("fastest forward", "fast"), ("turn left", "turn")):
            pick = [k for k in c["clips"] if k["role"] == role]
            if pick:
                diagrams.append(f"{c['name']}_{c['freq']:g}hz_stance{c['stance']:g}_{tag}.png")
                plot_gait_diagram(pick[0], fps, args.plots / diagrams[-1])
    if conditions:
        plot_coverage(conditions, args.plots / "grid_coverage.png")
    print(format_table(paper_rows, with_time=True) if paper_rows else "")
    print(condition_table(conditions) if conditions else "")
    all_rows = paper_rows + [r for c in conditions for r in c["rows"]]
    names = list(dict.fromkeys(str(n) for n in data["gait_names"]))
    counts = ", ".join(f"{n} {int(np.sum(data['gait_names'] == n))}" for n in names)
    summary = [
        "# CAMP source clips: trajectory-optimization summary",
        "",
        f"Generated by `{command}` -> `{display_path(args.out)}` ({len(clips)} clips x {data['states'].shape[1]}"
        f" frames at {fps} Hz, seed {args.seed}; {counts}). IPOPT time of the kept clips:"
        f" {sum(r.get('solve [s]', 0.0) for r in all_rows) / 60:.1f} min; this run (speed searches and rejected"
        f" tries included) {elapsed / 60:.1f} min in "
        + (f"{args.workers} processes (`--workers`)" if args.workers > 1 else "one process")
        + (" (solves found in `--cache` were read, not solved again)" if args.cache else ", no cache")
        + "; `--cache DIR` makes a rerun resume.",
        "",
    ]
    if paper_rows:
        summary += [
            f"## Paper table clips (`--subset paper`, {args.speed:g} m/s straight ahead, trunk 0.30 m)",
            "",
            format_table(paper_rows, with_time=False),
            "",
            "Columns: IPOPT status and iterations; cost = optimal objective; max viol. = largest constraint violation"
            " (dynamics defects, friction, reach, periodicity); IK err = largest FK(IK) foot residual over all"
            " frames; limit margin = smallest distance of a joint to its limit; qd/limit and tau/limit = largest"
            " joint speed and quasi-static torque (-J^T f through massless legs) relative to the Go1 limits;"
            " GRF = largest foot force.",
            "",
        ]
    if conditions:
        summary += [
            "## Grid conditions (`--subset grid`)",
            "",
            "Per condition g^p = (gait offsets, phi_stance, f): stepping in place (if that fails, the gait cannot hold"
            " the condition and it is left out), the fastest forward and backward"
            " straight clips that pass every check (start at the reach / joint-speed estimate of"
            " `kinematic_speed_limits`, back off x0.75 up to 3 tries), half speed, half speed turning left (trunk"
            " 0.25 m) and right (0.35 m), sideways left and right (0.20 m), 0.3 x top speed at 0.15 m; a rejected"
            " clip is retried once at 0.6 x its command. Checks: IPOPT converged, violation <= 1e-6, IK residual"
            " <= 1e-6 m, joint-limit margin >= 0.02 rad, joint speed <= 0.95 x limit, quasi-static torque <= limit,"
            " no geom but the feet below the ground and the trunk >= 3 cm above it (MuJoCo kinematic replay)."
            " `rejected` names each clip left out and its first failed check.",
            "",
            condition_table(conditions),
            "",
            "Coverage: `grid_coverage.png` (colour: fastest forward speed, number: clips, x: none).",
            "",
        ]
    summary += ["Gait diagrams: " + ", ".join(f"`{d}`" for d in diagrams) + ".", ""]
    args.plots.mkdir(parents=True, exist_ok=True)
    (args.plots / "trajopt_summary.md").write_text("\n".join(summary))
    log(f"wrote {display_path(args.out)}: {len(clips)} clips ({counts}) in {elapsed / 60:.1f} min")
    failed = paper_failed + [f"{r['gait']} {r['f [Hz]']:g} Hz" for r in paper_rows if r["problems"]]
    if failed:
        print(f"paper clips rejected: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0
