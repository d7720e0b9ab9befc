"""Static terrain shared by all worlds: tile grid generation, MuJoCo geoms, batched height queries.

terrain = generate_terrain(TerrainCfg())       # numpy, deterministic given cfg.seed
add_terrain_to_spec(spec, terrain)             # ground plane + heightfields + boxes on spec.worldbody
hmap = HeightMap.from_terrain(terrain, device)  # torch: hmap.query(xy), hmap.scan(base_pos, base_yaw)
"""

from legged_gait.envs.terrain.builder import (
    TERRAIN_GEOM_PREFIX,
    add_terrain_to_spec,
    build_terrain_spec,
    terrain_geom_ids,
)
from legged_gait.envs.terrain.config import TerrainCfg
from legged_gait.envs.terrain.generator import HField, Terrain, generate_terrain, make_test_terrain
from legged_gait.envs.terrain.height import NUM_SCAN_POINTS, SCAN_X, SCAN_Y, HeightMap, scan_points
from legged_gait.envs.terrain.kinds import (
    HFIELD_KINDS,
    KIND_TO_TYPE,
    TERRAIN_KINDS,
    TERRAIN_TYPES,
    TerrainKind,
    TerrainKindDef,
)

__all__ = [
    "HFIELD_KINDS",
    "KIND_TO_TYPE",
    "NUM_SCAN_POINTS",
    "SCAN_X",
    "SCAN_Y",
    "TERRAIN_GEOM_PREFIX",
    "TERRAIN_KINDS",
    "TERRAIN_TYPES",
    "HField",
    "HeightMap",
    "Terrain",
    "TerrainCfg",
    "TerrainKind",
    "TerrainKindDef",
    "add_terrain_to_spec",
    "build_terrain_spec",
    "generate_terrain",
    "make_test_terrain",
    "scan_points",
    "terrain_geom_ids",
]
