"""CAMPPPO + GaitRunner on the DummyEnv: style reward bookkeeping, training, checkpoints, HRL phases."""

from __future__ import annotations

import glob
import os

import pytest
import torch
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from legged_gait.algo.camp import discriminator_loss, style_reward
from legged_gait.algo.camp_ppo import CAMPPPO, weighted_mean, weighted_standardize
from legged_gait.algo.runner import GaitRunner
from tests.algo.dummy_env import DummyEnv, small_train_cfg, write_synthetic_camp_dataset

NUM_ENVS = 16
ITERATIONS = 20


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return write_synthetic_camp_dataset(tmp_path_factory.mktemp("camp") / "camp_dataset.npz")


@pytest.fixture(scope="module")
def trained(dataset, tmp_path_factory):
    """A GaitRunner trained for ITERATIONS iterations with TensorBoard logging."""
    torch.manual_seed(0)
    log_dir = str(tmp_path_factory.mktemp("run"))
    runner = GaitRunner(DummyEnv(num_envs=NUM_ENVS, seed=0), small_train_cfg(dataset), log_dir=log_dir)
    runner.learn(ITERATIONS)
    return runner, log_dir


def make_runner(dataset, log_dir=None, env=None, **algorithm) -> GaitRunner:
    env = env or DummyEnv(num_envs=NUM_ENVS, seed=1)
    return GaitRunner(env, small_train_cfg(dataset, **algorithm), log_dir=log_dir)


def scalars(log_dir: str, tag: str) -> list[float]:
    acc = EventAccumulator(log_dir, size_guidance={"scalars": 0})
    acc.Reload()
    return [e.value for e in acc.Scalars(tag)]


def test_style_reward_goes_to_common_envs_and_terminal_transitions_use_the_terminal_state(dataset):
    torch.manual_seed(0)
    runner = make_runner(dataset)
    env, alg = runner.env, runner.alg
    assert isinstance(alg, CAMPPPO)
    n_common = NUM_ENVS // 2
    env.episode_length_buf[:] = 0
    env.episode_length_buf[[1, NUM_ENVS - 1]] = env.max_episode_length - 1  # a common and an adaptive env time out
    with torch.inference_mode():
        obs = env.get_observations()
        actions = alg.act(obs)
        obs_next, rewards, dones, extras = env.step(actions)
        alg.process_env_step(obs_next, rewards, dones, extras)
    assert dones.nonzero().squeeze(-1).tolist() == [1, NUM_ENVS - 1]
    common = alg.common_env_ids
    assert common.tolist() == list(range(n_common))

    latest = alg.replay.latest(n_common)
    torch.testing.assert_close(latest.state, obs["camp_state"][:n_common])
    torch.testing.assert_close(latest.cond, obs["camp_cond"][:n_common])
    expected_next = obs_next["camp_state"][:n_common].clone()
    expected_next[1] = extras["camp_terminal_state"][1]
    torch.testing.assert_close(latest.next_state, expected_next)
    assert not torch.allclose(latest.next_state[1], obs_next["camp_state"][1])  # the reset state is not used

    with torch.no_grad():
        r_s = style_reward(alg.discriminator(*latest))
    bootstrap = alg.gamma * alg.storage.values[0].squeeze(-1) * extras["time_outs"]
    expected = rewards + bootstrap
    expected[:n_common] += 0.5 * 0.02 * r_s
    torch.testing.assert_close(alg.storage.rewards[0].squeeze(-1), expected)
    assert len(alg.replay) == n_common  # adaptive transitions are not stored


def test_standing_envs_get_no_style_reward(dataset):
    """f = 0 (standing) has no CAMP clip: those common envs get no style prior."""
    torch.manual_seed(0)
    runner = make_runner(dataset)
    env, alg = runner.env, runner.alg
    with torch.inference_mode():
        obs = env.get_observations()
        obs["camp_cond"][0, 4] = 0.0  # env 0 (common) stands, env 1 (common) steps
        alg._prev_cond = obs["camp_cond"][alg.common_env_ids].clone()
        alg._prev_state = obs["camp_state"][alg.common_env_ids].clone()
        actions = alg.act(obs)
        obs_next, rewards, dones, extras = env.step(actions)
        alg._prev_cond[0, 4] = 0.0
        alg.process_env_step(obs_next, rewards, dones, extras)
        stored = alg.storage.rewards[0].squeeze(-1)
        bootstrap = alg.gamma * alg.storage.values[0].squeeze(-1) * extras["time_outs"]
        bonus = stored - rewards - bootstrap
    assert bonus[0] == 0.0
    assert bonus[1] > 0.0


def test_only_stepping_transitions_enter_the_replay_and_the_style_statistics(dataset):
    """Standing (f = 0) has no expert clip: its transitions neither enter the replay (so D's policy scores and
    accuracy are over stepping transitions only) nor count in the logged mean style reward."""
    torch.manual_seed(0)
    runner = make_runner(dataset)
    env, alg = runner.env, runner.alg
    n_common = NUM_ENVS // 2
    standing = [0, 3, 5]  # common envs; the DummyEnv's camp_cond f column is its freq
    env.freq[standing] = 0.0
    with torch.inference_mode():
        obs = env.get_observations()
        actions = alg.act(obs)
        obs_next, rewards, dones, extras = env.step(actions)
        alg.process_env_step(obs_next, rewards, dones, extras)
    stepping = [i for i in range(n_common) if i not in standing]
    assert len(alg.replay) == len(stepping)
    stored = alg.replay.latest(len(stepping))
    torch.testing.assert_close(stored.state, obs["camp_state"][stepping])  # in env order, contiguous
    assert bool((stored.cond[:, alg.step_freq_index] > 0).all())
    with torch.no_grad():
        expected_style = style_reward(alg.discriminator(*stored)).mean().item()
    with torch.inference_mode():
        alg.compute_returns(obs_next)
    losses = alg.update()
    assert losses["style_reward"] == pytest.approx(expected_style, rel=1e-5)


def test_discriminator_loss_gradients_reach_only_the_discriminator(trained):
    runner, _ = trained
    alg = runner.alg
    for model in (alg.actor, alg.critic, alg.discriminator):
        model.zero_grad(set_to_none=True)
    loss = discriminator_loss(alg.discriminator, alg.motion_data.sample(64), alg.replay.sample(64), 10.0)
    loss.total.backward()
    assert all(p.grad is None for p in alg.actor.parameters())
    assert all(p.grad is None for p in alg.critic.parameters())
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in alg.discriminator.parameters())
    disc_opt = {id(p) for g in alg.disc_trainer.optimizer.param_groups for p in g["params"]}
    ppo_opt = {id(p) for g in alg.optimizer.param_groups for p in g["params"]}
    assert disc_opt == {id(p) for p in alg.discriminator.parameters()} and not disc_opt & ppo_opt


def test_training_lowers_discriminator_and_estimator_losses_and_logs_them(trained):
    _, log_dir = trained
    disc, est = scalars(log_dir, "Loss/disc"), scalars(log_dir, "Loss/estimator")
    assert len(disc) == len(est) == ITERATIONS
    assert sum(disc[-3:]) / 3 < 0.5 * sum(disc[:3]) / 3
    assert sum(est[-3:]) / 3 < 0.5 * sum(est[:3]) / 3
    for tag in (  # the discriminator's scores and accuracies and the style reward are not losses: CAMP/
        "CAMP/disc_accuracy",
        "CAMP/disc_accuracy_expert",
        "CAMP/disc_accuracy_policy",
        "Loss/disc_grad_penalty",
        "CAMP/style_reward",
        "CAMP/disc_expert",
    ):
        assert len(scalars(log_dir, tag)) == ITERATIONS
    acc = EventAccumulator(log_dir, size_guidance={"scalars": 0})
    acc.Reload()
    assert not {"Loss/disc_accuracy", "Loss/style_reward", "Loss/disc_expert"} & set(acc.Tags()["scalars"])
    assert scalars(log_dir, "CAMP/disc_accuracy")[-1] > 0.9
    assert len(scalars(log_dir, "/dummy/tracking")) == ITERATIONS  # env extras["log"] reach TensorBoard
    assert os.path.isfile(os.path.join(log_dir, f"model_{ITERATIONS - 1}.pt"))
    assert not glob.glob(os.path.join(log_dir, "*.tmp"))


def test_save_load_round_trip_restores_discriminator_optimizers_and_env_state(trained, dataset, tmp_path):
    runner, _ = trained
    path = str(tmp_path / "ckpt.pt")
    runner.save(path, infos={"note": "x"})
    assert os.path.isfile(path) and not os.path.exists(path + ".tmp")

    fresh = make_runner(dataset, env=DummyEnv(num_envs=NUM_ENVS, seed=7))
    assert fresh.env.curriculum_level != runner.env.curriculum_level
    assert fresh.load(path) == {"note": "x"}
    a, b = runner.alg, fresh.alg
    for key, value in a.discriminator.state_dict().items():
        torch.testing.assert_close(b.discriminator.state_dict()[key], value, rtol=0, atol=0)
    sa, sb = a.disc_trainer.optimizer.state_dict(), b.disc_trainer.optimizer.state_dict()
    assert sa["param_groups"] == sb["param_groups"] and len(sa["state"]) == len(sb["state"]) > 0
    for k, state in sa["state"].items():
        for name in ("exp_avg", "exp_avg_sq", "step"):
            torch.testing.assert_close(sb["state"][k][name], state[name], rtol=0, atol=0)
    for key, value in a.actor.state_dict().items():
        torch.testing.assert_close(b.actor.state_dict()[key], value, rtol=0, atol=0)
    assert b.optimizer.state_dict()["param_groups"][0]["lr"] == a.optimizer.state_dict()["param_groups"][0]["lr"]
    assert b.learning_rate == a.learning_rate
    assert b.learning_iteration == a.learning_iteration == ITERATIONS
    # the checkpoint's iter is the last completed iteration; a resumed run continues with the next one
    assert fresh.current_learning_iteration == runner.current_learning_iteration + 1
    assert fresh.env.curriculum_level == runner.env.curriculum_level


def test_save_on_interrupt_writes_a_checkpoint_and_reraises(dataset, tmp_path):
    runner = make_runner(dataset, log_dir=str(tmp_path), env=DummyEnv(num_envs=NUM_ENVS, fail_after_steps=30))
    with pytest.raises(RuntimeError, match="simulated failure"):
        runner.learn(5)
    path = runner.last_interrupt_checkpoint
    assert path is not None and os.path.basename(path) == "interrupted_model_0.pt" and os.path.isfile(path)
    ckpt = torch.load(path, weights_only=False)
    assert {"actor_state_dict", "camp_state_dict", "env_state_dict"} <= set(ckpt)


def _snapshot(module: torch.nn.Module) -> dict[str, torch.Tensor]:
    return {k: v.detach().clone() for k, v in module.state_dict().items()}


def _changed(before: dict[str, torch.Tensor], module: torch.nn.Module) -> bool:
    return any(not torch.equal(before[k], v) for k, v in module.state_dict().items())


def test_hrl_phase_switch_freezes_the_right_parameters(dataset):
    torch.manual_seed(0)
    runner = make_runner(dataset, framework="hrl", hrl_phase1_iterations=1)
    alg = runner.alg
    actor = alg.actor
    skills = {
        "stm": actor.stm_encoder,
        "estimator": actor.velocity_estimator,
        "encoder": actor.gait_encoder,
        "low_level": actor.low_level,
        "sigma": actor.distribution,
    }

    assert alg.hrl_phase == 1
    before = {name: _snapshot(m) for name, m in skills.items()}
    gen, critic = _snapshot(actor.gait_generator), _snapshot(alg.critic)
    runner.learn(1)
    assert all(_changed(before[name], m) for name, m in skills.items())
    assert not _changed(gen, actor.gait_generator)
    assert _changed(critic, alg.critic)

    assert alg.hrl_phase == 2
    before = {name: _snapshot(m) for name, m in skills.items()}
    norms, gen, critic = _snapshot(actor.input_normalizers), _snapshot(actor.gait_generator), _snapshot(alg.critic)
    runner.learn(1)
    assert not any(_changed(before[name], m) for name, m in skills.items())
    assert not _changed(norms, actor.input_normalizers)
    assert _changed(gen, actor.gait_generator)
    assert _changed(critic, alg.critic)
    assert all(p.requires_grad for p in actor.gait_generator.parameters())
    assert not any(p.requires_grad for m in skills.values() for p in m.parameters())


def test_sample_weights_and_weighted_statistics():
    group = torch.tensor([[0.0], [0.0], [1.0], [1.0]])
    assert CAMPPPO.sample_weights(group, None) is None
    assert CAMPPPO.sample_weights(group, 1).tolist() == [1.0, 1.0, 0.0, 0.0]
    assert CAMPPPO.sample_weights(group, 2).tolist() == [0.0, 0.0, 1.0, 1.0]
    x = torch.tensor([1.0, 3.0, 100.0, -50.0])
    assert weighted_mean(x, torch.tensor([1.0, 1.0, 0.0, 0.0])) == 2.0
    assert weighted_mean(x, None) == x.mean()
    z = weighted_standardize(x, torch.tensor([1.0, 1.0, 0.0, 0.0]))
    torch.testing.assert_close(z[:2], torch.tensor([-1.0, 1.0]) / 2**0.5, atol=1e-6, rtol=1e-6)
