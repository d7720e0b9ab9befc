"""Tracking a CAMP clip with the simulated Go1: only policy actions drive the robot, the recording is reproducible
from them, follows its clip, and a clip the robot cannot follow is rejected. Small: one clip, 0.4 s lead-in."""

from dataclasses import replace

import mujoco
import numpy as np
import pytest

from legged_gait.motion.dataset import FPS, paper_mask, speed_errors
from legged_gait.motion.tracking import (
    ClipReference,
    Go1Sim,
    TrackingCfg,
    _cross,
    distribute_forces,
    inverse_dynamics,
    track_clip,
)
from legged_gait.motion.tracking_dataset import (
    fidelity_cost,
    track_dataset,
    tracked_dataset,
    tracking_metrics,
    tracking_problems,
)
from legged_gait.motion.trajopt import GRAVITY
from legged_gait.robots import go1
from legged_gait.utils.config import ConfigError, ensure_checked

SHORT = TrackingCfg(lead_in_s=0.4, record_s=1.0)


@pytest.fixture(scope="module")
def trot(data):
    """The paper's trotting clip at 4 Hz (0.5 m/s)."""
    paper = np.flatnonzero(paper_mask(data))
    c = next(i for i in paper if data["gait_names"][i] == "trotting" and data["gait_params"][i, 4] == 4.0)
    return ClipReference.from_dataset(data, int(c))


@pytest.fixture(scope="module")
def tracked(sim, trot):
    return track_clip(sim, trot, SHORT)


def test_only_policy_actions_drive_the_robot(sim, trot, tracked):
    """Replaying the recorded actions open loop (target = nominal + scale * a, nothing else) from the clip's first
    frame reproduces the recorded window; every action is inside the policy's band."""
    assert np.abs(tracked.actions).max() <= SHORT.action_bound + 1e-9
    assert tracked.start == lead_steps(trot, SHORT) and tracked.states.shape == (int(SHORT.record_s * FPS) + 1, 30)
    model = sim.model
    mjd = mujoco.MjData(model)
    mjd.qpos[:], mjd.qvel[:] = trot.qpos[0], trot.qvel[0]
    mujoco.mj_forward(model, mjd)
    replay = []
    for step, action in enumerate(tracked.actions):
        if step >= tracked.start:
            replay.append(np.concatenate([mjd.qpos[7:], mjd.qvel[6:]]))
        mjd.ctrl[:] = go1.NOMINAL_JOINT_POS + go1.ACTION_SCALE * action
        for _ in range(4):
            mujoco.mj_step(model, mjd)
    replay.append(np.concatenate([mjd.qpos[7:], mjd.qvel[6:]]))
    np.testing.assert_allclose(np.array(replay), tracked.states[:, :24], atol=1e-6)
    assert np.all(mjd.xfrc_applied == 0.0)


def lead_steps(ref, cfg):
    from legged_gait.motion.tracking import lead_in_steps

    return lead_in_steps(ref, cfg)


def test_tracked_clip_follows_its_reference(trot, tracked):
    metrics = tracking_metrics(tracked, trot)
    assert tracking_problems(metrics, trot, SHORT) == []
    assert metrics["joint_rms"] < 0.1 and metrics["height_error"] < 0.02 and metrics["contact_match"] > 0.85
    assert metrics["mean_vx"] == pytest.approx(0.5, abs=0.05)
    # the recorded window starts at the reference's phase 0: frame 0 has the contacts of frame 25, two whole cycles
    # later at 4 Hz (one cycle is 12.5 frames, so frame 12 is half a frame early: a foot may be touching down)
    cycles = 2 * FPS / trot.gait_params[4]
    assert cycles == int(cycles) and tracked.contact[0].tolist() == tracked.contact[int(cycles)].tolist()


def test_a_clip_the_robot_cannot_follow_is_rejected(sim, data, trot):
    """The same clip with its trunk 12 cm higher (legs too short for it): rejected, the reason named."""
    lifted = replace(trot, qpos=trot.qpos.copy(), cycle_from=trot.cycle_from + [0, 0, 0.12])
    lifted.qpos[:, 2] += 0.12
    lifted.cycle_to = trot.cycle_to + [0, 0, 0.12]
    tracked = track_clip(sim, lifted, SHORT)
    problems = tracking_problems(tracking_metrics(tracked, lifted), lifted, SHORT)
    assert any("height error" in p for p in problems), problems


def test_reference_repeats_under_the_cycle_map(trot):
    """Step P + k of the reference is frame k moved by the cycle map (yaw ``cycle_yaw`` about the first frame, then
    to the last frame), same joints and base-frame velocity; the mean base-frame velocity is the command's."""
    p = trot.period
    c, s = np.cos(trot.cycle_yaw), np.sin(trot.cycle_yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    for k in (0, 7, p - 1):
        qpos, qvel, frame = trot.at(p + k)
        assert frame == k
        np.testing.assert_allclose(qpos[:3], rot @ (trot.qpos[k, :3] - trot.cycle_from) + trot.cycle_to, atol=1e-9)
        np.testing.assert_allclose(qpos[7:], trot.qpos[k, 7:], atol=1e-12)
        np.testing.assert_allclose(_rot(qpos[3:7]), rot @ _rot(trot.qpos[k, 3:7]), atol=1e-9)
        np.testing.assert_allclose(qvel[3:], trot.qvel[k, 3:], atol=1e-12)
        np.testing.assert_allclose(qvel[:3], rot @ trot.qvel[k, :3], atol=1e-9)
    assert abs(trot.cycle_yaw) < 0.05  # a straight clip
    body_v = np.einsum("fji,fj->fi", _rot(trot.qpos[:-1, 3:7]), trot.qvel[:-1, :3]).mean(0)
    np.testing.assert_allclose(body_v[:2], trot.command[:2], atol=1e-6)


def _rot(quat):
    from legged_gait.motion.kinematics import quat_to_rotmat

    return quat_to_rotmat(quat)


def test_inverse_dynamics_carries_the_weight(sim, trot):
    """Over a cycle the ground supplies the robot's weight; the stance feet's forces supply the base wrench."""
    ff = inverse_dynamics(sim, trot, TrackingCfg())
    assert ff.wrench[:-1, 2].mean() == pytest.approx(sim.mass * GRAVITY, rel=0.05)
    assert np.abs(ff.forces[:-1, :, 2].sum(1).mean() - sim.mass * GRAVITY) < 0.1 * sim.mass * GRAVITY
    assert np.all(ff.forces[..., 2] >= 0.0)


def test_the_feedforward_is_computed_once_per_force_setting(sim, data, trot):
    """A search tracks one reference with many settings: those that distribute the forces alike share one inverse
    dynamics (equal to a fresh one), a setting that distributes them otherwise gets its own, and a recording made
    through the shared one equals a recording from a fresh reference."""
    ref = ClipReference.from_dataset(data, 0)
    first = ref.feedforward(sim, TrackingCfg())
    assert ref.feedforward(sim, TrackingCfg(kp_attitude=300.0, target_offsets=(0.1, 0.0, 0.0, 0.0))) is first
    pressed = ref.feedforward(sim, TrackingCfg(min_stance_force=15.0))
    assert pressed is not first and len(ref.feedforward_cache) == 2
    fresh = inverse_dynamics(sim, ref, TrackingCfg(min_stance_force=15.0))
    np.testing.assert_array_equal(pressed.forces, fresh.forces)
    assert not np.array_equal(pressed.forces, first.forces)
    again = track_clip(sim, ref, SHORT)
    np.testing.assert_array_equal(again.states, track_clip(sim, ClipReference.from_dataset(data, 0), SHORT).states)


def test_the_batched_cross_product_is_numpy_s():
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=3), rng.normal(size=(4, 3))
    np.testing.assert_array_equal(_cross(a, b), np.cross(a, b))


def test_track_dataset_keeps_and_stores_clips(data, trot):
    """track_dataset on two clips: kept clips come back in the file format, with their source index, and pass the
    dataset's speed check."""
    clips = np.array([0, 2])
    rows = track_dataset(data, replace(SHORT, lead_in_s=0.5), variants=({},), clips=clips)
    kept = [r for r in rows if not r.problems]
    assert [r.clip for r in rows] == clips.tolist() and kept
    out = tracked_dataset(rows, data)
    assert out["states"].shape == (len(kept), int(SHORT.record_s * FPS) + 1, 30)
    assert out["source_clip"].tolist() == [r.clip for r in kept]
    err, allowed = speed_errors(out)
    assert np.all(err <= allowed)


def test_track_dataset_can_keep_the_setting_that_best_shows_the_gait(data):
    """select="fidelity" tries every setting and keeps, of those that pass, the one of least fidelity_cost; with a
    single setting it keeps what select="first" keeps."""
    cfg = replace(SHORT, lead_in_s=0.5)
    variants = ({}, {"kp_attitude": 300.0, "kd_attitude": 30.0}, {"min_stance_force": 15.0})
    (first,) = track_dataset(data, cfg, variants=variants[:1], clips=np.array([2]))
    (same,) = track_dataset(data, cfg, variants=variants[:1], clips=np.array([2]), select="fidelity")
    assert same.variant == first.variant == 0 and same.metrics == first.metrics
    (best,) = track_dataset(data, cfg, variants=variants, clips=np.array([2]), select="fidelity")
    ref = ClipReference.from_dataset(data, 2)
    costs = []
    sim = Go1Sim()
    for overrides in variants:
        setting = replace(cfg, **overrides)
        tracked = track_clip(sim, ref, setting)
        ok = not tracking_problems(tracking_metrics(tracked, ref), ref, setting)
        costs.append(fidelity_cost(tracked, ref) if ok else np.inf)
    assert best.variant == int(np.argmin(costs)) and np.isfinite(min(costs))
    with pytest.raises(ValueError, match="select"):
        track_dataset(data, cfg, variants=({},), clips=np.array([2]), select="best")


def test_fidelity_cost_prefers_the_scheduled_contacts(trot, tracked):
    """A recording whose feet follow the schedule costs less than one with a foot that lifts mid-stance."""
    from legged_gait.motion.dataset import stance_mask

    schedule = stance_mask(np.arange(tracked.grf.shape[0]) / FPS, trot.gait_params)
    good = replace(
        tracked, grf=np.where(schedule[..., None], [0.0, 0.0, 50.0], 0.0), states=np.zeros_like(tracked.states)
    )
    grf = good.grf.copy()
    leg = 2
    mid = next(k for k in range(2, len(schedule) - 2) if schedule[k - 2 : k + 3, leg].all())  # inside a stance
    grf[mid, leg] = 0.0
    bad = replace(good, grf=grf)
    assert fidelity_cost(good, trot) < 2.0 and fidelity_cost(bad, trot) > 10.0


def test_min_stance_force_presses_the_light_feet():
    """Three feet in a row (levers +0.3, -0.1, -0.2 m about the pitch axis) under a wrench whose least-norm split
    leaves the last foot light (12.6 N): with min_stance_force 15 N it pushes 15 N and the others still supply the
    wrench (65 N and 20 N)."""
    levers = np.array([0.3, -0.1, -0.2])
    jac = np.zeros((9, 6))  # rows: 3 feet x (x, y, z); columns: base force (3), base torque (3)
    for i, lever in enumerate(levers):
        jac[3 * i : 3 * i + 3, 0:3] = np.eye(3)
        jac[3 * i + 2, 4] = lever  # a vertical force at the lever pitches the base
    wrench = np.array([0.0, 0.0, 100.0, 0.0, 14.5, 0.0])
    prior = np.zeros((3, 3))
    f0, r0 = distribute_forces(jac, wrench, prior, TrackingCfg())
    f1, r1 = distribute_forces(jac, wrench, prior, TrackingCfg(min_stance_force=15.0))
    assert f0[2, 2] == pytest.approx(12.6, abs=0.2) and np.abs(r0).max() < 0.1
    np.testing.assert_allclose(f1[:, 2], [65.0, 20.0, 15.0], atol=0.2)
    assert np.abs(r1).max() < 0.1


def test_config_errors_name_the_field():
    with pytest.raises(ConfigError, match="max_joint_rms"):
        ensure_checked(TrackingCfg(max_joint_rms=-1.0))
