"""Issue 12: the MDP defects that would stop learning, each pinned by a behaviour test.

Action range, survival vs falling, the Go1's damping, where the common group walks, resuming episode state and
the learning diagnostics. (Reward norms: tests/envs/test_rewards.py; terrain curriculum both ways:
tests/envs/test_curriculum.py; equal fifths of terrain types: tests/envs/test_terrain.py.)
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import torch

from legged_gait.envs.config import EnvCfg
from legged_gait.motion.dataset import load_camp_dataset
from legged_gait.motion.kinematics import HIPS, leg_ik, static_joint_torques
from legged_gait.robots import go1
from legged_gait.sim.scene import go1_on_floor
from legged_gait.tasks import make_env


def _stance_targets(height: float) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles with every foot under its hip at trunk height ``height`` [m], and the PD targets that hold
    them statically under the robot's weight (target = q + tau / Kp, tau = -J^T f with f = m g / 4 per foot)."""
    q = np.concatenate(
        [
            leg_ik(
                HIPS[leg] + np.array([0.0, go1.LEG_SIDE[leg] * go1.THIGH_OFFSET_Y, -(height - go1.FOOT_RADIUS)]), leg
            )[0]
            for leg in range(4)
        ]
    )
    mass = float(go1_on_floor().body_subtreemass[1])
    tau = static_joint_torques(q, np.array([1.0, 0.0, 0.0, 0.0]), np.tile([0.0, 0.0, mass * 9.81 / 4], (4, 1)))
    return q, q + tau / go1.KP


def test_camp_clips_need_no_action_beyond_one():
    """The CAMP clips lie inside the tanh range (|a| < 1) of the action band: the simulated Go1 recorded them under
    PD targets with |a| <= 1 (``legged_gait.motion.tracking``, tests/motion/test_tracking.py), so only where the
    dynamics overshoot a target does a joint angle leave the band (4.9e-5 of the committed samples, |a| = 1.26 at
    most)."""
    data = load_camp_dataset()
    q = data["states"][..., :12]
    a = np.abs(q - go1.NOMINAL_JOINT_POS) / go1.ACTION_SCALE
    assert (a > 1.0).mean() < 1e-4, f"{(a > 1.0).mean():.1e} of the joint angles outside |a| < 1"
    assert a.max() < 1.5, f"max |a| = {a.max():.2f} at joint {a.max(axis=(0, 1)).argmax()}"


@pytest.mark.parametrize("height", [0.1, 0.4])
def test_static_stance_at_the_commanded_height_extremes_is_reachable(height):
    """h_b^cmd in [0.1, 0.4] m: the PD targets of a static stance at both ends lie within |a| <= 1 (the old
    +-0.25 rad range topped out near 0.32 m)."""
    _, target = _stance_targets(height)
    a = (target - go1.NOMINAL_JOINT_POS) / go1.ACTION_SCALE
    assert np.abs(a).max() <= 1.0
    old = (target - go1.NOMINAL_JOINT_POS) / 0.25
    assert np.abs(old).max() > 1.0  # what the old action scale could not reach


def test_crouched_stance_holds_in_mujoco():
    """The 0.1 m stance from those targets settles at 0.1 m in MuJoCo (Kp 20, Kd 0.5, Go1 model)."""
    q, target = _stance_targets(0.1)
    m = go1_on_floor()
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    d.qpos[2], d.qpos[7:], d.ctrl[:] = 0.105, q, target
    for _ in range(int(2.0 / m.opt.timestep)):
        mujoco.mj_step(m, d)
    assert abs(d.qpos[2] - 0.1) < 0.015 and np.abs(d.qvel).max() < 0.05


def test_go1_has_no_double_damping():
    """The actuators' kv 0.5 is the paper's Kd; the joints add no damping on top."""
    m = go1_on_floor()
    assert np.all(m.dof_damping[6:] == 0.0)
    np.testing.assert_allclose(m.actuator_biasprm[:, 2], -go1.KD)
    np.testing.assert_allclose(m.actuator_gainprm[:, 0], go1.KP)


def _standing_env(total: str, n: int = 2):
    cfg_overrides = [
        "terrain.mesh_type=plane",
        "terrain_curriculum.enabled=false",
        "domain_rand.enabled=false",
        "noise.enabled=false",
        "init.joint_pos_noise=0.0",
        "init.base_vel_noise=0.0",
        "gait.standing_prob=1.0",
        "commands.resample_time_s=100.0",
        f"rewards.total={total}",
        "common_fraction=0.5",
    ]
    return make_env("go1_gaits_flat", num_envs=n, device="cpu", overrides=cfg_overrides)


def _rollouts(env, command: float, fall_step: int, steps: int, noise: float = 0.0) -> tuple[float, float]:
    """(return of world 0 standing for ``steps``, return of world 1 falling at ``fall_step``); actions are
    Gaussian noise of std ``noise`` around zero (0.25 = the policy's initial std)."""
    env.set_commands(torch.tensor([command, 0.0, 0.0]))
    gen = torch.Generator().manual_seed(0)
    ret = torch.zeros(env.num_envs)
    alive = torch.ones(env.num_envs, dtype=torch.bool)
    for t in range(steps):
        actions = noise * torch.randn(env.num_envs, 12, generator=gen)
        if t == fall_step:  # world 1 collapses: trunk put on the ground
            env.sim.qpos[1, 2] = 0.03
        _, r, done, _ = env.step(actions)
        ret += torch.where(alive, r, torch.zeros_like(r))
        alive &= ~done
        assert bool(alive[0]) or t == steps - 1, "the standing robot must survive (until its time-out)"
    return float(ret[0]), float(ret[1])


@pytest.mark.parametrize("command, noise", [(0.0, 0.0), (1.0, 0.0), (1.0, 0.25)])
def test_falling_does_not_pay(command, noise):
    """A robot that falls at 1 s earns less than one that stands still for 20 s: with the command tracked,
    with an untracked 1 m/s command, and with the policy's initial action noise (every per-step total is >= 0,
    so no early end can pay)."""
    steps = int(20.0 / 0.02)
    env = _standing_env("positive_exp")
    stand, fall = _rollouts(env, command=command, fall_step=50, steps=steps, noise=noise)
    assert stand > fall >= 0.0


def test_common_group_cannot_reach_the_terrain_grid():
    """Common robots spawn farther from the terrain than they can walk in one episode at the top speed."""
    cfg = EnvCfg()
    from legged_gait.envs.terrain import generate_terrain

    cfg.terrain.num_rows = 2
    t = generate_terrain(cfg.terrain)
    reach = max(abs(v) for v in cfg.commands.vx_limits) * cfg.termination.episode_length_s
    lo = t.height_map_origin
    hi = lo + np.array(t.height_map.shape) * t.height_map_resolution
    for x, y, _ in t.flat_origins:
        dx = max(lo[0] - x, 0.0, x - hi[0])
        dy = max(lo[1] - y, 0.0, y - hi[1])
        assert np.hypot(dx, dy) > reach


def test_resume_restores_the_episodes_in_flight():
    """Commands, origins, spawn points and episode lengths come back with the env's state dict."""
    a = make_env("go1_gaits_flat", num_envs=4, device="cpu")
    for _ in range(3):
        a.step(torch.zeros(4, 12))
    a.commands[:] = torch.tensor([1.5, -0.2, 0.3])
    state = a.state_dict()
    b = make_env("go1_gaits_flat", num_envs=4, device="cpu", overrides=["seed=7"])
    b.load_state_dict(state)
    for name in ("commands", "env_origins", "episode_length_buf"):
        torch.testing.assert_close(getattr(b, name), getattr(a, name))
    for name in ("spawn_xy", "cmd_disp_w"):  # the terrain curriculum's episode state
        torch.testing.assert_close(getattr(b.terrain_episodes, name), getattr(a.terrain_episodes, name))
    torch.testing.assert_close(b.get_observations()["command"], a.commands)
    c = make_env("go1_gaits_flat", num_envs=2, device="cpu")  # another env count: episodes start afresh
    c.load_state_dict(
        {
            **state,
            "terrain_curriculum": c.terrain_curriculum.state_dict(),
            "command_sampler": c.command_sampler.state_dict(),
            "gait": c.gait.state_dict(),
        }
    )
    assert not torch.equal(c.commands, a.commands[:2])


def test_learning_diagnostics_are_logged_per_gait():
    """Episode length, terminations by cause, tracking and contact match per gait, curriculum extents."""
    env = make_env("go1_gaits_flat", num_envs=8, device="cpu", overrides=["termination.episode_length_s=0.1"])
    log = {}
    for _ in range(6):  # 5 steps per episode: every env finishes at least once
        log = env.step(torch.zeros(8, 12))[3]["log"]
    for gait in ("walk", "trot", "pace", "pronk", "bound", "standing", "adaptive"):
        assert f"Gait_Length_s/{gait}" in log and f"Termination_time_out/{gait}" in log
        assert f"Gait_LinVelError/{gait}" in log
    for cause in ("trunk_contact", "fell", "physics", "time_out"):
        assert f"Episode/termination_{cause}" in log
    assert "Gait_Contact/trot" in log and "Curriculum/trot/max_vx" in log
    assert float(log["Episode/termination_time_out"]) > 0.5  # every episode hit the 0.1 s limit


def test_observations_are_not_overwritten_by_the_next_step():
    """rsl-rl stores the observations of step t (with the action and its log-prob) only after step t+1 has run;
    no observation group may alias a buffer that the next step updates in place (the history used to be a view
    of the history buffer, so PPO recomputed log-probs on the next step's history and its KL never settled)."""
    env = make_env("go1_gaits_flat", num_envs=4, device="cpu", overrides=["noise.enabled=false"])
    obs = env.step(torch.zeros(4, 12))[0]
    kept = {k: v.clone() for k, v in obs.items()}
    env.step(0.5 * torch.ones(4, 12))
    for k, v in kept.items():
        torch.testing.assert_close(obs[k], v, msg=f"observation group {k!r} changed under the next step")
