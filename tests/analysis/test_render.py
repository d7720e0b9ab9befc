"""The video's tracking camera keeps the robot in the frame: content of the rendered frames, not just their count."""

import numpy as np
import pytest

pytest.importorskip("imageio.v2")  # the viz extra; skipped on a core install

import mujoco  # noqa: E402  (after conftest chose MUJOCO_GL)

from legged_gait.analysis.render import VideoRecorder  # noqa: E402
from legged_gait.sim.scene import go1_on_floor  # noqa: E402


def _red_trunk_model() -> mujoco.MjModel:
    """Go1 on the floor with every geom of the trunk pure red (nothing else in the scene is red)."""
    model = go1_on_floor()
    trunk = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "trunk")
    for g in range(model.ngeom):
        if model.geom_bodyid[g] == trunk:
            model.geom_rgba[g] = (1.0, 0.0, 0.0, 1.0)
    return model


def _trunk_pixels(img: np.ndarray) -> float:
    """Fraction of the frame's pixels that show the red trunk."""
    r, g, b = (img[..., k].astype(int) for k in range(3))
    return float(((r > 60) & (r > 2 * g + 10) & (r > 2 * b + 10)).mean())


def test_tracking_camera_keeps_the_moving_robot_in_the_frame(tmp_path):
    """The robot is carried 6 m forward and 1.5 m sideways over 30 frames (as ``play`` feeds a walking world's
    qpos): the trunk is visible in every frame and the camera's look-at follows it. Before ``mj_comPos`` ran in
    ``frame_from_qpos`` the camera stayed at the start and the robot left the picture after ~1 m."""
    model = _red_trunk_model()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home"))
    qpos0 = data.qpos.copy()
    rec = VideoRecorder(model, tmp_path / "v.mp4", width=160, height=128, fps=10)
    trunk = rec.camera.trackbodyid
    try:
        for k in range(30):
            qpos = qpos0.copy()
            qpos[0] += 6.0 * k / 29
            qpos[1] += 1.5 * k / 29
            img = rec.frame_from_qpos(qpos)
            assert _trunk_pixels(img) > 0.01, f"frame {k}: no trunk in the picture (robot at x = {qpos[0]:.2f} m)"
            assert np.linalg.norm(rec.camera.lookat[:2] - rec.data.xpos[trunk, :2]) < 0.2, f"frame {k}"
    finally:
        rec.close()
    assert rec.num_frames == 30


def test_frames_show_a_sky_and_the_overlay_text(tmp_path):
    """No black band above the horizon (the scene's skybox, `legged_gait.sim.scene.add_sky`), and the overlay rows
    are drawn into the top-left corner of the frame (MuJoCo's font), nowhere else."""
    model = go1_on_floor()
    assert model.ntex == 1 and model.tex_type[0] == mujoco.mjtTexture.mjTEXTURE_SKYBOX
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home"))
    rec = VideoRecorder(model, tmp_path / "v.mp4", width=320, height=240, fps=10, elevation=-5.0)
    try:
        rec.data.qpos[:] = data.qpos
        mujoco.mj_kinematics(model, rec.data)
        mujoco.mj_comPos(model, rec.data)
        plain = rec.render().astype(int)
        rec.overlay = [("gait", "trot"), ("f", "2 Hz"), ("cmd", "vx +1.00"), ("meas", "vx +0.71")]
        text = rec.frame().astype(int)
    finally:
        rec.close()
    top = plain[:20]  # above the horizon at a -5 deg camera
    assert (top.sum(-1) < 30).mean() == 0.0 and top[..., 2].mean() > 180  # sky blue, not black
    changed = np.abs(text - plain).sum(-1) > 30
    rows, cols = np.nonzero(changed)
    assert changed.mean() > 0.01 and rows.max() < 120 and cols.max() < 200  # a text box in the top-left corner
    assert rec.num_frames == 1
