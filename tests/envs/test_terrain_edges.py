"""Tile edges (issue 29, item 3): every tile of the grid meets its neighbours at z = 0, so no tile boundary is a wall.

The jump across a boundary is measured on the env's own height query (`HeightMap.query`, the box tops included) at
points one height-map cell either side of every shared tile edge, and compared with the largest step the tiles have
inside (their own riser, block or roughness over the same 2-cell baseline).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import torch

from legged_gait.envs.terrain import HeightMap, Terrain, TerrainCfg, build_terrain_spec, generate_terrain
from legged_gait.envs.terrain.kinds import KIND_NAMES
from legged_gait.tasks import make_env
from legged_gait.tasks.go1.go1_gaits import go1_gaits_env_cfg

#: The largest height jump (m) a tile boundary may have whatever its tiles (issue 29: 39 boundaries were > 0.25 m).
MAX_BOUNDARY_JUMP = 0.25


def _query(hmap: HeightMap, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Terrain height (m) at world points ``x, y`` (same shapes) through the env's query (bilinear height map)."""
    pts = torch.tensor(np.stack([x, y], axis=-1), dtype=torch.float32)
    return hmap.query(pts).numpy().astype(np.float64)


def tile_boundary_jumps(terrain: Terrain) -> tuple[np.ndarray, np.ndarray]:
    """Largest height jump (m) across each shared tile edge, sampled one map cell either side of the edge every map
    cell along it: ``(rows (R-1, C), cols (R, C-1))``, ``rows[i, j]`` between tiles (i, j) and (i+1, j) (edge at
    x = (i+1) L), ``cols[i, j]`` between (i, j) and (i, j+1) (edge at y = (j+1) L)."""
    L, R, C = terrain.cfg.tile_size, terrain.num_rows, terrain.num_cols
    hmap, d = HeightMap.from_terrain(terrain), terrain.height_map_resolution
    s = np.arange(1, int(round(L / d))) * d  # along the edge, off the corners
    # rows: edge x = (i+1) L, y = j L + s
    ex = (np.arange(1, R) * L)[:, None, None] + 0 * s
    ey = (np.arange(C) * L)[None, :, None] + s
    ex, ey = np.broadcast_arrays(ex, ey)
    rows = np.abs(_query(hmap, ex - d, ey) - _query(hmap, ex + d, ey)).max(axis=-1)
    # cols: edge y = (j+1) L, x = i L + s
    cx = (np.arange(R) * L)[:, None, None] + s
    cy = (np.arange(1, C) * L)[None, :, None] + 0 * s
    cx, cy = np.broadcast_arrays(cx, cy)
    cols = np.abs(_query(hmap, cx, cy - d) - _query(hmap, cx, cy + d)).max(axis=-1)
    return rows, cols


def tile_inner_steps(terrain: Terrain) -> np.ndarray:
    """(R, C) the largest height difference (m) inside each tile between two points 2 map cells apart along x or y
    (the same baseline as `tile_boundary_jumps`), one heightfield cell or more off the tile's edges (a heightfield's
    last cell belongs to both tiles): the tile's own riser, block edge, slope or roughness."""
    L, R, C = terrain.cfg.tile_size, terrain.num_rows, terrain.num_cols
    hmap, d = HeightMap.from_terrain(terrain), terrain.height_map_resolution
    m = max(terrain.cfg.hfield_resolution, d) + d
    t = np.arange(int(round(m / d)), int(round((L - m) / d)) + 1) * d
    gx = (np.arange(R)[:, None] * L + t)[:, :, None, None]  # (R, T, 1, 1)
    gy = (np.arange(C)[:, None] * L + t)[None, None, :, :]  # (1, 1, C, T)
    gx, gy = np.broadcast_arrays(gx, gy)
    dx = np.abs(_query(hmap, gx + d, gy) - _query(hmap, gx - d, gy))
    dy = np.abs(_query(hmap, gx, gy + d) - _query(hmap, gx, gy - d))
    return np.maximum(dx, dy).max(axis=(1, 3))


def boundary_report(terrain: Terrain) -> str:
    """One line: number of tile boundaries with a jump > `MAX_BOUNDARY_JUMP`, of all, and the largest jump."""
    rows, cols = tile_boundary_jumps(terrain)
    jumps = np.concatenate([rows.ravel(), cols.ravel()])
    worst = np.unravel_index(np.argmax(rows), rows.shape), np.unravel_index(np.argmax(cols), cols.shape)
    return (
        f"{int((jumps > MAX_BOUNDARY_JUMP).sum())} of {jumps.size} boundaries > {MAX_BOUNDARY_JUMP} m, "
        f"max {jumps.max():.3f} m (rows max {rows.max():.3f} at {tuple(map(int, worst[0]))}, "
        f"cols max {cols.max():.3f} at {tuple(map(int, worst[1]))})"
    )


@pytest.fixture(scope="module")
def task_terrain() -> Terrain:
    """The terrain of the ``go1_gaits`` task."""
    return generate_terrain(go1_gaits_env_cfg().terrain)


def test_task_tile_boundaries_have_no_walls(task_terrain):
    """No boundary of the ``go1_gaits`` grid jumps more than 0.25 m, nor more than its tiles' own largest step.
    Before (raised rims, 38a4c93): 40 of the 180 boundaries > 0.25 m, max 1.549 m (wave | stairs_up, row 9); with
    the edges at z = 0: none, max 0.196 m (a discrete block standing on its tile's edge, 0.2 m blocks)."""
    rows, cols = tile_boundary_jumps(task_terrain)
    print(boundary_report(task_terrain))
    assert rows.shape == (task_terrain.num_rows - 1, task_terrain.num_cols)
    assert cols.shape == (task_terrain.num_rows, task_terrain.num_cols - 1)
    assert rows.max() <= MAX_BOUNDARY_JUMP and cols.max() <= MAX_BOUNDARY_JUMP, boundary_report(task_terrain)
    # and no boundary is a larger step than the tiles it joins have inside
    own = tile_inner_steps(task_terrain)
    tol = 1e-4
    assert np.all(rows <= np.maximum(own[:-1], own[1:]) + tol), np.argwhere(rows > np.maximum(own[:-1], own[1:]))
    assert np.all(cols <= np.maximum(own[:, :-1], own[:, 1:]) + tol), np.argwhere(
        cols > np.maximum(own[:, :-1], own[:, 1:])
    )


def test_collision_geometry_has_no_walls_at_tile_edges(task_terrain):
    """The same jumps on MuJoCo's geometry (vertical rays), every metre along every shared edge: the height map is
    not hiding a wall of the boxes or heightfields."""
    m = build_terrain_spec(task_terrain).compile()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    L, R, C = task_terrain.cfg.tile_size, task_terrain.num_rows, task_terrain.num_cols
    e, s = task_terrain.height_map_resolution, np.arange(0.5, L, 1.0)
    pairs = [((i + 1) * L, j * L + t, 1.0, 0.0) for i in range(R - 1) for j in range(C) for t in s]
    pairs += [(i * L + t, (j + 1) * L, 0.0, 1.0) for i in range(R) for j in range(C - 1) for t in s]
    gid, down = np.zeros(1, dtype=np.int32), np.array([0.0, 0.0, -1.0])

    def ray_z(x: float, y: float) -> float:
        return 10.0 - mujoco.mj_ray(m, d, np.array([x, y, 10.0]), down, None, 1, -1, gid)

    jumps = [abs(ray_z(x - e * ux, y - e * uy) - ray_z(x + e * ux, y + e * uy)) for x, y, ux, uy in pairs]
    assert len(jumps) == 180 * 8 and max(jumps) <= MAX_BOUNDARY_JUMP, max(jumps)


def test_robots_spawn_on_every_tile():
    """A robot spawned on each tile of a 4-level grid (sunk pits included) starts at ``init.base_height`` above the
    terrain under it, inside its tile, and lands and stands there for 0.5 s with zero actions (not inside geometry,
    not above a hole). Longer, the nominal pose alone does not hold on every tile (a wave tile's robot touches down
    with its trunk after 0.84 s, before this change too)."""
    rows = 4
    env = make_env("go1_gaits", num_envs=rows * 10, device="cpu", overrides=[f"terrain.num_rows={rows}"])
    n, C, L = env.num_envs, env.terrain.num_cols, env.terrain.cfg.tile_size
    env.set_groups(torch.zeros(n, dtype=torch.bool))  # all adaptive: spawned on their tiles
    tc = env.terrain_curriculum
    tc.levels.copy_(torch.arange(n) // C)
    tc.types.copy_(torch.arange(n) % C)
    env.reset()
    pos = env.data.base_pos_w
    tile = torch.stack([tc.levels, tc.types], dim=-1).float()
    assert torch.all(torch.floor(pos[:, :2] / L) == tile)  # inside its tile
    torch.testing.assert_close(env.data.base_height, torch.full((n,), env.cfg.init.base_height), atol=1e-4, rtol=0)
    assert float(pos[:, 2].min()) < -1.5  # the deepest pits of the grid are below the tile edges
    fell = torch.zeros(n, dtype=torch.bool)
    for _ in range(25):
        _, _, dones, extras = env.step(torch.zeros(n, 12))
        fell |= dones & ~extras["time_outs"]
    assert not fell.any(), torch.nonzero(fell).ravel().tolist()
    assert float(env.data.base_height.min()) > 0.2


@pytest.mark.parametrize("kind", [k for k in KIND_NAMES if k != "discrete"])
def test_tile_edges_at_ground_level(kind):
    """Every kind's tiles end at z = 0 on their whole edge (discrete blocks may stand on it, up to their height)."""
    terrain = generate_terrain(TerrainCfg(num_rows=4, col_kinds=(kind,)))
    L, R = terrain.cfg.tile_size, terrain.num_rows
    hmap, d = HeightMap.from_terrain(terrain), terrain.height_map_resolution
    s = np.arange(int(round(R * L / d)) + 1) * d
    x_edges = np.arange(R + 1) * L
    gx, gy = np.meshgrid(x_edges, np.linspace(0.0, L, int(round(L / d)) + 1), indexing="ij")
    np.testing.assert_allclose(_query(hmap, gx, gy), 0.0, atol=1e-5)  # edges across x
    for y in (0.0, L):
        np.testing.assert_allclose(_query(hmap, s, np.full_like(s, y)), 0.0, atol=1e-5)  # edges along x
