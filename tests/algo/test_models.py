"""GaitActor / GaitCritic: the paper's network table, the unit latent, group routing, detaching, normalization."""

from __future__ import annotations

import pytest
import torch
import torch.nn as nn
from rsl_rl.utils import resolve_class
from tensordict import TensorDict

from legged_gait.algo.config import ACTOR_OBS_GROUPS, CRITIC_OBS_GROUPS, TrainCfg
from legged_gait.algo.models import GaitActor, GaitCritic, unit_latent
from tests.algo.dummy_env import DummyEnv

OBS_GROUPS = {"actor": list(ACTOR_OBS_GROUPS), "critic": list(CRITIC_OBS_GROUPS)}


def linear_shapes(module: nn.Module) -> list[tuple[int, int]]:
    return [(m.in_features, m.out_features) for m in module.modules() if isinstance(m, nn.Linear)]


def random_obs(n: int = 8, seed: int = 0) -> TensorDict:
    """DummyEnv-shaped observations with random content; proprio = last block of the history."""
    env_obs = DummyEnv(num_envs=n).get_observations()
    g = torch.Generator().manual_seed(seed)
    obs = TensorDict({k: torch.randn(v.shape, generator=g) for k, v in env_obs.items()}, batch_size=[n])
    obs["proprio"] = obs["proprio_history"][:, -42:].clone()
    obs["group"] = env_obs["group"]
    return obs


def build_models(obs: TensorDict, **actor_kw) -> tuple[GaitActor, GaitCritic]:
    actor = GaitActor(obs, OBS_GROUPS, "actor", 12, **actor_kw)
    critic = GaitCritic(obs, OBS_GROUPS, "critic", 1, latent_dim=actor.latent_dim)
    critic.bind_latent(actor.latent)
    return actor, critic


@pytest.fixture
def obs() -> TensorDict:
    return random_obs()


def test_actor_and_critic_linear_layers_match_the_paper_table(obs):
    actor, critic = build_models(obs)
    assert linear_shapes(actor.stm_encoder) == [(210, 256), (256, 128), (128, 32)]
    assert linear_shapes(actor.velocity_estimator) == [(32, 64), (64, 32), (32, 3)]
    assert linear_shapes(actor.gait_encoder) == [(8, 64), (64, 32), (32, 16)]
    assert linear_shapes(actor.gait_generator) == [(3 + 42, 128), (128, 64), (64, 16)]
    assert linear_shapes(actor.low_level) == [(3 + 32 + 3 + 16, 256), (256, 128), (128, 64), (64, 12)]
    assert len(linear_shapes(actor)) == 16  # no Linear outside the five parts
    assert linear_shapes(critic) == [(3 + 42 + 21 + 187 + 16, 512), (512, 256), (256, 128), (128, 1)]
    # ELU between hidden layers, tanh on the low-level output
    for part in (actor.stm_encoder, actor.velocity_estimator, actor.gait_encoder, actor.gait_generator, critic.mlp):
        assert all(isinstance(m, nn.ELU) for m in list(part)[1:-1:2])
    assert isinstance(actor.low_level[-1], nn.Tanh)
    assert all(isinstance(m, nn.ELU) for m in list(actor.low_level)[1:-2:2])


def test_actions_are_gaussian_with_state_independent_learned_sigma(obs):
    actor, _ = build_models(obs)
    assert actor.distribution.std_param.shape == (12,) and actor.distribution.std_param.requires_grad
    actor(obs, stochastic_output=True)
    std = actor.output_std
    assert torch.allclose(std, std[:1].expand_as(std))
    mean = actor(obs)
    assert mean.shape == (8, 12) and mean.abs().max() < 1.0  # tanh output


def test_latent_is_on_the_unit_sphere_for_both_groups(obs):
    actor, _ = build_models(obs)
    z = actor.latent(obs)
    assert z.shape == (8, 16)
    torch.testing.assert_close(z.norm(dim=-1), torch.ones(8))
    zero = unit_latent(torch.zeros(3, 16))
    assert torch.isfinite(zero).all() and (zero == 0).all()


def test_group_mask_routes_each_group_through_its_own_branch(obs):
    actor, _ = build_models(obs)
    common = obs["group"].squeeze(-1) < 0.5
    assert common.sum() == 4
    with torch.no_grad():
        base = actor(obs)
        changed_gait = obs.clone()
        changed_gait["gait"] = changed_gait["gait"] + 1.0
        after_gait = actor(changed_gait)
        changed_proprio = obs.clone()
        changed_proprio["proprio"] = changed_proprio["proprio"] + 1.0  # only the generator reads `proprio`
        after_proprio = actor(changed_proprio)
        again = actor(obs)
    assert (after_gait[common] - base[common]).abs().max() > 1e-4
    torch.testing.assert_close(after_gait[~common], base[~common], rtol=0, atol=0)
    assert (after_proprio[~common] - base[~common]).abs().max() > 1e-4
    torch.testing.assert_close(after_proprio[common], base[common], rtol=0, atol=0)
    torch.testing.assert_close(again, base, rtol=0, atol=0)  # same input, same output

    # the latent rows are exactly the encoder's (common) / generator's (adaptive) outputs
    with torch.no_grad():
        z = actor.latent(obs)
        actor.set_gait_source("encoder")
        z_enc = actor.latent(obs)
        actor.set_gait_source("generator")
        z_gen = actor.latent(obs)
        forced = actor(obs)
        forced_gait = actor(changed_gait)
    torch.testing.assert_close(z[common], z_enc[common])
    torch.testing.assert_close(z[~common], z_gen[~common])
    torch.testing.assert_close(forced_gait, forced)  # forced generator: the gait input is ignored for all envs
    with pytest.raises(ValueError, match="choose one of"):
        actor.set_gait_source("both")  # type: ignore[arg-type]


def test_gradients_of_each_group_reach_only_its_branch(obs):
    actor, _ = build_models(obs)
    common = obs["group"].squeeze(-1) < 0.5
    for rows, silent, active in (
        (common, actor.gait_generator, actor.gait_encoder),
        (~common, actor.gait_encoder, actor.gait_generator),
    ):
        actor.zero_grad(set_to_none=True)
        actor(obs)[rows].sum().backward()
        assert all(p.grad is None or (p.grad == 0).all() for p in silent.parameters())
        assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in active.parameters())


@pytest.mark.parametrize("detach", [True, False])
def test_velocity_estimate_detach_flag(obs, detach):
    actor, _ = build_models(obs, detach_velocity_estimate=detach)
    actor(obs).sum().backward()
    est_grad = sum(p.grad.abs().sum() for p in actor.velocity_estimator.parameters() if p.grad is not None)
    stm_grad = sum(p.grad.abs().sum() for p in actor.stm_encoder.parameters() if p.grad is not None)
    assert stm_grad > 0  # h_t always learns from the policy loss
    assert (est_grad == 0) if detach else (est_grad > 0)
    assert actor.last_features is not None and actor.last_features.velocity.requires_grad  # for the estimator loss


def test_critic_gets_detached_latent_but_no_actor_parameters(obs):
    actor, critic = build_models(obs)
    actor_params = {id(p) for p in actor.parameters()}
    assert not any(id(p) in actor_params for p in critic.parameters())
    assert all(k.startswith(("mlp.", "obs_normalizer.")) for k in critic.state_dict())
    common = obs["group"].squeeze(-1) < 0.5
    with torch.no_grad():
        v = critic(obs)
        changed = obs.clone()
        changed["gait"] = changed["gait"] + 1.0  # changes z of the common envs only
        v_changed = critic(changed)
    assert v.shape == (8, 1)
    assert (v_changed[common] - v[common]).abs().max() > 1e-6
    torch.testing.assert_close(v_changed[~common], v[~common], rtol=0, atol=0)
    critic(obs).sum().backward()
    assert all(p.grad is None for p in actor.parameters())
    unbound = GaitCritic(obs, OBS_GROUPS, "critic", 1)
    with pytest.raises(RuntimeError, match="bind_latent"):
        unbound(obs)


def test_observation_normalization_is_per_input_group(obs):
    actor, _ = build_models(obs, obs_normalization=True)
    assert set(actor.input_normalizers.keys()) == {"proprio_history", "command", "gait", "proprio"}  # not `group`
    big = random_obs(n=512, seed=1)
    big["command"] = 3.0 + 2.0 * big["command"]
    actor.train()
    actor.update_normalization(big)
    norm = actor.input_normalizers["command"]
    torch.testing.assert_close(norm.mean, big["command"].mean(0))
    torch.testing.assert_close(norm.std, big["command"].std(0, unbiased=False), atol=1e-4, rtol=1e-4)


def test_models_are_constructible_from_class_name_strings(obs):
    cfg = TrainCfg().to_rsl_rl_dict()
    actor_cls, actor_cfg = resolve_class(cfg["actor"])
    critic_cls, critic_cfg = resolve_class(cfg["critic"])
    actor = actor_cls(obs, OBS_GROUPS, "actor", 12, **actor_cfg)
    critic = critic_cls(obs, OBS_GROUPS, "critic", 1, **critic_cfg)
    assert isinstance(actor, GaitActor) and isinstance(critic, GaitCritic)
    assert actor.detach_velocity_estimate and actor.obs_normalization
    with pytest.raises(ValueError, match="lacks"):
        GaitActor(obs, {"actor": ["proprio_history", "command"]}, "actor", 12)
