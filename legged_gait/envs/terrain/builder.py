"""Turn a generated :class:`Terrain` into MuJoCo geoms on a ``mujoco.MjSpec`` (mujoco 4.0 MjSpec API).

Every terrain geom is static (on the worldbody) and named with the prefix ``terrain_``:

* ``terrain_ground``: the ground plane at z = ``Terrain.ground_z`` (infinite), under everything: z = 0 for the
  plane task and the evaluation tracks, below the deepest pit for the grid (whose ground at z = 0 is boxes);
* ``terrain_hfield_<i>``: heightfield geoms (their hfield assets have the same names);
* ``terrain_box_<i>``: stairs, discrete blocks, the floors of those tiles and the ground around the grid.

They share friction, visual group and contype / conaffinity from ``TerrainCfg`` (defaults 0 / 1: they
collide with the robot's geoms, which are 1 / 0, and not with each other), so the env can tell terrain
contacts from robot contacts by ``terrain_geom_ids(model)`` or by the contact's geom ids.
"""

from __future__ import annotations

import mujoco
import numpy as np

from legged_gait.envs.terrain.generator import Terrain, make_test_terrain
from legged_gait.envs.terrain.kinds import KINDS, TERRAIN_KINDS

__all__ = ["TERRAIN_GEOM_PREFIX", "add_terrain_to_spec", "build_terrain_spec", "make_test_terrain", "terrain_geom_ids"]

TERRAIN_GEOM_PREFIX = "terrain_"
#: Depth (m) of the heightfields' solid base below the ground plane (MuJoCo hfield size[3] reaches it).
HFIELD_BASE = 0.1

#: box colour per terrain kind (`kinds.py`) and per evaluation track
_KIND_RGBA = {
    **{k.name: k.rgba for k in TERRAIN_KINDS},
    "stairs": KINDS["stairs_up"].rgba,
    "slope": (0.50, 0.50, 0.50, 1.0),
    "ground": (0.35, 0.40, 0.45, 1.0),
}
_DEFAULT_RGBA = (0.5, 0.5, 0.5, 1.0)


def add_terrain_to_spec(spec: mujoco.MjSpec, terrain: Terrain) -> None:
    """Add the ground plane, heightfield assets + geoms and box geoms of ``terrain`` to ``spec.worldbody``.

    Heightfield ``i`` becomes an hfield asset of ``nrow = ny`` rows (along y) and ``ncol = nx`` columns,
    normalised to [0, 1] with ``size = (extent_x / 2, extent_y / 2, h_max - h_min, h_min - ground_z + HFIELD_BASE)``
    and a geom at ``(centre_x, centre_y, h_min)``, so that its surface is exactly ``HField.heights`` (m) and its
    solid base reaches ``HFIELD_BASE`` below the ground plane (``Terrain.ground_z``).
    """
    cfg = terrain.cfg
    common = {
        "friction": list(cfg.friction),
        "group": cfg.geom_group,
        "contype": cfg.contype,
        "conaffinity": cfg.conaffinity,
    }
    spec.worldbody.add_geom(
        name=f"{TERRAIN_GEOM_PREFIX}ground",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0.0, 0.0, 0.05],
        pos=[0.0, 0.0, float(terrain.ground_z)],
        rgba=list(_KIND_RGBA["ground"]),
        **common,
    )
    for hf in terrain.hfields:
        h = hf.heights.astype(np.float64)
        hmin, hmax = float(h.min()), float(h.max())
        zrange = hmax - hmin
        data = (h - hmin) / zrange if zrange > 1e-9 else np.zeros_like(h)
        nx, ny = h.shape
        half = hf.extent / 2
        spec.add_hfield(
            name=hf.name,
            size=[float(half[0]), float(half[1]), max(zrange, 1e-6), hmin - terrain.ground_z + HFIELD_BASE],
            nrow=ny,
            ncol=nx,
            userdata=data.T.ravel().tolist(),  # row r <-> y index r (row 0 at -y), column c <-> x index c
        )
        c = hf.center
        spec.worldbody.add_geom(
            name=hf.name,
            type=mujoco.mjtGeom.mjGEOM_HFIELD,
            hfieldname=hf.name,
            pos=[float(c[0]), float(c[1]), hmin],
            rgba=[0.55, 0.55, 0.50, 1.0],
            **common,
        )
    for k in range(terrain.num_boxes):
        kind = terrain.box_kind[k] if k < len(terrain.box_kind) else ""
        spec.worldbody.add_geom(
            name=f"{TERRAIN_GEOM_PREFIX}box_{k}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=terrain.box_pos[k].tolist(),
            size=terrain.box_size[k].tolist(),
            quat=terrain.box_quat[k].tolist(),
            rgba=list(_KIND_RGBA.get(kind, _DEFAULT_RGBA)),
            **common,
        )


def build_terrain_spec(terrain: Terrain) -> mujoco.MjSpec:
    """A fresh ``MjSpec`` holding only ``terrain`` (for tests, rendering and ray casts)."""
    spec = mujoco.MjSpec()
    add_terrain_to_spec(spec, terrain)
    return spec


def terrain_geom_ids(model: mujoco.MjModel) -> np.ndarray:
    """Sorted ids (int64) of the geoms of ``model`` whose names start with ``TERRAIN_GEOM_PREFIX``."""
    ids = [g for g in range(model.ngeom) if (model.geom(g).name or "").startswith(TERRAIN_GEOM_PREFIX)]
    return np.array(ids, dtype=np.int64)
