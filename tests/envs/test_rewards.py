"""Reward terms on hand-made env states, computed by hand, and the manager's weighting and sums."""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass
from types import SimpleNamespace

import pytest
import torch

from legged_gait.envs.data import RobotData
from legged_gait.envs.mdp import rewards as R
from legged_gait.envs.mdp.gait import GaitClock
from legged_gait.envs.mdp.rewards import RewardCfg, RewardManager, RewardTermCfg, term_params
from legged_gait.envs.terrain.height import NUM_SCAN_POINTS
from legged_gait.utils.config import ConfigError, apply_overrides, from_dict

DT = 0.02


def terms(**weights: float) -> dict[str, RewardTermCfg]:
    """The task's term configs (parameters at their defaults) with the given weights; unknown names get a plain
    `RewardTermCfg` without a function (the manager must reject them)."""
    table = RewardCfg().term_dict()
    out = {}
    for name, w in weights.items():
        out[name] = table.get(name, RewardTermCfg())
        out[name].weight = w
    return out


def make_env(n: int = 2) -> SimpleNamespace:
    """A resting robot: zero velocities/commands, nominal height, trot clock, all in the common group."""
    gait = GaitClock(n)
    gait.set(None, "trot", freq=2.0, stance=0.5, height=0.3, phi1=0.0)
    data = RobotData.zeros(n, NUM_SCAN_POINTS)
    data.base_height[:] = 0.3
    return SimpleNamespace(
        num_envs=n, dt=DT, data=data, commands=torch.zeros(n, 3), gait=gait, is_common=torch.ones(n, dtype=torch.bool)
    )


def test_tracking_terms_by_hand():
    env = make_env()
    env.commands[:] = torch.tensor([1.0, 0.2, 0.5])
    env.data.base_lin_vel_b[0] = torch.tensor([1.0, 0.2, 0.7])  # z velocity is not tracked
    env.data.base_ang_vel_b[0] = torch.tensor([0.3, 0.1, 0.5])
    env.data.base_lin_vel_b[1] = torch.tensor(
        [0.7, 0.6, 0.0]
    )  # error (0.3, -0.4): norm 0.5 (paper: ||.||_2, not squared)
    env.data.base_ang_vel_b[1] = torch.tensor([0.0, 0.0, 0.2])  # error 0.3
    lin, ang = R.tracking_lin_vel(env), R.tracking_ang_vel(env)
    assert float(lin[0]) == 1.0 and float(ang[0]) == 1.0
    assert float(lin[1]) == pytest.approx(math.exp(-0.5 / 0.15), rel=1e-5)
    assert float(ang[1]) == pytest.approx(math.exp(-0.3 / 0.15), rel=1e-5)


def test_perfect_tracking_gives_exactly_scale_times_dt():
    env = make_env()
    env.commands[:] = torch.tensor([2.0, -0.3, 1.0])
    env.data.base_lin_vel_b[:, :2] = env.commands[:, :2]
    env.data.base_ang_vel_b[:, 2] = env.commands[:, 2]
    mgr = RewardManager(terms(tracking_lin_vel=1.0, tracking_ang_vel=0.5), DT)
    assert torch.equal(mgr.compute(env), torch.full((2,), 1.0 * DT + 0.5 * DT))


def test_regularisation_terms_by_hand():
    env = make_env()
    env.data.joint_torque[:] = 2.0  # 12 * 4
    env.data.joint_vel[:] = 1.0  # (1 / 0.02)^2 * 12
    env.data.action[:] = 0.5  # 12 * 0.25
    env.data.joint_pos[0, :4] = 0.1  # ||q_{t-1} - q_t||_2 = sqrt(4 * 0.01) = 0.2
    env.data.joint_pos[1, 0] = -0.3  # 0.3
    env.data.base_height[:] = torch.tensor([0.25, 0.3])
    env.gait.height_cmd[1] = 0.4
    # squared on purpose (legged_gym / walk-these-ways weights of squared norms)
    assert torch.allclose(R.torques(env), torch.full((2,), 48.0))
    assert torch.allclose(R.dof_acc(env), torch.full((2,), 30000.0))
    assert torch.allclose(R.action_rate(env), torch.full((2,), 3.0))
    # the paper's plain norms: a 10 cm height error costs 0.1, not 0.01
    assert torch.allclose(R.dof_pos_change(env), torch.tensor([0.2, 0.3]))
    assert torch.allclose(R.base_height(env), torch.tensor([0.05, 0.1]))


def test_collision_counts_bodies_above_threshold():
    env = make_env()
    env.data.contact_force_w[0, 0] = torch.tensor([0.0, 0.0, 5.0])  # trunk
    env.data.contact_force_w[0, 4] = torch.tensor([3.0, 4.0, 0.0])  # a calf, 5 N sideways
    env.data.contact_force_w[0, 5] = torch.tensor([0.0, 0.0, 0.05])  # below 0.1 N
    env.data.contact_force_w[1, :] = torch.tensor([0.0, 0.2, 0.0])  # all 9 bodies
    torch.testing.assert_close(R.collision(env), torch.tensor([2.0, 9.0]))


def test_gait_contact_standing_robot_in_stance_is_zero():
    env = make_env()
    env.gait.set(None, "standing")
    env.data.foot_force_w[..., 2] = 32.0  # a 13 kg robot on four feet
    assert torch.equal(R.gait_contact(env), torch.zeros(2))


def test_gait_contact_loaded_swing_foot_and_slipping_stance_foot():
    env = make_env()
    env.gait.set(None, "trot", stance=0.5, phi1=0.75)  # FL, RR mid-swing; FR, RL mid-stance
    c = env.gait.contact_des()
    assert float(c[0, 0]) < 1e-3 and float(c[0, 1]) > 0.999
    env.data.foot_force_w[0, 0] = torch.tensor([0.0, 0.0, 100.0])  # swinging FL carries 100 N
    env.data.foot_vel_w[1, 1] = torch.tensor([1.0, 0.5, 0.7])  # standing FR slides; z ignored
    r = R.gait_contact(env)
    expected0 = -(1 - float(c[0, 0])) * (1 - math.exp(-100.0 / 50.0))  # ||f|| / 50
    expected1 = -float(c[1, 1]) * (1 - math.exp(-math.sqrt(1.25) / 1.25))  # ||v_xy|| / 1.25
    assert float(r[0]) == pytest.approx(expected0, rel=1e-4)
    assert float(r[0]) == pytest.approx(-(1 - math.exp(-2.0)), abs=1e-3)
    assert float(r[1]) == pytest.approx(expected1, rel=1e-4)


def test_gait_contact_is_zeroed_for_adaptive_group():
    env = make_env()
    env.gait.set(None, "trot", phi1=0.75)
    env.data.foot_force_w[:, 0, 2] = 100.0
    env.is_common = torch.tensor([True, False])
    mgr = RewardManager(terms(gait_contact=1.0), DT)
    total = mgr.compute(env)
    assert float(total[1]) == 0.0
    assert float(total[0]) == pytest.approx(float(R.gait_contact(env)[0]) * DT, rel=1e-6)
    assert float(mgr.raw["gait_contact"][1]) < -0.8  # the raw term exists, only the weight is masked


def test_dt_scaling_and_total_is_sum_of_terms():
    env = make_env()
    env.data.joint_torque[:] = 1.0
    env.data.action[:] = 0.1
    env.commands[:, 0] = 0.5
    scales = terms(tracking_lin_vel=1.0, torques=-1e-4, action_rate=-0.1)
    a = RewardManager(scales, 0.02).compute(env)
    b = RewardManager(scales, 0.01).compute(env)
    torch.testing.assert_close(a, 2 * b)
    by_hand = (math.exp(-0.5 / 0.15) * 1.0 - 12 * 1e-4 - 0.1 * 12 * 0.01) * 0.02
    torch.testing.assert_close(a, torch.full((2,), by_hand))


def test_manager_skips_zero_scales_and_rejects_unknown_terms():
    mgr = RewardManager(terms(torques=-1e-4, collision=0.0), DT)
    assert mgr.term_names == ["torques"]
    with pytest.raises(ConfigError, match=r"jump\.func"):
        RewardManager(terms(jump=1.0), DT)

    @dataclass
    class Misspelt(RewardTermCfg):
        sigmaa: float = 1.0  # the function's parameter is "sigma"

    with pytest.raises(ConfigError, match="sigmaa"):
        RewardManager({"tracking_lin_vel": Misspelt(func=R.tracking_lin_vel, weight=1.0)}, DT)


def test_episode_sums_and_reset():
    env = make_env(3)
    env.data.joint_torque[:] = torch.tensor([1.0, 2.0, 3.0]).view(3, 1)
    mgr = RewardManager(terms(torques=-1e-4), DT, num_envs=3)
    for _ in range(3):
        mgr.compute(env)
    per_step = -1e-4 * DT * 12 * torch.tensor([1.0, 4.0, 9.0])
    torch.testing.assert_close(mgr.episode_sums["torques"], 3 * per_step)
    log = mgr.reset_where(torch.tensor([True, False, True]))
    assert isinstance(log["Episode_Reward/torques"], torch.Tensor) and log["Episode_Reward/torques"].dim() == 0
    torch.testing.assert_close(log["Episode_Reward/torques"], (3 * per_step[[0, 2]]).mean())
    torch.testing.assert_close(mgr.episode_sums["torques"], torch.tensor([0.0, 3 * float(per_step[1]), 0.0]))
    empty = mgr.reset_where(torch.zeros(3, dtype=torch.bool))  # no episode ended: mean 0, sums untouched
    assert float(empty["Episode_Reward/torques"]) == 0.0
    torch.testing.assert_close(mgr.episode_sums["torques"], torch.tensor([0.0, 3 * float(per_step[1]), 0.0]))


def test_default_cfg_has_paper_weights_and_runs():
    cfg = RewardCfg()
    assert cfg.weights() == {
        "tracking_lin_vel": 1.0,
        "tracking_ang_vel": 0.5,
        "torques": -1e-4,
        "dof_acc": -2.5e-7,
        "dof_pos_change": -0.1,
        "action_rate": 0.0,
        "base_height": -1.0,
        "collision": -0.1,
        "gait_contact": 1.0,
    }
    env = make_env()
    mgr = RewardManager.from_cfg(cfg, DT)
    total = mgr.compute(env)
    assert len(mgr.term_names) == 8
    # resting robot with zero command, trot clock at phi1 = 0 with no foot forces: only r^g is nonzero
    torch.testing.assert_close(total, torch.full((2,), 1.5 * DT))


def test_cfg_overrides_merge_and_validate():
    cfg = apply_overrides(RewardCfg(), ["terms.torques.weight=-2.0e-4"])  # YAML 1.1 reads "-2e-4" as a string
    assert cfg.terms.torques.weight == -2e-4 and cfg.terms.gait_contact.weight == 1.0
    cfg = apply_overrides(cfg, ["terms.tracking_lin_vel.sigma=0.25"])  # a parameter next to its weight
    assert cfg.terms.tracking_lin_vel.sigma == 0.25 and cfg.terms.tracking_ang_vel.sigma == 0.15
    assert cfg.terms.tracking_lin_vel.weight == 1.0  # the rest of the term is kept
    with pytest.raises(ConfigError, match="unknown key"):
        apply_overrides(RewardCfg(), ["terms.jump.weight=1.0"])
    with pytest.raises(ConfigError, match=r"terms\.collision\.threshold"):
        apply_overrides(RewardCfg(), ["terms.collision.threshold=-1"])
    with pytest.raises(ConfigError, match="unknown key"):
        apply_overrides(RewardCfg(), ["terms.torques.sigma=1"])  # torques has no parameter


def test_every_term_config_matches_its_function():
    """Each term config's parameters are its function's keyword arguments, with the same defaults."""
    for name, term in RewardCfg().term_dict().items():
        fn = term.func
        assert fn is not None and fn.__name__ == name, name  # the paper's terms: the function of the same name
        sig = inspect.signature(fn).parameters
        for key, value in term_params(term).items():
            assert key in sig, (name, key)
            assert sig[key].default == value, (name, key)
    assert {n for n, t in RewardCfg().term_dict().items() if t.common_only} == {"gait_contact"}


def test_positive_exp_total_by_hand_and_never_negative():
    """walk-these-ways' total: r = r_+ exp(r_- / 0.02); the paper's sum would be negative here."""
    env = make_env()
    env.commands[:, 0] = 0.5  # robot at rest: lin tracking exp(-0.5 / 0.15)
    env.data.base_height[:] = torch.tensor([0.2, 0.3])  # 0.1 m error on env 0
    scales = terms(tracking_lin_vel=1.0, base_height=-1.0)
    pos = math.exp(-0.5 / 0.15) * DT
    neg = -0.1 * DT
    r = RewardManager(scales, DT, total="positive_exp", sigma_neg=0.02).compute(env)
    torch.testing.assert_close(r, torch.tensor([pos * math.exp(neg / 0.02), pos]))
    r_sum = RewardManager(scales, DT, total="sum").compute(env)
    assert float(r_sum[0]) < 0.0 < float(r[0])
    r_clip = RewardManager(scales, DT, total="clip_positive").compute(env)
    assert float(r_clip[0]) == 0.0
    with pytest.raises(ConfigError, match="total"):
        RewardManager(scales, DT, total="product")


def test_tracking_kernel_can_be_squared():
    env = make_env()
    env.commands[:, 0] = 0.5  # at rest: error 0.5 m/s
    assert float(R.tracking_lin_vel(env, squared=True)[0]) == pytest.approx(math.exp(-0.25 / 0.15), rel=1e-5)
    assert float(R.tracking_lin_vel(env)[0]) == pytest.approx(math.exp(-0.5 / 0.15), rel=1e-5)
    cfg = apply_overrides(RewardCfg(), ["terms.tracking_lin_vel.squared=true"])
    assert term_params(cfg.terms.tracking_lin_vel) == {
        "sigma": 0.15,
        "squared": True,
        "start_sigma": 0.0,
        "anneal_steps": (0, 0),
    }


def test_legacy_flat_reward_layout_is_read_into_terms():
    """Runs written before the per-term configs (their env.yaml) load with a DeprecationWarning, same values."""
    legacy = {
        "scales": {"torques": -2e-4, "gait_contact": 0.0},
        "tracking_sigma": 0.25,
        "tracking_squared": True,
        "collision_threshold": 0.5,
        "common_only": [],
        "total": "sum",
    }
    with pytest.warns(DeprecationWarning, match=r"rewards\.terms"):
        cfg = from_dict(RewardCfg, legacy, prefix="rewards")
    t = cfg.terms
    assert t.torques.weight == -2e-4 and t.gait_contact.weight == 0.0 and t.tracking_lin_vel.weight == 1.0
    assert t.tracking_lin_vel.sigma == t.tracking_ang_vel.sigma == 0.25 and t.tracking_ang_vel.squared
    assert t.collision.threshold == 0.5 and not t.gait_contact.common_only and cfg.total == "sum"


def test_kernel_curriculum_blends_from_the_squared_to_the_paper_kernel():
    """start_sigma / anneal_steps: the squared kernel exp(-e^2 / 0.25) before the first step of the schedule, the
    paper's exp(-|e| / 0.15) after the last, linear in between (the env's step counter)."""
    env = make_env(3)
    env.commands[:, 0] = 0.4  # a 0.4 m/s command, the robot stands: e = 0.4 m/s
    squared, paper = math.exp(-0.16 / 0.25), math.exp(-0.4 / 0.15)
    for step, w in [(0, 0.0), (100, 0.0), (150, 0.5), (200, 1.0), (10_000, 1.0)]:
        env.common_step_counter = torch.tensor(step)
        r = R.tracking_lin_vel(env, sigma=0.15, squared=False, start_sigma=0.25, anneal_steps=(100, 200))
        assert float(r[0]) == pytest.approx((1 - w) * squared + w * paper, rel=1e-5), step
    # standing under 0.4 m/s keeps 53 % of the squared kernel's reward and 7 % of the paper's (issue 21)
    assert squared == pytest.approx(0.527, abs=1e-3) and paper == pytest.approx(0.069, abs=1e-3)
    assert float(R.kernel_blend(torch.tensor(150), (100, 200))) == pytest.approx(0.5)
    # no curriculum (start_sigma 0): the kernel alone, and the step counter is not needed
    plain = make_env(1)
    plain.commands[:, 0] = 0.4
    assert float(R.tracking_lin_vel(plain)[0]) == pytest.approx(paper, rel=1e-5)


def test_go1_gaits_reaches_the_paper_kernel_by_a_curriculum():
    from legged_gait.envs.config import EnvCfg
    from legged_gait.tasks import task_configs
    from legged_gait.tasks.go1.go1_gaits import KERNEL_ANNEAL_STEPS

    paper, (task, _) = EnvCfg(), task_configs("go1_gaits")
    for name in ("tracking_lin_vel", "tracking_ang_vel"):
        p, t = getattr(paper.rewards.terms, name), getattr(task.rewards.terms, name)
        assert (t.sigma, t.squared) == (p.sigma, p.squared) == (0.15, False)  # the objective is the paper's
        assert t.start_sigma == 0.25 and tuple(t.anneal_steps) == KERNEL_ANNEAL_STEPS
    # the curricula judge velocity errors: the task keeps the defaults, whatever the kernel
    assert task.commands.lin_error_threshold == paper.commands.lin_error_threshold == 0.24


def test_the_penalty_side_comes_from_the_term_config():
    """A new positive-weight cost (values <= 0) declares ``values="nonpositive"`` in its config and lands in r_-;
    no hand-kept list of signed terms."""
    assert not hasattr(R, "SIGNED_TERMS")

    def toy_cost(env) -> torch.Tensor:  # a cost written as a reward: <= 0, weight +1
        return -torch.ones(env.num_envs)

    env = make_env()
    env.commands[:, 0] = 0.0  # perfect tracking: r_+ = 1 x dt
    cost = {"toy_cost": RewardTermCfg(func=toy_cost, weight=1.0, values="nonpositive")}
    mgr = RewardManager({**terms(tracking_lin_vel=1.0), **cost}, DT, total="positive_exp", sigma_neg=0.02)
    assert mgr.penalties == {"toy_cost"}
    total = mgr.compute(env)
    torch.testing.assert_close(total, torch.full((2,), DT * math.exp(-DT / 0.02)))
    # the same function declared as a reward (the default) would be added to r_+
    plain = RewardManager(
        {**terms(tracking_lin_vel=1.0), "toy_cost": RewardTermCfg(func=toy_cost, weight=1.0)}, DT, total="positive_exp"
    )
    assert plain.penalties == set()
    assert RewardTermCfg(weight=-0.1).is_penalty() and not RewardTermCfg(weight=-0.1, values="nonpositive").is_penalty()
    assert RewardCfg().terms.gait_contact.is_penalty()  # r^c: weight +1, values in [-4, 0]
    assert "values" not in term_params(RewardCfg().terms.gait_contact)


@pytest.mark.parametrize("term", ["tracking_lin_vel", "tracking_ang_vel", "gait_contact"])
def test_a_term_set_to_weight_zero_leaves_the_env_running(term):
    """``--set env.rewards.terms.<term>.weight=0`` drops the term from the manager (and from ``raw``); the env's
    curricula and logs read the velocity errors and the contact term without it."""
    from legged_gait.tasks import make_env as make_task_env

    env = make_task_env("go1_gaits_flat", num_envs=4, device="cpu", overrides=[f"env.rewards.terms.{term}.weight=0"])
    env.reset()
    for _ in range(3):
        _, rew, _, _ = env.step(torch.zeros(4, 12))
    assert term not in env.reward_manager.raw and torch.isfinite(rew).all()
