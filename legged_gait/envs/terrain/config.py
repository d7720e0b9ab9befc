"""Terrain configuration: one static grid of tiles shared by all worlds, plus a flat area.

Layout (world frame, metres): tile ``(row, col)`` covers ``x in [row*L, (row+1)*L]``,
``y in [col*L, (col+1)*L]`` with ``L = tile_size``. Rows are difficulty levels (0 easiest, the last one
hardest), columns are terrain kinds (``col_kinds``, each repeated ``cols_per_kind`` times). Every tile's edge is
at z = 0 (pits sink below it, summits rise above it), and so is the ground around the grid (``ground_extent``),
where the flat area for the common group lies, at ``y < -(border_size + flat_gap)``. A plane at
``z = -ground_depth``, below the deepest pit, is the floor everything stands on.

Per-level parameters are linear in the difficulty ``d = row / (num_rows - 1)`` between the two ends of
each ``(easiest, hardest)`` range below. Defaults follow legged_gym (tile 8 m, 10 levels, stairs up to
~0.2 m, slopes up to 0.4 rad, rough noise up to +-5 cm).

The kinds of ``col_kinds`` and the terrain types are the table of `legged_gait.envs.terrain.kinds`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Literal

from legged_gait.envs.terrain.kinds import HFIELD_KINDS, KIND_TO_TYPE, TERRAIN_TYPES, TerrainKind
from legged_gait.utils.config import ConfigError, Ge, Gt, Lt, NonEmpty, Ordered

__all__ = ["HFIELD_KINDS", "KIND_TO_TYPE", "TERRAIN_TYPES", "LevelRange", "TerrainCfg", "TerrainKind"]

#: (easiest, hardest) of a per-level parameter, both >= 0.
LevelRange = Annotated[tuple[float, float], Ordered(), Ge(0)]


@dataclass
class TerrainCfg:
    """Terrain grid parameters. Lengths in m, angles in rad, heights in m."""

    # "plane": only a ground plane at z = 0 (every origin at z = 0); "terrain": the tile grid, its surroundings at z = 0
    mesh_type: Literal["plane", "terrain"] = "terrain"
    seed: int = 0  # every random draw derives from (seed, row, col): same seed -> same terrain
    tile_size: Annotated[float, Gt(0)] = 8.0  # m, square tiles
    num_rows: Annotated[int, Ge(1)] = 10  # difficulty levels
    # the paper's five types in equal fifths: two columns each (slopes one up, one down; both stairs columns climb
    # up, as the robust test does: with one up and one down column only ~5 % of the robots trained the tested case);
    # the heightfield kinds stay adjacent so that they share one heightfield
    col_kinds: Annotated[tuple[TerrainKind, ...], NonEmpty()] = (
        "rough",
        "rough",
        "slope_up",
        "slope_down",
        "wave",
        "wave",
        "stairs_up",
        "stairs_up",
        "discrete",
        "discrete",
    )
    cols_per_kind: Annotated[int, Ge(1)] = 1  # each kind fills this many adjacent columns
    border_size: float = 2.0  # m, flat (z = 0) margin of the height map around the grid (>= one map cell)
    # m, the ground at z = 0 (4 boxes) reaches this far beyond the grid on every side (the flat area lies on it)
    ground_extent: Annotated[float, Gt(0)] = 500.0
    # m, depth of the floor plane under the grid (z = -ground_depth): every box and heightfield reaches down to it,
    # so every pit must be shallower (the defaults' deepest: a 40 deg slope pit, 2.1 m; 10 steps of 0.2 m, 2.0 m)
    ground_depth: Annotated[float, Gt(0)] = 3.0
    platform_size: Annotated[float, Ge(0)] = 3.0  # m, side of the flat square at the centre of slope/stairs/discrete
    hfield_resolution: Annotated[float, Gt(0)] = 0.1  # m, heightfield sample spacing (tile_size must be a multiple)
    height_map_resolution: Annotated[float, Gt(0)] = 0.05  # m, dense height map spacing (divides hfield_resolution)

    # m, rough and wave tiles fade to z = 0 over this distance from their edges (smoothstep), so edges meet at 0
    edge_blend: Annotated[float, Gt(0)] = 0.5
    rough_amplitude: LevelRange = (0.01, 0.05)  # m, noise in [-a, a] around z = 0
    rough_cell: float = 0.2  # m, spacing of the independent noise samples (linear in between; >= hfield_resolution)
    slope: Annotated[LevelRange, Lt(math.pi / 2)] = (0.0, 0.7)  # rad (0..40 deg): the robust test goes to 40 deg
    wave_amplitude: LevelRange = (0.02, 0.12)  # m, h = A (sin kx + sin ky) / 2
    wave_length: Annotated[float, Gt(0)] = 2.0  # m, wavelength (tile_size should be a multiple)
    stair_height: LevelRange = (0.05, 0.20)  # m, rise of one step
    # m, tread, drawn per tile on the height-map grid (min >= height_map_resolution)
    stair_width: Annotated[tuple[float, float], Ordered()] = (0.25, 0.35)
    discrete_height: LevelRange = (0.05, 0.20)  # m, block height drawn in [h/2, h]
    discrete_num_blocks: Annotated[int, Ge(0)] = 10  # blocks per discrete tile
    # m, side lengths drawn in this range (min >= height_map_resolution)
    discrete_block_size: Annotated[tuple[float, float], Ordered()] = (0.8, 2.0)

    num_flat_slots: Annotated[int, Ge(1)] = 64  # spawn points of the flat area (common group)
    flat_spacing: Annotated[float, Gt(0)] = 4.0  # m, spacing of the flat-area spawn points
    # m, from the height map's edge to the nearest flat-area spawn point: farther than a common robot can walk
    # in one episode (4.5 m/s x 20 s = 90 m), so the common group stays on flat ground
    flat_gap: Annotated[float, Ge(0)] = 100.0

    # MuJoCo geom friction (slide, spin, roll)
    friction: Annotated[tuple[float, float, float], Ge(0)] = (1.0, 0.005, 0.0001)
    geom_group: int = 0  # MuJoCo visual group of the terrain geoms
    contype: int = 0  # terrain geoms: contype 0 / conaffinity 1 (the robot's geoms are 1 / 0)
    conaffinity: int = 1

    @property
    def num_cols(self) -> int:
        """Number of tile columns."""
        return len(self.col_kinds) * self.cols_per_kind

    @property
    def column_kinds(self) -> tuple[str, ...]:
        """Kind of each column, ``(num_cols,)``: every kind repeated ``cols_per_kind`` times in a row."""
        return tuple(k for k in self.col_kinds for _ in range(self.cols_per_kind))

    def validate(self) -> None:
        """Cross-field checks: sizes and resolutions that must fit each other."""
        res = self.height_map_resolution
        if self.border_size < res:
            raise ConfigError(f"border_size: must be >= height_map_resolution {res} (the map's edge is flat ground)")
        if self.platform_size >= self.tile_size:
            raise ConfigError(f"platform_size: must be < tile_size {self.tile_size}, got {self.platform_size}")
        for name in ("hfield_resolution", "height_map_resolution"):
            if not _is_multiple(self.tile_size, getattr(self, name)):
                raise ConfigError(f"{name}: tile_size {self.tile_size} must be a multiple of {getattr(self, name)}")
        if not _is_multiple(self.hfield_resolution, res):
            raise ConfigError(
                "height_map_resolution: must divide hfield_resolution (the map reproduces the heightfield)"
            )
        if self.rough_cell < self.hfield_resolution:
            raise ConfigError(f"rough_cell: must be >= hfield_resolution {self.hfield_resolution}")
        for name in ("stair_width", "discrete_block_size"):
            if getattr(self, name)[0] < res:
                raise ConfigError(f"{name}: min must be >= height_map_resolution {res}, got {getattr(self, name)}")
        if (self.tile_size - self.platform_size) / 2 < self.stair_width[1]:
            raise ConfigError("stair_width: no step fits between the platform and the tile edge")
        if self.edge_blend > self.tile_size / 2:
            raise ConfigError(f"edge_blend: must be <= tile_size / 2 = {self.tile_size / 2}, got {self.edge_blend}")
        # the flat area and a flat_gap walk beyond its far side stay on the ground
        per_row = math.ceil(math.sqrt(self.num_flat_slots))
        reach = self.border_size + 2 * self.flat_gap + (per_row - 1) * self.flat_spacing
        if self.ground_extent < reach:
            raise ConfigError(f"ground_extent: must be >= {reach} (the flat area and flat_gap beyond it)")


def _is_multiple(value: float, step: float, tol: float = 1e-6) -> bool:
    """True if ``value / step`` is (numerically) an integer."""
    q = value / step
    return abs(q - round(q)) < tol
