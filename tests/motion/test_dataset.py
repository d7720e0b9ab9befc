"""The committed CAMP dataset: format, gait schedules, physics of its clips, MuJoCo replay, reproducibility."""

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
    stance_mask,
    validate_camp_dataset,
)
from legged_gait.motion.kinematics import forward_kinematics, quat_to_rotmat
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


def clip_feet(data, c):
    """World foot positions (F, 4, 3) of clip c by FK of its joint positions."""
    return forward_kinematics(data["base_pos"][c], data["base_quat"][c], data["states"][c, :, JOINT_POS])


def test_file_holds_the_paper_table_as_its_paper_subset(data):
    assert CAMP_DATASET.stat().st_size < 6_000_000  # committed: keep it a few MB
    paper = select_subset(data, "paper")
    expected = [(g, f) for g in CAMP_GAITS for f in CAMP_FREQS]
    assert [(str(g), float(p[4])) for g, p in zip(paper["gait_names"], paper["gait_params"])] == expected
    for name, params in zip(paper["gait_names"], paper["gait_params"]):
        np.testing.assert_allclose(params[:4], CAMP_GAITS[str(name)])
    np.testing.assert_allclose(paper["command"], np.tile([PAPER_SPEED, 0.0, 0.0], (10, 1)))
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
            assert (same & ~data["paper"]).sum() >= 5, (gait, f)


def test_contact_pattern_matches_schedule(data):
    """Foot heights from FK: on the ground at every scheduled stance frame, clearly lifted mid-swing."""
    times = clip_times()
    for c, params in enumerate(data["gait_params"]):
        height = clip_feet(data, c)[..., 2] - FOOT_RADIUS
        stance = stance_mask(times, params)
        swing_progress = (leg_phases(times, params) - params[3]) / (1.0 - params[3])
        mid_swing = ~stance & (swing_progress > 0.25) & (swing_progress < 0.75)
        assert mid_swing.sum() > 10
        assert np.abs(height[stance]).max() < 1e-3, data["gait_names"][c]
        assert height[mid_swing].min() > 0.01, data["gait_names"][c]
        assert height.min() > -1e-3


def test_stance_feet_do_not_slide(data):
    times = clip_times()
    for c, params in enumerate(data["gait_params"]):
        feet = clip_feet(data, c)
        stance = stance_mask(times, params)
        cycle = np.floor(times[:, None] * params[4] + np.array([0.0, *params[:3]]))  # index of the leg's stance
        same_stance = stance[1:] & stance[:-1] & (cycle[1:] == cycle[:-1])
        slip = np.linalg.norm(np.diff(feet, axis=0), axis=-1)[same_stance]
        assert slip.size > 20 and slip.max() < 1e-3, data["gait_names"][c]


def test_joint_positions_and_velocities_within_limits(data):
    q = data["states"][..., JOINT_POS]
    assert np.all(q >= JOINT_LOWER) and np.all(q <= JOINT_UPPER)
    limits = np.array([VELOCITY_LIMIT[j] for j in ("hip", "thigh", "calf")] * 4)
    assert np.all(np.abs(data["states"][..., JOINT_VEL]) < limits)


def test_grf_zero_in_swing_and_flight_is_ballistic(data):
    """No force on a swinging foot; in flight (pronking) the COM falls with g and angular momentum is constant."""
    times = clip_times()
    _, com_offset, inertia = composite_rigid_body()
    flights = {}
    for c, params in enumerate(data["gait_params"]):
        stance = stance_mask(times, params)
        assert np.all(data["grf"][c][~stance] == 0.0)
        assert np.all(data["grf"][c][..., 2] >= 0.0)
        flight = ~stance.any(axis=1)
        inner = flight[1:-1] & flight[:-2] & flight[2:]
        flights[str(data["gait_names"][c])] = flights.get(str(data["gait_names"][c]), 0) + int(inner.sum())
        if not inner.any():
            continue
        rot = quat_to_rotmat(data["base_quat"][c])
        com = data["base_pos"][c] + rot @ com_offset
        acc = (com[2:] - 2 * com[1:-1] + com[:-2]) / DT**2
        np.testing.assert_allclose(acc[inner], np.tile([0.0, 0.0, -GRAVITY], (inner.sum(), 1)), atol=0.02)
        momentum = np.einsum("fij,jk,fk->fi", rot, inertia, data["states"][c, :, BASE_ANG_VEL])
        both = flight[1:] & flight[:-1]
        assert np.abs(np.diff(momentum, axis=0)[both]).max() < 1e-3
    # pronking has flight phases at both frequencies; with phi_stance = 0.5 and offsets 0 / 0.5 the table's
    # bounding (like trotting and pacing) always has one leg pair on the ground, so it has none
    assert flights["pronking"] > 50


def test_paper_clips_flight_phases(data):
    """With phi_stance = 0.5 and offsets 0 / 0.5 the table's bounding (like trotting and pacing) always has one
    leg pair on the ground; pronking flies."""
    times = clip_times()
    for c in np.flatnonzero(data["paper"]):
        flight = ~stance_mask(times, data["gait_params"][c]).any(axis=1)
        assert flight.any() == (str(data["gait_names"][c]) == "pronking")


def test_clips_are_periodic_under_the_commanded_twist(data):
    """Last frame = first frame in the CAMP state (base frame); the trunk moves as the command's planar pose:
    heading + omega_z T, position Rz(omega_z T) p(0) + o(T) (legged_gait.motion.trajopt.planar_pose)."""
    duration = clip_times()[-1]
    np.testing.assert_allclose(data["command"][:, 0], data["speed"])
    for c in range(len(data["gait_names"])):
        states, base_pos, cmd = data["states"][c], data["base_pos"][c], data["command"][c]
        np.testing.assert_allclose(states[-1], states[0], atol=2e-4)
        origin, heading = planar_pose(np.array(duration), cmd)
        rot = np.array([[np.cos(heading), -np.sin(heading)], [np.sin(heading), np.cos(heading)]])
        np.testing.assert_allclose(base_pos[-1, :2], rot @ base_pos[0, :2] + origin, atol=1e-4)
        np.testing.assert_allclose(base_pos[-1, 2], base_pos[0, 2], atol=1e-5)
        displacement = base_pos[-1] - base_pos[0]
        # the mean yaw rate and the mean base-frame velocity are the command
        assert states[:-1, 29].mean() == pytest.approx(cmd[2], abs=0.03)
        # the base velocity (base frame) integrates to that displacement in the world
        world_vel = np.einsum("fij,fj->fi", quat_to_rotmat(data["base_quat"][c]), states[:, BASE_LIN_VEL])
        np.testing.assert_allclose(np.trapezoid(world_vel, dx=DT, axis=0), displacement, atol=5e-3)


def test_mujoco_kinematic_replay(data):
    """Set qpos = [base_pos, base_quat, joints] in native MuJoCo: no robot geom but the feet touches the ground,
    feet in stance are on it, MuJoCo's feet agree with our FK."""
    model = mujoco.MjModel.from_xml_path(str(GO1_XML))
    mjd = mujoco.MjData(model)
    adr = np.array([model.jnt_qposadr[model.joint(name).id] for name in JOINT_NAMES])
    feet_ids = np.array([model.geom(name).id for name in FOOT_NAMES])
    others = np.setdiff1d(np.arange(model.ngeom), feet_ids)
    trunk = model.body("trunk").id
    trunk_geoms = np.flatnonzero(model.geom_bodyid == trunk)
    assert trunk_geoms.size >= 2
    times = clip_times()
    for c, params in enumerate(data["gait_params"]):
        stance = stance_mask(times, params)
        fk_feet = clip_feet(data, c)
        lowest = np.empty((NUM_FRAMES, model.ngeom))
        feet = np.empty((NUM_FRAMES, 4, 3))
        for f in range(NUM_FRAMES):
            mjd.qpos[:3] = data["base_pos"][c, f]
            mjd.qpos[3:7] = data["base_quat"][c, f]
            mjd.qpos[adr] = data["states"][c, f, JOINT_POS]
            mujoco.mj_kinematics(model, mjd)
            # lowest point of each geom's bounding box (geom_aabb: centre, half sizes in the geom frame)
            rot_z = mjd.geom_xmat.reshape(-1, 3, 3)[:, 2, :]
            center, half = model.geom_aabb[:, :3], model.geom_aabb[:, 3:]
            lowest[f] = mjd.geom_xpos[:, 2] + np.sum(rot_z * center, 1) - np.sum(np.abs(rot_z) * half, 1)
            feet[f] = mjd.geom_xpos[feet_ids]
        name = str(data["gait_names"][c])
        assert lowest[:, trunk_geoms].min() > 0.03 - 1e-4, name
        assert lowest[:, others].min() > 0.0, name
        np.testing.assert_allclose(feet, fk_feet, atol=1e-5)
        foot_bottom = feet[..., 2] - model.geom_size[feet_ids, 0]
        assert np.abs(foot_bottom[stance]).max() < 2e-3, name
        assert foot_bottom.min() > -2e-3, name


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


def test_script_reproduces_a_committed_clip(tmp_path, data):
    """The generator run for one gait gives the committed clip (the file is what the script produces)."""
    pytest.importorskip("casadi")
    from legged_gait.scripts.generate_camp_dataset import main

    out = tmp_path / "one.npz"
    args = ["--subset", "paper", "--gaits", "trotting", "--freqs", "4", "--out", str(out), "--plots", str(tmp_path)]
    assert main(args) == 0
    one = load_camp_dataset(out)
    c = [
        i
        for i, (g, p, paper) in enumerate(zip(data["gait_names"], data["gait_params"], data["paper"]))
        if g == "trotting" and p[4] == 4 and paper
    ]
    for key in ("states", "base_pos", "base_quat", "grf"):
        np.testing.assert_allclose(one[key][0], data[key][c[0]], atol=1e-4, err_msg=key)
    assert (tmp_path / "trotting_4hz.png").stat().st_size > 1000
    assert "| trotting | 4.0 | Solve_Succeeded |" in (tmp_path / "summary.md").read_text()


def test_script_small_subset_reproduces_the_committed_grid_clips(tmp_path, data):
    """``--subset small`` (the grid of trotting at 4 Hz, phi_stance 0.5) gives the committed clips of that
    condition, bit for bit up to float32 rounding (deterministic regeneration), and its summary and figures."""
    pytest.importorskip("casadi")
    from legged_gait.scripts.generate_camp_dataset import main

    out = tmp_path / "small.npz"
    assert main(["--subset", "small", "--out", str(out), "--plots", str(tmp_path)]) == 0
    small = load_camp_dataset(out)
    assert not small["paper"].any() and len(small["gait_names"]) >= 7
    grid = ~data["paper"] & (data["gait_names"] == "trotting")
    grid &= np.all(np.abs(data["gait_params"] - [0.5, 0.5, 0.0, 0.5, 4.0]) < 1e-6, axis=1)
    committed = np.flatnonzero(grid)
    assert len(committed) == len(small["gait_names"])
    for key in ("states", "base_pos", "base_quat", "grf", "command", "base_height"):
        np.testing.assert_allclose(small[key], data[key][committed], atol=1e-4, err_msg=key)
    assert "| trotting | 4 | 0.5 |" in (tmp_path / "summary.md").read_text()
    assert (tmp_path / "grid_coverage.png").stat().st_size > 1000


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
