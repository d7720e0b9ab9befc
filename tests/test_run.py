"""One `Run` (issue 33, items 1-2): a task's own observation table reaches training, the learner, export and the
deploy side; runs resolve from a task or a checkpoint in one place."""

from __future__ import annotations

import json
import shutil

import pytest
import torch

from legged_gait import tasks
from legged_gait.envs.legged_env import GaitEnv
from legged_gait.envs.mdp.observations import OBSERVATION_GROUPS, ObsGroup
from legged_gait.scripts import export_policy, sim2sim, train
from legged_gait.tasks.go1.go1_gaits import go1_gaits_flat_env_cfg, go1_gaits_train_cfg
from legged_gait.tasks.run import Run

TASK = "test_proprio_without_gyro"
FAST = ["runner.num_steps_per_env=4", "algorithm.camp.batch_size=64", "runner.save_interval=1"]
DEFAULT_PROPRIO = OBSERVATION_GROUPS["proprio"].dim  # type: ignore[union-attr]


def proprio_without_gyro():
    """The default table with the gyro (``base_ang_vel``, 3 columns) dropped from o_t^p (and so from its history)."""
    groups = dict(OBSERVATION_GROUPS)
    proprio = groups["proprio"]
    assert isinstance(proprio, ObsGroup)
    groups["proprio"] = ObsGroup({k: t for k, t in proprio.terms.items() if k != "base_ang_vel"})
    return groups


@pytest.fixture(scope="module")
def small_task():
    tasks.list_tasks()  # the built-in tasks first
    tasks.register(TASK, GaitEnv, go1_gaits_flat_env_cfg, go1_gaits_train_cfg, observation_groups=proprio_without_gyro)
    yield TASK
    tasks.unregister(TASK)


@pytest.fixture(scope="module")
def trained(small_task, tmp_path_factory):
    root = tmp_path_factory.mktemp("logs")
    argv = ["--task", small_task, "--num_envs", "8", "--device", "cpu", "--max_iterations", "1"]
    assert train.cli([*argv, "--log_root", str(root), "--set", *FAST]) == 0  # the mirror loss is on (task default)
    (log_dir,) = (root / small_task).glob("*")
    return log_dir / "model_0.pt"


def test_a_run_of_a_task_has_its_table_and_builds_its_env(small_task):
    run = Run.from_task(small_task, ["env.seed=3", "seed=4"], num_envs=2)
    assert (run.task, run.source, run.env_cfg.seed, run.train_cfg.seed, run.env_cfg.num_envs) == (
        small_task,
        "task",
        3,
        4,
        2,
    )
    assert run.observation_groups["proprio"].dim == DEFAULT_PROPRIO - 3
    obs = run.make_env("cpu").get_observations()
    assert obs["proprio"].shape == (2, DEFAULT_PROPRIO - 3)
    assert obs["proprio_history"].shape == (2, 5 * (DEFAULT_PROPRIO - 3))
    assert Run.from_task().task == tasks.DEFAULT_TASK


def test_training_a_changed_proprio_layout_trains_it(trained, small_task):
    ckpt = torch.load(trained, weights_only=False)
    assert ckpt["task"] == small_task
    assert ckpt["actor_state_dict"]["input_normalizers.proprio._mean"].shape[-1] == DEFAULT_PROPRIO - 3
    run = Run.from_checkpoint(trained)
    assert (run.task, run.source, run.recorded_task) == (small_task, "run_dir", small_task)
    assert run.observation_groups["proprio"].dim == DEFAULT_PROPRIO - 3
    actor, it = run.load_actor()
    assert it == 0 and actor.proprio_dim == DEFAULT_PROPRIO - 3


def test_a_checkpoint_alone_keeps_its_task_and_configs(trained, small_task, tmp_path):
    alone = tmp_path / "model.pt"
    shutil.copy(trained, alone)
    run = Run.from_checkpoint(alone, num_envs=3)
    assert (run.task, run.source, run.env_cfg.num_envs) == (small_task, "checkpoint", 3)
    assert "saved in" in run.describe_source()
    fresh = Run.from_checkpoint(alone, "go1_gaits_flat", fresh_config=True)
    assert (fresh.task, fresh.source) == ("go1_gaits_flat", "none")


def test_export_and_sim2sim_use_the_runs_layout(trained, tmp_path):
    paths = export_policy.main(["--checkpoint", str(trained), "--out", str(tmp_path)])
    meta = json.loads((tmp_path / "policy.json").read_text())
    hist = meta["inputs"][0]
    assert hist["shape"] == ["B", 5 * (DEFAULT_PROPRIO - 3)]
    assert len(hist["proprio_columns"]) == DEFAULT_PROPRIO - 3
    assert not any(c.startswith("ang_vel_b") for c in hist["proprio_columns"])
    res = sim2sim.main(["--policy", str(paths["jit"]), "--gait", "trot", "--duration", "0.2"])
    assert res["steps"] > 0 or res["fall_time_s"] is not None
