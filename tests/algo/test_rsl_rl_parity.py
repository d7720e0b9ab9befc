"""The copies of rsl-rl code stay tied to rsl-rl (issue 16, item 6).

* ``CAMPPPO`` re-implements :meth:`rsl_rl.algorithms.PPO.update` (CAMP discriminator step, estimator loss, HRL
  weights, style reward). With HRL off (``framework="concurrent"``), the estimator loss off
  (``estimator_loss_coef=0``) and the style reward off (``camp_cfg["style_reward_weight"]=0``) it must be PPO: same
  rollouts into the storage, same returns, and after each update the same actor, critic (normalizers included),
  optimizer state and learning rate as rsl-rl's ``PPO`` from the same initial weights and seeds. The discriminator
  still trains (one step per PPO mini-batch): its optimizer and random draws must not leak into PPO. (This test
  found that ``estimator_loss_coef=0`` still gave the estimator zero gradients: an optimizer state PPO lacks, last-bit
  changes of the clipped gradient norm and, with AdamW, weight decay of the estimator; the term is now left out.)
* ``GaitRunner`` runs rsl-rl's ``OnPolicyRunner.learn`` (``super().learn``) and re-implements ``save`` / ``load``
  and the multi-process set-up: a short ``learn`` must give the stock runner's parameters and checkpoints (plus
  GaitRunner's extra keys), checkpoints load across the two runners into the same state, and the CUDA branch of
  ``_configure_multi_gpu`` makes the same calls and sets the same attributes as rsl-rl's.
"""

from __future__ import annotations

import copy

import pytest
import torch
from rsl_rl.algorithms import PPO
from rsl_rl.runners import OnPolicyRunner
from rsl_rl.storage import RolloutStorage

from legged_gait.algo.camp_ppo import CAMPPPO
from legged_gait.algo.config import ACTOR_OBS_GROUPS, CRITIC_OBS_GROUPS
from legged_gait.algo.models import GaitActor, GaitCritic
from legged_gait.algo.runner import GaitRunner
from tests.algo.dummy_env import DummyEnv, small_train_cfg, write_synthetic_camp_dataset

NUM_ENVS = 8
NUM_STEPS = 8
ITERATIONS = 2
OBS_GROUPS = {"actor": list(ACTOR_OBS_GROUPS), "critic": list(CRITIC_OBS_GROUPS)}
ACTOR = {
    "stm_hidden_dims": [32],
    "history_latent_dim": 8,
    "estimator_hidden_dims": [16],
    "gait_encoder_hidden_dims": [16],
    "gait_generator_hidden_dims": [16],
    "latent_dim": 4,
    "low_level_hidden_dims": [32, 32],
    "obs_normalization": True,
    "distribution_cfg": {"class_name": "rsl_rl.modules:GaussianDistribution", "init_std": 0.5, "std_type": "scalar"},
}
CRITIC = {"hidden_dims": [32, 32], "obs_normalization": True, "latent_dim": 4}
PPO_CASES = {
    # rsl-rl's defaults: advantages standardized over the rollout, clipped value loss, adaptive-KL learning rate
    "defaults": {"num_learning_epochs": 3, "num_mini_batches": 2, "desired_kl": 0.002},
    # the other branches: per-mini-batch advantages, plain value loss, fixed learning rate, AdamW (weight decay)
    "branches": {
        "num_learning_epochs": 2,
        "num_mini_batches": 4,
        "normalize_advantage_per_mini_batch": True,
        "use_clipped_value_loss": False,
        "schedule": "fixed",
        "optimizer": "adamw",
        "entropy_coef": 0.0,
    },
}


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return write_synthetic_camp_dataset(tmp_path_factory.mktemp("camp") / "camp_dataset.npz")


def camp_off_cfg(dataset) -> dict:
    """A small discriminator, and no style reward."""
    return {
        "dataset_path": str(dataset),
        "hidden_dims": [32, 32],
        "batch_size": 32,
        "replay_buffer_size": 512,
        "style_reward_weight": 0.0,
    }


def assert_same_tensors(actual: dict, expected: dict, what: str) -> None:
    assert actual.keys() == expected.keys(), what
    for key, value in expected.items():
        torch.testing.assert_close(actual[key], value, rtol=1e-6, atol=1e-7, msg=lambda m, k=key: f"{what}.{k}: {m}")


def assert_same_optimizer(actual: torch.optim.Optimizer, expected: torch.optim.Optimizer) -> None:
    sa, se = actual.state_dict(), expected.state_dict()
    assert sa["param_groups"] == se["param_groups"]
    assert sa["state"].keys() == se["state"].keys()
    for index, state in se["state"].items():
        assert_same_tensors(sa["state"][index], state, f"optimizer.state[{index}]")


def rollout(alg: PPO, env: DummyEnv, obs, seed: int):
    """One rollout as OnPolicyRunner.learn collects it; returns the last observation."""
    torch.manual_seed(seed)
    with torch.inference_mode():
        for _ in range(NUM_STEPS):
            actions = alg.act(obs)
            obs, rewards, dones, extras = env.step(actions)
            alg.process_env_step(obs, rewards, dones, extras)
        alg.compute_returns(obs)
    return obs


STORAGE_FIELDS = ("actions", "rewards", "dones", "values", "returns", "advantages", "actions_log_prob")


@pytest.mark.parametrize("case", list(PPO_CASES))
def test_camp_ppo_update_without_hrl_estimator_and_style_reward_is_rsl_rl_ppo(dataset, case):
    ppo_kwargs = PPO_CASES[case]
    env_ppo, env_camp = DummyEnv(NUM_ENVS, seed=3), DummyEnv(NUM_ENVS, seed=3)
    obs_ppo, obs_camp = env_ppo.get_observations(), env_camp.get_observations()
    torch.manual_seed(0)
    actor = GaitActor(obs_ppo, OBS_GROUPS, "actor", env_ppo.num_actions, **ACTOR)
    critic = GaitCritic(obs_ppo, OBS_GROUPS, "critic", 1, **CRITIC)
    ppo_actor, ppo_critic = copy.deepcopy(actor), copy.deepcopy(critic)
    ppo_critic.bind_latent(ppo_actor.latent)  # what CAMPPPO.__init__ does for its critic

    def storage() -> RolloutStorage:
        return RolloutStorage("rl", NUM_ENVS, NUM_STEPS, obs_ppo, [env_ppo.num_actions], "cpu")

    ppo = PPO(ppo_actor, ppo_critic, storage(), **ppo_kwargs)
    camp = CAMPPPO(
        actor,
        critic,
        storage(),
        camp_cfg=camp_off_cfg(dataset),
        estimator_loss_coef=0.0,
        framework="concurrent",
        **ppo_kwargs,
    )
    ppo.train_mode()
    camp.train_mode()
    initial_lr = camp.learning_rate
    for it in range(ITERATIONS):
        obs_ppo = rollout(ppo, env_ppo, obs_ppo, seed=10 + it)
        obs_camp = rollout(camp, env_camp, obs_camp, seed=10 + it)
        for name in STORAGE_FIELDS:
            torch.testing.assert_close(getattr(camp.storage, name), getattr(ppo.storage, name), rtol=0, atol=0)
        assert_same_tensors(camp.storage.observations.to_dict(), ppo.storage.observations.to_dict(), "observations")

        torch.manual_seed(20 + it)  # the mini-batch permutation (and the distribution's unused samples)
        ppo_losses = ppo.update()
        torch.manual_seed(20 + it)
        camp_losses = camp.update()

        assert "disc" in camp_losses  # the discriminator trained in between the PPO steps
        for key, value in ppo_losses.items():
            assert camp_losses[key] == pytest.approx(value, rel=1e-5, abs=1e-7), key
        assert_same_tensors(camp.actor.state_dict(), ppo.actor.state_dict(), f"it {it}: actor")
        assert_same_tensors(camp.critic.state_dict(), ppo.critic.state_dict(), f"it {it}: critic")
        assert_same_optimizer(camp.optimizer, ppo.optimizer)
        assert camp.learning_rate == ppo.learning_rate
    if ppo_kwargs.get("schedule", "adaptive") == "adaptive":
        assert camp.learning_rate != initial_lr  # the adaptive schedule acted


# ---------------------------------------------------------------------------------------------- GaitRunner
def tiny_train_cfg(dataset, algorithm: str) -> dict:
    """The project's train dict with tiny networks (``"camp"``: CAMPPPO, GaitActor, GaitCritic, everything on) or a
    plain rsl-rl config (``"ppo"``: rsl-rl's PPO with MLPModel actor and critic)."""
    cfg = small_train_cfg(dataset, num_learning_epochs=2, num_mini_batches=2)
    cfg.update(num_steps_per_env=NUM_STEPS, save_interval=1)
    cfg["actor"].update(ACTOR)
    cfg["critic"].update(CRITIC)
    cfg["algorithm"]["camp_cfg"].update(camp_off_cfg(dataset), style_reward_weight=0.5)
    if algorithm == "ppo":
        for key in (
            "camp_cfg",
            "estimator_loss_coef",
            "framework",
            "hrl_phase1_iterations",
            "optimizer_impl",
            "lr_schedule_on_device",
            "update_threads",
        ):
            del cfg["algorithm"][key]
        cfg["algorithm"]["class_name"] = "rsl_rl.algorithms:PPO"
        distribution = ACTOR["distribution_cfg"]
        cfg["actor"] = {"class_name": "rsl_rl.models:MLPModel", "hidden_dims": [32, 32], "obs_normalization": True}
        cfg["actor"]["distribution_cfg"] = dict(distribution)
        cfg["critic"] = {"class_name": "rsl_rl.models:MLPModel", "hidden_dims": [32, 32], "obs_normalization": True}
        cfg["obs_groups"] = {"actor": ["command", "gait", "proprio"], "critic": ["command", "proprio", "privileged"]}
    return cfg


def assert_same_state(actual, expected, what: str = "") -> None:
    """Nested dicts of tensors and plain values, equal (bitwise for tensors)."""
    if isinstance(expected, dict):
        assert isinstance(actual, dict) and actual.keys() == expected.keys(), what
        for key, value in expected.items():
            assert_same_state(actual[key], value, f"{what}.{key}")
    elif isinstance(expected, torch.Tensor):
        torch.testing.assert_close(actual, expected, rtol=0, atol=0, msg=lambda m: f"{what}: {m}")
    else:
        assert actual == expected, what


def make_runners(dataset, algorithm: str, log_root=None) -> dict[str, OnPolicyRunner]:
    """rsl-rl's OnPolicyRunner and GaitRunner from the same config, env seed and torch seed."""
    runners = {}
    for name, cls in (("rsl", OnPolicyRunner), ("gait", GaitRunner)):
        torch.manual_seed(0)
        log_dir = None if log_root is None else str(log_root / name)
        runners[name] = cls(DummyEnv(NUM_ENVS, seed=5), tiny_train_cfg(dataset, algorithm), log_dir=log_dir)
    return runners


@pytest.mark.parametrize("algorithm", ["camp", "ppo"])
def test_gait_runner_learn_save_and_load_match_on_policy_runner(dataset, tmp_path, algorithm):
    trained = make_runners(dataset, algorithm, log_root=tmp_path)
    for runner in trained.values():
        torch.manual_seed(1)
        runner.learn(ITERATIONS)
    rsl, gait = trained["rsl"], trained["gait"]
    assert_same_state(gait.alg.save(), rsl.alg.save(), "alg")
    assert gait.alg.learning_rate == rsl.alg.learning_rate
    assert gait.current_learning_iteration == rsl.current_learning_iteration == ITERATIONS - 1
    assert gait.logger.tot_timesteps == rsl.logger.tot_timesteps == ITERATIONS * NUM_STEPS * NUM_ENVS

    # the same checkpoints; GaitRunner's hold rsl-rl's keys and values plus the step count and the env state
    names = sorted(p.name for p in (tmp_path / "rsl").glob("*.pt"))
    assert names == [f"model_{it}.pt" for it in range(ITERATIONS)]
    assert sorted(p.name for p in (tmp_path / "gait").glob("*.pt")) == names
    for name in names:
        ckpt_rsl = torch.load(tmp_path / "rsl" / name, weights_only=False)
        ckpt_gait = torch.load(tmp_path / "gait" / name, weights_only=False)
        assert ckpt_gait.keys() - ckpt_rsl.keys() == {"tot_timesteps", "env_state_dict"}
        assert_same_state({key: ckpt_gait[key] for key in ckpt_rsl}, ckpt_rsl, name)

    # either runner loads either checkpoint into the trained state; GaitRunner resumes after the saved iteration
    last = names[-1]
    for source in ("rsl", "gait"):
        fresh = make_runners(dataset, algorithm)
        for runner in fresh.values():
            assert runner.load(str(tmp_path / source / last)) is None  # the infos
            assert_same_state(runner.alg.save(), rsl.alg.save(), f"{source} checkpoint")
            assert runner.alg.learning_rate == rsl.alg.learning_rate
        assert fresh["rsl"].current_learning_iteration == ITERATIONS - 1
        assert fresh["gait"].current_learning_iteration == ITERATIONS  # intended: rsl-rl would repeat the iteration
        assert fresh["gait"].logger.tot_timesteps == (rsl.logger.tot_timesteps if source == "gait" else 0)
        assert (fresh["gait"].env.curriculum_level == gait.env.curriculum_level) == (source == "gait")

    # a partial load (no iteration) leaves the iteration counters of both runners alone
    fresh = make_runners(dataset, algorithm)
    for runner in fresh.values():
        runner.load(str(tmp_path / "gait" / last), load_cfg={"actor": True})
        assert runner.current_learning_iteration == 0
        assert_same_state(runner.alg.get_policy().state_dict(), rsl.alg.get_policy().state_dict(), "actor")
    assert_same_state(fresh["gait"].alg.save(), fresh["rsl"].alg.save(), "partial load")


MULTI_GPU_CASES = {
    "single process": ({}, "cpu"),
    "rank 1 of 2": ({"WORLD_SIZE": "2", "RANK": "1", "LOCAL_RANK": "1"}, "cuda:1"),
    "wrong device": ({"WORLD_SIZE": "2", "RANK": "1", "LOCAL_RANK": "1"}, "cuda:0"),
    "local rank too high": ({"WORLD_SIZE": "2", "RANK": "0", "LOCAL_RANK": "2"}, "cuda:2"),
    "global rank too high": ({"WORLD_SIZE": "2", "RANK": "2", "LOCAL_RANK": "0"}, "cuda:0"),
}


@pytest.mark.parametrize("case", list(MULTI_GPU_CASES))
def test_configure_multi_gpu_on_cuda_matches_rsl_rl(monkeypatch, case):
    """GaitRunner's copy of the set-up (extended by the CPU/gloo branch and the reuse of an initialized group) does
    on CUDA what rsl-rl's does: the same attributes, process-group and device calls, and errors."""
    variables, device = MULTI_GPU_CASES[case]
    for key in ("WORLD_SIZE", "RANK", "LOCAL_RANK"):
        monkeypatch.delenv(key, raising=False)
    for key, value in variables.items():
        monkeypatch.setenv(key, value)
    calls: list = []
    monkeypatch.setattr(torch.distributed, "is_initialized", lambda: False)
    monkeypatch.setattr(torch.distributed, "init_process_group", lambda **kw: calls.append(("init_process_group", kw)))
    monkeypatch.setattr(torch.cuda, "set_device", lambda index: calls.append(("set_device", index)))

    outcomes = []
    for cls in (OnPolicyRunner, GaitRunner):
        calls.clear()
        runner = object.__new__(cls)
        runner.device, runner.cfg = device, {}
        try:
            cls._configure_multi_gpu(runner)
            error = None
        except ValueError as e:
            error = str(e).split(" (use")[0].rstrip(".")  # GaitRunner also names the expected device
        outcomes.append((vars(runner), list(calls), error))
    assert outcomes[1] == outcomes[0]
    assert (outcomes[0][2] is None) == (case in ("single process", "rank 1 of 2"))


def test_fused_optimizers_and_the_device_lr_schedule_keep_the_learning_maths(dataset):
    """What CUDA runs by default (fused Adam for PPO and D, the adaptive-KL rate kept on the device) against rsl-rl's
    path (per-tensor Adam, the KL compared on the host), on the CPU: the same rates bit for bit, parameters and
    discriminator equal to float rounding."""
    env_a, env_b = DummyEnv(NUM_ENVS, seed=3), DummyEnv(NUM_ENVS, seed=3)
    obs_a, obs_b = env_a.get_observations(), env_b.get_observations()
    torch.manual_seed(0)
    actor = GaitActor(obs_a, OBS_GROUPS, "actor", env_a.num_actions, **ACTOR)
    critic = GaitCritic(obs_a, OBS_GROUPS, "critic", 1, **CRITIC)
    algs = []
    for impl, on_device in (("default", False), ("fused", True)):
        storage = RolloutStorage("rl", NUM_ENVS, NUM_STEPS, obs_a, [env_a.num_actions], "cpu")
        torch.manual_seed(1)  # the discriminator's initial weights
        alg = CAMPPPO(
            copy.deepcopy(actor),
            copy.deepcopy(critic),
            storage,
            camp_cfg={**camp_off_cfg(dataset), "style_reward_weight": 0.5},
            optimizer_impl=impl,
            lr_schedule_on_device=on_device,
            **PPO_CASES["defaults"],
        )
        alg.train_mode()
        algs.append(alg)
    rsl, fast = algs
    assert fast.optimizer.param_groups[0]["fused"] and torch.is_tensor(fast.optimizer.param_groups[0]["lr"])
    assert not rsl.optimizer.param_groups[0]["fused"] and isinstance(rsl.optimizer.param_groups[0]["lr"], float)
    rates = []
    for it in range(ITERATIONS):
        obs_a = rollout(rsl, env_a, obs_a, seed=10 + it)
        obs_b = rollout(fast, env_b, obs_b, seed=10 + it)
        torch.manual_seed(20 + it)
        losses_a = rsl.update()
        torch.manual_seed(20 + it)
        losses_b = fast.update()
        assert fast.learning_rate == rsl.learning_rate  # the same schedule, float64 on the device
        rates.append(rsl.learning_rate)
        for key in ("value", "surrogate", "disc"):
            assert losses_b[key] == pytest.approx(losses_a[key], rel=1e-3, abs=1e-5), key
    assert rates[-1] != PPO_CASES["defaults"].get("learning_rate", 1e-3)  # the schedule acted
    for a, b in ((rsl.actor, fast.actor), (rsl.critic, fast.critic), (rsl.discriminator, fast.discriminator)):
        for (name, pa), pb in zip(a.state_dict().items(), b.state_dict().values()):
            torch.testing.assert_close(pb, pa, rtol=1e-4, atol=1e-6, msg=lambda m, n=name: f"{n}: {m}")
    saved = fast.save()["optimizer_state_dict"]["param_groups"][0]["lr"]
    assert isinstance(saved, float) and saved == pytest.approx(fast.learning_rate, rel=1e-6)  # checkpoints: a float
