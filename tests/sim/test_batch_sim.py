"""Warp BatchSim: zero-copy views, masked reset, per-world model fields, sensors, overflow flags (Warp CPU device).

These guard the GPU code path, so they ask for ``backend="warp"`` (the CPU default is native MuJoCo).
"""

import mujoco
import numpy as np
import pytest
import torch

from legged_gait.robots import go1
from legged_gait.sim import make_sim


@pytest.fixture(scope="module")
def sim(step_scene):
    return make_sim(
        step_scene, 4, device="cpu", decimation=4, randomized_fields=("geom_friction", "body_mass"), backend="warp"
    )


def _home(sim, n):
    m = sim.mjm
    q = torch.tensor(m.key("home").qpos, dtype=torch.float32).expand(n, -1).clone()
    u = torch.tensor(m.key("home").ctrl, dtype=torch.float32).expand(n, -1).clone()
    return q, torch.zeros(n, m.nv), u


def test_views_share_memory_with_warp(sim):
    q = sim.data.qpos.numpy()
    assert sim.qpos.shape == (4, sim.mjm.nq) and sim.ctrl.shape == (4, 12)
    sim.qpos[1, 0] = 1.25
    assert sim.data.qpos.numpy()[1, 0] == pytest.approx(1.25)
    assert q.shape == (4, 19)
    assert sim.xfrc_applied.shape == (4, sim.mjm.nbody, 6)
    assert sim.sensor("FL_foot_force").shape == (4, 3)


def test_masked_reset_leaves_other_worlds_untouched(sim):
    q, v, u = _home(sim, 4)
    sim.reset_where(torch.ones(4, dtype=torch.bool), q, v, u)
    for _ in range(5):
        sim.step()
    before = sim.qpos.clone()
    vel_before = sim.qvel.clone()
    q2 = q[:1].clone()
    q2[0, 2] = 0.5
    sim.reset_where(torch.tensor([False, False, True, False]), q2.expand(4, -1), v, u)  # other rows ignored
    assert torch.equal(sim.qpos[[0, 1, 3]], before[[0, 1, 3]])
    assert torch.equal(sim.qvel[[0, 1, 3]], vel_before[[0, 1, 3]])
    assert sim.qpos[2, 2] == pytest.approx(0.5)
    assert torch.all(sim.qvel[2] == 0)


def test_ctrl_drives_pd_and_feet_sense_weight(sim):
    q, v, u = _home(sim, 4)
    sim.reset_where(torch.ones(4, dtype=torch.bool), q, v, u)
    for _ in range(50):
        sim.step()
    forces = torch.stack([sim.sensor(f"{f}_force") for f in go1.FOOT_NAMES], 1)  # (N, 4, 3)
    total_z = -forces[..., 2].sum(1)  # the sensor reports the force the foot exerts on the ground
    weight = sim.mjm.body_mass.sum() * 9.81
    assert torch.allclose(total_z, torch.full_like(total_z, weight), rtol=0.05)
    assert torch.all(sim.actuator_force.abs() <= torch.tensor(go1.TORQUE_LIMITS, dtype=torch.float32) + 1e-4)


def test_per_world_friction_changes_only_that_world(sim):
    fr = sim.model_fields["geom_friction"]
    assert fr.shape == (4, sim.mjm.ngeom, 3)
    q, v, u = _home(sim, 4)
    # push all robots sideways with the same force: the world with ice slides further
    fr[:] = sim.default_fields["geom_friction"]
    fr[0, :, 0] = 0.05
    sim.reset_where(torch.ones(4, dtype=torch.bool), q, v, u)
    trunk = sim.body_id("trunk")
    for _ in range(25):
        sim.xfrc_applied[:, trunk, 1] = 60.0
        sim.step()
    dy = sim.qpos[:, 1]
    assert dy[0] > dy[1:].max() + 0.05
    assert torch.allclose(dy[1:], dy[1].expand(3), atol=1e-4)
    fr[:] = sim.default_fields["geom_friction"]


def test_overflow_flag_set_and_cleared_by_reset(step_scene):
    # too few contact slots: four feet on the ground overflow a 1-contact-per-world pool
    small = make_sim(step_scene, 2, device="cpu", nconmax=1, njmax=160, backend="warp")
    m = step_scene
    q = torch.tensor(np.stack([m.key("home").qpos] * 2), dtype=torch.float32)
    small.reset_where(torch.ones(2, dtype=torch.bool), q, torch.zeros(2, m.nv))
    small.step()
    assert small.overflowed().any()
    small.reset_where(torch.ones(2, dtype=torch.bool), q, torch.zeros(2, m.nv))
    assert not small.overflowed().any()


def test_bad_arguments_are_named():
    m = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><freejoint/><geom size='.1'/></body></worldbody></mujoco>"
    )
    with pytest.raises(ValueError, match="randomized_fields"):
        make_sim(m, 2, device="cpu", randomized_fields=("dof_frictionloss",), backend="warp")
    with pytest.raises(ValueError, match="device"):
        make_sim(m, 2, device="mps")
    with pytest.raises(ValueError, match="backend.*'auto', 'mujoco', 'warp'"):
        make_sim(m, 2, device="cpu", backend="jax")
    with pytest.raises(ValueError, match="backend: 'mujoco'.*CPU only"):
        make_sim(m, 2, device="cuda:0", backend="mujoco")
