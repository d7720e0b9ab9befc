"""Terrain configuration: one static grid of tiles shared by all worlds, plus a flat area.

Layout (world frame, metres): tile ``(row, col)`` covers ``x in [row*L, (row+1)*L]``,
``y in [col*L, (col+1)*L]`` with ``L = tile_size``. Rows are difficulty levels (0 easiest, the last one
hardest), columns are terrain kinds (``col_kinds``, each repeated ``cols_per_kind`` times). The flat area
for the common group lies on the ground plane beside the grid, at ``y < -(border_size + flat_gap)``.

Per-level parameters are linear in the difficulty ``d = row / (num_rows - 1)`` between the two ends of
each ``(easiest, hardest)`` range below. Defaults follow legged_gym (tile 8 m, 10 levels, stairs up to
~0.2 m, slopes up to 0.4 rad, rough noise up to +-5 cm).

Kinds, named after what a robot spawned at the tile centre does when it walks outward:

* ``rough``: uniform height noise (heightfield);
* ``slope_up`` / ``slope_down``: pyramid slopes, the centre is a pit / a summit (heightfield);
* ``wave``: sinusoidal waves in x and y (heightfield);
* ``stairs_up`` / ``stairs_down``: pyramid stairs, centre pit / summit (boxes);
* ``discrete``: random rectangular blocks around a flat centre platform (boxes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from legged_gait.utils.config import ConfigError

TerrainKind = Literal["rough", "slope_up", "slope_down", "wave", "stairs_up", "stairs_down", "discrete"]

#: The paper's five terrain types of the adaptive group; ``Terrain.col_types`` indexes this tuple.
TERRAIN_TYPES: tuple[str, ...] = ("rough", "slope", "wave", "stairs", "discrete")
#: Terrain kind -> index into ``TERRAIN_TYPES``.
KIND_TO_TYPE: dict[str, int] = {
    "rough": 0,
    "slope_up": 1,
    "slope_down": 1,
    "wave": 2,
    "stairs_up": 3,
    "stairs_down": 3,
    "discrete": 4,
}
#: Kinds whose collision geometry is a heightfield (the others are boxes).
HFIELD_KINDS: frozenset[str] = frozenset({"rough", "slope_up", "slope_down", "wave"})


@dataclass
class TerrainCfg:
    """Terrain grid parameters. Lengths in m, angles in rad, heights in m."""

    # "plane": only the ground plane (every origin at z = 0); "terrain": the tile grid on top of it
    mesh_type: Literal["plane", "terrain"] = "terrain"
    seed: int = 0  # every random draw derives from (seed, row, col): same seed -> same terrain
    tile_size: float = 8.0  # m, square tiles
    num_rows: int = 10  # difficulty levels
    # the paper's five types in equal fifths: two columns each (slopes and stairs one up, one down); the
    # heightfield kinds stay adjacent so that they share one heightfield
    col_kinds: tuple[TerrainKind, ...] = (
        "rough",
        "rough",
        "slope_up",
        "slope_down",
        "wave",
        "wave",
        "stairs_up",
        "stairs_down",
        "discrete",
        "discrete",
    )
    cols_per_kind: int = 1  # each kind fills this many adjacent columns
    border_size: float = 2.0  # m, flat (z = 0) margin of the height map around the grid
    platform_size: float = 3.0  # m, side of the flat square at the centre of slope/stairs/discrete tiles
    hfield_resolution: float = 0.1  # m, heightfield sample spacing (tile_size must be a multiple)
    height_map_resolution: float = 0.05  # m, dense height map spacing (divides hfield_resolution)

    rough_amplitude: tuple[float, float] = (0.01, 0.05)  # m, noise in [-a, a] (stored shifted by +a)
    rough_cell: float = 0.2  # m, spacing of the independent noise samples (linear in between)
    slope: tuple[float, float] = (0.0, 0.7)  # rad (0..40 deg): the robust test goes to 40 deg
    wave_amplitude: tuple[float, float] = (0.02, 0.12)  # m, h = A (1 + (sin kx + sin ky) / 2)
    wave_length: float = 2.0  # m, wavelength (tile_size should be a multiple)
    stair_height: tuple[float, float] = (0.05, 0.20)  # m, rise of one step
    stair_width: tuple[float, float] = (0.25, 0.35)  # m, tread, drawn per tile on the height-map grid
    discrete_height: tuple[float, float] = (0.05, 0.20)  # m, block height drawn in [h/2, h]
    discrete_num_blocks: int = 10  # blocks per discrete tile
    discrete_block_size: tuple[float, float] = (0.8, 2.0)  # m, side lengths drawn in this range

    num_flat_slots: int = 64  # spawn points of the flat area (common group)
    flat_spacing: float = 4.0  # m, spacing of the flat-area spawn points
    # m, from the height map's edge to the nearest flat-area spawn point: farther than a common robot can walk
    # in one episode (4.5 m/s x 20 s = 90 m), so the common group stays on flat ground
    flat_gap: float = 100.0

    friction: tuple[float, float, float] = (1.0, 0.005, 0.0001)  # MuJoCo geom friction (slide, spin, roll)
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
        """Raise ``ConfigError`` naming the first inconsistent field."""

        def fail(field: str, msg: str) -> None:
            raise ConfigError(f"terrain.{field}: {msg}")

        if self.tile_size <= 0:
            fail("tile_size", f"must be > 0, got {self.tile_size}")
        if self.num_rows < 1:
            fail("num_rows", f"must be >= 1, got {self.num_rows}")
        if len(self.col_kinds) == 0:
            fail("col_kinds", "needs at least one kind")
        for k in self.col_kinds:
            if k not in KIND_TO_TYPE:
                fail("col_kinds", f"{k!r} is not a terrain kind; choose from {list(KIND_TO_TYPE)}")
        if self.cols_per_kind < 1:
            fail("cols_per_kind", f"must be >= 1, got {self.cols_per_kind}")
        if self.border_size < self.height_map_resolution:
            fail("border_size", "must be at least one height-map cell (the map's edge must be flat ground)")
        if not 0 <= self.platform_size < self.tile_size:
            fail("platform_size", f"must be in [0, tile_size), got {self.platform_size}")
        for name in ("hfield_resolution", "height_map_resolution"):
            res = getattr(self, name)
            if res <= 0:
                fail(name, f"must be > 0, got {res}")
            if not _is_multiple(self.tile_size, res):
                fail(name, f"tile_size {self.tile_size} must be a multiple of {res}")
        if not _is_multiple(self.hfield_resolution, self.height_map_resolution):
            fail("height_map_resolution", "must divide hfield_resolution (the map reproduces the heightfield)")
        if self.rough_cell < self.hfield_resolution:
            fail("rough_cell", "must be >= hfield_resolution")
        for name in ("rough_amplitude", "slope", "wave_amplitude", "stair_height", "discrete_height"):
            lo, hi = getattr(self, name)
            if not 0 <= lo <= hi:
                fail(name, f"needs 0 <= easiest <= hardest, got {(lo, hi)}")
        if self.slope[1] >= math.pi / 2:
            fail("slope", "must stay below pi/2")
        lo, hi = self.stair_width
        if not self.height_map_resolution <= lo <= hi:
            fail("stair_width", f"needs height_map_resolution <= min <= max, got {(lo, hi)}")
        if (self.tile_size - self.platform_size) / 2 < hi:
            fail("stair_width", "no step fits between the platform and the tile edge")
        lo, hi = self.discrete_block_size
        if not self.height_map_resolution <= lo <= hi:
            fail("discrete_block_size", f"needs height_map_resolution <= min <= max, got {(lo, hi)}")
        if self.discrete_num_blocks < 0:
            fail("discrete_num_blocks", "must be >= 0")
        if self.wave_length <= 0:
            fail("wave_length", "must be > 0")
        if self.num_flat_slots < 1:
            fail("num_flat_slots", "must be >= 1")
        if self.flat_spacing <= 0 or self.flat_gap < 0:
            fail("flat_spacing", "flat_spacing must be > 0 and flat_gap >= 0")
        if any(f < 0 for f in self.friction):
            fail("friction", "must be >= 0")


def _is_multiple(value: float, step: float, tol: float = 1e-6) -> bool:
    """True if ``value / step`` is (numerically) an integer."""
    q = value / step
    return abs(q - round(q)) < tol
