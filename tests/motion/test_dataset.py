"""The CAMP data: the committed (tracked) dataset's format, coverage, contacts and simulated physics; the
trajectory-optimization source clips (generated here, ``--subset small``) for the optimization's own guarantees;
the two-stage pipeline reproduces the committed clips."""

import re

import mujoco
import numpy as np
import pytest

from legged_gait.motion.dataset import (
    BASE_ANG_VEL,
    BASE_LIN_VEL,
    CAMP_FREQS,
    CAMP_GAITS,
    FPS,
    JOINT_POS,
    JOINT_VEL,
    LIMIT_TOLERANCE,
    NUM_FRAMES,
    PAPER_HEIGHT,
    PAPER_SPEED,
    clip_times,
    condition_grid,
    leg_phases,
    load_camp_dataset,
    paper_mask,
    save_camp_dataset,
    select_subset,
    speed_errors,
    stance_mask,
    validate_camp_dataset,
)
from legged_gait.motion.kinematics import forward_kinematics, quat_to_rotmat
from legged_gait.motion.tracking_dataset import contact_match
from legged_gait.motion.trajopt import GRAVITY, composite_rigid_body, planar_pose
from legged_gait.robots.go1 import (
    CAMP_DATASET,
    FOOT_NAMES,
    FOOT_RADIUS,
    GO1_XML,
    JOINT_LOWER,
    JOINT_NAMES,
    JOINT_UPPER,
    VELOCITY_LIMIT,
)

DT = 1.0 / FPS


@pytest.fixture(scope="module")
def data():
    return load_camp_dataset(CAMP_DATASET)


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    """Trajectory-optimization clips of ``generate_camp_dataset --subset small`` (trotting, 4 Hz, phi_stance 0.5)."""
    pytest.importorskip("casadi")
    from legged_gait.scripts.generate_camp_dataset import main

    folder = tmp_path_factory.mktemp("trajopt")
    assert main(["--subset", "small", "--out", str(folder / "small.npz"), "--plots", str(folder)]) == 0
    return load_camp_dataset(folder / "small.npz", check_speed=False), folder


def clip_feet(data, c):
    """World foot positions (F, 4, 3) of clip c by FK of its joint positions."""
    return forward_kinematics(data["base_pos"][c], data["base_quat"][c], data["states"][c, :, JOINT_POS])


# the paper's pronking at 2 Hz (phi_stance 0.5, half the cycle in flight): the simulated Go1 followed only its table
# clip (0.5 m/s) and stepping in place, both by the per-clip offset search (dataset 7, docs/motion/fidelity.md);
# its other clips land the trunk on the ground, so that condition has one grid clip
SHORT_PAPER_CONDITIONS = {("pronking", 2.0)}


def test_file_holds_the_paper_table_as_its_paper_subset(data):
    assert CAMP_DATASET.stat().st_size < 6_000_000  # committed: keep it a few MB
    paper = select_subset(data, "paper")
    expected = [(g, f) for g in CAMP_GAITS for f in CAMP_FREQS]  # all ten since dataset 7
    assert [(str(g), float(p[4])) for g, p in zip(paper["gait_names"], paper["gait_params"])] == expected
    for name, params in zip(paper["gait_names"], paper["gait_params"]):
        np.testing.assert_allclose(params[:4], CAMP_GAITS[str(name)])
    np.testing.assert_allclose(paper["command"], np.tile([PAPER_SPEED, 0.0, 0.0], (len(expected), 1)))
    np.testing.assert_allclose(paper["base_height"], PAPER_HEIGHT)
    assert paper["states"].shape == (len(expected), NUM_FRAMES, 30)
    assert data["states"].dtype == np.float32
    assert int(data["fps"]) == 50
    assert tuple(data["joint_names"]) == JOINT_NAMES
    assert select_subset(data, "all") is data
    # files without the ``paper`` flags: every clip at a table point (also grid clips that happen to match)
    fallback = paper_mask({k: v for k, v in data.items() if k != "paper"})
    assert fallback[data["paper"]].all() and fallback.sum() < 2 * data["paper"].sum()
    with pytest.raises(ValueError, match="subset"):
        select_subset(data, "table")


def test_grid_covers_speeds_turns_heights_and_the_common_group_conditions(data):
    """Every gait has clips at several (phi_stance, f) conditions covering f in [1, 4] Hz, forward and backward
    speeds well away from 0.5 m/s, both turning directions, both sideways directions, trunk heights 0.15..0.35."""
    names = data["gait_names"].astype(str)
    grid = condition_grid(data)
    assert sorted(grid) == sorted(["walk", "trot", "pace", "pronk", "bound"])
    for gait in CAMP_GAITS:
        mine = names == gait
        cmd, height, params = data["command"][mine], data["base_height"][mine], data["gait_params"][mine]
        assert mine.sum() >= 40, gait
        assert set(params[:, 4].tolist()) >= {1.0, 2.0, 3.0, 4.0}, gait
        assert len({round(float(p), 4) for p in params[:, 3]}) >= 3, gait
        assert cmd[:, 0].max() > 1.0 and cmd[:, 0].min() < -0.5, gait
        assert cmd[:, 1].max() > 0.1 and cmd[:, 1].min() < -0.1, gait
        assert cmd[:, 2].max() > 0.5 and cmd[:, 2].min() < -0.5, gait
        assert height.min() <= 0.15 + 1e-6 and height.max() >= 0.35 - 1e-6, gait
    # the paper's table conditions are grid conditions too (clips at other speeds under the same g^p)
    for gait, table in CAMP_GAITS.items():
        for f in CAMP_FREQS:
            same = (names == gait) & np.all(np.abs(data["gait_params"] - [*table, f]) < 1e-6, axis=1)
            assert (same & ~data["paper"]).sum() >= (1 if (gait, f) in SHORT_PAPER_CONDITIONS else 5), (gait, f)


def test_trajopt_contact_pattern_matches_schedule(source):
    """Source clips, foot heights from FK: on the ground at every scheduled stance frame, lifted mid-swing."""
    src, _ = source
    times = clip_times()
    for c, params in enumerate(src["gait_params"]):
        height = clip_feet(src, c)[..., 2] - FOOT_RADIUS
        stance = stance_mask(times, params)
        swing_progress = (leg_phases(times, params) - params[3]) / (1.0 - params[3])
        mid_swing = ~stance & (swing_progress > 0.25) & (swing_progress < 0.75)
        assert mid_swing.sum() > 10
        assert np.abs(height[stance]).max() < 1e-3
        assert height[mid_swing].min() > 0.01
        assert height.min() > -1e-3


def test_contact_pattern_matches_schedule(data):
    """Committed clips: the simulated foot contacts (force > 1 N) follow the schedule on >= 80 % of the (frame,
    foot) pairs away from a scheduled touch-down / lift-off; a foot in contact is on the ground (FK), a foot that
    the schedule has in mid-swing is off it."""
    times = np.arange(data["states"].shape[1]) / FPS
    lifted, mid_total, on_ground = 0, 0, []
    for c, params in enumerate(data["gait_params"]):
        contact = data["grf"][c][..., 2] > 1.0
        stance = stance_mask(times, params)
        assert contact_match(contact, stance) >= 0.8, (c, data["gait_names"][c])
        height = clip_feet(data, c)[..., 2] - FOOT_RADIUS
        on_ground.append(np.abs(height[contact]))
        swing_progress = (leg_phases(times, params) - params[3]) / (1.0 - params[3])
        mid_swing = ~stance & (swing_progress > 0.25) & (swing_progress < 0.75)
        lifted += int((height[mid_swing] > 0.01).sum())
        mid_total += int(mid_swing.sum())
    assert lifted > 0.9 * mid_total
    # MuJoCo's soft contact lets a loaded foot sink by up to ~1 cm; the force is the one of the frame's last physics
    # step (5 ms before the state), so a foot lifting off may be a few mm up already
    on_ground = np.concatenate(on_ground)
    assert np.percentile(on_ground, 99) < 0.015 and on_ground.max() < 0.03


def test_trajopt_stance_feet_do_not_slide(source):
    src, _ = source
    times = clip_times()
    for c, params in enumerate(src["gait_params"]):
        feet = clip_feet(src, c)
        stance = stance_mask(times, params)
        cycle = np.floor(times[:, None] * params[4] + np.array([0.0, *params[:3]]))  # index of the leg's stance
        same_stance = stance[1:] & stance[:-1] & (cycle[1:] == cycle[:-1])
        slip = np.linalg.norm(np.diff(feet, axis=0), axis=-1)[same_stance]
        assert slip.size > 20 and slip.max() < 1e-3


def test_feet_in_contact_barely_slide(data):
    """Committed clips: a foot loaded in two consecutive frames moves little (rolling sphere, friction 0.8)."""
    slips = []
    for c in range(len(data["gait_names"])):
        feet = clip_feet(data, c)
        loaded = data["grf"][c][..., 2] > 20.0
        both = loaded[1:] & loaded[:-1]
        slips.append(np.linalg.norm(np.diff(feet[..., :2], axis=0), axis=-1)[both])
    slip = np.concatenate(slips)
    assert slip.size > 1000
    assert np.median(slip) < 2e-3 and np.percentile(slip, 99) < 1.5e-2


def test_joint_positions_and_velocities_within_limits(data):
    q = data["states"][..., JOINT_POS]
    assert np.all(q >= JOINT_LOWER - LIMIT_TOLERANCE) and np.all(q <= JOINT_UPPER + LIMIT_TOLERANCE)
    limits = np.array([VELOCITY_LIMIT[j] for j in ("hip", "thigh", "calf")] * 4)
    assert np.all(np.abs(data["states"][..., JOINT_VEL]) < limits)


def test_trajopt_grf_zero_in_swing(source):
    src, _ = source
    times = clip_times()
    for c, params in enumerate(src["gait_params"]):
        stance = stance_mask(times, params)
        assert np.all(src["grf"][c][~stance] == 0.0)
        assert np.all(src["grf"][c][..., 2] >= 0.0)


def test_simulated_forces_carry_the_weight(data):
    """Committed clips: over a clip (whole gait cycles, about periodic) the feet's vertical forces average to the
    robot's weight; no force on a foot off the ground."""
    weight = composite_rigid_body()[0] * GRAVITY
    mean_fz = data["grf"][..., 2].sum(-1).mean(-1)
    np.testing.assert_allclose(mean_fz, weight, rtol=0.12)
    assert np.all(data["grf"][..., 2] >= -1e-3)


def test_paper_clips_flight_phases(data):
    """With phi_stance = 0.5 and offsets 0 / 0.5 the table's bounding (like trotting and pacing) always has one
    leg pair on the ground; pronking flies."""
    times = np.arange(data["states"].shape[1]) / FPS
    for c in np.flatnonzero(data["paper"]):
        flight = ~stance_mask(times, data["gait_params"][c]).any(axis=1)
        assert flight.any() == (str(data["gait_names"][c]) == "pronking")


def test_trajopt_clips_are_periodic_under_the_commanded_twist(source):
    """Source clips: last frame = first frame in the CAMP state (base frame); the trunk moves as the command's
    planar pose: heading + omega_z T, position Rz(omega_z T) p(0) + o(T) (legged_gait.motion.trajopt.planar_pose)."""
    src, _ = source
    duration = clip_times()[-1]
    np.testing.assert_allclose(src["command"][:, 0], src["speed"])
    for c in range(len(src["gait_names"])):
        states, base_pos, cmd = src["states"][c], src["base_pos"][c], src["command"][c]
        np.testing.assert_allclose(states[-1], states[0], atol=2e-4)
        origin, heading = planar_pose(np.array(duration), cmd)
        rot = np.array([[np.cos(heading), -np.sin(heading)], [np.sin(heading), np.cos(heading)]])
        np.testing.assert_allclose(base_pos[-1, :2], rot @ base_pos[0, :2] + origin, atol=1e-4)
        np.testing.assert_allclose(base_pos[-1, 2], base_pos[0, 2], atol=1e-5)
        displacement = base_pos[-1] - base_pos[0]
        assert states[:-1, 29].mean() == pytest.approx(cmd[2], abs=0.03)
        world_vel = np.einsum("fij,fj->fi", quat_to_rotmat(src["base_quat"][c]), states[:, BASE_LIN_VEL])
        np.testing.assert_allclose(np.trapezoid(world_vel, dx=DT, axis=0), displacement, atol=5e-3)


def test_clips_move_at_their_command(data):
    """Committed clips: the speed check (mean base-frame (v_x, v_y) within 10 %, at least 5 cm/s, of the command),
    the yaw rate within max(0.15 rad/s, 10 %); the stored trunk pose integrates the stored base velocity."""
    err, allowed = speed_errors(data)
    assert np.all(err <= allowed)
    wz = data["states"][:, :-1, BASE_ANG_VEL][..., 2].mean(1)
    assert np.all(np.abs(wz - data["command"][:, 2]) <= np.maximum(0.15, 0.1 * np.abs(data["command"][:, 2])) + 1e-6)
    for c in range(0, len(data["gait_names"]), 25):
        world_vel = np.einsum("fij,fj->fi", quat_to_rotmat(data["base_quat"][c]), data["states"][c, :, BASE_LIN_VEL])
        displacement = data["base_pos"][c, -1] - data["base_pos"][c, 0]
        np.testing.assert_allclose(np.trapezoid(world_vel, dx=DT, axis=0), displacement, atol=0.02)


def test_mujoco_kinematic_replay(data):
    """Set qpos = [base_pos, base_quat, joints] in native MuJoCo: no colliding robot geom but the feet below the
    ground, the trunk >= 3 cm above it, MuJoCo's feet agree with our FK."""
    model = mujoco.MjModel.from_xml_path(str(GO1_XML))
    mjd = mujoco.MjData(model)
    adr = np.array([model.jnt_qposadr[model.joint(name).id] for name in JOINT_NAMES])
    feet_ids = np.array([model.geom(name).id for name in FOOT_NAMES])
    colliding = np.flatnonzero(model.geom_contype > 0)
    others = np.setdiff1d(colliding, feet_ids)
    trunk = model.body("trunk").id
    trunk_geoms = np.intersect1d(np.flatnonzero(model.geom_bodyid == trunk), colliding)
    assert trunk_geoms.size >= 2 and others.size >= 8
    frames = data["states"].shape[1]
    for c in range(0, len(data["gait_names"]), 7):
        fk_feet = clip_feet(data, c)
        lowest = np.empty((frames, model.ngeom))
        feet = np.empty((frames, 4, 3))
        for f in range(frames):
            mjd.qpos[:3] = data["base_pos"][c, f]
            mjd.qpos[3:7] = data["base_quat"][c, f]
            mjd.qpos[adr] = data["states"][c, f, JOINT_POS]
            mujoco.mj_kinematics(model, mjd)
            rot_z = mjd.geom_xmat.reshape(-1, 3, 3)[:, 2, :]
            center, half = model.geom_aabb[:, :3], model.geom_aabb[:, 3:]
            lowest[f] = mjd.geom_xpos[:, 2] + np.sum(rot_z * center, 1) - np.sum(np.abs(rot_z) * half, 1)
            feet[f] = mjd.geom_xpos[feet_ids]
        name = str(data["gait_names"][c])
        assert lowest[:, trunk_geoms].min() > 0.03 - 1e-3, name
        assert lowest[:, others].min() > -2e-3, name
        np.testing.assert_allclose(feet, fk_feet, atol=2e-4)
        foot_bottom = feet[..., 2] - model.geom_size[feet_ids, 0]
        assert foot_bottom.min() > -0.03, name  # MuJoCo's soft contact: a foot sinks ~2 mm loaded, < 2 cm on impact


def test_save_load_round_trip_and_validation(tmp_path, data):
    path = tmp_path / "camp.npz"
    save_camp_dataset(path, data)
    again = load_camp_dataset(path)
    assert again.keys() == data.keys()
    for key in data:
        np.testing.assert_array_equal(again[key], data[key])
    # same arrays -> same bytes
    path2 = tmp_path / "camp2.npz"
    save_camp_dataset(path2, again)
    assert path.read_bytes() == path2.read_bytes()

    broken = dict(data, joint_names=np.array(JOINT_NAMES[::-1]))
    with pytest.raises(ValueError, match="joint_names"):
        validate_camp_dataset(broken)
    states = data["states"].copy()
    states[0, 0, 2] = JOINT_UPPER[2] + 0.1
    with pytest.raises(ValueError, match="limits"):
        validate_camp_dataset(dict(data, states=states))
    with pytest.raises(ValueError, match="base_quat"):
        validate_camp_dataset(dict(data, base_quat=data["base_quat"][:, :-1]))
    with pytest.raises(ValueError, match="misses"):
        validate_camp_dataset({k: v for k, v in data.items() if k != "grf"})


def test_pipeline_reproduces_a_committed_clip(tmp_path, data):
    """The two stages run for one paper clip (optimization, then tracking) give the committed clip: the file is
    what the scripts produce."""
    pytest.importorskip("casadi")
    from legged_gait.scripts.generate_camp_dataset import main as optimize
    from legged_gait.scripts.track_camp_dataset import main as track

    src = tmp_path / "one.npz"
    args = ["--subset", "paper", "--gaits", "trotting", "--freqs", "4", "--out", str(src), "--plots", str(tmp_path)]
    assert optimize(args) == 0
    trajopt_summary = (tmp_path / "trajopt_summary.md").read_text()
    assert "| trotting | 4.0 | Solve_Succeeded |" in trajopt_summary
    # the run's own time, not a figure of another run (one clip solves in seconds)
    minutes = float(
        re.search(r"this run \(speed searches and rejected tries included\) ([0-9.]+) min", trajopt_summary)[1]
    )
    assert minutes < 5 and "no cache" in trajopt_summary and "37 min" not in trajopt_summary
    out = tmp_path / "tracked.npz"
    # the shipped file's rule: the production search (the settings of TRACKING_SHORTLIST, then seeded random ones)
    assert track(["--source", str(src), "--out", str(out), "--docs", str(tmp_path), "--select", "shortlist"]) == 0
    one = load_camp_dataset(out)
    c = [
        i
        for i, (g, p, paper) in enumerate(zip(data["gait_names"], data["gait_params"], data["paper"]))
        if g == "trotting" and p[4] == 4 and paper
    ]
    for key in ("states", "base_pos", "base_quat", "grf"):
        np.testing.assert_allclose(one[key][0], data[key][c[0]], atol=2e-3, err_msg=key)
    summary = (tmp_path / "summary.md").read_text()
    assert "1 of 1 clips kept" in summary and (tmp_path / "grid_coverage.png").stat().st_size > 1000


def test_trajopt_small_subset_writes_its_summary_and_figures(source):
    src, folder = source
    assert not src["paper"].any() and len(src["gait_names"]) >= 7
    assert "| trotting | 4 | 0.5 |" in (folder / "trajopt_summary.md").read_text()
    assert (folder / "grid_coverage.png").stat().st_size > 1000


def test_validation_of_the_optional_keys(data):
    validate_camp_dataset({k: v for k, v in data.items() if k not in ("command", "base_height", "paper")})
    with pytest.raises(ValueError, match="command has shape"):
        validate_camp_dataset(dict(data, command=data["command"][:, :2]))
    command = data["command"].copy()
    command[0, 0] += 0.1
    with pytest.raises(ValueError, match="differs from speed"):
        validate_camp_dataset(dict(data, command=command))
    with pytest.raises(ValueError, match="base_height"):
        validate_camp_dataset(dict(data, base_height=data["base_height"] + 1.0))
    with pytest.raises(ValueError, match="paper must be bool"):
        validate_camp_dataset(dict(data, paper=data["paper"].astype(np.int64)))
    with pytest.raises(ValueError, match="source_clip has shape"):
        validate_camp_dataset(dict(data, source_clip=data["source_clip"][:-1]))


def test_workers_solve_the_grid_in_order_with_the_clips_of_one_process(tmp_path, source):
    """``generate_camp_dataset --workers 2`` solves the grid's conditions in two processes (issue 31's generation
    time) and writes them in the grid's order, each with the clips one process makes (the ``source`` fixture's
    condition, solved alone in this process, is the second one here)."""
    from legged_gait.scripts.generate_camp_dataset import main, parse_args

    small, _ = source
    out = tmp_path / "two.npz"
    grid = ["--subset", "grid", "--gaits", "trotting", "--freqs", "4", "--stances", "0.75", "0.5"]
    assert main([*grid, "--workers", "2", "--out", str(out), "--plots", str(tmp_path)]) == 0
    two = load_camp_dataset(out, check_speed=False)
    n = len(small["states"])
    stance = two["gait_params"][:, 3]
    assert len(stance) > n and np.all(stance[:-n] == 0.75) and np.all(stance[-n:] == 0.5)
    for key in ("states", "base_pos", "base_quat", "grf", "command", "base_height"):
        np.testing.assert_array_equal(two[key][-n:], small[key], err_msg=key)
    assert "in 2 processes (`--workers`)" in (tmp_path / "trajopt_summary.md").read_text()
    with pytest.raises(SystemExit):
        parse_args(["--workers", "0"])
