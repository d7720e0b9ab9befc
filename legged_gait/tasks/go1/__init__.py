"""Go1 tasks: ``go1_gaits`` (the paper's setup) and ``go1_gaits_flat`` (flat ground only, for quick runs), each
with a ``_play`` variant (randomization, noise and curricula off: `legged_gait.envs.config.play_variant`)."""

from legged_gait.envs.legged_env import GaitEnv
from legged_gait.tasks.go1.go1_gaits import (
    go1_gaits_env_cfg,
    go1_gaits_flat_env_cfg,
    go1_gaits_flat_play_env_cfg,
    go1_gaits_play_env_cfg,
    go1_gaits_train_cfg,
)
from legged_gait.tasks.registry import register

register(
    "go1_gaits",
    GaitEnv,
    go1_gaits_env_cfg,
    go1_gaits_train_cfg,
    "Go1, common group on flat ground + adaptive group on the five terrain types (paper)",
)
register(
    "go1_gaits_flat",
    GaitEnv,
    go1_gaits_flat_env_cfg,
    go1_gaits_train_cfg,
    "Go1, both groups on a plane (quick runs, tests)",
)
register(
    "go1_gaits_play",
    GaitEnv,
    go1_gaits_play_env_cfg,
    go1_gaits_train_cfg,
    "go1_gaits for play / evaluation: randomization, noise and curricula off",
)
register(
    "go1_gaits_flat_play",
    GaitEnv,
    go1_gaits_flat_play_env_cfg,
    go1_gaits_train_cfg,
    "go1_gaits_flat for play / evaluation: randomization, noise and curricula off",
)
