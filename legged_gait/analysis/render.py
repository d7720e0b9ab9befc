"""Headless video: MuJoCo's offscreen renderer on a native `MjModel`/`MjData`, a tracking camera, MP4 via imageio.

Set ``MUJOCO_GL`` before mujoco is first imported (``osmesa`` on CPU machines, ``egl`` with a GPU); the scripts do
this with :func:`default_gl_backend`. The batch simulator's state is shown by copying one world's qpos into the
native data each frame (:meth:`VideoRecorder.frame_from_qpos`); frames show the scene's sky and an optional text
overlay (:attr:`VideoRecorder.overlay`).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np


def default_gl_backend(device: str | None) -> str:
    """Set ``MUJOCO_GL`` if unset (``egl`` for a CUDA device, ``osmesa`` otherwise); returns the value in use.

    Call before anything imports mujoco (afterwards it has no effect on the already loaded GL backend).
    """
    if "MUJOCO_GL" not in os.environ:
        os.environ["MUJOCO_GL"] = "egl" if device is not None and str(device).startswith("cuda") else "osmesa"
    return os.environ["MUJOCO_GL"]


class VideoRecorder:
    """Offscreen frames of ``model`` with a camera tracking ``body`` (default the trunk), streamed into an MP4.

    Frames show the scene's sky (`legged_gait.sim.scene.add_sky`: no black band above the horizon) and, when
    :attr:`overlay` holds rows, a text box in the top-left corner drawn by MuJoCo's own font (``mjr_overlay``): play
    sets it to the gait, f, the command and the measured velocity of each frame (no extra dependency).

    Args:
        model: a native ``mujoco.MjModel`` (e.g. ``env.mjm``: robot + terrain). Its headlight is brightened and its
            offscreen buffer enlarged if needed (visual settings only, physics untouched).
        path: the MP4 file (H.264 through imageio-ffmpeg); frames are encoded as they come (no frame buffer).
        width, height: frame size [px] (multiples of 16 encode best).
        fps: frame rate of the MP4.
        distance, elevation, azimuth: camera distance [m] and angles [deg] relative to the tracked body (default: a
            side view from the robot's right, slightly from behind).
        grid: spacing [m] of reference lines drawn on z = 0 around the robot (the plain floor shows no motion
            under a tracking camera); None: no lines.
    """

    def __init__(
        self,
        model,
        path: str | Path,
        width: int = 640,
        height: int = 480,
        fps: float = 50.0,
        body: str = "trunk",
        distance: float = 2.0,
        elevation: float = -15.0,
        azimuth: float = 60.0,
        grid: float | None = 0.5,
    ):
        import mujoco

        self._mj = mujoco
        self.model = model
        self.data = mujoco.MjData(model)
        self.width, self.height = int(width), int(height)
        vis = model.vis
        vis.global_.offwidth = max(int(vis.global_.offwidth), self.width)
        vis.global_.offheight = max(int(vis.global_.offheight), self.height)
        vis.headlight.ambient[:] = 0.45
        vis.headlight.diffuse[:] = 0.7
        vis.headlight.specular[:] = 0.1
        # MuJoCo's offscreen pipeline (what mujoco.Renderer does), kept here so that text can be drawn into the
        # frame between mjr_render and mjr_readPixels
        self._gl: Any = mujoco.GLContext(self.width, self.height)
        self._gl.make_current()
        scale = mujoco.mjtFontScale.mjFONTSCALE_100 if self.height < 400 else mujoco.mjtFontScale.mjFONTSCALE_150
        self._con: Any = mujoco.MjrContext(model, scale)  # the overlay's font: smaller in small frames
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._con)
        self._rect = mujoco.MjrRect(0, 0, self.width, self.height)
        self.scene = mujoco.MjvScene(model, maxgeom=10_000)
        self._pert = mujoco.MjvPerturb()
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        self.camera.trackbodyid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
        self.camera.distance, self.camera.elevation, self.camera.azimuth = distance, elevation, azimuth
        self.option = mujoco.MjvOption()
        self.option.geomgroup[3] = 1  # the robot's collision geoms (legs, feet) are its only leg visuals
        self.option.sitegroup[:] = 0
        self.grid = grid
        self.overlay: list[tuple[str, str]] = []
        """(label, value) rows drawn into the next frames (empty: no text box)."""
        self.fps = fps
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        import imageio.v2 as imageio

        self._writer: Any = imageio.get_writer(str(self.path), fps=fps, codec="libx264", quality=7, macro_block_size=16)
        self.num_frames = 0

    def render(self, data=None) -> np.ndarray:
        """The frame of ``data`` (default the recorder's own) with the grid and the overlay: (height, width, 3)
        uint8, not appended to the video."""
        mj = self._mj
        data = self.data if data is None else data
        if self._con is None:
            raise RuntimeError("VideoRecorder: render after close")
        self._gl.make_current()
        mj.mjv_updateScene(self.model, data, self.option, self._pert, self.camera, mj.mjtCatBit.mjCAT_ALL, self.scene)
        if self.grid:
            self._draw_grid(data.xpos[self.camera.trackbodyid])
        mj.mjr_render(self._rect, self.scene, self._con)
        if self.overlay:
            labels = "\n".join(label for label, _ in self.overlay)
            values = "\n".join(value for _, value in self.overlay)
            mj.mjr_overlay(
                mj.mjtFont.mjFONT_NORMAL, mj.mjtGridPos.mjGRID_TOPLEFT, self._rect, labels, values, self._con
            )
        img = np.empty((self.height, self.width, 3), dtype=np.uint8)
        mj.mjr_readPixels(img, None, self._rect, self._con)
        return np.flipud(img)

    def frame(self, data=None) -> np.ndarray:
        """Render ``data`` (default the recorder's own), append it to the video: (height, width, 3) uint8."""
        img = self.render(data)
        self._writer.append_data(img)
        self.num_frames += 1
        return img

    def _draw_grid(self, centre: np.ndarray, half: float = 4.0) -> None:
        """Add grid lines (spacing ``self.grid`` [m], +-``half`` m around ``centre``) to the scene."""
        assert self.grid is not None
        mj, scene, g = self._mj, self.scene, self.grid
        x0, y0 = np.floor((centre[:2] - half) / g) * g
        ticks = np.arange(0.0, 2 * half + 1e-9, g)
        for axis in (0, 1):
            for t in ticks:
                if scene.ngeom >= scene.maxgeom:
                    return
                a = np.array([x0 + t, y0, 0.002]) if axis == 0 else np.array([x0, y0 + t, 0.002])
                b = a + (np.array([0.0, 2 * half, 0.0]) if axis == 0 else np.array([2 * half, 0.0, 0.0]))
                geom = scene.geoms[scene.ngeom]
                mj.mjv_initGeom(
                    geom,
                    mj.mjtGeom.mjGEOM_LINE,
                    np.zeros(3),
                    np.zeros(3),
                    np.eye(3).ravel(),
                    np.array([0.8, 0.8, 0.8, 0.6], dtype=np.float32),
                )
                mj.mjv_connector(geom, mj.mjtGeom.mjGEOM_LINE, 1.5, a, b)
                scene.ngeom += 1

    def frame_from_qpos(self, qpos: np.ndarray) -> np.ndarray:
        """Copy ``qpos (nq,)`` into the recorder's data, run kinematics and render one frame.

        ``mj_comPos`` after ``mj_kinematics``: the tracking camera looks at ``data.subtree_com`` of its body, which
        kinematics alone leaves at its old value (the camera would stay where the robot started).
        """
        self.data.qpos[:] = qpos
        self._mj.mj_kinematics(self.model, self.data)
        self._mj.mj_comPos(self.model, self.data)
        return self.frame()

    def close(self) -> Path:
        """Finish the MP4 and release the GL context; returns the video's path."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None
        if self._con is not None:
            self._gl.make_current()
            self._con.free()
            self._con = None
            self._gl.free()
        return self.path

    def __enter__(self) -> VideoRecorder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
