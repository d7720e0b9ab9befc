"""Scene assembly with `mujoco.MjSpec`: the robot model plus whatever the task adds (floor, terrain, boxes)."""

from __future__ import annotations

from pathlib import Path

import mujoco

from legged_gait.robots.go1 import GO1_XML

# Terrain geoms collide with the robot only (robot geoms: contype 1 / conaffinity 0).
TERRAIN_CONTYPE = 0
TERRAIN_CONAFFINITY = 1


SKY_TOP, SKY_HORIZON = (0.55, 0.70, 0.88), (0.93, 0.95, 0.98)
"""The sky's colours (a vertical gradient) behind rendered frames: without one, everything above the horizon and
past the terrain's edge renders black (the video's black band)."""


def load_robot_spec(xml: str | Path = GO1_XML) -> mujoco.MjSpec:
    """The robot's MJCF as an editable spec, with the sky of :func:`add_sky`."""
    spec = mujoco.MjSpec.from_file(str(xml))
    add_sky(spec)
    return spec


def add_sky(spec: mujoco.MjSpec, width: int = 16) -> mujoco.MjsTexture:
    """A skybox (a gradient from :data:`SKY_TOP` to :data:`SKY_HORIZON`, 6 faces of ``width`` px: 4.6 kB at 16):
    visual only, physics and sensors are untouched; rendering interpolates the gradient, so a few pixels suffice."""
    return spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=list(SKY_TOP),
        rgb2=list(SKY_HORIZON),
        width=width,
        height=width,
    )


def add_floor(spec: mujoco.MjSpec, friction: float = 0.8, name: str = "floor") -> mujoco.MjsGeom:
    """An infinite ground plane at z = 0."""
    return spec.worldbody.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0, 0, 0.05],
        contype=TERRAIN_CONTYPE,
        conaffinity=TERRAIN_CONAFFINITY,
        friction=[friction, 0.005, 0.0001],
        rgba=[0.35, 0.4, 0.45, 1],
    )


def add_box(spec: mujoco.MjSpec, center, half_size, name: str | None = None, friction: float = 0.8) -> mujoco.MjsGeom:
    """A static box obstacle (stairs, steps)."""
    kw = {"name": name} if name else {}
    return spec.worldbody.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=list(center),
        size=list(half_size),
        contype=TERRAIN_CONTYPE,
        conaffinity=TERRAIN_CONAFFINITY,
        friction=[friction, 0.005, 0.0001],
        rgba=[0.5, 0.45, 0.4, 1],
        **kw,
    )


def go1_on_floor() -> mujoco.MjModel:
    """Go1 on an infinite plane: the benchmark and model-test scene."""
    spec = load_robot_spec()
    add_floor(spec)
    return spec.compile()
