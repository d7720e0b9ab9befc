"""Shared fixtures of the analysis tests: one random checkpoint and one small evaluation env per session."""

import pytest

from legged_gait.analysis.smoke import write_random_checkpoint


@pytest.fixture(scope="session")
def random_checkpoint(tmp_path_factory):
    """model_0.pt + env.yaml + train.yaml of a randomly initialised actor (shared with tests/scripts by path)."""
    return write_random_checkpoint(tmp_path_factory.getbasetemp() / "random_checkpoint")


@pytest.fixture(scope="session")
def eval_env(random_checkpoint):
    """A 4-world evaluation env (randomization off) on the flat test track."""
    from legged_gait.analysis.rollout import eval_env_cfg, make_eval_env
    from legged_gait.envs.terrain.generator import make_test_terrain

    cfg = eval_env_cfg(random_checkpoint, num_envs=4, duration_s=5.0)
    return make_eval_env(cfg, make_test_terrain("flat"), device="cpu")
