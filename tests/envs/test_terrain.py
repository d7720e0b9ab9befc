"""Terrain package: tile geometry, height map vs. MuJoCo ray casts, evaluation tracks, scans, mujoco-warp load."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
import torch

from legged_gait.envs.terrain import (
    KIND_TO_TYPE,
    NUM_SCAN_POINTS,
    SCAN_X,
    SCAN_Y,
    HeightMap,
    TerrainCfg,
    add_terrain_to_spec,
    build_terrain_spec,
    generate_terrain,
    make_test_terrain,
    scan_points,
    terrain_geom_ids,
)
from legged_gait.utils.config import ConfigError, apply_overrides, check_config, from_dict, to_dict


@pytest.fixture(scope="module")
def terrain():
    return generate_terrain(TerrainCfg())


@pytest.fixture(scope="module")
def model_data(terrain):
    m = build_terrain_spec(terrain).compile()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    return m, d


def ray_heights(m: mujoco.MjModel, d: mujoco.MjData, xy: np.ndarray, z0: float = 20.0) -> np.ndarray:
    """Height of the first surface hit by a vertical ray from z0 down at each point of xy (K, 2)."""
    gid = np.zeros(1, dtype=np.int32)
    down = np.array([0.0, 0.0, -1.0])
    out = np.empty(len(xy))
    for k, (x, y) in enumerate(xy):
        dist = mujoco.mj_ray(m, d, np.array([x, y, z0]), down, None, 1, -1, gid)
        out[k] = z0 - dist if dist >= 0 else np.nan
    return out


def box_edge_distance(terrain, xy: np.ndarray) -> np.ndarray:
    """Distance (m) in xy from each point to the nearest vertical box face or tile border."""
    x, y = xy[:, 0], xy[:, 1]
    lo = terrain.box_pos[:, :2] - terrain.box_size[:, :2]
    hi = terrain.box_pos[:, :2] + terrain.box_size[:, :2]
    L = terrain.cfg.tile_size
    dist = np.minimum(np.abs(x / L - np.round(x / L)) * L, np.abs(y / L - np.round(y / L)) * L)
    for (lx, ly), (hx, hy) in zip(lo, hi):
        near_y = (y >= ly - 0.1) & (y <= hy + 0.1)
        near_x = (x >= lx - 0.1) & (x <= hx + 0.1)
        dx = np.minimum(np.abs(x - lx), np.abs(x - hx))
        dy = np.minimum(np.abs(y - ly), np.abs(y - hy))
        dist = np.minimum(dist, np.where(near_y, dx, np.inf))
        dist = np.minimum(dist, np.where(near_x, dy, np.inf))
    return dist


# ----------------------------------------------------------------------------------------------------------
# config


def test_config_defaults_validate_and_round_trip():
    cfg = check_config(TerrainCfg(), "terrain")
    assert cfg.num_cols == 10 and cfg.column_kinds[6] == "stairs_up"
    # the paper's five types in equal fifths
    types = [KIND_TO_TYPE[k] for k in cfg.column_kinds]
    assert [types.count(t) for t in range(5)] == [2, 2, 2, 2, 2]
    again = from_dict(TerrainCfg, to_dict(cfg))
    assert again == cfg
    apply_overrides(cfg, ["num_rows=5", "col_kinds=[rough, stairs_up]", "cols_per_kind=2"])
    assert cfg.num_rows == 5 and cfg.column_kinds == ("rough", "rough", "stairs_up", "stairs_up")
    with pytest.raises(ConfigError, match="col_kinds"):
        apply_overrides(cfg, ["col_kinds=[rough, lava]"])
    with pytest.raises(ConfigError, match="hfield_resolution"):
        apply_overrides(TerrainCfg(), ["hfield_resolution=0.3"])
    with pytest.raises(ConfigError, match="stair_height"):
        apply_overrides(TerrainCfg(), ["stair_height=[0.2, 0.1]"])


# ----------------------------------------------------------------------------------------------------------
# grid layout and tiles


def test_layout_shapes_types_and_geom_counts(terrain):
    cfg = terrain.cfg
    R, C, L = cfg.num_rows, cfg.num_cols, cfg.tile_size
    assert terrain.tile_origins.shape == (R, C, 3)
    assert terrain.flat_origins.shape == (cfg.num_flat_slots, 3)
    assert terrain.col_kinds == cfg.column_kinds
    assert terrain.col_types.tolist() == [KIND_TO_TYPE[k] for k in cfg.column_kinds]
    assert sorted(set(terrain.col_types.tolist())) == [0, 1, 2, 3, 4]  # the paper's five types
    np.testing.assert_allclose(terrain.tile_origins[..., 0], (np.arange(R)[:, None] + 0.5) * L * np.ones((1, C)))
    np.testing.assert_allclose(terrain.tile_origins[..., 1], (np.arange(C)[None, :] + 0.5) * L * np.ones((R, 1)))
    # the flat area lies beyond the height map, on the ground at z = 0 around the grid
    assert np.all(terrain.flat_origins[:, 1] < terrain.height_map_origin[1]) and np.all(terrain.flat_origins[:, 2] == 0)
    assert np.all(terrain.flat_origins[:, 1] > -cfg.ground_extent + cfg.flat_gap)
    # one heightfield for the adjacent heightfield columns, tight to them
    n_hf = sum(k in ("rough", "slope_up", "slope_down", "wave") for k in cfg.column_kinds)
    assert len(terrain.hfields) == 1
    hf = terrain.hfields[0]
    np.testing.assert_allclose(hf.origin, [0.0, 0.0])
    np.testing.assert_allclose(hf.extent, [R * L, n_hf * L])
    assert hf.shape == (round(R * L / cfg.hfield_resolution) + 1, round(n_hf * L / cfg.hfield_resolution) + 1)
    assert terrain.num_geoms == 1 + 1 + terrain.num_boxes
    # two climbing stairs columns: 4 boxes per pit ring and the pit's bottom; a floor box per discrete tile; the
    # 4 boxes of the ground around the grid (856 with the defaults)
    assert terrain.num_boxes < 900 and terrain.box_kind.count("ground") == 4


def test_heights_above_the_plane_and_boxes_on_it(terrain):
    """Pits sink below z = 0 (the tile edges' level, issue 29); the ground plane lies below the deepest of them and
    every box stands on it."""
    ground_z = terrain.ground_z
    assert ground_z == -terrain.cfg.ground_depth
    assert terrain.height_map.min() > ground_z + 0.5 and terrain.height_map.min() < -2.0  # the 40 deg pit: -2.1 m
    assert all(hf.heights.min() > ground_z for hf in terrain.hfields)
    np.testing.assert_allclose(terrain.box_pos[:, 2] - terrain.box_size[:, 2], ground_z, atol=1e-12)
    assert np.all(terrain.box_size > 0)
    # the map's outer edge is ground level, so clamped queries outside it are correct
    hm = terrain.height_map
    assert np.all(hm[0] == 0) and np.all(hm[-1] == 0) and np.all(hm[:, 0] == 0) and np.all(hm[:, -1] == 0)
    # spawn heights are the terrain under the origin (within the spawn square)
    o = terrain.tile_origins.reshape(-1, 3)
    assert np.all(o[:, 2] >= terrain.height_at(o[:, 0], o[:, 1]) - 1e-6)


def _profile_from_centre(terrain, i, j, n=400):
    """Height-map profile (n,) along +x from the centre of tile (i, j) to its edge, and the x offsets."""
    cx, cy, _ = terrain.tile_origins[i, j]
    dx = np.linspace(0.0, terrain.cfg.tile_size / 2 - 0.01, n)
    return dx, terrain.height_at(cx + dx, np.full(n, cy))


def test_both_stairs_columns_climb_up(terrain):
    """The robust test climbs stairs: both stairs columns of the default grid are pits (a robot walking out of the
    centre climbs), keeping the paper's equal fifths per terrain type."""
    kinds = terrain.cfg.column_kinds
    assert kinds.count("stairs_up") == 2 and "stairs_down" not in kinds
    assert sorted(np.bincount(terrain.col_types).tolist()) == [2] * 5


def test_stairs_step_heights_and_widths():
    terrain = generate_terrain(TerrainCfg(col_kinds=("stairs_up", "stairs_down")))
    cfg = terrain.cfg
    for kind, sign in (("stairs_up", 1.0), ("stairs_down", -1.0)):
        j = terrain.col_kinds.index(kind)
        for i in range(cfg.num_rows):
            h = terrain.tile_params[i, j]
            w = terrain.tile_extras["stair_width"][i, j]
            expected_h = cfg.stair_height[0] + i / (cfg.num_rows - 1) * (cfg.stair_height[1] - cfg.stair_height[0])
            assert h == pytest.approx(expected_h)
            assert cfg.stair_width[0] - 1e-9 <= w <= cfg.stair_width[1] + 1e-9
            # sample the middle of every tread walking out from the platform edge to the tile edge
            n = int((cfg.tile_size - cfg.platform_size) / (2 * w) + 1e-6)
            q = cfg.tile_size / 2 - n * w  # half side of the centre platform
            cx, cy, cz = terrain.tile_origins[i, j]
            mids = q + (np.arange(n) + 0.5) * w
            zs = terrain.height_at(cx + mids, np.full(n, cy))
            np.testing.assert_allclose(np.diff(zs), sign * h, atol=1e-5)
            # the edge is at z = 0: a pit's centre n steps below it, a pyramid's summit n steps above it
            assert cz == pytest.approx(-n * h if kind == "stairs_up" else n * h, abs=1e-5)
            assert zs[-1] == pytest.approx(0.0, abs=1e-5)  # the outermost tread
            # every box top is a whole number of steps: a pit's bottom and 4 boxes per ring; a pyramid's floor at
            # z = 0 and one box per step
            in_tile = np.all(np.abs(terrain.box_pos[:, :2] - [cx, cy]) < cfg.tile_size / 2, axis=1)
            sel = in_tile & np.array([k == kind for k in terrain.box_kind])
            assert sel.sum() == (4 * n + 1 if kind == "stairs_up" else n + 1)
            tops = terrain.box_pos[sel, 2] + terrain.box_size[sel, 2]
            k_steps = tops / h
            assert np.all(np.abs(k_steps - np.round(k_steps)) < 1e-6)
            expected_k = range(-n, 1) if kind == "stairs_up" else range(0, n + 1)
            assert sorted(set(np.round(k_steps).astype(int).tolist())) == list(expected_k)


def test_slope_inclination(terrain):
    cfg = terrain.cfg
    for kind in ("slope_up", "slope_down"):
        j = terrain.col_kinds.index(kind)
        for i in (3, cfg.num_rows - 1):
            slope = terrain.tile_params[i, j]
            dx, z = _profile_from_centre(terrain, i, j)
            face = (dx > cfg.platform_size / 2 + 0.2) & (dx < cfg.tile_size / 2 - 0.2)
            grad = np.polyfit(dx[face], z[face], 1)[0]
            assert math.atan(abs(grad)) == pytest.approx(slope, abs=1e-3)
            assert np.sign(grad) == (1.0 if kind == "slope_up" else -1.0)
    assert terrain.tile_params[-1, terrain.col_kinds.index("slope_up")] == pytest.approx(cfg.slope[1])


def test_rough_and_wave_amplitudes(terrain):
    """Noise and waves lie in [-a, a] around the tiles' edge level z = 0 (no longer shifted to [0, 2a]: issue 29)
    and fade to 0 over ``edge_blend`` along the edges."""
    cfg = terrain.cfg
    L = cfg.tile_size
    hf = terrain.hfields[0]
    n = int(round(L / hf.resolution))
    b = int(round(cfg.edge_blend / hf.resolution))
    for kind in ("rough", "wave"):
        j = terrain.col_kinds.index(kind)
        for i in range(cfg.num_rows):
            a = terrain.tile_params[i, j]
            tile = hf.heights[i * n : (i + 1) * n + 1, j * n : (j + 1) * n + 1]
            assert tile.min() >= -a - 1e-9 and tile.max() <= a + 1e-9
            for edge in (tile[0], tile[-1], tile[:, 0], tile[:, -1]):
                np.testing.assert_allclose(edge, 0.0, atol=1e-12)
            inner = tile[b:-b, b:-b]  # past the blend band
            assert inner.max() - inner.min() > 1.5 * a  # the noise / wave actually spans most of its range
    j = terrain.col_kinds.index("rough")
    assert terrain.tile_params[-1, j] == pytest.approx(cfg.rough_amplitude[1])


def test_discrete_blocks_avoid_platform(terrain):
    cfg = terrain.cfg
    j = terrain.col_kinds.index("discrete")
    sel = np.array([k == "discrete" for k in terrain.box_kind])
    top = terrain.box_pos[:, 2] + terrain.box_size[:, 2]
    # one floor box per tile covering it at z = 0 (the ground plane is below the pits), then the blocks on it
    floor = sel & (np.abs(top) < 1e-9)
    assert floor.sum() == cfg.num_rows * cfg.column_kinds.count("discrete")
    np.testing.assert_allclose(terrain.box_size[floor, :2], cfg.tile_size / 2)
    sel &= ~floor
    pos, half = terrain.box_pos[sel], terrain.box_size[sel]
    assert len(pos) == cfg.discrete_num_blocks * cfg.num_rows * cfg.column_kinds.count("discrete")
    assert np.all(2 * half[:, :2] >= cfg.discrete_block_size[0] - cfg.height_map_resolution)
    for i in range(cfg.num_rows):
        cx, cy, cz = terrain.tile_origins[i, j]
        assert cz == 0.0
        ins = (np.abs(pos[:, 0] - cx) < cfg.tile_size / 2) & (np.abs(pos[:, 1] - cy) < cfg.tile_size / 2)
        p = cfg.platform_size / 2
        overlap_x = np.abs(pos[ins, 0] - cx) < half[ins, 0] + p - 1e-9
        overlap_y = np.abs(pos[ins, 1] - cy) < half[ins, 1] + p - 1e-9
        assert not np.any(overlap_x & overlap_y)
        tops = pos[ins, 2] + half[ins, 2]
        assert np.all(tops <= terrain.tile_params[i, j] + 1e-9)
        assert np.all(tops >= 0.5 * terrain.tile_params[i, j] - 1e-9)


# ----------------------------------------------------------------------------------------------------------
# height map vs collision geometry


def test_height_map_matches_mj_ray(terrain, model_data):
    m, d = model_data
    hmap = HeightMap.from_terrain(terrain, device="cpu")
    rng = np.random.default_rng(0)
    L, R = terrain.cfg.tile_size, terrain.num_rows
    for j, kind in enumerate(terrain.col_kinds):
        xy = rng.uniform([0.0, j * L], [R * L, (j + 1) * L], size=(250, 2))
        xy = xy[box_edge_distance(terrain, xy) > 0.06]
        assert len(xy) > 100
        expected = ray_heights(m, d, xy)
        got = hmap.query(torch.tensor(xy, dtype=torch.float32)).numpy()
        err = np.abs(got - expected)
        assert err.max() < 0.01, f"{kind}: max |map - ray| = {err.max():.4f} m"
    # outside the grid both are the ground plane
    far = np.array([[-10.0, -10.0], [200.0, 30.0], *terrain.flat_origins[:3, :2]])
    np.testing.assert_allclose(ray_heights(m, d, far), 0.0, atol=1e-6)
    np.testing.assert_allclose(hmap.query(torch.tensor(far, dtype=torch.float32)).numpy(), 0.0, atol=1e-6)


def test_terrain_geoms_in_model(terrain, model_data):
    m, _ = model_data
    ids = terrain_geom_ids(m)
    assert len(ids) == m.ngeom == terrain.num_geoms
    hf = terrain.hfields[0]
    assert m.nhfield == 1 and m.hfield_ncol[0] == hf.shape[0] and m.hfield_nrow[0] == hf.shape[1]
    cfg = terrain.cfg
    assert np.all(m.geom_contype[ids] == cfg.contype) and np.all(m.geom_conaffinity[ids] == cfg.conaffinity)
    np.testing.assert_allclose(m.geom_friction[ids], np.tile(cfg.friction, (len(ids), 1)))
    assert m.geom_type[ids[0]] == mujoco.mjtGeom.mjGEOM_PLANE


# ----------------------------------------------------------------------------------------------------------
# evaluation tracks


def _track_model(t):
    m = build_terrain_spec(t).compile()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    return m, d


@pytest.mark.parametrize("step_height", [0.05, 0.20])
def test_test_terrain_stairs(step_height):
    t = make_test_terrain("stairs", step_height, length=6.0)
    m, d = _track_model(t)
    np.testing.assert_allclose(t.tile_origins[0, 0], 0.0)
    x = 0.5 + (np.arange(20) + 0.5) * 0.25  # tread centres
    xy = np.stack([x, np.full_like(x, 0.3)], axis=1)
    z = ray_heights(m, d, xy)
    np.testing.assert_allclose(z, (np.arange(20) + 1) * step_height, atol=1e-6)  # 25 cm treads, given risers
    np.testing.assert_allclose(t.height_at(xy[:, 0], xy[:, 1]), z, atol=1e-5)
    # step edges every 0.25 m
    edges = np.sort(np.unique(np.round(t.box_pos[:, 0] - t.box_size[:, 0], 6)))
    np.testing.assert_allclose(np.diff(edges), 0.25, atol=1e-9)
    assert t.box_pos[:, 0].max() + t.box_size[:, 0].max() > 4.0  # more than 4 m of stairs
    assert t.col_kinds == ("stairs",) and t.tile_params[0, 0] == step_height


@pytest.mark.parametrize("deg", [10.0, 40.0])
def test_test_terrain_slope(deg):
    t = make_test_terrain("slope", deg, length=8.0)
    m, d = _track_model(t)
    x = np.linspace(1.0, 8.0, 15)
    xy = np.stack([x, np.full_like(x, -0.4)], axis=1)
    z = ray_heights(m, d, xy)
    assert math.degrees(math.atan(np.polyfit(x, z, 1)[0])) == pytest.approx(deg, abs=1e-3)
    np.testing.assert_allclose(t.height_at(xy[:, 0], xy[:, 1]), z, atol=0.005)
    assert ray_heights(m, d, np.array([[0.0, 0.0]]))[0] == pytest.approx(0.0, abs=1e-9)  # spawn on the flat


def test_test_terrain_rough_and_flat():
    t = make_test_terrain("rough", 0.03, length=6.0)
    m, d = _track_model(t)
    heights = t.hfields[0].heights
    assert heights.min() >= 0.0 and heights.max() <= 0.06 + 1e-9 and np.ptp(heights) > 0.045  # +-3 cm, shifted
    rng = np.random.default_rng(1)
    xy = rng.uniform([0.6, -2.9], [6.4, 2.9], size=(200, 2))
    np.testing.assert_allclose(t.height_at(xy[:, 0], xy[:, 1]), ray_heights(m, d, xy), atol=0.01)
    flat = make_test_terrain("flat")
    assert flat.num_geoms == 1 and flat.num_boxes == 0 and not flat.hfields
    assert np.all(flat.height_map == 0)
    with pytest.raises(ValueError, match="kind"):
        make_test_terrain("lava", 1.0)


# ----------------------------------------------------------------------------------------------------------
# torch height map and scan


def _ramp_map(device="cpu"):
    """Synthetic map h = 0.5 x + 0.25 y (m) over x, y in [-5, 5]."""
    res = 0.05
    g = np.arange(201) * res - 5.0
    gx, gy = np.meshgrid(g, g, indexing="ij")
    return HeightMap(0.5 * gx + 0.25 * gy, (-5.0, -5.0), res, device=device)


def test_scan_points_layout():
    pts = scan_points(3)
    assert pts.shape == (3, NUM_SCAN_POINTS, 2) and NUM_SCAN_POINTS == 187
    assert len(SCAN_X) == 17 and len(SCAN_Y) == 11
    np.testing.assert_allclose(pts[0, 0].numpy(), [-0.8, -0.5], atol=1e-6)
    np.testing.assert_allclose(pts[0, 1].numpy(), [-0.8, -0.4], atol=1e-6)  # x-major: y varies fastest
    np.testing.assert_allclose(pts[0, -1].numpy(), [0.8, 0.5], atol=1e-6)
    np.testing.assert_allclose(np.diff(np.unique(pts[0, :, 0].numpy())), 0.1, atol=1e-6)


def test_scan_yaw_rotation_and_query():
    hmap = _ramp_map()
    base = torch.tensor([[1.0, -2.0, 0.4], [1.0, -2.0, 0.4], [0.0, 0.0, 0.3]])
    yaw = torch.tensor([0.0, math.pi / 2, math.pi])
    scan = hmap.scan(base, yaw)
    assert scan.shape == (3, 187) and scan.dtype == torch.float32
    p = scan_points(1)[0].numpy()
    # yaw 0: world = base + p;  yaw pi/2: world = base + (-py, px);  yaw pi: world = base - p
    exp0 = 0.5 * (1.0 + p[:, 0]) + 0.25 * (-2.0 + p[:, 1])
    exp1 = 0.5 * (1.0 - p[:, 1]) + 0.25 * (-2.0 + p[:, 0])
    exp2 = 0.5 * (-p[:, 0]) + 0.25 * (-p[:, 1])
    np.testing.assert_allclose(scan[0].numpy(), exp0, atol=1e-5)
    np.testing.assert_allclose(scan[1].numpy(), exp1, atol=1e-5)
    np.testing.assert_allclose(scan[2].numpy(), exp2, atol=1e-5)
    # batched query with any leading shape, clamped outside the map
    q = hmap.query(torch.tensor([[[0.0, 0.0], [100.0, 0.0]], [[-100.0, -100.0], [0.123, 0.0]]]))
    np.testing.assert_allclose(q.numpy(), [[0.0, 2.5], [-3.75, 0.0615]], atol=1e-5)
    nearest = HeightMap(hmap.heights, (-5.0, -5.0), 0.05, mode="nearest")
    assert nearest.query(torch.tensor([0.123, 0.0])).item() == pytest.approx(0.5 * 0.1, abs=1e-5)


# ----------------------------------------------------------------------------------------------------------
# determinism, plane mode, layout options


def test_determinism_for_a_seed():
    cfg = TerrainCfg(num_rows=3, seed=7)
    a, b = generate_terrain(cfg), generate_terrain(TerrainCfg(num_rows=3, seed=7))
    np.testing.assert_array_equal(a.height_map, b.height_map)
    np.testing.assert_array_equal(a.box_pos, b.box_pos)
    np.testing.assert_array_equal(a.box_size, b.box_size)
    np.testing.assert_array_equal(a.hfields[0].heights, b.hfields[0].heights)
    np.testing.assert_array_equal(a.tile_origins, b.tile_origins)
    c = generate_terrain(TerrainCfg(num_rows=3, seed=8))
    assert not np.array_equal(a.hfields[0].heights, c.hfields[0].heights)


def test_plane_mode_and_cols_per_kind():
    plane = generate_terrain(TerrainCfg(mesh_type="plane", num_rows=4))
    assert plane.num_geoms == 1 and plane.tile_origins.shape == (4, 10, 3)
    assert np.all(plane.tile_origins[..., 2] == 0)
    hmap = HeightMap.from_terrain(plane)
    assert torch.all(hmap.query(torch.tensor([[3.0, 5.0], [-50.0, 700.0]])) == 0)
    t = generate_terrain(TerrainCfg(num_rows=2, col_kinds=("rough", "stairs_down", "wave"), cols_per_kind=2))
    assert t.col_kinds == ("rough", "rough", "stairs_down", "stairs_down", "wave", "wave")
    assert len(t.hfields) == 2  # two runs of heightfield columns, separated by the stairs
    np.testing.assert_allclose([hf.origin[1] for hf in t.hfields], [0.0, 32.0])
    # rough and waves around z = 0 (waves down to -A = -0.12 m), all above the plane
    assert t.height_map.min() > t.ground_z and t.height_map.min() >= -t.cfg.wave_amplitude[1] - 1e-6


def test_loads_into_mujoco_warp(terrain):
    import mujoco_warp as mjw
    import warp as wp

    from legged_gait.robots.go1 import GO1_XML

    wp.set_device("cpu")
    spec = mujoco.MjSpec.from_file(str(GO1_XML))
    add_terrain_to_spec(spec, terrain)
    mjm = spec.compile()
    m = mjw.put_model(mjm)
    assert m.nhfield == 1 and m.ngeom == mjm.ngeom
    robot = np.setdiff1d(np.arange(mjm.ngeom), terrain_geom_ids(mjm))
    assert len(terrain_geom_ids(mjm)) == terrain.num_geoms
    robot_colliders = int(np.sum(mjm.geom_contype[robot] == 1))
    # every robot collision geom is paired with every terrain geom, nothing else
    assert m.nxn_geom_pair_filtered.shape[0] == robot_colliders * terrain.num_geoms
