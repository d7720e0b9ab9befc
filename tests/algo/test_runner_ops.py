"""GaitRunner operations: SIGTERM and SIGINT save the last completed iteration, stale temporary files are removed,
per-process temporary names, the total step count survives a resume."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest
import torch

from legged_gait.algo.runner import GaitRunner, Terminated, atomic_torch_save, remove_stale_tmp
from tests.algo.dummy_env import DummyEnv, small_train_cfg, write_synthetic_camp_dataset

NUM_ENVS = 8
STEPS = 24  # num_steps_per_env of small_train_cfg


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return write_synthetic_camp_dataset(tmp_path_factory.mktemp("camp") / "camp_dataset.npz")


class SignalEnv(DummyEnv):
    """Sends ``signum`` to this process at step ``at`` (counted over the runner's life)."""

    def __init__(self, signum: int, at: int, **kw) -> None:
        super().__init__(num_envs=NUM_ENVS, seed=0, **kw)
        self.signum, self.at, self.count = signum, at, 0

    def step(self, actions):
        self.count += 1
        if self.count == self.at:
            os.kill(os.getpid(), self.signum)
        return super().step(actions)


def _runner(dataset, env, log_dir) -> GaitRunner:
    return GaitRunner(env, small_train_cfg(dataset), log_dir=str(log_dir))


def test_sigterm_saves_the_last_completed_iteration_and_restores_the_handler(dataset, tmp_path):
    before = signal.getsignal(signal.SIGTERM)
    runner = _runner(dataset, SignalEnv(signal.SIGTERM, at=2 * STEPS + 5), tmp_path)  # in iteration 2
    with pytest.raises(Terminated):
        runner.learn(5)
    assert signal.getsignal(signal.SIGTERM) is before
    path = runner.last_interrupt_checkpoint
    assert os.path.basename(path) == "interrupted_model_1.pt"
    ckpt = torch.load(path, weights_only=False)
    assert ckpt["iter"] == 1 and ckpt["tot_timesteps"] == 2 * STEPS * NUM_ENVS
    resumed = _runner(dataset, DummyEnv(num_envs=NUM_ENVS), tmp_path / "resumed")
    resumed.load(path)
    assert resumed.current_learning_iteration == 2  # repeats the interrupted iteration
    assert resumed.logger.tot_timesteps == 2 * STEPS * NUM_ENVS


class WatchEnv(SignalEnv):
    """A SignalEnv that records, at every step, whether the runner patched its algorithm or logger."""

    runner: GaitRunner | None = None
    patched: bool = False

    def step(self, actions):
        if self.runner is not None:
            self.patched |= bool({"update"} & set(vars(self.runner.alg)))
            self.patched |= bool({"init_logging_writer", "log"} & set(vars(self.runner.logger)))
        return super().step(actions)


def test_learn_patches_nothing_and_counts_updates_from_the_algorithm_after_a_resume(dataset, tmp_path):
    first = _runner(dataset, DummyEnv(num_envs=NUM_ENVS), tmp_path / "first")
    first.learn(2)  # iterations 0, 1
    env = WatchEnv(signal.SIGINT, at=STEPS + 3)  # in the second iteration of the resumed learn
    runner = _runner(dataset, env, tmp_path / "resumed")
    env.runner = runner
    runner.load(str(tmp_path / "first" / "model_1.pt"))
    assert runner.current_learning_iteration == 2 and runner.alg.learning_iteration == 2
    with pytest.raises(KeyboardInterrupt):
        runner.learn(5)
    assert not env.patched and env.count >= STEPS + 3
    assert os.path.basename(runner.last_interrupt_checkpoint) == "interrupted_model_2.pt"


def test_sigint_during_iteration_0_resumes_at_iteration_0(dataset, tmp_path):
    runner = _runner(dataset, SignalEnv(signal.SIGINT, at=5), tmp_path)
    with pytest.raises(KeyboardInterrupt):
        runner.learn(3)
    path = runner.last_interrupt_checkpoint
    assert os.path.basename(path) == "interrupted_model_before_0.pt"
    assert torch.load(path, weights_only=False)["iter"] == -1
    resumed = _runner(dataset, DummyEnv(num_envs=NUM_ENVS), tmp_path / "resumed")
    resumed.load(path)
    assert resumed.current_learning_iteration == 0
    resumed.learn(1)
    assert torch.load(tmp_path / "resumed" / "model_0.pt", weights_only=False)["iter"] == 0


def test_sigint_is_handled_when_inherited_as_ignored_and_says_what_was_saved(dataset, tmp_path, capfd):
    """A job started with `&` by a script inherits SIGINT as ignored: learn() still saves on `kill -INT`; the message
    names the signal (no empty parentheses) and, in iteration 0, no "iteration -1"."""
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        runner = _runner(dataset, SignalEnv(signal.SIGINT, at=5), tmp_path)  # in iteration 0
        with pytest.raises(KeyboardInterrupt) as e:
            runner.learn(3)
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN  # restored
    finally:
        signal.signal(signal.SIGINT, previous)
    assert str(e.value) == "SIGINT" and not isinstance(e.value, Terminated)
    (line,) = [ln for ln in capfd.readouterr().err.splitlines() if "training interrupted" in ln]
    assert os.path.basename(runner.last_interrupt_checkpoint) == "interrupted_model_before_0.pt"
    assert "training interrupted (SIGINT); no iteration completed; checkpoint of the state before iteration 0" in line
    assert "iteration -1" not in line and "()" not in line
    runner = _runner(dataset, SignalEnv(signal.SIGINT, at=STEPS + 5), tmp_path / "second")  # in iteration 1
    with pytest.raises(KeyboardInterrupt):
        runner.learn(3)
    assert "training interrupted (SIGINT); checkpoint of iteration 0 saved to" in capfd.readouterr().err


def test_stale_tmp_files_are_removed_on_the_next_save(tmp_path):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = [tmp_path / "model_0.pt.tmp", tmp_path / f"model_1.pt.{dead.pid}.tmp"]
    alive = tmp_path / f"model_1.pt.{os.getppid()}.tmp"  # a live writer's file is left alone
    for p in [*stale, alive]:
        p.write_bytes(b"half a checkpoint")
    atomic_torch_save({"x": 1}, tmp_path / "model_2.pt")
    assert torch.load(tmp_path / "model_2.pt") == {"x": 1}
    assert not any(p.exists() for p in stale) and alive.exists()
    assert remove_stale_tmp(tmp_path) == []


def test_temporary_names_are_per_process(tmp_path, monkeypatch):
    seen = []
    real_save = torch.save

    def spy(obj, f, *a, **k):
        seen.append(os.path.basename(f))
        return real_save(obj, f, *a, **k)

    monkeypatch.setattr(torch, "save", spy)
    atomic_torch_save({"x": 1}, tmp_path / "model_0.pt")
    assert seen == [f"model_0.pt.{os.getpid()}.tmp"]
    assert sorted(os.listdir(tmp_path)) == ["model_0.pt"]


def test_resume_maps_the_checkpoint_onto_the_runners_device(dataset, tmp_path, monkeypatch):
    """A checkpoint written on a GPU must resume on a CPU: the load maps its tensors to the runner's device (the
    first GPU run's checkpoint failed to resume on the CPU without this)."""
    runner = _runner(dataset, DummyEnv(num_envs=NUM_ENVS), tmp_path)
    runner.learn(1)
    seen = []
    real_load = torch.load

    def spy(*args, **kwargs):
        seen.append(kwargs.get("map_location"))
        return real_load(*args, **kwargs)

    monkeypatch.setattr(torch, "load", spy)
    resumed = _runner(dataset, DummyEnv(num_envs=NUM_ENVS), tmp_path / "resumed")
    resumed.load(str(tmp_path / "model_0.pt"))
    assert seen == [resumed.device] and resumed.current_learning_iteration == 1
