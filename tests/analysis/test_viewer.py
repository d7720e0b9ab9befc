"""The live viewer's key and step logic (issue 34), headless: key codes go into ViewerControls and into the viewer
loop through a stand-in for mujoco.viewer.launch_passive; the gait, frequency and command that result are checked."""

from __future__ import annotations

import contextlib

import numpy as np
import pytest

from legged_gait.analysis import viewer as v
from legged_gait.analysis.viewer import ViewerControls


def test_keys_switch_gait_frequency_and_command_inside_the_trained_ranges():
    c = ViewerControls(gait="trot", freq=2.0, command=(0.5, 0.0, 0.0), freq_range=(1.0, 3.0), vx_limits=(-1.0, 1.0))
    assert (
        c.handle_key(v.KEY_PAGE_UP) == "[viewer] pace 2 Hz, command v_x +0.50 m/s, v_y +0.00 m/s, omega_z +0.00 rad/s"
    )
    assert c.gait == "pace" and c.changed
    c.changed = False
    c.handle_key(v.KEY_EQUAL), c.handle_key(v.KEY_EQUAL)
    assert c.freq == 3.0 and c.changed  # 2 -> 2.5 -> 3
    c.changed = False
    c.handle_key(v.KEY_EQUAL)
    assert c.freq == 3.0 and "nothing changed" in c.log[-1] and not c.changed  # the top of freq_range
    c.handle_key(v.KEY_MINUS)
    assert c.freq == 2.5 and c.changed
    for _ in range(7):
        c.handle_key(v.KEY_UP)
    assert c.command[0] == 1.0  # clamped at vx_limits
    c.handle_key(v.KEY_LEFT), c.handle_key(v.KEY_LEFT), c.handle_key(v.KEY_PERIOD)
    assert c.command == (1.0, -0.1, 0.2)
    c.handle_key(v.KEY_HOME)
    assert c.command == (0.0, 0.0, 0.0)
    for _ in range(3):
        c.handle_key(v.KEY_PAGE_UP)
    assert c.gait == "standing" and not c.stepping and c.segment().freq is None
    c.handle_key(v.KEY_PAGE_UP)
    assert c.gait == "adaptive" and c.segment().adaptive
    c.handle_key(v.KEY_PAGE_UP)
    assert c.gait == "walk"  # wraps around
    c.handle_key(v.KEY_PAGE_DOWN)
    assert c.gait == "adaptive"
    assert c.handle_key(ord("A")) is None  # not ours (the viewer's own shortcut)


def test_controls_start_inside_the_run_ranges():
    from legged_gait.tasks import get_task

    cfg = get_task("go1_gaits").env_cfg()
    c = ViewerControls.from_env_cfg(cfg, gait="walk", freq=9.0, command=(9.0, 0.0, -9.0))
    assert c.freq == cfg.gait.freq_range[1] and c.command == (cfg.commands.vx_limits[1], 0.0, cfg.commands.wz_limits[0])
    with pytest.raises(ValueError, match="gallop"):
        ViewerControls(gait="gallop")
    assert "Page Up: next gait" in v.key_help() and "Home: zero command" in v.key_help()


class FakeViewer:
    """mujoco.viewer.launch_passive's handle without a window: presses ``keys`` ({step: [codes]}) through the
    key callback before that many syncs, runs ``steps`` syncs, records the overlay texts."""

    def __init__(self, steps: int, keys: dict[int, list[int]]):
        self.steps, self.keys, self.syncs, self.texts, self.closed = steps, keys, 0, [], False
        self.callback = None
        self.data = None

    def launch(self, model, data, key_callback=None):
        self.callback, self.data = key_callback, data
        for code in self.keys.get(0, []):
            key_callback(code)
        return self

    def is_running(self) -> bool:
        return self.syncs < self.steps

    def lock(self):
        return contextlib.nullcontext()

    def set_texts(self, texts):
        self.texts.append(texts)

    def sync(self) -> None:
        self.syncs += 1
        for code in self.keys.get(self.syncs, []):
            self.callback(code)

    def close(self) -> None:
        self.closed = True


@pytest.fixture(scope="module")
def play_env_and_actor(tmp_path_factory):
    from legged_gait.algo.policy_io import load_actor
    from legged_gait.analysis.rollout import eval_env_cfg, make_eval_env
    from legged_gait.analysis.smoke import write_random_checkpoint

    ckpt = write_random_checkpoint(tmp_path_factory.mktemp("viewer_ckpt"))
    cfg = eval_env_cfg(ckpt, num_envs=2, duration_s=10.0, test_track=False)
    return make_eval_env(cfg, None, device="cpu"), load_actor(ckpt, "cpu")[0], cfg


def test_the_viewer_loop_applies_keys_as_new_segments(play_env_and_actor):
    env, actor, cfg = play_env_and_actor
    controls = ViewerControls.from_env_cfg(cfg, gait="trot", freq=2.0, command=(0.5, 0.0, 0.0))
    fake = FakeViewer(steps=12, keys={4: [v.KEY_PAGE_UP, v.KEY_EQUAL], 8: [v.KEY_UP, v.KEY_UP]})
    lines: list[str] = []
    trace = v.run_viewer(env, actor, controls, fake.launch, realtime=False, transition_s=0.04, log=lines.append)
    assert fake.closed and len(trace.time) == 12
    assert [s[2] for s in trace.segments] == ["trot 2Hz", "pace 2.5Hz", "pace 2.5Hz"]
    assert [round(s[0] / env.dt) for s in trace.segments] == [0, 4, 8]  # a change starts a segment at the next step
    np.testing.assert_allclose(trace.command[[0, 5, 11]], [[0.5, 0, 0], [0.5, 0, 0], [0.7, 0, 0]], atol=1e-6)
    assert float(env.gait.freq[0]) == pytest.approx(2.5)  # the env's gait clock follows the keys
    np.testing.assert_allclose(fake.data.qpos, env.sim.qpos[0].numpy(), atol=1e-6)  # the viewer shows world 0
    labels, values = fake.texts[-1][2:]
    assert labels.splitlines()[:3] == ["gait", "f", "command"] and values.splitlines()[:2] == ["pace", "2.5 Hz"]
    assert "vx +0.70" in values and any("pace 2.5 Hz" in ln for ln in lines) and "Page Up" in lines[0]


def test_without_a_display_play_viewer_is_one_line(monkeypatch, capsys, tmp_path):
    from legged_gait.scripts import play

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    with pytest.raises(SystemExit) as e:
        play.main(["--checkpoint", str(tmp_path / "none.pt"), "--viewer", "--device", "cpu"])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "play: error: --viewer: no display (DISPLAY and WAYLAND_DISPLAY are not set); record a video instead: --video"
    ]
    monkeypatch.setenv("MUJOCO_GL", "egl")
    with pytest.raises(SystemExit):
        play.main(["--checkpoint", str(tmp_path / "none.pt"), "--viewer", "--device", "cpu"])
    assert "needs MUJOCO_GL=glfw (it is 'egl')" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        play.main(["--checkpoint", str(tmp_path / "none.pt"), "--viewer", "--interactive", "--device", "cpu"])
    assert "--viewer and --interactive do not combine" in capsys.readouterr().err


def test_play_draws_gait_frequency_command_and_measured_velocity_into_each_frame(play_env_and_actor):
    """run_play sets the video's overlay before every frame: the segment's gait and f, the command and world 0's
    measured velocity of that step (a stand-in recorder keeps what it was given)."""
    from legged_gait.analysis.play import Segment, run_play

    env, actor, _ = play_env_and_actor

    class Recorder:
        overlay: list = []

        def __init__(self):
            self.frames: list[list[tuple[str, str]]] = []

        def frame_from_qpos(self, qpos):
            self.frames.append(list(self.overlay))

    video = Recorder()
    segments = [Segment("walk", 0.04, 3.0), Segment("adaptive", 0.04)]
    trace = run_play(env, actor, segments, command=(0.6, 0.1, -0.2), video=video, video_every=1, log=lambda m: None)
    assert len(video.frames) == len(trace.time) == 4
    first, last = dict(video.frames[0]), dict(video.frames[-1])
    assert (first["gait"], first["f"], last["gait"], last["f"]) == ("walk", "3 Hz", "adaptive", "-")
    assert first["cmd"] == "vx +0.60 vy +0.10 wz -0.20"
    vx, vy, wz = trace.velocity[-1]
    assert last["meas"] == f"vx {vx:+.2f} vy {vy:+.2f} wz {wz:+.2f}" and last["t"] == "0.08 s"
