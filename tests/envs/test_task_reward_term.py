"""A task adds a reward term in its own file (issue 33, item 1): a `RewardTerms` subclass with one more field
holding the term's function, weight and parameters; the env scores and logs it, and its ``env.yaml`` names the
function."""

from __future__ import annotations

from dataclasses import dataclass, field

import pytest
import torch
import yaml
from torch import Tensor

from legged_gait.algo.config import TrainCfg
from legged_gait.envs.config import EnvCfg
from legged_gait.envs.data import MDPEnv
from legged_gait.envs.legged_env import GaitEnv
from legged_gait.envs.mdp.rewards import RewardCfg, RewardTermCfg, RewardTerms, reward_term
from legged_gait.tasks import list_tasks, make_env, register, unregister
from legged_gait.utils.config import ConfigError, dump_yaml, from_dict

TASK = "test_upright_bonus"


def upright_bonus(env: MDPEnv, scale: float = 2.0) -> Tensor:
    """scale x cos(tilt): the task's own term (not in `legged_gait.envs.mdp.rewards`)."""
    return -scale * env.data.projected_gravity_b[:, 2]


@dataclass
class UprightTermCfg(RewardTermCfg):
    scale: float = 2.0


@dataclass
class BonusTerms(RewardTerms):
    upright_bonus: UprightTermCfg = reward_term(upright_bonus, 0.3, UprightTermCfg, scale=3.0)


@dataclass
class BonusRewardCfg(RewardCfg):
    terms: BonusTerms = field(default_factory=BonusTerms)


@dataclass
class BonusEnvCfg(EnvCfg):
    rewards: BonusRewardCfg = field(default_factory=BonusRewardCfg)


def bonus_env_cfg() -> BonusEnvCfg:
    cfg = BonusEnvCfg()
    cfg.terrain.mesh_type = "plane"
    cfg.terrain_curriculum.enabled = False
    cfg.termination.episode_length_s = 0.1  # 5 steps: every episode ends within the test
    return cfg


@pytest.fixture(scope="module")
def env():
    if TASK not in list_tasks():
        register(TASK, GaitEnv, bonus_env_cfg, TrainCfg, "go1_gaits_flat with an upright bonus (test)")
    yield make_env(TASK, num_envs=4, device="cpu")
    unregister(TASK)  # the registry is the process's: later tests (the config reference) see the built-in tasks


def test_the_tasks_term_is_scored_and_logged(env):
    mgr = env.reward_manager
    assert "upright_bonus" in mgr.term_names and mgr.scales["upright_bonus"] == 0.3
    logged, ended = {}, torch.zeros(env.num_envs, dtype=torch.bool)
    sums = torch.zeros(env.num_envs)
    for _ in range(6):
        _, _, dones, extras = env.step(torch.zeros(env.num_envs, env.num_actions))
        raw = mgr.raw["upright_bonus"]
        assert float(raw.min()) > 2.9 and float(raw.max()) <= 3.0 + 1e-6  # upright: the configured scale 3
        sums += raw * 0.3 * env.dt
        if bool(dones.any()):
            logged, ended = extras["log"], dones
            break
    assert "Episode_Reward/upright_bonus" in logged  # the manager's per-term episode sums, logged as the others
    assert float(logged["Episode_Reward/upright_bonus"]) == pytest.approx(float(sums[ended].mean()), rel=1e-5)


def test_the_tasks_env_yaml_names_its_function_and_loads_back(tmp_path):
    cfg = bonus_env_cfg()
    text = dump_yaml(cfg, tmp_path / "env.yaml")
    saved = yaml.safe_load(text)["rewards"]["terms"]
    assert saved["upright_bonus"]["func"] == f"{__name__}:upright_bonus"
    assert saved["torques"]["func"] == "legged_gait.envs.mdp.rewards:torques"
    back = from_dict(BonusEnvCfg, yaml.safe_load(text))
    assert back.rewards.terms.upright_bonus.func is upright_bonus and back.rewards.terms.upright_bonus.scale == 3.0
    # an env.yaml of before the term functions were recorded (no func): the task's defaults
    for term in saved.values():
        term.pop("func")
    old = from_dict(BonusEnvCfg, {"rewards": {"terms": saved}})
    assert old.rewards.terms.upright_bonus.func is upright_bonus
    with pytest.raises(ConfigError, match=r"rewards\.terms\.torques\.func: cannot import"):
        from_dict(EnvCfg, {"rewards": {"terms": {"torques": {"func": "legged_gait.envs.mdp.rewards:nope"}}}})
    with pytest.raises(ConfigError, match=r"terms\.torques\.func: a term with a nonzero weight needs a function"):
        from_dict(EnvCfg, {"rewards": {"terms": {"torques": {"func": None}}}})
