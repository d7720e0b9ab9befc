"""Trajectory optimization: composite rigid body vs MuJoCo, a small re-solve, schedule/physics of its solution."""

from dataclasses import replace

import mujoco
import numpy as np
import pytest

pytest.importorskip("casadi")

from legged_gait.motion.dataset import gait_params, make_clip, stance_mask
from legged_gait.motion.kinematics import quat_to_rotmat
from legged_gait.motion.trajopt import (
    GRAVITY,
    TOConfig,
    composite_rigid_body,
    cycle_nodes,
    foothold_maps,
    force_nodes,
    planar_pose,
    solve_gait,
)
from legged_gait.robots.go1 import FOOT_RADIUS, GO1_XML, NOMINAL_JOINT_POS

SPEED = 0.5
SMALL = TOConfig(node_dt=0.02)  # short problem: 16 intervals per cycle at 4 Hz


@pytest.fixture(scope="module")
def trot():
    return solve_gait(gait_params("trotting", 4.0), SPEED, SMALL, seed=0)


@pytest.fixture(scope="module")
def pronk():
    return solve_gait(gait_params("pronking", 4.0), SPEED, SMALL, seed=0)


def test_composite_rigid_body_matches_mujoco():
    model = mujoco.MjModel.from_xml_path(str(GO1_XML))
    data = mujoco.MjData(model)
    data.qpos[:7] = [0, 0, 0, 1, 0, 0, 0]
    data.qpos[7:] = NOMINAL_JOINT_POS
    mujoco.mj_forward(model, data)
    mass, com, inertia = composite_rigid_body()
    trunk = model.body("trunk").id
    assert mass == pytest.approx(model.body_subtreemass[trunk], rel=1e-6)
    np.testing.assert_allclose(com, data.subtree_com[trunk], atol=1e-3)
    # rotational block of the free joint = inertia about the trunk origin (trunk axes, identity orientation)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    about_com = full[3:6, 3:6] - mass * (com @ com * np.eye(3) - np.outer(com, com))
    np.testing.assert_allclose(inertia, about_com, atol=2e-3)


def test_cycle_nodes_and_force_nodes():
    assert cycle_nodes(gait_params("trotting", 4.0), 0.02) == 16
    assert cycle_nodes(gait_params("walking", 2.0), 0.01) % 4 == 0
    params = gait_params("walking", 2.0)
    nodes = cycle_nodes(params, 0.01)
    loaded = force_nodes(params, nodes)
    h = 1.0 / (nodes * params[4])
    times = np.arange(nodes) * h
    # a loaded node is in stance, and so are the midpoints of both intervals next to it
    for shift in (-0.5 * h, 0.0, 0.5 * h):
        assert np.all(stance_mask(times + shift, params)[loaded])
    # every stance interval but the touch-down and lift-off nodes is loaded
    assert loaded.sum(axis=0).tolist() == [int(0.75 * nodes) - 1] * 4


def test_small_solve_converges(trot):
    assert trot.success and trot.status == "Solve_Succeeded"
    assert trot.max_violation < 1e-6
    assert trot.solve_time < 10.0
    assert trot.state.shape == (16, 12)


def test_solution_is_deterministic_for_a_seed(trot):
    again = solve_gait(gait_params("trotting", 4.0), SPEED, SMALL, seed=0)
    np.testing.assert_array_equal(again.state, trot.state)
    np.testing.assert_array_equal(again.forces, trot.forces)


def test_periodic_with_commanded_average_speed(trot):
    sample = trot.sample(np.array([0.0, trot.period, 3 * trot.period]))
    np.testing.assert_allclose(sample["com_pos"][1] - sample["com_pos"][0], [SPEED * trot.period, 0, 0], atol=1e-9)
    np.testing.assert_allclose(sample["com_pos"][2] - sample["com_pos"][0], [3 * SPEED * trot.period, 0, 0], atol=1e-9)
    for key in ("com_vel", "rpy", "base_ang_vel", "grf"):
        np.testing.assert_allclose(sample[key][1], sample[key][0], atol=1e-9)


def test_forces_respect_schedule_friction_and_limits(trot):
    times = np.linspace(0.0, trot.period, 400, endpoint=False)
    sample = trot.sample(times)
    grf = sample["grf"]
    assert np.all(grf[~sample["stance"]] == 0.0)
    fz = grf[..., 2]
    assert fz.min() >= -1e-9 and fz.max() <= SMALL.max_normal_force + 1e-6
    assert np.all(np.abs(grf[..., :2]) <= SMALL.mu * fz[..., None] + 1e-6)
    # average vertical force carries the weight over a cycle
    assert grf[..., 2].sum(axis=1).mean() == pytest.approx(trot.mass * GRAVITY, rel=0.02)


def test_feet_fixed_in_stance_lifted_in_swing(trot):
    times = np.linspace(0.0, 2 * trot.period, 800, endpoint=False)
    sample = trot.sample(times)
    stance = sample["stance"]
    np.testing.assert_allclose(sample["feet"][..., 2][stance], FOOT_RADIUS, atol=1e-12)
    assert np.all(sample["feet_vel"][stance] == 0.0)
    assert sample["feet"][..., 2][~stance].max() == pytest.approx(FOOT_RADIUS + SMALL.swing_height, abs=1e-3)
    # a stance foot sits on its foothold; the n-th stance of a leg is n strides further
    offsets = np.concatenate([[0.0], trot.params[:3]])
    n = np.floor(times[:, None] * trot.params[4] + offsets)
    on_foothold = sample["feet"][..., :2] - n[..., None] * np.array([trot.stride, 0.0])
    footholds = np.broadcast_to(trot.footholds, on_foothold.shape)
    np.testing.assert_allclose(on_foothold[stance], footholds[stance], atol=1e-12)


def test_dynamics_residual_of_the_interpolated_trajectory(trot):
    """Finite-difference COM acceleration of the sampled trajectory matches sum(f)/m + g at the nodes."""
    nodes = trot.state.shape[0]
    h = trot.period / nodes
    eps = 1e-5
    times = np.arange(1, nodes) * h
    acc = (trot.sample(times + eps)["com_vel"] - trot.sample(times - eps)["com_vel"]) / (2 * eps)
    expected = trot.forces[1:].sum(axis=1) / trot.mass + np.array([0.0, 0.0, -GRAVITY])
    np.testing.assert_allclose(acc, expected, atol=0.1)


def test_clip_velocities_are_time_derivatives(trot):
    """Joint and base velocities of a clip equal finite differences of its joint positions and base position."""
    times = np.linspace(0.05, 0.2, 31)
    eps = 1e-6
    params = trot.params
    clips = [make_clip("trotting", params, SPEED, trot.sample(times + d)) for d in (-eps, 0.0, eps)]
    q_minus, q_plus = clips[0]["states"][:, :12], clips[2]["states"][:, :12]
    np.testing.assert_allclose(clips[1]["states"][:, 12:24], (q_plus - q_minus) / (2 * eps), atol=1e-3)
    sample = trot.sample(times)
    v_fd = (trot.sample(times + eps)["base_pos"] - trot.sample(times - eps)["base_pos"]) / (2 * eps)
    np.testing.assert_allclose(sample["base_lin_vel"], v_fd, atol=1e-5)


def test_pronk_flight_is_ballistic(pronk):
    assert pronk.success
    times = np.linspace(0.0, pronk.period, 500, endpoint=False)
    sample = pronk.sample(times)
    flight = ~sample["stance"].any(axis=1)
    assert flight.sum() > 100
    assert np.all(sample["grf"][flight] == 0.0)
    eps = 1e-5
    inner = flight & np.roll(flight, 1) & np.roll(flight, -1)
    acc = (pronk.sample(times[inner] + eps)["com_vel"] - pronk.sample(times[inner] - eps)["com_vel"]) / (2 * eps)
    np.testing.assert_allclose(acc, np.tile([0.0, 0.0, -GRAVITY], (inner.sum(), 1)), atol=1e-4)
    # and the node dynamics themselves: gravity only on flight nodes
    loaded = force_nodes(pronk.params, pronk.state.shape[0]).any(axis=1)
    np.testing.assert_allclose(pronk.state_dot[~loaded, 3:6], np.tile([0, 0, -GRAVITY], ((~loaded).sum(), 1)))


TURN = (0.4, 0.15, 0.8)  # v_x, v_y [m/s], omega_z [rad/s]


@pytest.fixture(scope="module")
def turn():
    return solve_gait(gait_params("trotting", 4.0), TURN[0], SMALL, seed=0, lateral=TURN[1], yaw_rate=TURN[2])


def test_planar_pose_integrates_the_body_twist():
    t = np.linspace(0.0, 2.0, 2001)
    origin, heading = planar_pose(t, TURN)
    # d origin / dt = Rz(heading) (v_x, v_y)
    vel = np.gradient(origin, t, axis=0)
    expected = np.stack(
        [np.cos(heading) * TURN[0] - np.sin(heading) * TURN[1], np.sin(heading) * TURN[0] + np.cos(heading) * TURN[1]],
        -1,
    )
    np.testing.assert_allclose(vel[1:-1], expected[1:-1], atol=1e-5)
    np.testing.assert_allclose(heading, TURN[2] * t)
    straight, _ = planar_pose(t, (0.5, -0.2, 0.0))
    np.testing.assert_allclose(straight, np.stack([0.5 * t, -0.2 * t], -1))


def test_turning_solve_is_periodic_under_the_cycle_map(turn):
    assert turn.success and turn.max_violation < 1e-6
    period = turn.period
    times = np.linspace(0.0, 3 * period, 241)
    sample = turn.sample(times)
    rot, shift = foothold_maps(np.array(1), period, TURN)
    a, b = turn.sample(times[:80]), turn.sample(times[:80] + period)
    np.testing.assert_allclose(b["com_pos"][:, :2], a["com_pos"][:, :2] @ rot.T + shift, atol=1e-9)
    np.testing.assert_allclose(b["com_pos"][:, 2], a["com_pos"][:, 2], atol=1e-9)
    np.testing.assert_allclose(b["rpy"][:, 2] - a["rpy"][:, 2], TURN[2] * period, atol=1e-9)
    for key in ("base_ang_vel",):
        np.testing.assert_allclose(b[key], a[key], atol=1e-9)
    # body-frame trunk velocity averages to the command; yaw rate too
    rot_b = np.einsum("fji,fj->fi", quat_to_rotmat(sample["base_quat"]), sample["base_lin_vel"])
    np.testing.assert_allclose(rot_b[:-1].mean(0)[:2], TURN[:2], atol=0.02)
    assert sample["base_ang_vel"][:-1, 2].mean() == pytest.approx(TURN[2], abs=0.02)
    # trunk origin follows the commanded circle once per cycle
    nominal, _ = planar_pose(np.arange(4) * period, TURN)
    np.testing.assert_allclose(turn.sample(np.arange(4) * period)["base_pos"][:, :2], nominal, atol=1e-6)


def test_turning_feet_stand_on_mapped_footholds_and_forces_stay_in_the_cone(turn):
    times = np.linspace(0.0, 2 * turn.period, 400, endpoint=False)
    sample = turn.sample(times)
    stance = sample["stance"]
    offsets = np.concatenate([[0.0], turn.params[:3]])
    n = np.floor(times[:, None] * turn.params[4] + offsets).astype(int)
    rot, shift = foothold_maps(n, turn.period, TURN)
    expected = np.einsum("flij,lj->fli", rot, turn.footholds) + shift
    np.testing.assert_allclose(sample["feet"][..., :2][stance], expected[stance], atol=1e-12)
    np.testing.assert_allclose(sample["feet"][..., 2][stance], FOOT_RADIUS, atol=1e-12)
    grf = sample["grf"]
    assert np.all(grf[~stance] == 0.0)
    fz = grf[..., 2]
    assert fz.min() >= -1e-9 and fz.max() <= SMALL.max_normal_force + 1e-6
    # the friction pyramid holds in the world axes the optimization used for cycle 0
    first = times < turn.period
    assert np.all(np.abs(grf[first][..., :2]) <= SMALL.mu * fz[first][..., None] + 1e-6)
    # swing feet velocities are the time derivative of the feet positions
    eps = 1e-6
    fd = (turn.sample(times + eps)["feet"] - turn.sample(times - eps)["feet"]) / (2 * eps)
    np.testing.assert_allclose(sample["feet_vel"], fd, atol=1e-4)


def test_base_height_target_is_tracked():
    low = solve_gait(gait_params("trotting", 4.0), 0.3, replace(SMALL, base_height=0.2), seed=0)
    assert low.success
    z = low.sample(np.linspace(0.0, low.period, 50))["base_pos"][:, 2]
    assert z.mean() == pytest.approx(0.2, abs=0.01)


def test_min_normal_force_holds_at_every_loaded_node():
    """``min_normal_force``: a short walking clip, whose stance feet carry less than the bound without it, keeps
    every loaded (scheduled-stance) node's normal force >= the bound; touch-down / lift-off nodes stay at 0."""
    params = gait_params("walking", 2.0)
    free = solve_gait(params, SPEED, SMALL, seed=0)
    bounded = solve_gait(params, SPEED, replace(SMALL, min_normal_force=20.0), seed=0)
    loaded = force_nodes(params, free.state.shape[0])
    assert free.success and free.forces[..., 2][loaded].min() < 20.0  # the bound is active
    assert bounded.success and bounded.max_violation < 1e-6
    fz = bounded.forces[..., 2]
    assert fz[loaded].min() >= 20.0 - 1e-6
    assert fz[loaded].max() <= SMALL.max_normal_force + 1e-6
    assert np.all(bounded.forces[~loaded] == 0.0)
    # the sampled clip: every scheduled-stance time away from touch-down / lift-off is pressed too
    h = bounded.period / bounded.state.shape[0]
    times = np.linspace(0.0, bounded.period, 500, endpoint=False)
    inner = stance_mask(times - h, params) & stance_mask(times + h, params)
    assert bounded.sample(times)["grf"][..., 2][inner].min() >= 20.0 - 1e-6


def test_min_normal_force_default_is_no_bound_and_bad_values_are_rejected():
    from legged_gait.utils.config import ConfigError, check_config

    assert TOConfig().min_normal_force == 0.0  # the committed source clips
    with pytest.raises(ConfigError, match=r"^min_normal_force: -1\.0 is not allowed; must be >= 0$"):
        check_config(TOConfig(min_normal_force=-1.0))
    with pytest.raises(ConfigError, match=r"^min_normal_force: 160\.0 is not allowed; must be < max_normal_force"):
        check_config(TOConfig(min_normal_force=160.0))
    with pytest.raises(ConfigError, match="min_normal_force"):
        solve_gait(gait_params("trotting", 4.0), SPEED, replace(SMALL, min_normal_force=float("nan")))


def test_generate_camp_dataset_passes_min_normal_force():
    from legged_gait.motion.camp_pipeline import GenerateOptions
    from legged_gait.scripts.generate_camp_dataset import parse_args

    assert GenerateOptions(**vars(parse_args(["--min-normal-force", "12.5"]))).min_normal_force == 12.5
    assert parse_args([]).min_normal_force == GenerateOptions().min_normal_force


def test_condition_specs_make_each_turn_and_sideways_direction_at_both_heights():
    """Issue 31: a direction made at one trunk height only left the tracker a side it failed (taller and lower
    trunks fail more often); every turn and sideways direction now comes at both of the grid's heights."""
    from legged_gait.motion.camp_pipeline import condition_specs
    from legged_gait.motion.trajopt import TOConfig

    specs = condition_specs("pacing", (0.5, 0.0, 0.5), 0.5, 2.0, vmax=1.0, vback=0.8, config=TOConfig())
    assert len({s.role for s in specs}) == len(specs)
    turns = {(np.sign(s.wz), round(s.height, 2)) for s in specs if s.wz != 0.0}
    assert turns == {(1.0, 0.25), (1.0, 0.35), (-1.0, 0.25), (-1.0, 0.35)}
    sideways = {(np.sign(s.vy), round(s.height, 2)) for s in specs if s.vy != 0.0}
    assert sideways == {(1.0, 0.2), (1.0, 0.3), (-1.0, 0.2), (-1.0, 0.3)}
    # a sideways clip goes forward at the default height and backward at the low one, in either direction
    for s in specs:
        if s.vy != 0.0:
            assert (s.vx > 0) == (round(s.height, 2) == 0.3)
    assert all(s.params == (0.5, 0.0, 0.5, 0.5, 2.0) for s in specs)
