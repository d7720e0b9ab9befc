"""The terrain kinds and the one terrain-type vocabulary.

A terrain kind is one :class:`TerrainKindDef` row of :data:`TERRAIN_KINDS`: its name (``TerrainCfg.col_kinds``), its
terrain type (an entry of :data:`TERRAIN_TYPES`: the curriculum's columns, its logs and reports), its geometry
(``"hfield"``: node heights of a heightfield; ``"boxes"``: box geoms), the ``TerrainCfg`` field of its per-level
parameter (an (easiest, hardest) range), its colour, and its generator ``tile(cfg, rng, level_value)`` (from
`tiles.py`). Everything else (`TerrainKind`, :data:`KIND_TO_TYPE`, :data:`HFIELD_KINDS`, the generator's loops, the
builder's colours) derives from the table: adding a kind is one generator function and one row here (plus a
``TerrainCfg`` field where it has a parameter of its own).

Kinds, named after what a robot spawned at the tile centre does when it walks outward; every tile's edge is at
z = 0, so the "up" kinds are pits sunk below it (legged_gym's negative pyramids), not rims raised above it:

* ``rough``: uniform height noise around z = 0, faded to 0 along the edge (heightfield);
* ``slope_up`` / ``slope_down``: pyramid slopes, the centre is a pit / a summit (heightfield);
* ``wave``: sinusoidal waves in x and y around z = 0, faded to 0 along the edge (heightfield);
* ``stairs_up`` / ``stairs_down``: pyramid stairs, centre pit / summit (boxes);
* ``discrete``: random rectangular blocks around a flat centre platform, on a floor at z = 0 (boxes).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from legged_gait.envs.terrain.tiles import (
    discrete_boxes,
    pit_stairs_boxes,
    pyramid_stairs_boxes,
    rough_tile,
    slope_tile,
    wave_tile,
)

_EPS = 1e-6

#: The paper's five terrain types of the adaptive group, the one vocabulary of terrain types: the curriculum's
#: columns (``TerrainCurriculum.column_types``), its ``Curriculum/terrain_level_<type>`` logs and reports, and
#: ``Terrain.col_types`` (an index into this tuple). ``rough_flat``: rough or flat ground (the agile switch).
TERRAIN_TYPES: tuple[str, ...] = ("rough_flat", "slope", "wave", "stairs", "steps")

#: ``tile(cfg, rng, p)`` -> (geometry, extras): node heights ``(n+1, n+1)`` (hfield) or boxes ``(K, 2, 3)``, and
#: per-tile values to record (``Terrain.tile_extras``, e.g. ``{"stair_width": w}``); ``p``: the level's parameter.
TileFn = Callable[[Any, np.random.Generator, float], tuple[np.ndarray, dict[str, float]]]


@dataclass(frozen=True)
class TerrainKindDef:
    """One terrain kind (see the module docstring)."""

    name: str
    type: str  # an entry of TERRAIN_TYPES
    geometry: Literal["hfield", "boxes"]
    level_param: str  # TerrainCfg field: (easiest, hardest) of the level parameter (m, or rad)
    tile: TileFn
    rgba: tuple[float, float, float, float] = (0.5, 0.5, 0.5, 1.0)


def _rough(cfg: Any, rng: np.random.Generator, p: float) -> tuple[np.ndarray, dict[str, float]]:
    return rough_tile(rng, cfg.tile_size, cfg.hfield_resolution, p, cfg.rough_cell, cfg.edge_blend), {}


def _slope(pit: bool) -> TileFn:
    def tile(cfg: Any, rng: np.random.Generator, p: float) -> tuple[np.ndarray, dict[str, float]]:
        return slope_tile(cfg.tile_size, cfg.hfield_resolution, p, cfg.platform_size, pit=pit), {}

    return tile


def _wave(cfg: Any, rng: np.random.Generator, p: float) -> tuple[np.ndarray, dict[str, float]]:
    return wave_tile(cfg.tile_size, cfg.hfield_resolution, p, cfg.wave_length, cfg.edge_blend), {}


def _stairs(up: bool) -> TileFn:
    def tile(cfg: Any, rng: np.random.Generator, h: float) -> tuple[np.ndarray, dict[str, float]]:
        res = cfg.height_map_resolution
        lo = int(math.ceil(cfg.stair_width[0] / res - _EPS))
        hi = max(int(math.floor(cfg.stair_width[1] / res + _EPS)), lo)
        w = rng.integers(lo, hi + 1) * res  # tread on the height-map grid
        fn = pit_stairs_boxes if up else pyramid_stairs_boxes
        return fn(cfg.tile_size, w, h, cfg.platform_size, -cfg.ground_depth), {"stair_width": w}

    return tile


def _discrete(cfg: Any, rng: np.random.Generator, h: float) -> tuple[np.ndarray, dict[str, float]]:
    boxes = discrete_boxes(
        rng,
        cfg.tile_size,
        h,
        cfg.discrete_num_blocks,
        cfg.discrete_block_size,
        cfg.platform_size,
        cfg.height_map_resolution,
        -cfg.ground_depth,
    )
    return boxes, {}


#: The terrain kinds (``TerrainCfg.col_kinds`` names them).
TERRAIN_KINDS: tuple[TerrainKindDef, ...] = (
    TerrainKindDef("rough", "rough_flat", "hfield", "rough_amplitude", _rough),
    TerrainKindDef("slope_up", "slope", "hfield", "slope", _slope(pit=True)),
    TerrainKindDef("slope_down", "slope", "hfield", "slope", _slope(pit=False)),
    TerrainKindDef("wave", "wave", "hfield", "wave_amplitude", _wave),
    TerrainKindDef("stairs_up", "stairs", "boxes", "stair_height", _stairs(up=True), (0.55, 0.45, 0.35, 1.0)),
    TerrainKindDef("stairs_down", "stairs", "boxes", "stair_height", _stairs(up=False), (0.45, 0.50, 0.40, 1.0)),
    TerrainKindDef("discrete", "steps", "boxes", "discrete_height", _discrete, (0.40, 0.45, 0.55, 1.0)),
)
KIND_NAMES: tuple[str, ...] = tuple(k.name for k in TERRAIN_KINDS)
#: name -> its row
KINDS: dict[str, TerrainKindDef] = {k.name: k for k in TERRAIN_KINDS}
#: Terrain kind -> index into ``TERRAIN_TYPES``.
KIND_TO_TYPE: dict[str, int] = {k.name: TERRAIN_TYPES.index(k.type) for k in TERRAIN_KINDS}
#: Kinds whose collision geometry is a heightfield (the others are boxes).
HFIELD_KINDS: frozenset[str] = frozenset(k.name for k in TERRAIN_KINDS if k.geometry == "hfield")

if TYPE_CHECKING:  # the type checker sees a name; the config checker sees the table's choices
    TerrainKind = str
else:
    TerrainKind = Literal[KIND_NAMES]

assert all(k.type in TERRAIN_TYPES for k in TERRAIN_KINDS), "a terrain kind names a type outside TERRAIN_TYPES"
