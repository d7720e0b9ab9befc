"""Configs of the Go1 gait tasks. Defaults of the dataclasses are the paper's values; a task states what it changes.
The ``_play`` variants are the training configs with `play_variant` applied (randomization, noise and curricula off)."""

from __future__ import annotations

from legged_gait.algo.config import TrainCfg
from legged_gait.envs.config import EnvCfg, play_variant

#: Policy steps of the kernel curriculum of a fresh run (24 steps per PPO iteration): the squared kernel alone for
#: the first 300 iterations (the first GPU run walked whole episodes after ~50 and tracked with it), then blended
#: into the paper's kernel by iteration 1000. A resumed trained policy can switch almost at once
#: (``--set env.rewards.terms.tracking_lin_vel.anneal_steps=[0,2400]`` and the same for tracking_ang_vel).
KERNEL_ANNEAL_STEPS = (300 * 24, 1000 * 24)


def go1_gaits_env_cfg() -> EnvCfg:
    """The paper's task. The tracking objective is the paper's kernel exp(-||e|| / 0.15), reached by a curriculum
    from legged_gym's exp(-||e||^2 / 0.25) (`KERNEL_ANNEAL_STEPS`): the plain kernel pays almost nothing far from
    the command (e = 0.75 m/s: 0.007), and the CPU trot run with it alone never tracked (docs/results/cpu_trot);
    the squared one alone pays for stalling (standing under 0.4 m/s keeps 53 % of it, 0.8 m/s under 1 m/s 85 %),
    which the first GPU run did (docs/results/gpu_gaits). The curricula judge velocity errors, so they are the same
    under either kernel."""
    cfg = EnvCfg()
    for term in (cfg.rewards.terms.tracking_lin_vel, cfg.rewards.terms.tracking_ang_vel):
        term.start_sigma, term.anneal_steps = 0.25, KERNEL_ANNEAL_STEPS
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


#: Mirror-loss coefficient of the gait tasks (not in the paper; `SymmetryCfg`). Chosen by measurement (issue 29
#: item 6, docs/training.md "Mirror loss"): on the CPU trot task the run without it had not moved after 150 iterations
#: and the one with it trotted (offset error 0.03-0.08 cycle); the GPU policy trained without it drags its rear-right
#: foot (duty 0.68 against 0.39-0.50). On the flat multi-gait task neither variant stepped yet after 229 / 284
#: iterations (the mirror run made 229 iterations in the wall time of the other run's 284).
MIRROR_LOSS_COEF = 5.0


def go1_gaits_train_cfg() -> TrainCfg:
    cfg = TrainCfg()
    cfg.runner.experiment_name = "go1_gaits"
    cfg.algorithm.symmetry.mirror_loss_coef = MIRROR_LOSS_COEF
    return cfg
