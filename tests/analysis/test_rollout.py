"""Evaluation plumbing on a real (CPU) env: the GaitEnv.set_groups hook, per-world specs given at construction,
batched actors, latent injection and slerp."""

import math

import pytest
import torch

from legged_gait.algo.policy_io import build_actor, load_actor, run_train_cfg
from legged_gait.analysis.rollout import (
    BatchedPolicy,
    WorldSpec,
    encode_gait,
    eval_env,
    eval_env_cfg,
    generate_latent,
    low_level_actions,
    slerp,
)
from legged_gait.envs.terrain.generator import make_test_terrain
from legged_gait.envs.worlds import WorldCfg
from legged_gait.gaits import GAITS, gait_vector

MIXED_SPECS = [
    WorldSpec(gait="walk", freq=4.0, command=(1.0, 0.0, 0.0)),
    WorldSpec(gait=None, command=(2.0, 0.0, 0.0)),
    WorldSpec(gait="bound", freq=3.0, height=0.25, command=(0.5, 0.1, 0.2)),
    WorldSpec(gait="standing", height=0.1),
]


@pytest.fixture(scope="module")
def mixed_env(random_checkpoint):
    """4 worlds built with MIXED_SPECS in their config: walk 4 Hz, adaptive, bound 3 Hz, standing."""
    env, _ = eval_env(random_checkpoint, MIXED_SPECS, make_test_terrain("flat"), duration_s=5.0)
    return env


def test_eval_cfg_switches_randomization_off(random_checkpoint):
    cfg = eval_env_cfg(random_checkpoint, num_envs=1, duration_s=30.0)
    assert cfg.num_envs == 2  # the env needs both groups at construction
    assert not cfg.domain_rand.enabled and not cfg.noise.enabled
    assert cfg.init.xy_noise == 0.0 and not cfg.init.random_yaw
    assert cfg.commands.resample_time_s > 30.0 and cfg.termination.episode_length_s >= 31.0
    assert cfg.terrain.mesh_type == "terrain" and not cfg.sim.graph_env_step and not cfg.terrain_curriculum.enabled
    assert cfg.gait.resample_time_s is None and cfg.worlds == []


def test_world_specs_become_the_env_worlds(random_checkpoint):
    specs = [WorldSpec(gait="trot", freq=3.0, command=(1.0, 0.0, 0.0)), WorldSpec(actor=1, command=(2.0, 0.0, 0.5))]
    assert [s.world() for s in specs] == [
        WorldCfg("common", "trot", 3.0, None, 0.3, (1.0, 0.0, 0.0), True),
        WorldCfg("adaptive", command=(2.0, 0.0, 0.5), hold_command=True),
    ]
    assert WorldSpec(gait="standing", freq=2.0, height=0.1).world().freq is None  # f is ignored for standing
    cfg = eval_env_cfg(random_checkpoint, worlds=[s.world() for s in specs], duration_s=1.0)
    assert cfg.num_envs == 2 and cfg.worlds[1].group == "adaptive"


def test_set_groups_hook_switches_the_latent_source_per_world(eval_env):
    env = eval_env
    env.set_groups(torch.tensor([True, False, True, False]))
    assert env.get_observations()["group"].flatten().tolist() == [0.0, 1.0, 0.0, 1.0]
    assert env.is_common.tolist() == [True, False, True, False] and env.num_common == 2
    obs, *_ = env.step(torch.zeros(4, 12))
    assert obs["group"].flatten().tolist() == [0.0, 1.0, 0.0, 1.0]


def test_eval_env_starts_with_gait_group_command_per_world(mixed_env):
    env = mixed_env
    obs = env.get_observations()  # the first observation, no setter called
    assert obs["group"].flatten().tolist() == [0.0, 1.0, 0.0, 0.0]
    assert torch.allclose(env.gait.offsets[0], torch.tensor(GAITS["walk"]))
    assert env.gait.freq.tolist() == pytest.approx([4.0, env.cfg.gait.adaptive_freq, 3.0, 0.0])
    assert env.gait.stance.tolist() == pytest.approx([0.75, env.cfg.gait.adaptive_stance, 0.5, 0.5])
    assert env.gait.height_cmd.tolist() == pytest.approx([0.3, env.cfg.gait.adaptive_height, 0.25, 0.1])
    assert torch.allclose(obs["gait"], env.gait.gait_obs())
    assert torch.allclose(obs["command"][2], torch.tensor([0.5, 0.1, 0.2]))
    assert torch.allclose(obs["command"], torch.tensor([s.command for s in MIXED_SPECS]))
    # the env keeps these gaits across steps
    env.step(torch.zeros(4, 12))
    assert env.gait.freq.tolist() == pytest.approx([4.0, env.cfg.gait.adaptive_freq, 3.0, 0.0])
    g = env.gait
    assert torch.allclose(gait_vector(g.phi1, g.offsets, g.freq, g.stance, g.height_cmd), g.gait_obs())


def test_eval_env_pads_to_two_worlds(random_checkpoint):
    specs = [WorldSpec(gait="pace", command=(0.7, 0.0, 0.0))]
    env, specs = eval_env(random_checkpoint, specs, make_test_terrain("flat"), duration_s=1.0)
    assert env.num_envs == 2 and specs[1].tags == {"filler": True} and specs[1].gait == "pace"
    assert env.get_observations()["command"][:, 0].tolist() == pytest.approx([0.7, 0.7])


def test_latent_injection_reproduces_the_actor(mixed_env, random_checkpoint):
    env = mixed_env
    obs = env.step(torch.zeros(4, 12))[0]
    actor, _ = load_actor(random_checkpoint)
    with torch.inference_mode():
        actor.set_gait_source("group")
        z = actor.features(obs).latent
        assert torch.allclose(low_level_actions(actor, obs, z), actor(obs), atol=1e-6)
        actor.set_gait_source("encoder")
        assert torch.allclose(encode_gait(actor, obs["gait"]), actor.features(obs).latent, atol=1e-6)
        actor.set_gait_source("generator")
        assert torch.allclose(generate_latent(actor, obs), actor.features(obs).latent, atol=1e-6)
        assert torch.allclose(low_level_actions(actor, obs, generate_latent(actor, obs)), actor(obs), atol=1e-6)
        actor.set_gait_source("group")


def test_batched_policy_drives_each_world_with_its_actor(mixed_env, random_checkpoint):
    env = mixed_env
    obs = env.get_observations()
    a0, _ = load_actor(random_checkpoint)
    torch.manual_seed(123)
    a1 = build_actor(run_train_cfg(random_checkpoint)).eval()
    policy = BatchedPolicy([a0, a1], torch.tensor([0, 1, 1, 0]))
    with torch.inference_mode():
        out = policy(obs)
        ref0, ref1 = a0(obs), a1(obs)
        z = policy.latent(obs)
    # a sub-batch may sum in another order than the full batch: equal to float rounding
    assert torch.allclose(out[[0, 3]], ref0[[0, 3]], atol=1e-6) and torch.allclose(out[[1, 2]], ref1[[1, 2]], atol=1e-6)
    assert not torch.allclose(ref0[1], ref1[1])
    assert torch.allclose(z.norm(dim=-1), torch.ones(4), atol=1e-5)


def test_slerp_on_the_unit_sphere():
    torch.manual_seed(0)
    z0 = torch.nn.functional.normalize(torch.randn(5, 16), dim=-1)
    z1 = torch.nn.functional.normalize(torch.randn(5, 16), dim=-1)
    assert torch.allclose(slerp(z0, z1, 0.0), z0, atol=1e-6) and torch.allclose(slerp(z0, z1, 1.0), z1, atol=1e-6)
    mid = slerp(z0, z1, 0.5)
    assert torch.allclose(mid.norm(dim=-1), torch.ones(5), atol=1e-6)
    angle = torch.arccos((z0 * z1).sum(-1))
    assert torch.allclose(torch.arccos((z0 * mid).sum(-1).clamp(-1, 1)), angle / 2, atol=1e-4)
    # per-row alphas, and the parallel case falls back to a finite result
    out = slerp(z0, z0, torch.linspace(0, 1, 5))
    assert torch.allclose(out, z0, atol=1e-6)
    assert math.isclose(float(slerp(z0[:1], z1[:1], torch.tensor([0.25])).norm()), 1.0, abs_tol=1e-6)


def test_a_checkpoint_alone_is_played_in_its_recorded_tasks_env(tmp_path):
    """Issue 34 item 3: a checkpoint without env.yaml beside it and without saved configs (the shipped CPU trot, a
    go1_gaits_flat run from before checkpoints carried them) is played in its recorded task's env, not go1_gaits'."""
    import shutil

    from legged_gait.analysis.rollout import eval_env_cfg
    from legged_gait.robots.go1 import resource_path

    alone = tmp_path / "model.pt"
    shutil.copy(resource_path("policies", "go1_trot_cpu", "model.pt"), alone)
    assert eval_env_cfg(alone, test_track=False).terrain.mesh_type == "plane"  # go1_gaits_flat
    assert eval_env_cfg(alone, task="go1_gaits", test_track=False).terrain.mesh_type == "terrain"  # --task wins
