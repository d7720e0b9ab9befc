"""CAMPPPO's left-right mirror loss (``algorithm.symmetry``, issue 21 item 11) on the DummyEnv."""

from __future__ import annotations

import pytest
import torch

from legged_gait.algo.config import SymmetryCfg, TrainCfg
from legged_gait.algo.runner import GaitRunner
from legged_gait.envs.mirror import mirror_actions, mirror_observations
from legged_gait.utils.config import ConfigError, apply_overrides
from tests.algo.dummy_env import DummyEnv, small_train_cfg, write_synthetic_camp_dataset

NUM_ENVS = 16


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return write_synthetic_camp_dataset(tmp_path_factory.mktemp("camp") / "camp_dataset.npz")


def mirror_error(actor, obs) -> float:
    """mean ||mu(M o) - M mu(o)||^2 / 12 of the actor's deterministic actions on ``obs``."""
    with torch.inference_mode():
        return float((actor(mirror_observations(obs)) - mirror_actions(actor(obs))).square().mean())


def one_update(dataset, coef: float, seed: int = 0) -> dict:
    """One rollout and one PPO update (5 epochs x 4 mini-batches) with mirror loss weight ``coef``; the mirror error
    of the actor on the rollout's observations before and after, and the update's losses."""
    torch.manual_seed(seed)
    env = DummyEnv(num_envs=NUM_ENVS, seed=seed)
    runner = GaitRunner(env, small_train_cfg(dataset, symmetry=SymmetryCfg(mirror_loss_coef=coef)))
    alg = runner.alg
    obs = env.get_observations()
    with torch.inference_mode():
        for _ in range(runner.cfg["num_steps_per_env"]):
            actions = alg.act(obs)
            obs, rewards, dones, extras = env.step(actions)
            alg.process_env_step(obs, rewards, dones, extras)
        alg.compute_returns(obs)
    probe = alg.storage.observations.flatten(0, 1).clone()
    before = mirror_error(alg.actor, probe)
    losses = alg.update()
    return {"alg": alg, "before": before, "after": mirror_error(alg.actor, probe), "losses": losses, "probe": probe}


@pytest.fixture(scope="module")
def updates(dataset):
    return {coef: one_update(dataset, coef) for coef in (0.0, 50.0)}


def test_the_option_is_off_by_default_and_maps_onto_rsl_rls_symmetry_cfg():
    cfg = TrainCfg()
    assert cfg.algorithm.symmetry.mirror_loss_coef == 0.0
    assert cfg.to_rsl_rl_dict()["algorithm"]["symmetry_cfg"] is None
    apply_overrides(cfg, ["algorithm.symmetry.mirror_loss_coef=0.5"])
    sym = cfg.to_rsl_rl_dict()["algorithm"]["symmetry_cfg"]
    assert sym["use_mirror_loss"] and sym["mirror_loss_coeff"] == 0.5 and not sym["use_data_augmentation"]
    assert sym["data_augmentation_func"] == "legged_gait.envs.mirror:augment_mirror"
    with pytest.raises(ConfigError, match="mirror_loss_coef"):
        apply_overrides(TrainCfg(), ["algorithm.symmetry.mirror_loss_coef=-1"])


def test_a_short_update_with_the_mirror_loss_makes_the_actor_more_symmetric(updates):
    off, on = updates[0.0], updates[50.0]
    assert on["before"] == pytest.approx(off["before"])  # the same initial actor and rollout
    assert on["before"] > 1e-3  # a random actor is not symmetric
    # measured: 0.019 -> 0.0022 with the loss, 0.019 -> 0.019 without (one update: 20 gradient steps)
    assert on["after"] < 0.3 * on["before"] and on["after"] < 0.3 * off["after"]
    assert on["alg"].mirror.coef == 50.0 and off["alg"].mirror.coef == 0.0
    assert on["losses"]["mirror"] > 0.0 and "mirror" not in off["losses"]  # reported per update: Loss/mirror


def test_the_mirror_loss_is_its_definition_and_trains_through_the_mirrored_pass(updates):
    alg = updates[50.0]["alg"]
    batch = updates[50.0]["probe"][:64]
    alg.actor(batch, stochastic_output=True)
    mean = alg.actor.output_mean.detach()
    loss = alg.mirror(alg.actor, batch, mean, None)
    expected = (alg.actor(mirror_observations(batch)) - mirror_actions(mean)).square().mean()
    torch.testing.assert_close(loss, expected)
    weights = (torch.arange(64) % 2).float()  # HRL weights: the mean over the weighted rows
    per_row = (alg.actor(mirror_observations(batch)) - mirror_actions(mean)).square().mean(-1)
    torch.testing.assert_close(alg.mirror(alg.actor, batch, mean, weights), per_row[1::2].mean())
    alg.actor.zero_grad()
    loss.backward()  # the target is detached: the gradient comes through the pass on the mirrored observations
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in alg.actor.parameters())


def test_data_augmentation_is_refused(dataset):
    cfg = small_train_cfg(dataset, symmetry=SymmetryCfg(1.0))
    cfg["algorithm"]["symmetry_cfg"]["use_data_augmentation"] = True
    with pytest.raises(NotImplementedError, match="data augmentation"):
        GaitRunner(DummyEnv(num_envs=NUM_ENVS, seed=0), cfg)


def test_the_gait_tasks_train_with_the_mirror_loss():
    """Issue 29 item 6: the measured winner is the gait tasks' default (the dataclass keeps the paper's none)."""
    from legged_gait.tasks import task_configs
    from legged_gait.tasks.go1.go1_gaits import MIRROR_LOSS_COEF

    for task in ("go1_gaits", "go1_gaits_flat"):
        _, train_cfg = task_configs(task, [], validate=False)
        assert train_cfg.algorithm.symmetry.mirror_loss_coef == MIRROR_LOSS_COEF > 0.0
        assert train_cfg.to_rsl_rl_dict()["algorithm"]["symmetry_cfg"]["use_mirror_loss"]
