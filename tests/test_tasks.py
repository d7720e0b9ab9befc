"""The task layer: a task may bring its own observation table (issue 25, item 7)."""

from __future__ import annotations

import torch

from legged_gait import tasks
from legged_gait.envs.legged_env import GaitEnv
from legged_gait.envs.mdp.observations import OBSERVATION_GROUPS, ObsGroup, ObsTerm
from legged_gait.tasks.go1.go1_gaits import go1_gaits_flat_env_cfg, go1_gaits_train_cfg


def base_height_obs(env) -> torch.Tensor:
    """A new observation term: one function ..."""
    return env.data.base_height.unsqueeze(-1)


def toy_observations():
    # ... and one entry of the task's table
    return {**OBSERVATION_GROUPS, "toy": ObsGroup({"base_height_obs": ObsTerm(base_height_obs, 1, ("h_b",))})}


def test_a_task_overrides_the_observation_table():
    tasks.list_tasks()  # the built-in tasks first
    tasks.register(
        "toy_obs_task", GaitEnv, go1_gaits_flat_env_cfg, go1_gaits_train_cfg, observation_groups=toy_observations
    )
    try:
        env = tasks.make_env("toy_obs_task", num_envs=2, device="cpu")
        obs = env.get_observations()
        assert obs["toy"].shape == (2, 1) and set(OBSERVATION_GROUPS) < set(obs.keys())
        torch.testing.assert_close(obs["toy"][:, 0], env.data.base_height)
        assert "toy" not in tasks.make_env("go1_gaits_flat", num_envs=2, device="cpu").get_observations().keys()
    finally:
        tasks.unregister("toy_obs_task")
