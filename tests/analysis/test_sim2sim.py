"""The deploy-time observation pipeline of sim2sim against the training env's observations for the same state."""

import mujoco
import numpy as np
import pytest
import torch

from legged_gait.analysis.rollout import WorldSpec, eval_env
from legged_gait.analysis.sim2sim import DeployGaitClock, DeployObservation, gait_clock_for
from legged_gait.envs.mdp.gait import GaitCfg, GaitClock
from legged_gait.envs.terrain.generator import make_test_terrain
from legged_gait.gaits import GAITS
from legged_gait.sim.scene import go1_on_floor


def test_deploy_proprio_matches_the_env_from_sensors_only(random_checkpoint):
    specs = [WorldSpec(gait="trot", command=(1.0, 0.0, 0.0))] * 4
    env, _ = eval_env(random_checkpoint, specs, make_test_terrain("flat"), duration_s=5.0)
    torch.manual_seed(0)
    for _ in range(8):  # move away from the symmetric spawn pose: tilt, spin, joint motion
        obs, *_ = env.step(0.5 * torch.randn(4, 12))
    data = mujoco.MjData(env.mjm)
    pipe = DeployObservation(env.mjm)
    for w in range(2):
        data.qpos[:] = env.sim.qpos[w].double().numpy()
        data.qvel[:] = env.sim.qvel[w].double().numpy()
        mujoco.mj_forward(env.mjm, data)
        proprio = pipe.proprio(data, env.data.action[w].numpy())
        np.testing.assert_allclose(proprio, obs["proprio"][w].numpy(), atol=2e-4)
    assert np.abs(proprio[:6]).max() > 1e-3  # the state is not trivial


def test_deploy_history_starts_filled_and_rolls():
    model = go1_on_floor()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    pipe = DeployObservation(model)
    h0 = pipe.reset(data, np.zeros(12, np.float32))
    assert h0.shape == (210,) and np.allclose(h0[:42], h0[-42:])
    np.testing.assert_allclose(h0[:3], [0.0, 0.0, -1.0], atol=1e-6)  # level trunk: gravity straight down
    h1 = pipe.update(data, np.ones(12, np.float32))
    assert np.allclose(h1[-12:], 1.0) and np.allclose(h1[:42], h0[:42])


@pytest.mark.parametrize("gait,freq,phi1", [("trot", 3.0, 0.2), ("walk", 2.0, 0.9), ("bound", 4.0, 0.0)])
def test_deploy_gait_clock_matches_the_env_clock(gait, freq, phi1):
    env_clock = GaitClock(1, GaitCfg())
    env_clock.set(None, gait, freq=freq, phi1=phi1)
    clock, mode = gait_clock_for(gait, freq)
    clock.phi1 = phi1
    assert mode == 0.0
    for _ in range(37):
        env_clock.step()
        clock.step()
    np.testing.assert_allclose(clock.observation(), env_clock.gait_obs()[0].numpy(), atol=1e-5)
    np.testing.assert_allclose(clock.phases(), env_clock.phases()[0].numpy(), atol=1e-5)


def test_gait_clock_choices():
    clock, mode = gait_clock_for("adaptive")
    assert mode == 1.0 and tuple(clock.offsets) == GAITS["trot"]
    standing, mode = gait_clock_for("standing")
    phi = standing.phi1
    standing.step()
    assert mode == 0.0 and standing.freq == 0.0 and standing.phi1 == phi
    with pytest.raises(ValueError):
        gait_clock_for("gallop")
    assert DeployGaitClock((0.5, 0.5, 0.0), 2.0, 0.5, 0.3).observation().shape == (8,)


@pytest.mark.parametrize("policy", ["go1_gaits", "go1_gaits_cpu", "go1_trot_cpu"])
def test_every_shipped_export_reads_as_a_layout_the_deploy_side_builds(policy):
    """An export from before the observation table (the GPU policy's) names its proprio terms in prose; they read
    as today's term names, so sim2sim runs every shipped export."""
    import json

    from legged_gait.analysis.sim2sim import DeployLayout
    from legged_gait.robots.go1 import POLICIES_DIR

    meta = json.loads((POLICIES_DIR / policy / "policy.json").read_text())
    layout = DeployLayout.from_policy_json(meta)
    assert layout == DeployLayout.default()
    DeployObservation(go1_on_floor(), layout)  # raises for a term it cannot measure
