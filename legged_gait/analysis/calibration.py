"""Curriculum calibration: replay a checkpoint in a task's *training* env and measure what the curricula would do.

Before GPU time is spent on a training piece, the thresholds of the curricula are checked on the CPU against the
policy the piece resumes: a replay of ``episodes`` whole episodes of ``num_envs`` worlds, with the training env
(domain randomization, noise, pushes, command grids of the checkpoint) but with the curricula *frozen*: they judge
every episode and command segment exactly as in training (``TerrainCurriculum.record``,
``CommandSampler.segment_counts``) and move nothing, so every episode is judged at the level it was given.

Reported (:func:`calibrate` returns it, :func:`report_markdown` renders it):

* command segments per grid (walk .. bound, agile, and the terrain group's fixed grid): judged, passed, mean lin /
  yaw velocity errors, the pass rate of each threshold alone, the gait adherence (mean C_des agreement of the
  segments, its quartiles) and the pass rates with and without the gait-adherence gate;
* terrain episodes per type and level: promoted / demoted / unjudged (``levels="zero"``: every adaptive robot on
  level 0; ``"spread"``: the adaptive robots spread evenly over all levels, to see demotions on the hardest rows);
* the style reward and the discriminator's accuracy on the common group's stepping transitions whose command lies
  in the range of its condition's clips ("in range"), and on the others; the accuracy on expert transitions.

Targets of a calibrated task (issue 21): segments passed 5-40 % per grid (neither frozen nor free), at level 0
terrain promotions >= 50 % and unjudged <= 10 %, demotions > 0 on the hardest rows.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
import torch
from torch import Tensor

from legged_gait.utils.config import Ge, apply_overrides, check_config, ensure_checked

LevelLayout = Literal["zero", "spread"]


@dataclass
class CalibrationCfg:
    """Size and setup of a calibration replay."""

    num_envs: Annotated[int, Ge(2)] = 256
    episodes: Annotated[int, Ge(1)] = 1  # whole episodes per world
    levels: LevelLayout = "zero"  # adaptive robots all on level 0, or spread evenly over the levels
    # command grids: the checkpoint's, or the task's initial cells (what a fresh run's first segments face)
    grids: Literal["checkpoint", "initial"] = "checkpoint"
    deterministic: bool = False  # True: the actor's mean action; False: sampled as in training
    seed: int = 0
    in_range_margin: Annotated[float, Ge(0)] = 0.1  # m/s, rad/s around a condition's clip commands


def calibration_run(
    checkpoint: str | Path,
    task: str | None = None,
    num_envs: int = 256,
    overrides: Sequence[str] = (),
    seed: int = 0,
):
    """The `legged_gait.tasks.run.Run` of a replay: the checkpoint's run, its env config the task's (``task`` given:
    its current config, as ``train.py --fresh_config`` would train it) or the run's (``env.yaml`` beside
    ``checkpoint``, else saved in it, else its task's), with the curricula frozen; ``overrides``: env keys."""
    from legged_gait.tasks.run import Run

    run = Run.from_checkpoint(checkpoint, task, fresh_config=task is not None)
    if task is not None:  # the weights' train config is still the run's (the actor must fit it)
        run.train_cfg = Run.from_checkpoint(checkpoint).train_cfg
    cfg = run.env_cfg
    cfg.num_envs, cfg.seed, cfg.worlds = int(num_envs), int(seed), []
    apply_overrides(cfg, list(overrides), validate=False)
    cfg.terrain_curriculum.enabled = False  # judge and count, move nothing
    cfg.commands.curriculum = False
    check_config(cfg)
    return run


def calibration_env_cfg(
    checkpoint: str | Path,
    task: str | None = None,
    num_envs: int = 256,
    overrides: Sequence[str] = (),
    seed: int = 0,
):
    """The env config of :func:`calibration_run` (same arguments)."""
    return calibration_run(checkpoint, task, num_envs, overrides, seed).env_cfg


def spread_levels(active: Tensor, num_rows: int) -> Tensor:
    """(N,) long: the active envs in order get levels 0, 1, ..., num_rows - 1, 0, 1, ... (others 0)."""
    rank = torch.cumsum(active.long(), dim=0) - 1
    return torch.where(active, rank.clamp(min=0) % num_rows, torch.zeros_like(rank))


class StyleProbe:
    """The checkpoint's discriminator scoring the common group's transitions, split by whether the command lies in
    the range of the condition's clips (per component, +- ``margin``)."""

    def __init__(self, checkpoint_state: dict, train_cfg, device: torch.device, margin: float):
        from legged_gait.algo.camp import ConditionalDiscriminator, MotionDataset
        from legged_gait.motion.dataset import load_camp_dataset, select_subset

        camp = train_cfg.algorithm.camp
        self.dataset = MotionDataset(camp.resolved_dataset_path(), device, subset=camp.dataset_subset)
        self.disc = ConditionalDiscriminator(
            self.dataset.state_dim,
            self.dataset.cond_dim,
            camp.hidden_dims,
            camp.activation,
            camp.state_normalization,
        ).to(device)
        self.disc.load_state_dict(checkpoint_state["camp_state_dict"]["discriminator"])
        self.disc.eval()
        data = select_subset(load_camp_dataset(camp.resolved_dataset_path()), camp.dataset_subset)
        conds = np.round(data["gait_params"].astype(np.float64), 4)
        speed = data["speed"].astype(np.float64)
        commands = data["command"] if "command" in data else np.stack([speed, 0 * speed, 0 * speed], axis=1)
        keys, inverse = np.unique(conds, axis=0, return_inverse=True)
        lo = np.stack([commands[inverse == k].min(0) for k in range(len(keys))])
        hi = np.stack([commands[inverse == k].max(0) for k in range(len(keys))])
        self.cond_keys = torch.as_tensor(keys, dtype=torch.float32, device=device)  # (K, 5)
        self.cmd_lo = torch.as_tensor(lo - margin, dtype=torch.float32, device=device)  # (K, 3)
        self.cmd_hi = torch.as_tensor(hi + margin, dtype=torch.float32, device=device)
        self.sums = {k: torch.zeros(3, device=device) for k in ("in_range", "out_of_range")}  # n, r^s, accuracy

    def in_range(self, cond: Tensor, command: Tensor) -> Tensor:
        """(M,) bool: ``command (M, 3)`` inside the clip-command box of the dataset condition nearest to
        ``cond (M, 5)`` (no match within 1e-3: out of range)."""
        dist = torch.cdist(cond, self.cond_keys)
        d, k = dist.min(dim=1)
        inside = (command >= self.cmd_lo[k]) & (command <= self.cmd_hi[k])
        return inside.all(dim=1) & (d < 1e-3)

    @torch.no_grad()
    def add(self, state: Tensor, next_state: Tensor, cond: Tensor, command: Tensor) -> None:
        """Score (M,) transitions of stepping common-group worlds and add them to the in/out-of-range sums."""
        from legged_gait.algo.camp import style_reward

        score = self.disc(state, next_state, cond)
        rs, acc = style_reward(score), (score < 0).float()
        inside = self.in_range(cond, command).float()
        for key, w in (("in_range", inside), ("out_of_range", 1.0 - inside)):
            self.sums[key] += torch.stack([w.sum(), (rs * w).sum(), (acc * w).sum()])

    @torch.no_grad()
    def expert_accuracy(self, n: int = 20000) -> float:
        """P(D > 0) on ``n`` expert transitions drawn as in training."""
        batch = self.dataset.sample(n)
        return float((self.disc(*batch) > 0).float().mean())

    def report(self) -> dict[str, dict[str, float]]:
        out = {}
        for key, (n, rs, acc) in self.sums.items():
            n = float(n)
            out[key] = {
                "transitions": int(n),
                "style_reward": float(rs) / n if n else float("nan"),
                "policy_accuracy": float(acc) / n if n else float("nan"),
            }
        return out


def calibrate(
    checkpoint: str | Path,
    cfg: CalibrationCfg | None = None,
    task: str | None = None,
    overrides: Sequence[str] = (),
    device: str = "cpu",
    log=print,
) -> dict:
    """Replay ``checkpoint`` in the training env (see the module docstring); returns the report dict."""
    from legged_gait.algo.camp_ppo import EXTRA_TERMINAL_STATE, OBS_CAMP_COND, OBS_CAMP_STATE, step_freq_index

    cfg = ensure_checked(cfg or CalibrationCfg(), "calibration")
    torch.manual_seed(cfg.seed)
    run = calibration_run(checkpoint, task, cfg.num_envs, overrides, cfg.seed)
    env_cfg, train_cfg = run.env_cfg, run.train_cfg
    state = torch.load(checkpoint, map_location=device, weights_only=False)
    actor, iteration = run.load_actor(device)
    env = run.make_env(device)
    f_col = step_freq_index(env.observation_groups)
    if "env_state_dict" in state:  # the checkpoint's command grids (per-env state is re-initialised)
        env.load_state_dict(state["env_state_dict"])
    sampler = env.command_sampler
    if cfg.grids == "initial":
        sampler.weights.copy_(sampler.initial_weights())
    sampler.segment_log = []
    tc = env.terrain_curriculum
    if cfg.levels == "spread":
        tc.levels.copy_(spread_levels(tc.active, tc.num_rows))
    else:
        tc.levels.zero_()
    obs = env.reset()
    tc.counts.zero_()
    sampler.segment_counts.zero_()
    sampler.segment_log.clear()
    probe = StyleProbe(state, train_cfg, env.device, cfg.in_range_margin) if "camp_state_dict" in state else None
    common = env.is_common
    steps = cfg.episodes * env.max_episode_length
    with torch.inference_mode():
        for k in range(steps):
            action = actor(obs, stochastic_output=not cfg.deterministic)
            prev_state, prev_cond, prev_cmd = obs[OBS_CAMP_STATE], obs[OBS_CAMP_COND], env.commands.clone()
            obs, _, dones, extras = env.step(action)
            if probe is not None:
                done = dones.bool().unsqueeze(-1)
                next_state = torch.where(done, extras[EXTRA_TERMINAL_STATE], obs[OBS_CAMP_STATE])
                sel = common & (prev_cond[:, f_col] > 0)  # stepping common worlds (a report: indexing ok)
                probe.add(prev_state[sel], next_state[sel], prev_cond[sel], prev_cmd[sel])
            if (k + 1) % env.max_episode_length == 0:
                log(f"[calibrate] episode {(k + 1) // env.max_episode_length}/{cfg.episodes} done")
    return {
        "checkpoint": str(checkpoint),
        "iteration": iteration,
        "task": task or "(run's env.yaml)",
        "settings": asdict(cfg),
        "thresholds": {
            "lin_error_threshold": env_cfg.commands.lin_error_threshold,
            "ang_error_threshold": env_cfg.commands.ang_error_threshold,
            "gait_agreement_threshold": env_cfg.commands.gait_agreement_threshold,
            "terrain": asdict(env_cfg.terrain_curriculum),
        },
        "segments": sampler.segment_report(),
        "segment_errors": segment_error_quantiles(sampler.segment_log),
        "segment_samples": judged_segments(sampler.segment_log),
        "terrain": tc.report(),
        "style": None if probe is None else {**probe.report(), "expert_accuracy": probe.expert_accuracy()},
    }


def judged_segments(log: list[Tensor]) -> dict[str, list[list[float]]]:
    """Per grid: the judged segments' [mean lin error, mean yaw error, mean C_des agreement] (for other thresholds
    than the env's)."""
    from legged_gait.envs.mdp.commands import CURRICULUM_NAMES

    if not log:
        return {}
    rows = torch.cat(log).cpu()
    rows = rows[rows[:, 3] > 0]
    return {
        name: [[round(a, 4), round(b, 4), round(c, 4)] for a, b, c in rows[rows[:, 0] == cid][:, [1, 2, 4]].tolist()]
        for cid, name in enumerate(CURRICULUM_NAMES)
        if bool((rows[:, 0] == cid).any())
    }


def segment_error_quantiles(log: list[Tensor], q: Sequence[float] = (0.25, 0.5, 0.75)) -> dict[str, dict]:
    """Per grid: quantiles ``q`` of the judged segments' mean lin [m/s] and yaw [rad/s] errors and C_des agreement
    (to choose the thresholds by), from a `CommandSampler.segment_log`."""
    from legged_gait.envs.mdp.commands import CURRICULUM_NAMES

    if not log:
        return {}
    rows = torch.cat(log).cpu()
    rows = rows[rows[:, 3] > 0]
    qs = torch.tensor(list(q))
    out = {}
    for cid, name in enumerate(CURRICULUM_NAMES):
        sel = rows[rows[:, 0] == cid]
        if len(sel):
            out[name] = {
                "quantiles": list(q),
                "lin_error": torch.quantile(sel[:, 1], qs).tolist(),
                "ang_error": torch.quantile(sel[:, 2], qs).tolist(),
                "agreement": torch.quantile(sel[:, 4], qs).tolist(),
            }
    return out


def terrain_summary_rows(terrain: dict[str, list[dict]]) -> list[tuple[str, int, float, float, float]]:
    """(type, episodes, promoted, demoted, unjudged) per terrain type over all levels, episode-weighted."""
    rows = []
    for name, levels in terrain.items():
        n = sum(r["episodes"] for r in levels)
        promoted, demoted, unjudged = (
            float(sum(r[key] * r["episodes"] for r in levels) / n) for key in ("promoted", "demoted", "unjudged")
        )
        rows.append((name, n, promoted, demoted, unjudged))
    return rows


def report_markdown(report: dict) -> str:
    """The report as Markdown tables."""
    th = report["thresholds"]
    lines = [
        f"Calibration of `{report['checkpoint']}` (iteration {report['iteration']}), env: {report['task']}, "
        f"{report['settings']['num_envs']} worlds x {report['settings']['episodes']} episode(s), "
        f"levels {report['settings']['levels']}, grids {report['settings']['grids']}",
        "",
        f"Command segments (pass: mean |e_lin| < {th['lin_error_threshold']:g} m/s and mean |e_yaw| < "
        f"{th['ang_error_threshold']:g} rad/s over a whole 10 s segment and, on a gait's grid, mean C_des agreement "
        f">= {th.get('gait_agreement_threshold', 0.0):g}; a fall fails it; 'no gate': the velocity thresholds alone)",
        "",
        "| grid | segments | passed | passed, no gate | lin ok | yaw ok | gait ok | mean agreement | "
        "mean lin error [m/s] | mean yaw error [rad/s] |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, r in report["segments"].items():
        speed = r.get("speed_pass_rate", float("nan"))
        gait_ok, agree = r.get("gait_ok_rate", float("nan")), r.get("mean_agreement", float("nan"))
        lines.append(
            f"| {name} | {r['segments']} | {100 * r['pass_rate']:.0f} % | {100 * speed:.0f} % | "
            f"{100 * r['lin_ok_rate']:.0f} % | {100 * r['ang_ok_rate']:.0f} % | {100 * gait_ok:.0f} % | "
            f"{100 * agree:.0f} % | {r['mean_lin_error']:.3f} | {r['mean_ang_error']:.3f} |"
        )
    quant = report.get("segment_errors") or {}
    if quant:
        lines += ["", "Segment errors and gait adherence, quartiles (lin [m/s] / yaw [rad/s] / C_des agreement)", ""]
        lines += [
            "| grid | lin 25 / 50 / 75 % | yaw 25 / 50 / 75 % | agreement 25 / 50 / 75 % |",
            "| --- | --- | --- | --- |",
        ]
        for name, r in quant.items():
            lin = " / ".join(f"{x:.2f}" for x in r["lin_error"])
            ang = " / ".join(f"{x:.2f}" for x in r["ang_error"])
            agree = " / ".join(f"{x:.2f}" for x in r.get("agreement", []))
            lines.append(f"| {name} | {lin} | {ang} | {agree} |")
    lines += [
        "",
        "Terrain episodes (adaptive group)",
        "",
        "| type | level | episodes | promoted | demoted | unjudged |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for name, levels in report["terrain"].items():
        for r in levels:
            lines.append(
                f"| {name} | {r['level']} | {r['episodes']} | {100 * r['promoted']:.0f} % | "
                f"{100 * r['demoted']:.0f} % | {100 * r['unjudged']:.0f} % |"
            )
    for name, n, up, down, unjudged in terrain_summary_rows(report["terrain"]):
        lines.append(f"| {name} | all | {n} | {100 * up:.0f} % | {100 * down:.0f} % | {100 * unjudged:.0f} % |")
    style = report.get("style")
    if style:
        lines += [
            "",
            f"Style (common group, stepping; D accuracy on expert transitions {100 * style['expert_accuracy']:.1f} %)",
            "",
            "| commands | transitions | mean r^s | D accuracy on policy |",
            "| --- | --- | --- | --- |",
        ]
        for key in ("in_range", "out_of_range"):
            r = style[key]
            lines.append(
                f"| {key.replace('_', ' ')} | {r['transitions']} | {r['style_reward']:.3f} | "
                f"{100 * r['policy_accuracy']:.1f} % |"
            )
    return "\n".join(lines) + "\n"
