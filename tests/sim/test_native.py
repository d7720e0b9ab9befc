"""Native MuJoCo backend of BatchSim: zero-copy views, MuJoCo's own results, masked reset, per-world model fields
(pool of model copies, chunked when smaller than the batch), MuJoCo warnings as overflow bits, backend choice."""

import mujoco
import numpy as np
import pytest
import torch

from legged_gait.robots import go1
from legged_gait.sim import BatchSim, SimBase, make_sim
from legged_gait.sim.native import WARNING_BITS, NativeBatchSim, resolve_backend

FIELDS = ("geom_friction", "body_mass", "actuator_gainprm", "actuator_biasprm")


@pytest.fixture(scope="module")
def sim(step_scene):
    return make_sim(step_scene, 4, device="cpu", decimation=4, randomized_fields=FIELDS)


def _home(m, n):
    q = torch.tensor(m.key("home").qpos, dtype=torch.float32).expand(n, -1).clone()
    u = torch.tensor(m.key("home").ctrl, dtype=torch.float32).expand(n, -1).clone()
    return q, torch.zeros(n, m.nv), u


def test_auto_backend_is_native_on_cpu_and_warp_on_cuda(sim):
    assert type(sim) is NativeBatchSim and isinstance(sim, SimBase) and sim.backend == "mujoco"
    assert resolve_backend("auto", "cpu") == "mujoco" and resolve_backend("auto", "cuda:0") == "warp"
    assert resolve_backend("warp", "cpu") == "warp"
    assert sim.nthread >= 1 and not sim.is_cuda and sim.torch_device.type == "cpu"


def test_views_are_float32_and_shared_with_the_stepped_arrays(sim, step_scene):
    m = step_scene
    assert sim.qpos.shape == (4, m.nq) and sim.qpos.dtype == torch.float32
    assert sim.ctrl.shape == (4, m.nu) and sim.xfrc_applied.shape == (4, m.nbody, 6)
    assert sim.sensor("FL_foot_force").shape == (4, 3) and sim.overflow.dtype == torch.int32
    ptr = sim.qpos.data_ptr()
    q, v, u = _home(m, 4)
    sim.reset_where(torch.ones(4, dtype=torch.bool), q, v, u)
    sim.qpos[1, 0] = 0.5  # a write into the view moves world 1
    sim.step()
    assert sim.qpos.data_ptr() == ptr  # stepping writes in place
    assert sim.qpos[1, 0] == pytest.approx(0.5, abs=1e-3) and sim.qpos[0, 0] == pytest.approx(0.0, abs=1e-3)


def test_one_world_matches_native_mj_step(sim, step_scene):
    """Every world is plain MuJoCo: state, sensors, actuator forces and kinematics of mj_step (float32 views)."""
    m = step_scene
    q, v, u = _home(m, 4)
    sim.model_fields["geom_friction"][:] = sim.default_fields["geom_friction"]
    sim.reset_where(torch.ones(4, dtype=torch.bool), q, v, u)
    d = mujoco.MjData(m)
    d.qpos[:], d.ctrl[:] = m.key("home").qpos, m.key("home").ctrl
    for _ in range(50):  # 1 s: the robot has settled on its feet
        sim.step()
        for _ in range(4):
            mujoco.mj_step(m, d)
    np.testing.assert_allclose(sim.qpos[2].numpy(), d.qpos, atol=1e-5)
    np.testing.assert_allclose(sim.qvel[2].numpy(), d.qvel, atol=1e-3)
    np.testing.assert_allclose(sim.sensordata[2].numpy(), d.sensordata, atol=1e-3, rtol=1e-4)
    np.testing.assert_allclose(sim.actuator_force[2].numpy(), d.actuator_force, atol=1e-4)
    mujoco.mj_kinematics(m, d)  # xpos of the current qpos (mj_step's are one substep older)
    np.testing.assert_allclose(sim.xpos[2].numpy(), d.xpos, atol=1e-5)
    np.testing.assert_allclose(sim.xquat[2].numpy(), d.xquat, atol=1e-5)
    np.testing.assert_allclose(sim.site_xpos[2].numpy(), d.site_xpos, atol=1e-5)
    forces = torch.stack([sim.sensor(f"{f}_force") for f in go1.FOOT_NAMES], 1)
    weight = m.body_mass.sum() * 9.81
    assert torch.allclose(-forces[..., 2].sum(1), torch.full((4,), weight, dtype=torch.float32), rtol=0.05)


def test_masked_reset_leaves_other_worlds_untouched(sim, step_scene):
    m = step_scene
    q, v, u = _home(m, 4)
    sim.reset_where(torch.ones(4, dtype=torch.bool), q, v, u)
    for _ in range(3):
        sim.step()
    before, vel_before = sim.qpos.clone(), sim.qvel.clone()
    q2 = q.clone()
    q2[:, 2] = 0.5
    mask = torch.tensor([False, False, True, False])
    sim.xfrc_applied[2, 1, 2] = 5.0
    sim.overflow[2] = 8
    sim.reset_where(mask, q2, torch.ones(4, m.nv), u)
    keep = ~mask
    assert torch.equal(sim.qpos[keep], before[keep]) and torch.equal(sim.qvel[keep], vel_before[keep])
    assert sim.qpos[2, 2] == pytest.approx(0.5) and torch.all(sim.qvel[2] == 1)
    assert torch.all(sim.xfrc_applied[2] == 0) and sim.overflow[2] == 0
    assert sim._state64[2, 0] == 0.0 and sim._state64[0, 0] > 0.0  # time restarts in the reset world only


def test_per_world_fields_take_effect_after_writes(sim, step_scene):
    """Friction written into model_fields after the worlds ran (as the env's randomizer does at resets)."""
    m = step_scene
    q, v, u = _home(m, 4)
    fr = sim.model_fields["geom_friction"]
    fr[:] = sim.default_fields["geom_friction"]
    sim.reset_where(torch.ones(4, dtype=torch.bool), q, v, u)
    sim.step()
    fr[0, :, 0] = 0.05  # ice in world 0 only
    kp = sim.model_fields["actuator_gainprm"]
    trunk = sim.body_id("trunk")
    for _ in range(25):
        sim.xfrc_applied[:, trunk, 1] = 60.0
        sim.step()
    dy = sim.qpos[:, 1]
    assert dy[0] > dy[1:].max() + 0.05
    assert torch.allclose(dy[1:], dy[1].expand(3), atol=1e-4)
    assert kp.shape == (4, m.nu, 10) and torch.equal(kp, sim.default_fields["actuator_gainprm"])
    fr[:] = sim.default_fields["geom_friction"]


def test_model_pool_smaller_than_the_batch_gives_the_same_worlds(step_scene):
    """With a pool of 2 model copies for 5 worlds (chunks of 2), each world still steps with its own fields."""
    m = step_scene
    big = make_sim(m, 5, device="cpu", randomized_fields=("body_mass",), nthread=2)
    small = make_sim(m, 5, device="cpu", randomized_fields=("body_mass",), nthread=2, model_pool_bytes=1)
    assert big.pool_size == 5 and small.pool_size == 2
    q, v, u = _home(m, 5)
    trunk = m.body("trunk").id
    for s in (big, small):
        s.model_fields["body_mass"][:, trunk] += torch.arange(5, dtype=torch.float32) * 2.0  # 0..8 kg extra
        s.reset_where(torch.ones(5, dtype=torch.bool), q, v, u)
        for _ in range(20):
            s.step()
    torch.testing.assert_close(small.qpos, big.qpos, atol=1e-6, rtol=0)
    heights = big.qpos[:, 2]
    assert torch.all(heights[1:] < heights[:-1])  # heavier trunks sag further under the same PD gains


def test_mujoco_warning_sets_overflow_until_reset(step_scene, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo logs the warning to ./MUJOCO_LOG.TXT: not into the repository
    m = step_scene
    s = make_sim(m, 3, device="cpu")
    q, v, u = _home(m, 3)
    s.reset_where(torch.ones(3, dtype=torch.bool), q, v, u)
    s.ctrl[1, 0] = float("nan")  # MuJoCo: mjWARN_BADCTRL, the rollout freezes the world
    s.step()
    assert s.overflowed().tolist() == [False, True, False]
    assert s.overflow[1] & WARNING_BITS[int(mujoco.mjtWarning.mjWARN_BADCTRL)]
    assert (tmp_path / "MUJOCO_LOG.TXT").is_file()  # where MuJoCo put its warning
    s.reset_where(torch.tensor([False, True, False]), q, v, u)
    s.step()
    assert not s.overflowed().any()
    s.overflow[0] = 1  # a Warp-style NEFC bit written by hand counts as lost data too
    assert s.overflowed()[0]


def test_make_sim_picks_the_backend_no_class_builds_another():
    # the factory chooses; neither backend class is the other's base, none overrides __new__
    assert not issubclass(NativeBatchSim, BatchSim) and not issubclass(BatchSim, NativeBatchSim)
    assert BatchSim.__new__ is object.__new__ and NativeBatchSim.__new__ is object.__new__
    assert issubclass(BatchSim, SimBase) and issubclass(NativeBatchSim, SimBase)


def test_bad_arguments_are_named(step_scene):
    with pytest.raises(ValueError, match="randomized_fields"):
        make_sim(step_scene, 2, device="cpu", randomized_fields=("dof_frictionloss",))
    with pytest.raises(ValueError, match="backend.*allowed"):
        make_sim(step_scene, 2, device="cpu", backend="native")
    with pytest.raises(ValueError, match="backend: 'mujoco'.*CPU only.*'warp'"):
        resolve_backend("mujoco", "cuda:0")
    with pytest.raises(ValueError, match="nthread"):
        make_sim(step_scene, 2, device="cpu", nthread=0)


def test_forward_recomputes_sensors_of_a_written_state(sim, step_scene):
    m = step_scene
    q, v, u = _home(m, 4)
    sim.reset_where(torch.ones(4, dtype=torch.bool), q, v, u)
    sim.qpos[3, 2] = 0.2  # pressed into the floor: contact forces appear without stepping
    sim.forward()
    d = mujoco.MjData(m)
    d.qpos[:], d.ctrl[:] = sim.qpos[3].double().numpy(), m.key("home").ctrl
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(sim.sensordata[3].numpy(), d.sensordata, rtol=1e-4, atol=1e-3)
    np.testing.assert_allclose(sim.actuator_force[3].numpy(), d.actuator_force, atol=1e-4)
    assert sim.sensor("FL_foot_force")[3].abs().sum() > 1.0


def test_sim_cfg_backend_is_validated_with_the_allowed_values():
    from legged_gait.envs.config import SIM_BACKENDS, SimCfg
    from legged_gait.sim import BACKENDS
    from legged_gait.utils.config import ConfigError, check_config

    assert SIM_BACKENDS == BACKENDS
    check_config(SimCfg(backend="mujoco"), "sim")
    with pytest.raises(ConfigError, match=r"sim.backend: 'gpu'.*\['auto', 'mujoco', 'warp'\]"):
        check_config(SimCfg(backend="gpu"), "sim")


def test_shifted_com_keeps_the_bodys_contacts(step_scene):
    """A per-world body_ipos (COM) shift must not lose contacts: MuJoCo's bounding volumes follow the COM."""
    m = step_scene
    s = make_sim(m, 2, device="cpu", randomized_fields=("body_ipos",))
    trunk = s.body_id("trunk")
    s.model_fields["body_ipos"][1, trunk] += torch.tensor([-0.03, 0.01, -0.02])
    q, v, u = _home(m, 2)
    q[:, 2] = 0.055  # upside down, trunk box pressed onto the floor
    q[:, 3:7] = torch.tensor([0.0, 1.0, 0.0, 0.0])
    s.reset_where(torch.ones(2, dtype=torch.bool), q, v, u)
    s.step()
    trunk_force = s.sensor("trunk_contact")[:, 2].abs()
    assert torch.all(trunk_force > 10.0), trunk_force
    assert torch.all(s.qpos[:, 2] > 0.05)  # held up by the floor, not sinking through it
