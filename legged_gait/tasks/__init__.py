"""Task registry (legged_gym style; mjlab's place for it: above the env and the learner). A task is an (env class,
env config, train config) triple; ``go1/`` registers the Go1 gait tasks.

    env = make_env("go1_gaits", num_envs=64, device="cpu", overrides=["terrain.num_rows=4"])
    env_cfg, train_cfg = task_configs("go1_gaits", overrides=["env.seed=3", "algorithm.camp.batch_size=512"])

A run (a new one of a task, or the one that wrote a checkpoint) is a :class:`~legged_gait.tasks.run.Run`
(``tasks/run.py``; ``from legged_gait.tasks import Run`` imports it on first use: it loads the simulator's modules):
its task, configs and observation table, the env it builds and the run directory's files.

Overrides are ``key=value`` strings; keys start with ``env.`` or name a train-config field (``runner.``,
``algorithm.``, ``actor.``, ``critic.``, ``seed``). Unknown tasks and keys raise ``ConfigError``. Both are config
boundaries: the resolved configs are checked once (``legged_gait.utils.config.check_config``).

The common group's (phi_stance, f) conditions come from the CAMP dataset the run trains with
(``algorithm.camp.dataset_path`` / ``dataset_subset``): :func:`resolve_condition_grid` fills an unset
``env.gait.condition_grid`` from it where the configs are resolved, :func:`check_condition_grid_matches` (train
preflight) refuses a grid with a condition the dataset has no clip of.
"""

from __future__ import annotations

from typing import Any

from legged_gait.tasks.configs import (
    check_condition_grid_matches,
    get_task,
    list_tasks,
    make_env,
    resolve_condition_grid,
    split_overrides,
    task_configs,
)
from legged_gait.tasks.registry import DEFAULT_TASK, Task, register, unregister

__all__ = [
    "DEFAULT_TASK",
    "Run",
    "Task",
    "check_condition_grid_matches",
    "get_task",
    "list_tasks",
    "make_env",
    "register",
    "unregister",
    "resolve_condition_grid",
    "split_overrides",
    "task_configs",
]


def __getattr__(name: str) -> Any:
    if name == "Run":  # on first use: tasks/run.py imports the env's modules (and mujoco)
        from legged_gait.tasks.run import Run

        return Run
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
