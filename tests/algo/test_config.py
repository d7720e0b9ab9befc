"""TrainCfg: paper defaults, the rsl-rl dict, YAML round trip, validation errors that name the field."""

from __future__ import annotations

import dataclasses

import pytest
from rsl_rl.utils import resolve_callable

from legged_gait.algo.camp_ppo import CAMPPPO
from legged_gait.algo.config import CAMPCfg, TrainCfg
from legged_gait.algo.models import GaitActor, GaitCritic
from legged_gait.robots import go1
from legged_gait.utils.config import ConfigError, apply_overrides, dump_yaml, from_dict, load_yaml, to_dict


def test_defaults_are_the_paper_values():
    cfg = TrainCfg()
    a, c, camp, alg = cfg.actor, cfg.critic, cfg.algorithm.camp, cfg.algorithm
    assert (a.stm_hidden_dims, a.history_latent_dim) == ([256, 128], 32)
    assert (a.estimator_hidden_dims, a.velocity_dim) == ([64, 32], 3)
    assert (a.gait_encoder_hidden_dims, a.gait_generator_hidden_dims, a.latent_dim) == ([64, 32], [128, 64], 16)
    assert a.low_level_hidden_dims == [256, 128, 64] and a.activation == "elu" and a.detach_velocity_estimate
    assert c.hidden_dims == [512, 256, 128] and c.activation == "elu"
    assert camp.hidden_dims == [1024, 512] and camp.grad_penalty_coef == 10.0
    assert camp.style_reward_weight == 0.5 and camp.dt == 0.02
    assert camp.resolved_dataset_path() == str(go1.CAMP_DATASET)
    assert (alg.clip_param, alg.learning_rate, alg.schedule, alg.desired_kl) == (0.2, 1e-3, "adaptive", 0.01)
    assert (alg.gamma, alg.lam, alg.entropy_coef, alg.value_loss_coef) == (0.99, 0.95, 0.01, 1.0)
    assert (alg.num_learning_epochs, alg.num_mini_batches, alg.max_grad_norm) == (5, 4, 1.0)
    assert alg.framework == "concurrent" and cfg.runner.num_steps_per_env == 24


def test_rsl_rl_dict_layout_and_class_names():
    d = TrainCfg().to_rsl_rl_dict()
    for key in ("num_steps_per_env", "max_iterations", "save_interval", "experiment_name", "obs_groups", "logger"):
        assert key in d
    assert d["obs_groups"]["actor"] == ["proprio_history", "command", "gait", "proprio", "group"]
    assert d["obs_groups"]["critic"] == ["command", "proprio", "privileged", "height_scan"]
    assert resolve_callable(d["algorithm"]["class_name"]) is CAMPPPO
    assert resolve_callable(d["actor"]["class_name"]) is GaitActor
    assert resolve_callable(d["critic"]["class_name"]) is GaitCritic
    assert set(d["algorithm"]["camp_cfg"]) == {f.name for f in dataclasses.fields(CAMPCfg)}
    assert "camp" not in d["algorithm"]
    dist = d["actor"]["distribution_cfg"]
    assert resolve_callable(dist["class_name"]).__name__ == "GaussianDistribution" and dist["init_std"] == 0.2
    assert "init_noise_std" not in d["actor"] and d["critic"]["latent_dim"] == 16


def test_yaml_round_trip_and_overrides(tmp_path):
    cfg = TrainCfg()
    apply_overrides(cfg, ["algorithm.framework=hrl", "algorithm.camp.learning_rate=5e-4", "actor.init_noise_std=0.5"])
    path = tmp_path / "train.yaml"
    dump_yaml(cfg, path)
    loaded = load_yaml(TrainCfg, path)
    assert to_dict(loaded) == to_dict(cfg)
    assert loaded.algorithm.framework == "hrl" and loaded.algorithm.camp.learning_rate == 5e-4
    assert loaded.to_rsl_rl_dict()["actor"]["distribution_cfg"]["init_std"] == 0.5


@pytest.mark.parametrize(
    ("data", "field", "allowed"),
    [
        ({"algorithm": {"framework": "joint"}}, "algorithm.framework", "concurrent"),
        ({"algorithm": {"schedule": "cosine"}}, "algorithm.schedule", "adaptive"),
        ({"algorithm": {"camp": {"grad_penalty_coef": -1.0}}}, "algorithm.camp.grad_penalty_coef", ">= 0"),
        ({"algorithm": {"camp": {"activation": "swishy"}}}, "algorithm.camp.activation", "relu"),
        ({"algorithm": {"camp": {"expert_weighting": "even"}}}, "algorithm.camp.expert_weighting", "'clips'"),
        ({"algorithm": {"camp": {"grad_penalty_condition": 2}}}, "algorithm.camp.grad_penalty_condition", "true/false"),
        ({"algorithm": {"camp": {"replay_buffer_size": 10}}}, "algorithm.camp.replay_buffer_size", "batch_size"),
        ({"actor": {"low_level_hidden_dims": []}}, "actor.low_level_hidden_dims", "must not be empty"),
        ({"actor": {"low_level_hidden_dims": [64, 0]}}, "actor.low_level_hidden_dims[1]", "must be > 0"),
        ({"actor": {"init_noise_std": 0.0}}, "actor.init_noise_std", "> 0"),
        ({"runner": {"obs_groups": {"actor": ["proprio"], "critic": ["proprio"]}}}, "runner.obs_groups.actor", "group"),
        (
            {"runner": {"max_iterations": 10}, "algorithm": {"framework": "hrl", "hrl_phase1_iterations": 10}},
            "algorithm.hrl_phase1_iterations",
            "[1, ",
        ),
        ({"algorithm": {"lr": 1e-3}}, "algorithm.lr", "unknown key"),
    ],
)
def test_bad_values_raise_config_error_naming_field_and_allowed_values(data, field, allowed):
    with pytest.raises(ConfigError) as err:
        from_dict(TrainCfg, data)
    assert field in str(err.value) and allowed in str(err.value)


def test_validate_catches_direct_assignment():
    cfg = TrainCfg()
    cfg.algorithm.framework = "both"  # type: ignore[assignment]
    with pytest.raises(ConfigError, match=r"algorithm\.framework.*'concurrent', 'hrl'"):
        cfg.to_rsl_rl_dict()
