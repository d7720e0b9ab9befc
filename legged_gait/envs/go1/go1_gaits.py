"""Configs of the Go1 gait tasks. Defaults of the dataclasses are the paper's values already; the ``_play`` variants
are the training configs with `play_variant` applied (randomization, noise and curricula off)."""

from __future__ import annotations

from legged_gait.algo.config import TrainCfg
from legged_gait.envs.config import EnvCfg, play_variant


def go1_gaits_env_cfg() -> EnvCfg:
    return EnvCfg()


def go1_gaits_flat_env_cfg() -> EnvCfg:
    cfg = EnvCfg()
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
