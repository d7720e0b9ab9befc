"""The paper's ablation tests (agile, robust) and a gait-fidelity test, batched: one env per terrain condition.

Agile test (paper, Sec. "Ablation Study"): normal flat and rough flat (+-3 cm), v_x^cmd = 1, 2, 3, 4 m/s, the adaptive
gait (gait generator) and the five common gaits at f = 4 Hz (gait encoder; phi_stance of the CAMP table: walk 0.75,
others 0.5; h_b^cmd 0.3 m). Metric: RMSE of the base-frame v_x against v_x^cmd over the run after a start-up
transient (``agile_transient_s``, the acceleration from standing); a world that terminates (trunk contact, fall)
counts as standing still (v_x = 0) for the rest of the run. Per world one RMSE; per seed the mean over its runs;
the cell reports mean +- std (population std) over the seeds.

Robust test: stairs of 25 cm tread and 5, 10, 15, 20 cm risers; slopes of 10, 20, 30, 40 deg; v_x^cmd = 0.4 m/s;
common gaits at 2 Hz. Success: the base gets more than 4 m (in x, from its start, staying on the 6 m wide track)
within 20 s without termination. Cell: success rate over the runs [%].

Gait fidelity (beyond the paper): the five gaits at f = 2, 3, 4 Hz on flat ground at ``fidelity_speed``; each foot's
duty factor and phase offset relative to FL from its contacts (||F|| > ``contact_threshold``), against the commanded
phi_stance and offsets (see `legged_gait.analysis.metrics`).

Seeds and runs. All worlds of a condition run in one batched env (runs x seeds x gaits [x speeds]); a (seed, run)
pair is one world with its own random initial state (joint positions +-0.1 rad, base velocity +-0.2, gait phase
phi_1), drawn by the env's generator seeded with ``seed``. The rough track is drawn once from ``seed``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from legged_gait.analysis.conditions import (  # noqa: F401  (re-exported: the protocol's public names)
    ADAPTIVE_C,
    ADAPTIVE_H,
    COMMON_COLUMNS,
    Column,
    EvalSettings,
    agile_conditions,
    agile_label,
    robust_conditions,
    slope_label,
    stairs_label,
    table_columns,
)
from legged_gait.analysis.metrics import circular_distance, circular_mean, gait_fidelity
from legged_gait.analysis.rollout import EVAL_NOTES, BatchedPolicy, WorldSpec, eval_env
from legged_gait.analysis.tables import write_evaluation, write_json
from legged_gait.envs.terrain.config import TerrainCfg
from legged_gait.envs.terrain.generator import make_test_terrain
from legged_gait.gaits import CAMP_STANCE, GAITS
from legged_gait.utils.math import vec3


@dataclass
class Cell:
    """One aggregated result. ``metric``: ``"rmse"`` [m/s] or ``"success"`` [%]; ``mean``/``std`` over seeds
    (rmse) or the rate over runs (success, std NaN); ``fall_rate`` [%] of worlds that terminated."""

    test: str
    terrain: str
    param: float
    label: str
    column: str
    metric: str
    mean: float
    std: float
    n_worlds: int
    fall_rate: float
    extra: dict = field(default_factory=dict)


# ---------------------------------------------------------------- one batched rollout


Log = Callable[[str], None]


def _policy(actors, specs: list[WorldSpec], device) -> BatchedPolicy:
    return BatchedPolicy(actors, torch.tensor([s.actor for s in specs], dtype=torch.long, device=device))


def run_agile_condition(
    actors, checkpoint, terrain, specs: list[WorldSpec], s: EvalSettings, device: str
) -> dict[str, np.ndarray]:
    """Roll out the agile worlds ``specs`` on ``terrain``; per world: ``rmse`` [m/s], ``fell`` (bool, terminated),
    ``overflowed`` (bool, terminated because the simulator lost contacts: an artefact, not a fall), ``mean_vx``
    [m/s] after the transient (alive steps only)."""
    env, specs = eval_env(checkpoint, specs, terrain, s.agile_duration_s, s.seed, device)
    policy = _policy(actors, specs, env.device)
    dt = env.dt
    steps = int(round(s.agile_duration_s / dt))
    vcmd = torch.tensor([sp.command[0] for sp in specs], device=env.device)
    alive = torch.ones(env.num_envs, dtype=torch.bool, device=env.device)
    lost = torch.zeros_like(alive)
    sq = torch.zeros(env.num_envs, device=env.device)
    v_sum = torch.zeros_like(sq)
    v_cnt = torch.zeros_like(sq)
    counted = 0
    obs = env.get_observations()
    for k in range(steps):
        obs, _, dones, extras = env.step(policy(obs))
        lost |= alive & extras["overflowed"]
        alive &= ~dones
        if (k + 1) * dt > s.agile_transient_s + 1e-9:
            v = torch.where(alive, env.data.base_lin_vel_b[:, 0], torch.zeros_like(vcmd))
            sq += (vcmd - v) ** 2
            v_sum += torch.where(alive, v, 0.0)
            v_cnt += alive.float()
            counted += 1
    rmse = (sq / counted).sqrt() if counted else torch.full_like(sq, float("nan"))
    out = {
        "rmse": rmse.cpu().numpy(),
        "fell": (~alive).cpu().numpy(),
        "overflowed": lost.cpu().numpy(),
        "mean_vx": (v_sum / v_cnt.clamp(min=1)).where(v_cnt > 0, torch.nan).cpu().numpy(),
    }
    del env
    return out


def run_robust_condition(
    actors, checkpoint, terrain, specs: list[WorldSpec], s: EvalSettings, device: str
) -> dict[str, np.ndarray]:
    """Roll out the robust worlds; per world: ``success`` (bool), ``time_s`` to success (NaN if none),
    ``progress`` [m] (largest x reached from the start while alive), ``fell`` and ``overflowed`` (bool)."""
    # the stated friction on the feet too: their geom priority makes MuJoCo use the foot's friction, not the track's
    friction = [f"domain_rand.fixed_foot_friction={s.robust_friction}"]
    env, specs = eval_env(checkpoint, specs, terrain, s.robust_duration_s, s.seed, device, overrides=friction)
    policy = _policy(actors, specs, env.device)
    dt = env.dt
    steps = int(round(s.robust_duration_s / dt))
    start = env.data.base_pos_w[:, :2].clone()
    n = env.num_envs
    alive = torch.ones(n, dtype=torch.bool, device=env.device)
    lost = torch.zeros_like(alive)
    success = torch.zeros_like(alive)
    t_success = torch.full((n,), float("nan"), device=env.device)
    progress = torch.zeros(n, device=env.device)
    obs = env.get_observations()
    for k in range(steps):
        obs, _, dones, extras = env.step(policy(obs))
        lost |= alive & extras["overflowed"]
        alive &= ~dones
        dx = env.data.base_pos_w[:, 0] - start[:, 0]
        on_track = (env.data.base_pos_w[:, 1] - start[:, 1]).abs() < s.track_width / 2
        progress = torch.where(alive, torch.maximum(progress, dx), progress)
        reached = alive & on_track & (dx > s.robust_distance) & ~success
        t_success = torch.where(reached, torch.full_like(t_success, (k + 1) * dt), t_success)
        success |= reached
    out = {
        "success": success.cpu().numpy(),
        "time_s": t_success.cpu().numpy(),
        "progress": progress.cpu().numpy(),
        "fell": (~alive).cpu().numpy(),
        "overflowed": lost.cpu().numpy(),
    }
    del env
    return out


def run_fidelity(actors, checkpoint, s: EvalSettings, device: str) -> tuple[list[WorldSpec], dict[str, np.ndarray]]:
    """Common gaits x ``fidelity_freqs`` x runs on flat ground; returns the specs and per-world arrays
    ``contacts (N, T, 4)``, ``contact_des (N, T, 4)``, ``alive (N, T)`` (bool, after each step), ``overflowed (N,)``,
    ``dt``."""
    specs = [
        WorldSpec(
            actor=0,
            gait=g,
            freq=f,
            height=s.height_cmd,
            command=(s.fidelity_speed, 0.0, 0.0),
            tags={"gait": g, "freq": f, "run": r},
        )
        for g in GAITS
        for f in s.fidelity_freqs
        for r in range(s.runs)
    ]
    n_real = len(specs)
    env, specs = eval_env(checkpoint, specs, make_test_terrain("flat"), s.fidelity_duration_s, s.seed, device)
    policy = _policy(actors[:1], specs, env.device)
    steps = int(round(s.fidelity_duration_s / env.dt))
    alive = torch.ones(env.num_envs, dtype=torch.bool, device=env.device)
    lost = torch.zeros_like(alive)
    contacts, des, alives = [], [], []
    obs = env.get_observations()
    for _ in range(steps):
        obs, _, dones, extras = env.step(policy(obs))
        lost |= alive & extras["overflowed"]
        alive &= ~dones
        contacts.append(torch.linalg.norm(env.data.foot_force_w, dim=-1) > s.contact_threshold)
        des.append(env.gait.contact_des())
        alives.append(alive.clone())
    arrays: dict[str, Any] = {
        "contacts": torch.stack(contacts, dim=1)[:n_real].cpu().numpy(),
        "contact_des": torch.stack(des, dim=1)[:n_real].cpu().numpy(),
        "alive": torch.stack(alives, dim=1)[:n_real].cpu().numpy(),
        "overflowed": lost[:n_real].cpu().numpy(),
        "dt": np.float64(env.dt),
    }
    del env
    return specs[:n_real], arrays


# ---------------------------------------------------------------- the tests


def _seed_stats(values: np.ndarray, seeds: np.ndarray) -> tuple[float, float, list[float]]:
    """Mean over the runs of each seed, then mean and population std over the seeds (NaN-aware)."""
    per_seed = []
    for sd in np.unique(seeds):
        v = values[seeds == sd]
        per_seed.append(float(np.nanmean(v)) if np.isfinite(v).any() else float("nan"))
    arr = np.array(per_seed)
    if not np.isfinite(arr).any():
        return float("nan"), float("nan"), per_seed
    return float(np.nanmean(arr)), float(np.nanstd(arr)), per_seed


def agile_test(
    actors,
    checkpoint,
    columns: Sequence[Column],
    s: EvalSettings,
    device: str,
    log: Log = print,
    into: list[Cell] | None = None,
) -> list[Cell]:
    """The agile rows of the ablation table: list of :class:`Cell` (metric ``"rmse"``). ``into``: append each
    condition's cells there as soon as it is done (what an interrupted evaluation keeps); returned."""
    cells: list[Cell] = [] if into is None else into
    # the rough patch starts behind the spawn point, so the whole run is on rough ground
    start = -1.0
    length = max(s.agile_speeds) * s.agile_duration_s + 5.0 - start
    for terrain_name, kind, param in agile_conditions(s):
        t0 = time.time()
        specs = [
            WorldSpec(
                actor=c.actor,
                gait=c.gait,
                freq=s.agile_freq,
                height=s.height_cmd,
                command=(v, 0.0, 0.0),
                tags={"speed": v, "column": c.name, "seed": sd, "run": r},
            )
            for v in s.agile_speeds
            for c in columns
            for sd in range(s.seeds)
            for r in range(s.runs)
        ]
        terrain = make_test_terrain(kind, param, length=length, width=s.rough_width, start=start, seed=s.seed)
        res = run_agile_condition(actors, checkpoint, terrain, specs, s, device)
        n = len(specs)
        speed = np.array([sp.tags["speed"] for sp in specs])
        col = np.array([sp.tags["column"] for sp in specs])
        seed = np.array([sp.tags["seed"] for sp in specs])
        for v in s.agile_speeds:
            for c in columns:
                m = (speed == v) & (col == c.name)
                mean, std, per_seed = _seed_stats(res["rmse"][:n][m], seed[m])
                vx = res["mean_vx"][:n][m]
                cells.append(
                    Cell(
                        "agile",
                        terrain_name,
                        v,
                        agile_label(v),
                        c.name,
                        "rmse",
                        mean,
                        std,
                        int(m.sum()),
                        100.0 * float(res["fell"][:n][m].mean()),
                        {
                            "per_seed": per_seed,
                            "mean_vx": float(np.nanmean(vx)) if np.isfinite(vx).any() else None,
                            "overflowed_worlds": int(res["overflowed"][:n][m].sum()),
                        },
                    )
                )
        log(f"[evaluate] agile {terrain_name}: {n} worlds, {time.time() - t0:.1f} s{_overflow_note(res, n)}")
    return cells


def robust_test(
    actors,
    checkpoint,
    columns: Sequence[Column],
    s: EvalSettings,
    device: str,
    log: Log = print,
    into: list[Cell] | None = None,
) -> list[Cell]:
    """The robust rows of the ablation table: list of :class:`Cell` (metric ``"success"``); ``into`` as in
    :func:`agile_test`."""
    cells: list[Cell] = [] if into is None else into
    length = s.robust_distance + 2.0
    for terrain_name, kind, param, label in robust_conditions(s):
        t0 = time.time()
        specs = [
            WorldSpec(
                actor=c.actor,
                gait=c.gait,
                freq=s.robust_freq,
                height=s.height_cmd,
                command=(s.robust_speed, 0.0, 0.0),
                tags={"column": c.name, "run": r},
            )
            for c in columns
            for r in range(s.runs)
        ]
        terrain = make_test_terrain(
            kind,
            param,
            length=length,
            width=s.track_width,
            step_width=s.stair_width,
            seed=s.seed,
            cfg=TerrainCfg(friction=(s.robust_friction, 0.005, 0.0001)),
        )
        res = run_robust_condition(actors, checkpoint, terrain, specs, s, device)
        n = len(specs)
        col = np.array([sp.tags["column"] for sp in specs])
        for c in columns:
            m = col == c.name
            times = res["time_s"][:n][m]
            cells.append(
                Cell(
                    "robust",
                    terrain_name,
                    param,
                    label,
                    c.name,
                    "success",
                    100.0 * float(res["success"][:n][m].mean()),
                    float("nan"),
                    int(m.sum()),
                    100.0 * float(res["fell"][:n][m].mean()),
                    {
                        "mean_progress_m": float(res["progress"][:n][m].mean()),
                        "friction": s.robust_friction,  # feet and track (the contact's sliding friction)
                        "mean_time_to_success_s": float(np.nanmean(times)) if np.isfinite(times).any() else None,
                        "overflowed_worlds": int(res["overflowed"][:n][m].sum()),
                    },
                )
            )
        log(f"[evaluate] robust {label} ({terrain_name}): {n} worlds, {time.time() - t0:.1f} s{_overflow_note(res, n)}")
    return cells


@dataclass
class FidelityRow:
    """Gait fidelity of one (gait, f): commanded vs measured (means over the worlds; offsets circular means).

    duty: measured duty factor, mean over legs and worlds; duty_std: std over worlds of the per-world leg mean;
    offset_error: max over FR, RL, RR of the circular distance to the commanded offset [cycles], mean over worlds;
    locking: resultant length of the touch-down phases (1 = phase-locked to f), mean over legs and worlds;
    agreement: fraction of samples with contact == (C_des > 0.5) [%]; step_freq: touch-downs per second [Hz].
    """

    gait: str
    freq: float
    stance_cmd: float
    offsets_cmd: tuple[float, float, float]
    duty: float
    duty_std: float
    duty_per_leg: tuple[float, float, float, float]
    offsets: tuple[float, float, float]
    offset_error: float
    locking: float
    agreement: float
    step_freq: float
    fall_rate: float
    n_worlds: int
    overflowed_worlds: int = 0


def _overflow_note(res: dict, n: int) -> str:
    """Log suffix when worlds were terminated by lost contacts/constraints (raise ``sim.nconmax``/``njmax``)."""
    k = int(np.asarray(res["overflowed"])[:n].sum())
    return f"; WARNING: {k} worlds lost contacts (overflow), counted as terminated" if k else ""


def _nanmean(x) -> float:
    x = np.asarray(x, dtype=np.float64)
    return float(np.nanmean(x)) if np.isfinite(x).any() else float("nan")


def fidelity_test(actors, checkpoint, s: EvalSettings, device: str, log: Log = print) -> list[FidelityRow]:
    """Gait fidelity per common gait and frequency (see module docstring)."""
    t0 = time.time()
    specs, a = run_fidelity(actors, checkpoint, s, device)
    dt = float(a["dt"])
    t = np.arange(a["alive"].shape[1]) * dt + dt
    valid = a["alive"] & (t[None, :] > s.fidelity_transient_s + 1e-9)
    freq = np.array([sp.freq for sp in specs])
    fid = gait_fidelity(a["contacts"], freq, dt, valid=valid, contact_des=a["contact_des"])
    gaits = np.array([sp.gait for sp in specs])
    rows = []
    for g, offsets_cmd in GAITS.items():
        for f in s.fidelity_freqs:
            m = (gaits == g) & (freq == f)
            duty_w = np.nanmean(fid.duty[m], axis=1) if np.isfinite(fid.duty[m]).any() else np.full(m.sum(), np.nan)
            off = fid.offsets[m]  # (W, 3)
            ok = np.isfinite(off)
            mean_off, _ = circular_mean(np.where(ok, off, 0.0), axis=0, weights=ok.astype(float))
            err = circular_distance(off, np.array(offsets_cmd)[None, :])
            err_w = np.where(np.isfinite(err).all(axis=1), err.max(axis=1, initial=0.0), np.nan)
            rows.append(
                FidelityRow(
                    gait=g,
                    freq=float(f),
                    stance_cmd=CAMP_STANCE[g],
                    offsets_cmd=vec3(offsets_cmd),
                    duty=_nanmean(duty_w),
                    duty_std=float(np.nanstd(duty_w)) if np.isfinite(duty_w).any() else float("nan"),
                    duty_per_leg=(
                        _nanmean(fid.duty[m][:, 0]),
                        _nanmean(fid.duty[m][:, 1]),
                        _nanmean(fid.duty[m][:, 2]),
                        _nanmean(fid.duty[m][:, 3]),
                    ),
                    offsets=vec3(mean_off),
                    offset_error=_nanmean(err_w),
                    locking=_nanmean(fid.locking[m]),
                    agreement=100.0 * _nanmean(fid.agreement[m]),
                    step_freq=_nanmean(fid.step_freq[m]),
                    fall_rate=100.0 * float((~a["alive"][m, -1]).mean()),
                    n_worlds=int(m.sum()),
                    overflowed_worlds=int(a["overflowed"][m].sum()),
                )
            )
    log(f"[evaluate] gait fidelity: {len(specs)} worlds, {time.time() - t0:.1f} s{_overflow_note(a, len(specs))}")
    return rows


def training_kernel(checkpoint: str | Path) -> str:
    """The tracking kernel the checkpoint was trained with, from the run's ``env.yaml`` beside it (results tables
    state the kernel that produced them)."""
    from legged_gait.algo.run_files import run_env_cfg

    cfg, _ = run_env_cfg(checkpoint)
    if cfg is None:
        return "unknown (no env.yaml beside the checkpoint, no configs saved in it)"
    term = cfg.rewards.terms.tracking_lin_vel
    final = f"exp(-|e|^2 / {term.sigma:g})" if term.squared else f"exp(-|e| / {term.sigma:g})"
    if term.start_sigma <= 0.0:
        return final
    a, b = term.anneal_steps
    return f"exp(-|e|^2 / {term.start_sigma:g}) blended into {final} over policy steps {a}-{b}"


def evaluate(
    checkpoint: str | Path,
    out_dir: str | Path,
    settings: EvalSettings,
    hrl_checkpoint: str | Path | None = None,
    device: str = "cpu",
    tests: Sequence[str] = ("agile", "robust", "fidelity"),
    log: Log = print,
) -> dict:
    """Run the tests and write ``ablation.{md,csv}``, ``ablation_long.csv``, ``fidelity.{md,csv}`` and
    ``results.json`` to ``out_dir``; returns the results dict (cells, fidelity rows, settings, notes; ``files``: the
    written paths, ``results.json`` included).

    A ``KeyboardInterrupt`` (Ctrl-C, SIGINT; SIGTERM as `legged_gait.utils.cli.Terminated`) during a test keeps the
    conditions finished so far: they are written as above (the rest of the table reads N/A) with ``"interrupted"``
    set to the signal's name in the results, which are returned (the caller decides the exit status)."""
    from legged_gait.tasks.run import Run
    from legged_gait.utils.cli import interrupt_reason

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    actor, iteration = Run.from_checkpoint(checkpoint).load_actor(device)
    actors = [actor]
    if hrl_checkpoint is not None:
        actors.append(Run.from_checkpoint(hrl_checkpoint).load_actor(device)[0])
    columns = table_columns(hrl_checkpoint is not None)
    cells: list[Cell] = []
    fidelity: list[FidelityRow] = []
    interrupted = None
    try:
        if "agile" in tests:
            agile_test(actors, checkpoint, columns, settings, device, log, into=cells)
        if "robust" in tests:
            robust_test(actors, checkpoint, columns, settings, device, log, into=cells)
        if "fidelity" in tests:
            fidelity = fidelity_test(actors, checkpoint, settings, device, log)
    except KeyboardInterrupt as e:
        interrupted = interrupt_reason(e)
        log(
            f"[evaluate] interrupted ({interrupted}): writing the {len(cells)} finished cells and "
            f"{len(fidelity)} fidelity rows"
        )
    notes = {
        "evaluation_env": EVAL_NOTES,
        "agile": (
            f"RMSE of base-frame v_x vs v_x^cmd over t in ({settings.agile_transient_s:g}, "
            f"{settings.agile_duration_s:g}] s (start-up transient skipped); after a termination the world counts "
            "as standing (v_x = 0); mean +- population std over seeds of the per-seed mean over runs"
        ),
        "robust": (
            f"success = base x > {settings.robust_distance:g} m from the start, |y| < {settings.track_width / 2:g} m, "
            f"within {settings.robust_duration_s:g} s, no termination; rate over {settings.runs} runs; sliding "
            f"friction {settings.robust_friction:g} on the track and the feet (the feet's geom priority makes it the "
            "contact's)"
        ),
        "training_kernel": training_kernel(checkpoint),
        "fidelity": (
            f"contact = ||foot force|| > {settings.contact_threshold:g} N; window t > "
            f"{settings.fidelity_transient_s:g} s until a termination, trimmed to whole periods; offsets from "
            "touch-down phases (circular means), relative to FL"
        ),
    }
    results = {
        "checkpoint": str(checkpoint),
        "iteration": iteration,
        "hrl_checkpoint": None if hrl_checkpoint is None else str(hrl_checkpoint),
        "device": device,
        "quick": bool(settings.is_quick),  # smoke-test sizes (evaluate.py --quick): not results to report
        "settings": asdict(settings),
        "columns": [c.name for c in columns],
        "cells": [asdict(c) for c in cells],
        "fidelity": [asdict(r) for r in fidelity],
        "notes": notes,
    }
    if interrupted:
        results["interrupted"] = interrupted
    files = write_evaluation(out, results, settings)
    files["results_json"] = str(out / "results.json")
    results["files"] = files
    write_json(out / "results.json", results)
    return results


def nan_to_none(x: float) -> float | None:
    """JSON-friendly float."""
    return None if x is None or (isinstance(x, float) and not math.isfinite(x)) else x
