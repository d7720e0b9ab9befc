"""The learning-phase options of the CPU recipe (issue 32, "CPU speed"): torch threads during the update, a
discriminator step every k-th mini-batch, the mirror loss on a share of each mini-batch."""

from __future__ import annotations

import dataclasses

import pytest
import torch

from legged_gait.algo.config import CAMPCfg, SymmetryCfg, TrainCfg
from legged_gait.algo.runner import GaitRunner
from legged_gait.envs.mirror import mirror_actions, mirror_observations
from legged_gait.utils.config import ConfigError, apply_overrides
from tests.algo.dummy_env import DummyEnv, small_train_cfg, write_synthetic_camp_dataset

NUM_ENVS = 16


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return write_synthetic_camp_dataset(tmp_path_factory.mktemp("camp") / "camp_dataset.npz")


def filled(dataset, **algorithm):
    """A runner's CAMPPPO after one rollout of the dummy env (storage full, returns computed)."""
    torch.manual_seed(0)
    env = DummyEnv(num_envs=NUM_ENVS, seed=0)
    alg = GaitRunner(env, small_train_cfg(dataset, **algorithm)).alg
    obs = env.get_observations()
    with torch.inference_mode():
        for _ in range(24):
            obs, rewards, dones, extras = env.step(alg.act(obs))
            alg.process_env_step(obs, rewards, dones, extras)
        alg.compute_returns(obs)
    return alg


def count_calls(obj, name: str, record=None) -> list:
    """Wrap the real method ``obj.name`` so that every call is recorded (``record()`` or None) and still runs."""
    calls: list = []
    real = getattr(obj, name)

    def wrapper(*args, **kwargs):
        calls.append(record() if record else None)
        return real(*args, **kwargs)

    setattr(obj, name, wrapper)
    return calls


@pytest.mark.parametrize("interval, steps", [(1, 20), (2, 10), (3, 6)])
def test_the_discriminator_steps_after_every_kth_mini_batch(dataset, interval, steps):
    camp = dataclasses.replace(
        CAMPCfg(), batch_size=128, replay_buffer_size=4096, learning_rate=5e-4, disc_step_interval=interval
    )
    camp = dataclasses.replace(camp, dataset_path=str(dataset))
    alg = filled(dataset, camp=camp)
    calls = count_calls(alg.disc_trainer, "step")
    losses = alg.update()  # 5 epochs x 4 mini-batches
    assert len(calls) == steps
    assert 0.0 <= losses["disc_accuracy"] <= 1.0  # averaged over the steps taken


def test_the_update_runs_on_update_threads_and_gives_the_setting_back(dataset):
    before = torch.get_num_threads()
    try:
        torch.set_num_threads(1)
        alg = filled(dataset, update_threads=2)
        inside = count_calls(alg, "_ppo_step", record=torch.get_num_threads)
        alg.update()
        assert inside and set(inside) == {2}
        assert torch.get_num_threads() == 1
        alg_default = filled(dataset)  # 0: torch's setting stays
        inside = count_calls(alg_default, "_ppo_step", record=torch.get_num_threads)
        alg_default.update()
        assert set(inside) == {1}
    finally:
        torch.set_num_threads(before)


def test_the_mirror_loss_on_a_share_of_the_mini_batch_is_the_loss_of_its_first_rows(dataset):
    alg = filled(dataset, symmetry=SymmetryCfg(mirror_loss_coef=1.0, mirror_loss_fraction=0.25))
    assert alg.mirror.fraction == 0.25
    batch = alg.storage.observations.flatten(0, 1)[:64].clone()
    alg.actor(batch, stochastic_output=True)
    mean = alg.actor.output_mean.detach()
    head = batch[:16]
    expected = (alg.actor(mirror_observations(head)) - mirror_actions(mean[:16])).square().mean()
    torch.testing.assert_close(alg.mirror(alg.actor, batch, mean, None), expected)
    weights = (torch.arange(64) % 2).float()
    per_row = (alg.actor(mirror_observations(head)) - mirror_actions(mean[:16])).square().mean(-1)
    torch.testing.assert_close(alg.mirror(alg.actor, batch, mean, weights), per_row[1::2].mean())
    assert alg.update()["mirror"] > 0.0


def test_the_options_default_to_the_paper_schedule_and_reject_bad_values():
    cfg = TrainCfg()
    assert cfg.algorithm.update_threads == 0
    assert cfg.algorithm.camp.disc_step_interval == 1
    assert cfg.algorithm.symmetry.mirror_loss_fraction == 1.0
    for bad, field in [
        ("algorithm.camp.disc_step_interval=0", "disc_step_interval"),
        ("algorithm.symmetry.mirror_loss_fraction=0", "mirror_loss_fraction"),
        ("algorithm.symmetry.mirror_loss_fraction=1.5", "mirror_loss_fraction"),
        ("algorithm.update_threads=-1", "update_threads"),
    ]:
        with pytest.raises(ConfigError, match=field):
            apply_overrides(TrainCfg(), [bad])
