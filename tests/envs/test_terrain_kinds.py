"""Terrain kinds are one table (envs/terrain/kinds.py) with one terrain-type vocabulary (issue 25, item 6)."""

from __future__ import annotations

import subprocess
import sys
import textwrap

from legged_gait.envs.mdp import curriculum
from legged_gait.envs.terrain import KIND_TO_TYPE, TERRAIN_TYPES, config, kinds, make_test_terrain
from legged_gait.envs.terrain.generator import TEST_KIND_TYPES


def test_one_terrain_type_vocabulary():
    assert curriculum.TERRAIN_TYPES is kinds.TERRAIN_TYPES is config.TERRAIN_TYPES is TERRAIN_TYPES
    assert TERRAIN_TYPES == ("rough_flat", "slope", "wave", "stairs", "steps")  # the logged names
    assert KIND_TO_TYPE == {k.name: TERRAIN_TYPES.index(k.type) for k in kinds.TERRAIN_KINDS}
    # every evaluation track has a type of the vocabulary (no -1 mapped to 0 behind the scenes)
    for track in ("flat", "rough", "slope", "stairs"):
        (t,) = make_test_terrain(track, 0.1).col_types.tolist()
        assert 0 <= t < len(TERRAIN_TYPES) and t == TEST_KIND_TYPES[track]
    assert TERRAIN_TYPES[TEST_KIND_TYPES["flat"]] == "rough_flat"


NEW_KIND = """
import importlib, pathlib

import numpy as np

import legged_gait.envs.mdp.curriculum as curriculum
import legged_gait.envs.terrain as terrain
from legged_gait.envs.terrain import builder, config, generator, kinds

path = pathlib.Path(kinds.__file__)
src = path.read_text()
# one generator function and one row of the table
src = src.replace("#: The terrain kinds", '''def _ramp(cfg, rng, p):
    n = int(round(cfg.tile_size / cfg.hfield_resolution))
    return np.tile(np.linspace(0.0, p, n + 1)[:, None], (1, n + 1)), {}


#: The terrain kinds''')
last = '    TerrainKindDef("discrete", "steps", "boxes", "discrete_height", _discrete, (0.40, 0.45, 0.55, 1.0)),\\n'
assert src.count(last) == 1
src = src.replace(last, last + '    TerrainKindDef("ramp", "slope", "hfield", "wave_amplitude", _ramp),\\n')
exec(compile(src, str(path), "exec"), kinds.__dict__)  # the edited kinds.py, then what imports it
for m in (config, generator, builder, terrain, curriculum):
    importlib.reload(m)

from legged_gait.envs.terrain import TERRAIN_TYPES, TerrainCfg, build_terrain_spec, generate_terrain
from legged_gait.envs.mdp.curriculum import TerrainCurriculum

cfg = TerrainCfg(num_rows=3, col_kinds=("ramp", "rough", "stairs_up"))
t = generate_terrain(cfg)
assert [TERRAIN_TYPES[i] for i in t.col_types] == ["slope", "rough_flat", "stairs"]
assert len(t.hfields) == 1 and np.isclose(t.tile_params[2, 0], cfg.wave_amplitude[1])
assert t.height_map.max() > 0.1
build_terrain_spec(t).compile()
TerrainCurriculum(3, 3, 6, column_types=[TERRAIN_TYPES[i] for i in t.col_types])
print("ok")
"""


def test_a_new_terrain_kind_is_one_function_and_one_row():
    out = subprocess.run([sys.executable, "-c", textwrap.dedent(NEW_KIND)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0 and out.stdout.strip().endswith("ok"), out.stderr[-4000:]
