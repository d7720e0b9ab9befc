"""Configs of the Go1 gait tasks. Defaults of the dataclasses are the paper's values; a task states what it changes.
The ``_play`` variants are the training configs with `play_variant` applied (randomization, noise and curricula off)."""

from __future__ import annotations

import dataclasses

from legged_gait.algo.config import TrainCfg
from legged_gait.envs.config import EnvCfg, play_variant
from legged_gait.envs.mdp.rewards import TrackingTermCfg, tracking_error_at, tracking_reward_at


def go1_gaits_env_cfg() -> EnvCfg:
    """The paper's task, with the one change its first learning run needed: legged_gym's squared tracking kernel
    exp(-||e||^2 / 0.25) instead of the paper's exp(-||e|| / 0.15). The plain kernel pays almost nothing far from the
    command (e = 0.75 m/s: 0.007), and the CPU trot run with it never tracked (docs/results/cpu_trot); with the
    squared one the first GPU run tracks all five gaits (docs/results/gpu_gaits)."""
    cfg = EnvCfg()
    paper = dataclasses.replace(cfg.rewards.terms.tracking_lin_vel)  # the kernel the curriculum thresholds are for
    for term in (cfg.rewards.terms.tracking_lin_vel, cfg.rewards.terms.tracking_ang_vel):
        term.squared, term.sigma = True, 0.25
    # the curricula compare mean tracking rewards: keep the velocity errors they tolerate (0.16 m/s to grow a command
    # cell or climb a terrain level, 0.21 rad/s in yaw, 0.35 m/s before a demotion), not the reward values. The first
    # GPU run kept the values: its grids accepted 0.51 m/s errors and reached 4.5 m/s early (docs/results/gpu_gaits)
    lin, ang = cfg.rewards.terms.tracking_lin_vel, cfg.rewards.terms.tracking_ang_vel
    c, tc = cfg.commands, cfg.terrain_curriculum
    c.lin_threshold = _same_error(c.lin_threshold, paper, lin)
    c.ang_threshold = _same_error(c.ang_threshold, paper, ang)
    tc.up_lin_track = _same_error(tc.up_lin_track, paper, lin)
    tc.down_lin_track = _same_error(tc.down_lin_track, paper, lin)
    return cfg


def _same_error(threshold: float, old: TrackingTermCfg, new: TrackingTermCfg) -> float:
    """The reward threshold under kernel ``new`` that tolerates the velocity error ``threshold`` tolerated under
    kernel ``old``."""
    error = tracking_error_at(threshold, old.sigma, old.squared)
    return round(tracking_reward_at(error, new.sigma, new.squared), 3)


def go1_gaits_flat_env_cfg() -> EnvCfg:
    cfg = go1_gaits_env_cfg()
    cfg.terrain.mesh_type = "plane"
    cfg.terrain_curriculum.enabled = False
    return cfg


def go1_gaits_play_env_cfg() -> EnvCfg:
    return play_variant(go1_gaits_env_cfg())


def go1_gaits_flat_play_env_cfg() -> EnvCfg:
    return play_variant(go1_gaits_flat_env_cfg())


def go1_gaits_train_cfg() -> TrainCfg:
    cfg = TrainCfg()
    cfg.runner.experiment_name = "go1_gaits"
    return cfg
