"""GaitEnv on the CPU: observation groups and their content, terminations, masked resets, terminal CAMP state."""

import math

import pytest
import torch

from legged_gait.envs.spec import OBSERVATION_DIMS
from legged_gait.robots import go1
from legged_gait.sim.scene import load_robot_spec
from legged_gait.tasks import get_task, list_tasks, make_env, task_configs
from legged_gait.utils.config import ConfigError
from legged_gait.utils.math import quat_to_mat, yaw_from_quat

# the paper's dims, written out here on purpose (the spec module must agree with the paper, not with itself)
PAPER_DIMS = {
    "proprio": 42,
    "proprio_history": 5 * 42,
    "command": 3,
    "gait": 8,
    "privileged": 21,
    "height_scan": 187,
    "group": 1,
    "camp_state": 30,
    "camp_cond": 5,
    "base_lin_vel": 3,
}


def test_registry_lists_tasks_and_rejects_unknown():
    assert {"go1_gaits", "go1_gaits_flat"} <= set(list_tasks())
    with pytest.raises(ConfigError, match="go1_gaits"):
        get_task("go1_trot")
    with pytest.raises(ConfigError, match="unknown key"):
        task_configs("go1_gaits", overrides=["env.terrain.num_rowz=3"])
    with pytest.raises(ConfigError, match="mesh_type"):
        task_configs("go1_gaits", overrides=["env.terrain.mesh_type=trimesh"])
    env_cfg, train_cfg = task_configs("go1_gaits", overrides=["env.rewards.terms.torques.weight=-2e-4", "seed=7"])
    assert env_cfg.rewards.terms.torques.weight == pytest.approx(-2e-4) and train_cfg.seed == 7


def test_observation_groups_have_the_papers_dims(flat_env):
    obs = flat_env.get_observations()
    assert {k: v.shape[-1] for k, v in obs.items()} == PAPER_DIMS == OBSERVATION_DIMS
    assert obs.batch_size == torch.Size([8])
    group = obs["group"][:, 0]
    assert torch.equal(group, torch.tensor([0.0] * 4 + [1.0] * 4))  # half common, half adaptive


def test_observation_content_on_a_hand_made_state(flat_env):
    env = flat_env
    n = env.num_envs
    pitch = 0.3
    q = env.home_qpos.expand(n, -1).clone()
    q[:, 3:7] = torch.tensor([math.cos(pitch / 2), 0.0, math.sin(pitch / 2), 0.0])
    q[:, 7:] = torch.tensor(go1.NOMINAL_JOINT_POS, dtype=torch.float32) + 0.1
    v = torch.zeros(n, env.mjm.nv)
    v[:, :3] = torch.tensor([1.0, 0.0, 0.0])  # world-frame linear velocity
    v[:, 3:6] = torch.tensor([0.0, 0.0, 0.5])  # body-frame angular velocity
    v[:, 6:] = 2.0
    env.sim.qpos.copy_(q)
    env.sim.qvel.copy_(v)
    env._refresh_state()
    env._compute_observations(reset_mask=torch.ones(n, dtype=torch.bool))
    obs = env.get_observations()
    rot = quat_to_mat(q[0, 3:7])
    g_body = rot.T @ torch.tensor([0.0, 0.0, -1.0])
    torch.testing.assert_close(obs["proprio"][0, 0:3], g_body)
    assert obs["proprio"][0, 0].item() == pytest.approx(math.sin(pitch), abs=1e-5)
    torch.testing.assert_close(obs["proprio"][:, 3:6], v[:, 3:6])
    torch.testing.assert_close(obs["proprio"][:, 6:18], torch.full((n, 12), 0.1), atol=1e-5, rtol=0)
    torch.testing.assert_close(obs["proprio"][:, 18:30], torch.full((n, 12), 2.0))
    torch.testing.assert_close(obs["proprio"][:, 30:42], env.data.action)
    lin_body = rot.T @ torch.tensor([1.0, 0.0, 0.0])
    torch.testing.assert_close(obs["base_lin_vel"][0], lin_body)
    torch.testing.assert_close(obs["privileged"][0, :3], lin_body)
    camp = obs["camp_state"][0]
    torch.testing.assert_close(camp[:12], q[0, 7:])
    torch.testing.assert_close(camp[24:27], lin_body)
    torch.testing.assert_close(camp[27:30], v[0, 3:6])
    # a fresh history repeats the current observation 5 times, oldest first
    torch.testing.assert_close(obs["proprio_history"].view(n, 5, 42)[:, -1], obs["proprio"])
    torch.testing.assert_close(obs["proprio_history"].view(n, 5, 42)[:, 0], obs["proprio"])
    torch.testing.assert_close(obs["gait"], env.gait.gait_obs())
    torch.testing.assert_close(obs["camp_cond"], env.gait.camp_cond())
    # privileged external force and its point come from the randomizer
    # the force is drawn in the world frame and observed in the base frame: R^T f
    f_b = torch.einsum("nji,nj->ni", env.data.base_rot_w, env.randomizer.ext_force)
    torch.testing.assert_close(obs["privileged"][:, 15:18], f_b)
    torch.testing.assert_close(obs["privileged"][:, 18:21], env.randomizer.ext_point)


def test_history_shifts_oldest_first(flat_env):
    env = flat_env
    before = env.get_observations()["proprio_history"].view(env.num_envs, 5, 42).clone()
    obs, *_ = env.step(torch.zeros(env.num_envs, 12))
    hist = obs["proprio_history"].view(env.num_envs, 5, 42)
    done_free = ~env.extras["time_outs"]
    torch.testing.assert_close(hist[done_free, :4], before[done_free, 1:])
    torch.testing.assert_close(hist[:, 4], obs["proprio"])


def test_upside_down_robot_terminates_and_reports_terminal_camp_state(flat_env):
    env = flat_env
    n = env.num_envs
    q = env.home_qpos.expand(n, -1).clone()
    q[:, :2] = env.data.base_pos_w[:, :2]
    q[0, 2] = 0.055  # trunk box (half height 0.057) pressed onto the floor
    q[0, 3:7] = torch.tensor([0.0, 1.0, 0.0, 0.0])  # rolled by pi: trunk on the ground
    env.sim.qpos.copy_(q)
    env.sim.qvel.zero_()
    env.episode_length_buf[:] = 10
    obs, rew, dones, extras = env.step(torch.zeros(n, 12))
    assert dones[0] and not extras["time_outs"][0]
    assert torch.isfinite(rew).all()
    # the terminal state is the state before the reset, the observation is after it
    term = extras["camp_terminal_state"]
    assert not torch.allclose(term[0], obs["camp_state"][0])
    not_done = ~dones
    torch.testing.assert_close(term[not_done], obs["camp_state"][not_done])
    assert env.episode_length_buf[0] == 0 and env.data.base_pos_w[0, 2] > 0.25


def test_overflowed_world_is_reset(flat_env):
    env = flat_env
    env.sim.overflow[1] = 1  # NEFC: the world lost constraint rows
    _, _, dones, extras = env.step(torch.zeros(env.num_envs, 12))
    assert dones[1] and extras["overflowed"][1]
    assert env.sim.overflow[1] == 0


def test_time_out_after_episode_length():
    env = make_env("go1_gaits_flat", num_envs=4, device="cpu", overrides=["termination.episode_length_s=0.1"])
    assert env.max_episode_length == 5
    for _ in range(5):
        _, _, dones, extras = env.step(torch.zeros(4, 12))
    assert extras["time_outs"].all() and dones.all()
    assert (env.episode_length_buf == 0).all()


def test_domain_randomization_writes_per_world_fields(flat_env):
    env = flat_env
    fr = env.sim.model_fields["geom_friction"][:, env.randomizer.feet, 0]
    lo, hi = env.cfg.domain_rand.friction_range
    assert ((fr >= lo) & (fr <= hi)).all() and fr[:, 0].std() > 0
    kp = env.sim.model_fields["actuator_gainprm"][:, :, 0]
    assert torch.allclose(kp, -env.sim.model_fields["actuator_biasprm"][:, :, 1])
    assert ((kp >= go1.KP * 0.9 - 1e-4) & (kp <= go1.KP * 1.1 + 1e-4)).all()


def test_terrain_env_runs_two_seconds_without_nans(terrain_env):
    env = terrain_env
    gen = torch.Generator().manual_seed(0)
    for _ in range(100):  # 2 s at 50 Hz
        obs, rew, dones, extras = env.step(0.3 * torch.randn(env.num_envs, 12, generator=gen))
        assert torch.isfinite(rew).all()
        for k, v in obs.items():
            assert torch.isfinite(v).all(), k
    assert not extras["overflowed"].any()
    log = extras["log"]
    assert "Episode_Reward/tracking_lin_vel" in log and "Curriculum/terrain_level_mean" in log
    # adaptive envs stand on their terrain tiles, common envs on the flat area
    adaptive = ~env.is_common
    assert (env.env_origins[adaptive, 0] < env.terrain_episodes.flat_origins[:, 0].min()).all() or (
        env.env_origins[adaptive, 1] != env.env_origins[~adaptive][0, 1]
    ).any()


def test_heading_commands_steer_the_terrain_group(terrain_env):
    """Issue 21: the adaptive group on the terrain curriculum follows heading commands (omega_z^cmd from the heading
    error, every step), so its episodes cross terrain; the common group keeps its sampled yaw rates."""
    env = terrain_env
    sampler, adaptive = env.command_sampler, ~env.is_common
    assert bool(sampler.heading_mode[adaptive].all()) and not bool(sampler.heading_mode[env.is_common].any())
    wz_before = env.commands[:, 2].clone()
    env.step(torch.zeros(env.num_envs, 12))
    yaw = yaw_from_quat(env.data.base_quat_w)
    err = torch.remainder(sampler.heading - yaw + math.pi, 2 * math.pi) - math.pi
    expected = (sampler.cfg.heading_stiffness * err).clamp(*sampler.cfg.adaptive_wz)
    kept = env.episode_length_buf > 0  # worlds not reset by this step (a reset samples a new command)
    torch.testing.assert_close(env.commands[adaptive & kept, 2], expected[adaptive & kept])
    torch.testing.assert_close(env.commands[env.is_common & kept, 2], wz_before[env.is_common & kept])


def test_step_counter_drives_the_kernel_curriculum_and_is_checkpointed(flat_env):
    env = flat_env
    before = int(env.common_step_counter)
    env.step(torch.zeros(env.num_envs, 12))
    assert int(env.common_step_counter) == before + 1
    state = env.state_dict()
    assert int(state["common_step_counter"]) == before + 1
    env.common_step_counter.fill_(0)
    env.load_state_dict(state)
    assert int(env.common_step_counter) == before + 1
    old = {k: v for k, v in state.items() if k != "common_step_counter"}  # a checkpoint of before 2026-12-17
    env.load_state_dict(old)
    assert int(env.common_step_counter) == before + 1  # kept


def test_critic_height_scan_is_clean_by_default():
    """Issue 21: the height scan is the (privileged) critic's alone: no observation noise on it by default, while
    the actor's proprioception stays noisy."""
    env = make_env("go1_gaits", num_envs=4, device="cpu", overrides=["terrain.num_rows=2"])
    assert env.cfg.noise.enabled and env.cfg.noise.height_scan == 0.0
    obs = env.step(torch.zeros(4, 12))[0]
    torch.testing.assert_close(obs["height_scan"], env.data.height_scan)
    assert not torch.allclose(obs["proprio"][:, 3:6], env.data.base_ang_vel_b)  # noisy gyro


def test_fixed_foot_friction_while_randomization_is_off():
    """Issue 21: the foot geoms have priority 1 in go1.xml, so MuJoCo uses the foot's friction for every foot
    contact; evaluation sets it with domain_rand.fixed_foot_friction (the robust test: 1.0), else the model's 0.8."""
    from legged_gait.envs.config import EnvCfg, play_variant

    model = load_robot_spec().compile()
    assert [int(model.geom_priority[model.geom(g).id]) for g in go1.FOOT_NAMES] == [1] * 4
    assert [float(model.geom_friction[model.geom(g).id, 0]) for g in go1.FOOT_NAMES] == pytest.approx([0.8] * 4)
    for fixed, expected in ((None, 0.8), (1.0, 1.0)):
        cfg = play_variant(EnvCfg(num_envs=2))
        cfg.terrain.mesh_type = "plane"
        cfg.domain_rand.fixed_foot_friction = fixed
        env = make_env("go1_gaits_flat", env_cfg=cfg, device="cpu")
        fr = env.sim.model_fields["geom_friction"][:, env.randomizer.feet, 0]
        torch.testing.assert_close(fr, torch.full_like(fr, expected))
