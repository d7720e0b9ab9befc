"""Configs of the Go1 gait tasks. Defaults of the dataclasses are the paper's values; a task states what it changes.
The ``_play`` variants are the training configs with `play_variant` applied (randomization, noise and curricula off)."""

from __future__ import annotations

from legged_gait.algo.config import TrainCfg
from legged_gait.envs.config import EnvCfg, play_variant


def go1_gaits_env_cfg() -> EnvCfg:
    """The paper's task, with the one change its first learning run needed: legged_gym's squared tracking kernel
    exp(-||e||^2 / 0.25) instead of the paper's exp(-||e|| / 0.15). The plain kernel pays almost nothing far from the
    command (e = 0.75 m/s: 0.007), and the CPU trot run with it never tracked (docs/results/cpu_trot); with the
    squared one the first GPU run tracks all five gaits (docs/results/gpu_gaits)."""
    cfg = EnvCfg()
    for term in (cfg.rewards.terms.tracking_lin_vel, cfg.rewards.terms.tracking_ang_vel):
        term.squared, term.sigma = True, 0.25
    return cfg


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
