"""Pure-numpy terrain generation: the grid layout of the kinds' tiles (`kinds.py`, `tiles.py`), evaluation tracks.

Everything is in metres, world frame (x forward along the rows / levels, y along the columns / kinds,
z up). Every tile's edge is at z = 0 (legged_gym's rule: no tile boundary is a wall), pits sink below it and
summits rise above it; the ground around the grid is at z = 0 too. A ground plane at ``Terrain.ground_z =
-cfg.ground_depth``, below the deepest pit, is the floor all geometry stands on (and catches a robot that walks
off the ground's far edge).

Collision geometry (what ``builder.add_terrain_to_spec`` turns into MuJoCo geoms):

* heightfields: one per run of adjacent heightfield columns (``rough``, ``slope_*``, ``wave``), spanning
  all rows and nothing else, so the heightfield stays tight to its tiles; their solid base reaches the plane;
* boxes, every one reaching down to the plane: stairs and discrete blocks (pyramid stairs are a floor box
  at z = 0 and nested boxes, one per step; a pit of stairs is its bottom platform and a ring of 4 boxes per
  step; discrete blocks stand on a floor box at z = 0), and the ground: 4 boxes with their top at z = 0
  around the grid, ``cfg.ground_extent`` wide (kind ``"ground"``).

The dense height map samples the very same surfaces on a finer node grid: heightfields with MuJoCo's
triangulation (exact up to float rounding), boxes by their top faces (exact away from box edges).

Heightfield triangulation (MuJoCo ``mjc_ConvexHField`` / mujoco-warp): a cell between nodes
``(c, r)`` and ``(c+1, r+1)`` (c along x, r along y) is split along the diagonal ``(c, r)-(c+1, r+1)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from legged_gait.envs.terrain.config import TerrainCfg
from legged_gait.envs.terrain.kinds import HFIELD_KINDS, KIND_TO_TYPE, KINDS, TERRAIN_TYPES
from legged_gait.envs.terrain.tiles import (  # noqa: F401  (the tile generators, re-exported)
    bilinear,
    discrete_boxes,
    pit_stairs_boxes,
    pyramid_stairs_boxes,
    rough_tile,
    slope_tile,
    wave_tile,
)
from legged_gait.utils.config import ConfigError, ensure_checked

#: Half side (m) of the square around a tile centre whose highest point gives the spawn height.
SPAWN_HALF_WIDTH = 0.5
_IDENTITY_QUAT = np.array([1.0, 0.0, 0.0, 0.0])
_EPS = 1e-6


@dataclass
class HField:
    """A heightfield on a regular node grid.

    ``heights[ix, iy]`` (m, shape ``(nx, ny)``) is the elevation at
    ``(origin[0] + ix * resolution, origin[1] + iy * resolution)``.
    """

    name: str
    origin: np.ndarray  # (2,) xy of node [0, 0], m
    resolution: float  # m
    heights: np.ndarray  # (nx, ny), m

    @property
    def shape(self) -> tuple[int, int]:
        """``(nx, ny)`` number of nodes along x and y."""
        nx, ny = self.heights.shape
        return nx, ny

    @property
    def extent(self) -> np.ndarray:
        """(2,) side lengths along x and y, m."""
        return (np.array(self.heights.shape) - 1) * self.resolution

    @property
    def center(self) -> np.ndarray:
        """(2,) xy centre, m."""
        return self.origin + 0.5 * self.extent

    def surface(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Elevation (m) of the triangulated surface at points ``x, y`` (same shapes), clamped at the edges."""
        return triangulated_surface(self.heights, self.origin, self.resolution, x, y)


@dataclass
class Terrain:
    """The generated terrain: collision geometry, dense height map, spawn origins.

    Box arrays have one row per box: centre ``box_pos`` (K, 3), half sizes ``box_size`` (K, 3), orientation
    ``box_quat`` (K, 4) as (w, x, y, z); every box of the grid is axis aligned and stands on the ground plane
    (z = ``ground_z``). The height map ``height_map[ix, iy]`` (m, shape (nx, ny)) is the terrain height at
    ``height_map_origin + (ix, iy) * height_map_resolution``; outside it the terrain is flat at z = 0.
    """

    cfg: TerrainCfg
    hfields: list[HField]
    box_pos: np.ndarray  # (K, 3) m
    box_size: np.ndarray  # (K, 3) m, half sizes
    box_quat: np.ndarray  # (K, 4) (w, x, y, z)
    box_kind: list[str]  # (K,) kind of the tile each box belongs to ("ground": the ground around the grid)
    height_map: np.ndarray  # (nx, ny) float32, m
    height_map_origin: np.ndarray  # (2,) m
    height_map_resolution: float  # m
    tile_origins: np.ndarray  # (num_rows, num_cols, 3) spawn point at each tile centre, m
    flat_origins: np.ndarray  # (num_flat_slots, 3) spawn points of the flat area, m
    col_kinds: tuple[str, ...]  # (num_cols,) terrain kind per column
    col_types: np.ndarray  # (num_cols,) int64 index into TERRAIN_TYPES (`kinds.py`)
    tile_params: np.ndarray  # (num_rows, num_cols) the level's parameter (m, or rad for slopes)
    tile_extras: dict[str, np.ndarray] = field(default_factory=dict)  # e.g. "stair_width" (num_rows, num_cols)
    ground_z: float = 0.0  # m, height of the ground plane (the grid: -cfg.ground_depth, below every pit)

    @property
    def num_rows(self) -> int:
        """Number of difficulty levels."""
        return self.tile_origins.shape[0]

    @property
    def num_cols(self) -> int:
        """Number of tile columns."""
        return self.tile_origins.shape[1]

    @property
    def num_boxes(self) -> int:
        """Number of box geoms."""
        return self.box_pos.shape[0]

    @property
    def num_geoms(self) -> int:
        """Number of terrain geoms the builder adds: ground plane + heightfields + boxes."""
        return 1 + len(self.hfields) + self.num_boxes

    def height_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Bilinear height-map lookup (m) at world points ``x, y`` (same shapes), clamped at the map's edge."""
        return bilinear(self.height_map, self.height_map_origin, self.height_map_resolution, x, y)


# ----------------------------------------------------------------------------------------------------------
# surface helpers


def triangulated_surface(
    heights: np.ndarray, origin: np.ndarray, res: float, x: np.ndarray, y: np.ndarray
) -> np.ndarray:
    """Evaluate a heightfield ``heights`` (nx, ny) with MuJoCo's triangulation at points ``x, y`` (m)."""
    nx, ny = heights.shape
    u = np.clip((np.asarray(x, dtype=np.float64) - origin[0]) / res, 0.0, nx - 1)
    v = np.clip((np.asarray(y, dtype=np.float64) - origin[1]) / res, 0.0, ny - 1)
    c = np.minimum(np.floor(u).astype(np.int64), nx - 2)
    r = np.minimum(np.floor(v).astype(np.int64), ny - 2)
    fu, fv = u - c, v - r
    h00, h10 = heights[c, r], heights[c + 1, r]
    h01, h11 = heights[c, r + 1], heights[c + 1, r + 1]
    lower = h00 + fu * (h10 - h00) + fv * (h11 - h10)  # triangle (c,r), (c+1,r), (c+1,r+1): fu >= fv
    upper = h00 + fv * (h01 - h00) + fu * (h11 - h01)  # triangle (c,r), (c,r+1), (c+1,r+1): fu < fv
    return np.where(fu >= fv, lower, upper)


def _lerp(rng_pair: tuple[float, float], d: float) -> float:
    """Level parameter at difficulty ``d`` in [0, 1] between (easiest, hardest)."""
    return float(rng_pair[0] + d * (rng_pair[1] - rng_pair[0]))


def _tile_rng(seed: int, row: int, col: int) -> np.random.Generator:
    """Independent generator per tile, so a tile does not depend on the others' draws."""
    return np.random.default_rng(np.random.SeedSequence([seed, row, col]))


# ----------------------------------------------------------------------------------------------------------
# height map rasterisation


def _raster_box_aligned(hmap: np.ndarray, origin: np.ndarray, res: float, pos: np.ndarray, half: np.ndarray) -> None:
    """Raise ``hmap`` to the top of an axis-aligned box at the nodes inside its xy footprint (closed)."""
    nx, ny = hmap.shape
    i0 = max(int(math.ceil((pos[0] - half[0] - origin[0]) / res - _EPS)), 0)
    i1 = min(int(math.floor((pos[0] + half[0] - origin[0]) / res + _EPS)), nx - 1)
    j0 = max(int(math.ceil((pos[1] - half[1] - origin[1]) / res - _EPS)), 0)
    j1 = min(int(math.floor((pos[1] + half[1] - origin[1]) / res + _EPS)), ny - 1)
    if i1 < i0 or j1 < j0:
        return
    top = pos[2] + half[2]
    np.maximum(hmap[i0 : i1 + 1, j0 : j1 + 1], top, out=hmap[i0 : i1 + 1, j0 : j1 + 1])


def _quat_to_mat(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _raster_box_rotated(
    hmap: np.ndarray, origin: np.ndarray, res: float, pos: np.ndarray, half: np.ndarray, quat: np.ndarray
) -> None:
    """Raise ``hmap`` to where a vertical ray from above first hits a rotated box (slab test per node)."""
    rot = _quat_to_mat(quat)
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    world = corners @ rot.T + pos
    nx, ny = hmap.shape
    i0 = max(int(math.floor((world[:, 0].min() - origin[0]) / res)), 0)
    i1 = min(int(math.ceil((world[:, 0].max() - origin[0]) / res)), nx - 1)
    j0 = max(int(math.floor((world[:, 1].min() - origin[1]) / res)), 0)
    j1 = min(int(math.ceil((world[:, 1].max() - origin[1]) / res)), ny - 1)
    if i1 < i0 or j1 < j0:
        return
    xs = origin[0] + res * np.arange(i0, i1 + 1)
    ys = origin[1] + res * np.arange(j0, j1 + 1)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    z_start = world[:, 2].max() + 1.0
    start = np.stack([gx, gy, np.full_like(gx, z_start)], axis=-1) - pos  # (a, b, 3)
    o = start @ rot  # R^T (p - c), box frame
    d = rot.T @ np.array([0.0, 0.0, -1.0])
    t_enter = np.full(gx.shape, -np.inf)
    t_exit = np.full(gx.shape, np.inf)
    for a in range(3):
        if abs(d[a]) < 1e-12:
            outside = np.abs(o[..., a]) > half[a]
            t_enter = np.where(outside, np.inf, t_enter)
            continue
        t1 = (-half[a] - o[..., a]) / d[a]
        t2 = (half[a] - o[..., a]) / d[a]
        t_enter = np.maximum(t_enter, np.minimum(t1, t2))
        t_exit = np.minimum(t_exit, np.maximum(t1, t2))
    hit = (t_enter <= t_exit) & (t_exit >= 0)
    z = np.where(hit, z_start - t_enter, -np.inf)
    block = hmap[i0 : i1 + 1, j0 : j1 + 1]
    np.maximum(block, z, out=block)


def _rasterize(
    hfields: list[HField],
    box_pos: np.ndarray,
    box_size: np.ndarray,
    box_quat: np.ndarray,
    origin: np.ndarray,
    res: float,
    shape: tuple[int, int],
    ground_z: float = 0.0,
) -> np.ndarray:
    """Dense height map (nx, ny) float32 of the ground plane (``ground_z``), heightfields and boxes (max of all)."""
    hmap = np.full(shape, ground_z, dtype=np.float64)
    for hf in hfields:
        lo = hf.origin
        hi = hf.origin + hf.extent
        i0 = max(int(math.ceil((lo[0] - origin[0]) / res - _EPS)), 0)
        i1 = min(int(math.floor((hi[0] - origin[0]) / res + _EPS)), shape[0] - 1)
        j0 = max(int(math.ceil((lo[1] - origin[1]) / res - _EPS)), 0)
        j1 = min(int(math.floor((hi[1] - origin[1]) / res + _EPS)), shape[1] - 1)
        gx, gy = np.meshgrid(
            origin[0] + res * np.arange(i0, i1 + 1), origin[1] + res * np.arange(j0, j1 + 1), indexing="ij"
        )
        block = hmap[i0 : i1 + 1, j0 : j1 + 1]
        np.maximum(block, hf.surface(gx, gy), out=block)
    for pos, half, quat in zip(box_pos, box_size, box_quat):
        if np.allclose(quat, _IDENTITY_QUAT):
            _raster_box_aligned(hmap, origin, res, pos, half)
        else:
            _raster_box_rotated(hmap, origin, res, pos, half, quat)
    return hmap.astype(np.float32)


def _spawn_height(terrain_map: np.ndarray, origin: np.ndarray, res: float, xy: np.ndarray) -> float:
    """Highest height-map value within ``SPAWN_HALF_WIDTH`` of ``xy`` (m)."""
    i0 = int(round((xy[0] - SPAWN_HALF_WIDTH - origin[0]) / res))
    i1 = int(round((xy[0] + SPAWN_HALF_WIDTH - origin[0]) / res))
    j0 = int(round((xy[1] - SPAWN_HALF_WIDTH - origin[1]) / res))
    j1 = int(round((xy[1] + SPAWN_HALF_WIDTH - origin[1]) / res))
    nx, ny = terrain_map.shape
    block = terrain_map[max(i0, 0) : min(i1, nx - 1) + 1, max(j0, 0) : min(j1, ny - 1) + 1]
    return float(block.max()) if block.size else 0.0


def _ground_boxes(cfg: TerrainCfg) -> np.ndarray:
    """(4, 2, 3) [centre, half] boxes of the ground around the grid, top at z = 0, bottom on the plane at
    ``-ground_depth``, ``ground_extent`` wide: the strips x < 0 and x > grid (all y), then y < 0 and y > grid."""
    gx, gy, e = cfg.num_rows * cfg.tile_size, cfg.num_cols * cfg.tile_size, cfg.ground_extent
    zc, hz = -cfg.ground_depth / 2, cfg.ground_depth / 2  # centre z, half height
    return np.array(
        [
            [[-e / 2, gy / 2, zc], [e / 2, gy / 2 + e, hz]],
            [[gx + e / 2, gy / 2, zc], [e / 2, gy / 2 + e, hz]],
            [[gx / 2, -e / 2, zc], [gx / 2, e / 2, hz]],
            [[gx / 2, gy + e / 2, zc], [gx / 2, e / 2, hz]],
        ]
    )


def _stack_boxes(parts: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    if not parts:
        return np.zeros((0, 3)), np.zeros((0, 3))
    allb = np.concatenate(parts, axis=0)
    return allb[:, 0].copy(), allb[:, 1].copy()


# ----------------------------------------------------------------------------------------------------------
# grid layout


def _record(tile_extras: dict[str, np.ndarray], extras: dict[str, float], i: int, j: int) -> None:
    """Write a tile's reported values into the (rows, cols) arrays of ``tile_extras`` (new keys start at 0)."""
    shape = next(iter(tile_extras.values())).shape
    for key, value in extras.items():
        tile_extras.setdefault(key, np.zeros(shape))[i, j] = value


def _make_tile(
    cfg: TerrainCfg, name: str, i: int, j: int, tile_params: np.ndarray, tile_extras: dict[str, np.ndarray]
) -> np.ndarray:
    """The one per-tile step of both geometries: tile (row ``i``, column ``j``) of kind ``name`` at its level
    (row 0 the easiest, the last row the hardest), from the tile's own generator; records its level parameter in
    ``tile_params`` and what the kind reports in ``tile_extras``. Returns the kind's output: node heights
    ``(n+1, n+1)`` (heightfield kinds) or boxes ``(K, 2, 3)`` in tile-centred xy (box kinds)."""
    rows = cfg.num_rows
    kind = KINDS[name]
    p = _lerp(getattr(cfg, kind.level_param), i / (rows - 1) if rows > 1 else 1.0)
    tile, extras = kind.tile(cfg, _tile_rng(cfg.seed, i, j), p)
    _record(tile_extras, extras, i, j)
    tile_params[i, j] = p
    return tile


def flat_spawn_origins(cfg: TerrainCfg) -> np.ndarray:
    """(num_flat_slots, 3) spawn points of the flat area (m): a square-ish grid at spacing ``flat_spacing``,
    centred on the grid's x range, starting ``flat_gap`` beyond the height map's -y edge, at z = 0."""
    n = cfg.num_flat_slots
    per_row = int(math.ceil(math.sqrt(n)))
    idx = np.arange(n)
    ix, iy = idx % per_row, idx // per_row
    x = cfg.num_rows * cfg.tile_size / 2 + (ix - (per_row - 1) / 2) * cfg.flat_spacing
    y = -(cfg.border_size + cfg.flat_gap) - iy * cfg.flat_spacing
    return np.stack([x, y, np.zeros(n)], axis=1)


def generate_terrain(cfg: TerrainCfg | None = None) -> Terrain:
    """Generate the tile grid of ``cfg`` (deterministic given ``cfg.seed``).

    Returns a :class:`Terrain` with tile origins (num_rows, num_cols, 3) at the tile centres (z = highest
    point within 0.5 m: below 0 in a pit), flat-area origins, per-column kinds/types and per-tile level parameters
    (``tile_params``: rough amplitude, slope (rad), wave amplitude, stair height or block height, m).
    ``cfg.mesh_type == "plane"`` gives no geometry besides the ground plane at z = 0 and a zero height map.
    Raises ConfigError if a pit reaches the ground plane (``cfg.ground_depth``).
    """
    cfg = ensure_checked(cfg or TerrainCfg(), "terrain")
    L, R = cfg.tile_size, cfg.num_rows
    kinds = cfg.column_kinds
    C = len(kinds)
    col_types = np.array([KIND_TO_TYPE[k] for k in kinds], dtype=np.int64)
    centres = np.stack(np.meshgrid((np.arange(R) + 0.5) * L, (np.arange(C) + 0.5) * L, indexing="ij"), axis=-1)
    tile_params = np.zeros((R, C))
    tile_extras = {"stair_width": np.zeros((R, C))}  # per-tile values the kinds' generators report
    res_map = cfg.height_map_resolution

    if cfg.mesh_type == "plane":
        origin = np.array([-cfg.border_size, -cfg.border_size])
        extent = np.array([R * L, C * L]) + 2 * cfg.border_size
        return Terrain(
            cfg=cfg,
            hfields=[],
            box_pos=np.zeros((0, 3)),
            box_size=np.zeros((0, 3)),
            box_quat=np.zeros((0, 4)),
            box_kind=[],
            height_map=np.zeros((2, 2), dtype=np.float32),
            height_map_origin=origin,
            height_map_resolution=float(extent.max()),
            tile_origins=np.concatenate([centres, np.zeros((R, C, 1))], axis=-1),
            flat_origins=flat_spawn_origins(cfg),
            col_kinds=kinds,
            col_types=col_types,
            tile_params=tile_params,
            tile_extras=tile_extras,
        )

    res_hf = cfg.hfield_resolution
    n_hf = int(round(L / res_hf))
    hfields: list[HField] = []
    box_parts: list[np.ndarray] = []
    box_kind: list[str] = []

    # heightfields: one per run of adjacent heightfield columns, covering all rows
    col = 0
    while col < C:
        if kinds[col] not in HFIELD_KINDS:
            col += 1
            continue
        start = col
        while col < C and kinds[col] in HFIELD_KINDS:
            col += 1
        heights = np.full((R * n_hf + 1, (col - start) * n_hf + 1), -np.inf)
        for j in range(start, col):
            for i in range(R):
                tile = _make_tile(cfg, kinds[j], i, j, tile_params, tile_extras)
                a, b = i * n_hf, (j - start) * n_hf
                view = heights[a : a + n_hf + 1, b : b + n_hf + 1]
                np.maximum(view, tile, out=view)
        hfields.append(
            HField(
                name=f"terrain_hfield_{len(hfields)}",
                origin=np.array([0.0, start * L]),
                resolution=res_hf,
                heights=heights,
            )
        )

    # boxes: stairs and discrete blocks
    for j, name in enumerate(kinds):
        if KINDS[name].geometry != "boxes":
            continue
        for i in range(R):
            part = _make_tile(cfg, name, i, j, tile_params, tile_extras).copy()
            part[:, 0, :2] += centres[i, j]
            box_parts.append(part)
            box_kind.extend([name] * len(part))
    ground_z = -cfg.ground_depth
    lows = [float(hf.heights.min()) for hf in hfields] + [float((p[:, 0, 2] + p[:, 1, 2]).min()) for p in box_parts]
    lowest = min(lows, default=0.0)  # the deepest surface point: heightfield nodes, box tops
    if lowest <= ground_z:
        raise ConfigError(
            f"ground_depth: the deepest pit reaches z = {lowest:.3f} m, the ground plane is at {ground_z} m (deepen it)"
        )
    box_parts.append(_ground_boxes(cfg))
    box_kind.extend(["ground"] * 4)
    box_pos, box_size = _stack_boxes(box_parts)
    box_quat = np.tile(_IDENTITY_QUAT, (len(box_pos), 1))

    origin = np.array([-cfg.border_size, -cfg.border_size])
    shape = (
        int(round((R * L + 2 * cfg.border_size) / res_map)) + 1,
        int(round((C * L + 2 * cfg.border_size) / res_map)) + 1,
    )
    hmap = _rasterize(hfields, box_pos, box_size, box_quat, origin, res_map, shape, ground_z)
    z = np.array([[_spawn_height(hmap, origin, res_map, centres[i, j]) for j in range(C)] for i in range(R)])
    return Terrain(
        cfg=cfg,
        hfields=hfields,
        box_pos=box_pos,
        box_size=box_size,
        box_quat=box_quat,
        box_kind=box_kind,
        height_map=hmap,
        height_map_origin=origin,
        height_map_resolution=res_map,
        tile_origins=np.concatenate([centres, z[..., None]], axis=-1),
        flat_origins=flat_spawn_origins(cfg),
        col_kinds=kinds,
        col_types=col_types,
        tile_params=tile_params,
        tile_extras=tile_extras,
        ground_z=ground_z,
    )


# ----------------------------------------------------------------------------------------------------------
# evaluation tracks

#: Terrain type (``TERRAIN_TYPES``) of each evaluation track: flat ground is a rough flat of amplitude 0.
TEST_KIND_TYPES: dict[str, int] = {
    kind: TERRAIN_TYPES.index(t)
    for kind, t in {"flat": "rough_flat", "rough": "rough_flat", "slope": "slope", "stairs": "stairs"}.items()
}


def make_test_terrain(
    kind: str,
    param: float = 0.0,
    length: float = 10.0,
    width: float = 6.0,
    start: float = 0.5,
    step_width: float = 0.25,
    end_platform: float = 2.0,
    seed: int = 0,
    cfg: TerrainCfg | None = None,
) -> Terrain:
    """A straight evaluation track in +x; the robot spawns at the origin (0, 0, 0) on flat ground.

    The feature covers ``x in [start, start + length]``, ``|y| <= width / 2`` (m); around it is the ground plane.

    * ``"flat"``: the ground plane only (``param`` unused);
    * ``"rough"``: uniform noise of amplitude ``param`` (m, e.g. 0.03 for the paper's +-3 cm) added to the
      flat (shifted by +param to stay >= 0), drawn every ``cfg.rough_cell`` m, as a heightfield;
    * ``"stairs"``: stairs going up, treads ``step_width`` (m, paper 0.25) and risers ``param`` (m, paper
      0.05 to 0.20), one nested box per step, then a flat top of ``end_platform`` m;
    * ``"slope"``: a planar ramp inclined by ``param`` degrees (paper 10 to 40) as one rotated box, then a
      flat top of ``end_platform`` m.

    ``cfg`` supplies resolutions, friction and geom properties (default ``TerrainCfg()``).
    Returns a :class:`Terrain` with one tile: ``tile_origins`` (1, 1, 3) and ``flat_origins`` (1, 3) are the
    spawn, ``col_kinds == (kind,)``, ``tile_params[0, 0] == param``.
    """
    if kind not in TEST_KIND_TYPES:
        raise ValueError(f"kind {kind!r}: choose one of {list(TEST_KIND_TYPES)}")
    cfg = cfg or TerrainCfg()
    res_map = cfg.height_map_resolution
    hfields: list[HField] = []
    box_pos = np.zeros((0, 3))
    box_size = np.zeros((0, 3))
    box_quat = np.zeros((0, 4))
    end = start + length
    if kind == "rough":
        res = cfg.hfield_resolution
        nx = int(round(length / res)) + 1
        ny = int(round(width / res)) + 1
        m = (int(math.ceil(length / cfg.rough_cell - _EPS)) + 1, int(math.ceil(width / cfg.rough_cell - _EPS)) + 1)
        coarse = np.random.default_rng(seed).uniform(-param, param, size=m)
        gx, gy = np.meshgrid(np.arange(nx) * res, np.arange(ny) * res, indexing="ij")
        heights = bilinear(coarse, np.zeros(2), cfg.rough_cell, gx, gy) + param
        hfields.append(HField("terrain_hfield_0", np.array([start, -width / 2]), res, heights))
    elif kind == "stairs":
        n = int(math.floor(length / step_width + _EPS))
        parts = []
        for k in range(1, n + 1):
            x0 = start + (k - 1) * step_width
            x1 = end + end_platform
            parts.append([[(x0 + x1) / 2, 0.0, k * param / 2], [(x1 - x0) / 2, width / 2, k * param / 2]])
        arr = np.array(parts).reshape(-1, 2, 3)
        box_pos, box_size = arr[:, 0].copy(), arr[:, 1].copy()
        box_quat = np.tile(_IDENTITY_QUAT, (n, 1))
    elif kind == "slope":
        theta = math.radians(param)
        top = length * math.tan(theta)
        thick = 0.5
        normal = np.array([-math.sin(theta), 0.0, math.cos(theta)])
        face_centre = np.array([start + length / 2, 0.0, top / 2])
        ramp_pos = face_centre - thick / 2 * normal
        ramp_half = np.array([length / (2 * math.cos(theta)), width / 2, thick / 2])
        ramp_quat = np.array([math.cos(-theta / 2), 0.0, math.sin(-theta / 2), 0.0])  # pitch -theta about y
        plat_pos = np.array([end + end_platform / 2, 0.0, top / 2])
        plat_half = np.array([end_platform / 2, width / 2, top / 2])
        box_pos = np.stack([ramp_pos, plat_pos])
        box_size = np.stack([ramp_half, plat_half])
        box_quat = np.stack([ramp_quat, _IDENTITY_QUAT])
    margin = 1.0
    origin = np.array([-margin - 1.0, -width / 2 - margin])
    ext = np.array([end + end_platform + 2 * margin + 1.0, width + 2 * margin])
    nx, ny = (int(math.ceil(e / res_map - _EPS)) + 1 for e in ext)
    shape = (nx, ny)
    if kind == "flat":
        hmap = np.zeros((2, 2), dtype=np.float32)
        map_res = float(ext.max())
    else:
        hmap = _rasterize(hfields, box_pos, box_size, box_quat, origin, res_map, shape)
        map_res = res_map
    spawn = np.zeros(3)
    spawn[2] = float(bilinear(hmap, origin, map_res, np.zeros(1), np.zeros(1))[0])  # 0 unless start < 0
    return Terrain(
        cfg=cfg,
        hfields=hfields,
        box_pos=box_pos,
        box_size=box_size,
        box_quat=box_quat,
        box_kind=[kind] * len(box_pos),
        height_map=hmap,
        height_map_origin=origin,
        height_map_resolution=map_res,
        tile_origins=spawn.reshape(1, 1, 3),
        flat_origins=spawn.reshape(1, 3),
        col_kinds=(kind,),
        col_types=np.array([TEST_KIND_TYPES[kind]], dtype=np.int64),
        tile_params=np.array([[param]]),
        tile_extras={"stair_width": np.array([[step_width if kind == "stairs" else 0.0]])},
    )
