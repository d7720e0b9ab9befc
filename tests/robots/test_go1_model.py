"""The Go1 MJCF agrees with the reference figures and stands under the paper's PD controller."""

import mujoco
import numpy as np
import pytest

from legged_gait.robots import go1
from legged_gait.sim.scene import go1_on_floor, load_robot_spec


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return go1_on_floor()


def test_total_mass(model):
    assert 12.0 <= model.body_mass.sum() <= 13.5


def test_joint_names_ranges_and_order(model):
    names = [model.joint(i).name for i in range(1, model.njnt)]
    assert tuple(names) == go1.JOINT_NAMES
    np.testing.assert_allclose(model.jnt_range[1:, 0], go1.JOINT_LOWER)
    np.testing.assert_allclose(model.jnt_range[1:, 1], go1.JOINT_UPPER)
    assert model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE


def test_actuators_are_pd_with_paper_gains_and_torque_limits(model):
    assert model.nu == 12
    np.testing.assert_allclose(model.actuator_gainprm[:, 0], go1.KP)
    np.testing.assert_allclose(model.actuator_biasprm[:, 1], -go1.KP)
    np.testing.assert_allclose(model.actuator_biasprm[:, 2], -go1.KD)
    np.testing.assert_allclose(model.actuator_forcerange[:, 1], go1.TORQUE_LIMITS)
    assert model.actuator_forcelimited.all()
    # armature = rotor inertia x gear^2; no joint damping: the actuators' kv is the paper's whole Kd
    np.testing.assert_allclose(model.dof_armature[6:].reshape(4, 3)[:, 2], 0.000111842 * 81, rtol=1e-3)
    np.testing.assert_allclose(model.dof_armature[6:].reshape(4, 3)[:, :2], 0.000111842 * 36, rtol=1e-3)
    assert (model.dof_damping[6:] == 0).all()


def test_named_feet_imu_and_keyframe(model):
    for foot in go1.FOOT_NAMES:
        g = model.geom(foot)
        assert g.type == mujoco.mjtGeom.mjGEOM_SPHERE and np.isclose(g.size[0], go1.FOOT_RADIUS)
        model.site(f"{foot}_site")
    model.site("imu")
    key = model.key("home")
    np.testing.assert_allclose(key.qpos[7:], go1.NOMINAL_JOINT_POS)
    np.testing.assert_allclose(key.ctrl, go1.NOMINAL_JOINT_POS)


def test_no_self_collision_in_robot_model():
    m = load_robot_spec().compile()
    robot = [i for i in range(m.ngeom) if m.geom_contype[i] or m.geom_conaffinity[i]]
    for i in robot:
        for j in robot:
            assert not (m.geom_contype[i] & m.geom_conaffinity[j])


def test_stands_for_two_seconds_under_pd_targets(model):
    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, model.key("home").id)
    trunk = model.body("trunk").id
    heights = []
    for _ in range(int(2.0 / model.opt.timestep)):
        mujoco.mj_step(model, d)
        heights.append(d.qpos[2])
        for c in d.contact[: d.ncon]:
            assert trunk not in (model.geom_bodyid[c.geom1], model.geom_bodyid[c.geom2]), "trunk touched the ground"
    assert min(heights) > 0.22
    assert abs(heights[-1] - go1.STANDING_BASE_HEIGHT) < 0.02
    # upright: projected gravity along -z of the base
    w, x, y, z = d.qpos[3:7]
    assert 1 - 2 * (x * x + y * y) > 0.99
