"""A failed CUDA-graph capture of the env step is loud (issue 21, item 8): one line in the run's log (stdout), the
TensorBoard scalar ``Perf/env_step_graph`` (1 graphed, 0 eager) through ``extras["log"]``, and
``sim.graph_env_step: required`` stops the run instead of running eagerly.

A CPU never captures, so the GPU branch is entered by setting ``use_env_graph`` (what ``__init__`` sets on CUDA) and
the capture is made to fail the way a capture-unsafe op fails it (a RuntimeError from ``torch.cuda.graph``)."""

from __future__ import annotations

import pytest
import torch
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from legged_gait.algo.runner import GaitRunner
from legged_gait.envs.legged_env import GRAPH_FLAG_KEY, GRAPH_WARMUP_STEPS
from legged_gait.tasks import get_task, make_env, task_configs
from legged_gait.utils.config import ConfigError

CAPTURE_ERROR = "Cannot copy between CPU and CUDA tensors during CUDA graph capture"


def _failing_capture():
    raise RuntimeError(CAPTURE_ERROR)


def _env(**sim):
    overrides = [f"sim.{k}={v}" for k, v in sim.items()]
    return make_env("go1_gaits_flat", num_envs=4, device="cpu", overrides=["noise.enabled=false", *overrides])


def test_eager_steps_log_the_flag_zero():
    env = _env()
    _, _, _, extras = env.step(torch.zeros(4, 12))
    assert extras["log"][GRAPH_FLAG_KEY] == 0.0


def test_a_failed_capture_is_logged_once_flagged_and_the_run_goes_on_eagerly(monkeypatch, capsys):
    env = _env()
    env.use_env_graph = True  # the CUDA branch
    monkeypatch.setattr(env, "_capture_post_physics", _failing_capture)
    flags = [env.step(torch.zeros(4, 12))[3]["log"][GRAPH_FLAG_KEY] for _ in range(GRAPH_WARMUP_STEPS + 4)]
    assert flags == [1.0] * GRAPH_WARMUP_STEPS + [0.0] * 4  # warm-up towards the graph, then eager
    assert not env.use_env_graph and env._post_graphs is None
    out = capsys.readouterr()
    assert out.out.count("CUDA graph capture of the env step failed") == 1  # once, in the training log
    assert CAPTURE_ERROR in out.out and "running the env step eagerly" in out.out
    obs, rewards, dones, _ = env.step(torch.zeros(4, 12))
    assert torch.isfinite(rewards).all() and obs["proprio"].shape == (4, 42)


def test_required_graph_stops_at_a_failed_capture(monkeypatch):
    env = _env(graph_env_step="required")
    env.use_env_graph = True
    monkeypatch.setattr(env, "_capture_post_physics", _failing_capture)
    for _ in range(GRAPH_WARMUP_STEPS):
        env.step(torch.zeros(4, 12))
    with pytest.raises(RuntimeError, match=f"sim.graph_env_step='required': .*{CAPTURE_ERROR}"):
        env.step(torch.zeros(4, 12))


def test_required_graph_on_a_device_without_graphs_stops_at_the_first_step():
    env = _env(graph_env_step="required")
    assert not env.use_env_graph  # the CPU
    with pytest.raises(RuntimeError, match="'required'.*graphs need CUDA"):
        env.step(torch.zeros(4, 12))


def test_graph_env_step_accepts_true_false_and_required_only():
    for value, expected in (("true", True), ("false", False), ("required", "required")):
        env_cfg, _ = task_configs("go1_gaits_flat", [f"env.sim.graph_env_step={value}"])
        assert env_cfg.sim.graph_env_step == expected
    with pytest.raises(ConfigError, match="sim.graph_env_step: 'always' is not allowed"):
        task_configs("go1_gaits_flat", ["env.sim.graph_env_step=always"])


def test_a_training_run_writes_the_flag_to_tensorboard_and_the_warning_to_its_log(monkeypatch, tmp_path, capsys):
    env_cfg, train_cfg = task_configs(
        "go1_gaits_flat",
        ["runner.num_steps_per_env=4", "algorithm.camp.batch_size=64", "algorithm.num_learning_epochs=1"],
        num_envs=8,
    )
    env = get_task("go1_gaits_flat").env_cls(env_cfg, device="cpu")
    env.use_env_graph = True
    monkeypatch.setattr(env, "_capture_post_physics", _failing_capture)
    runner = GaitRunner(env, train_cfg.to_rsl_rl_dict(), log_dir=str(tmp_path), device="cpu")
    runner.learn(2)
    acc = EventAccumulator(str(tmp_path), size_guidance={"scalars": 0})
    acc.Reload()
    values = [e.value for e in acc.Scalars(GRAPH_FLAG_KEY)]
    # iteration 0: 3 warm-up steps towards the graph, then the failed capture (eager); iteration 1: eager
    assert values == [GRAPH_WARMUP_STEPS / 4, 0.0]
    assert capsys.readouterr().out.count("CUDA graph capture of the env step failed") == 1
