"""Live play in MuJoCo's viewer: keys switch the gait, the stepping frequency and the command while the policy runs.

:class:`ViewerControls` holds what the keys change (gait, f, v_x, v_y, omega_z, each kept inside the run's trained
ranges) and maps GLFW key codes to changes (:meth:`ViewerControls.handle_key`; no window needed, so it is tested
headless by feeding key codes). :func:`run_viewer` is the loop: every change starts a new play segment (the latent
slerps into it as in a schedule, `legged_gait.analysis.play.PlayStepper`), world 0 is copied into the viewer's data
each policy step, and the steps run in real time until the window is closed (or Ctrl-C). It takes the viewer as a
``launch`` function (``mujoco.viewer.launch_passive``'s signature), so the loop is tested with a stand-in.

Keys (:data:`KEYS`; the viewer's own shortcuts keep working: Tab / Shift+Tab hide its panels, '[' ']' switch
cameras, the letters toggle what it draws)::

    Page Up / Page Down   next / previous gait (walk trot pace pronk bound standing adaptive)
    = / -                 f + / - 0.5 Hz (stepping gaits)
    Up / Down             v_x + / - 0.1 m/s
    . / ,                 v_y - / + 0.1 m/s (to the right / left)
    Left / Right          omega_z + / - 0.1 rad/s (turn left / right)
    Home                  zero command (stand on the spot in the current gait)
"""

from __future__ import annotations

import queue
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from legged_gait.analysis.play import MAX_PLAY_S, SEGMENT_GAITS, PlayStepper, PlayTrace, Segment

# GLFW key codes (what MuJoCo's viewer passes to key_callback)
KEY_RIGHT, KEY_LEFT, KEY_DOWN, KEY_UP = 262, 263, 264, 265
KEY_PAGE_UP, KEY_PAGE_DOWN, KEY_HOME = 266, 267, 268
KEY_COMMA, KEY_MINUS, KEY_PERIOD, KEY_EQUAL = 44, 45, 46, 61

#: key code -> (action, what it does)
KEYS: dict[int, tuple[str, str]] = {
    KEY_PAGE_UP: ("next_gait", "Page Up: next gait"),
    KEY_PAGE_DOWN: ("previous_gait", "Page Down: previous gait"),
    KEY_EQUAL: ("freq_up", "=: f + 0.5 Hz"),
    KEY_MINUS: ("freq_down", "-: f - 0.5 Hz"),
    KEY_UP: ("vx_up", "Up: v_x + 0.1 m/s"),
    KEY_DOWN: ("vx_down", "Down: v_x - 0.1 m/s"),
    KEY_COMMA: ("vy_up", ",: v_y + 0.1 m/s (left)"),
    KEY_PERIOD: ("vy_down", ".: v_y - 0.1 m/s (right)"),
    KEY_LEFT: ("wz_up", "Left: omega_z + 0.1 rad/s (turn left)"),
    KEY_RIGHT: ("wz_down", "Right: omega_z - 0.1 rad/s (turn right)"),
    KEY_HOME: ("stop", "Home: zero command"),
}


def key_help() -> str:
    """One line listing the keys (printed when the viewer opens)."""
    return "keys: " + "; ".join(text for _, text in KEYS.values())


def _pair(r: Any) -> tuple[float, float]:
    return float(r[0]), float(r[1])


def _clamp(x: float, lo_hi: tuple[float, float]) -> float:
    return float(min(max(x, lo_hi[0]), lo_hi[1]))


@dataclass
class ViewerControls:
    """The gait and command the keys set, inside the run's trained ranges (``freq_range`` [Hz], ``vx_limits``,
    ``vy_range`` [m/s], ``wz_limits`` [rad/s]). ``changed`` is set by every key that changes something and cleared
    by the loop when it starts the new segment."""

    gait: str = "trot"
    freq: float = 2.0
    command: tuple[float, float, float] = (0.0, 0.0, 0.0)
    freq_range: tuple[float, float] = (1.0, 4.0)
    vx_limits: tuple[float, float] = (-2.0, 4.5)
    vy_range: tuple[float, float] = (-0.6, 0.6)
    wz_limits: tuple[float, float] = (-3.0, 3.0)
    freq_step: float = 0.5
    v_step: float = 0.1
    w_step: float = 0.1
    changed: bool = True
    log: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        if self.gait not in SEGMENT_GAITS:
            raise ValueError(f"gait {self.gait!r} is not one of {list(SEGMENT_GAITS)}")
        self.freq = _clamp(self.freq, self.freq_range)
        vx, vy, wz = self.command
        self.command = (_clamp(vx, self.vx_limits), _clamp(vy, self.vy_range), _clamp(wz, self.wz_limits))

    @classmethod
    def from_env_cfg(cls, cfg: Any, **kwargs: Any) -> ViewerControls:
        """Controls bounded by an env config's ``gait.freq_range`` and ``commands.vx_limits / vy_range /
        wz_limits`` (the run's trained ranges)."""
        c, g = cfg.commands, cfg.gait
        return cls(
            freq_range=_pair(g.freq_range),
            vx_limits=_pair(c.vx_limits),
            vy_range=_pair(c.vy_range),
            wz_limits=_pair(c.wz_limits),
            **kwargs,
        )

    @property
    def stepping(self) -> bool:
        return self.gait not in ("standing", "adaptive")

    def handle_key(self, key: int) -> str | None:
        """Apply GLFW key code ``key``; returns a line saying what changed, None for a key that is not bound (or a
        change that a range stops: the value stays, the line says so)."""
        if key not in KEYS:
            return None
        action = KEYS[key][0]
        before = (self.gait, self.freq, self.command)
        vx, vy, wz = self.command
        i = SEGMENT_GAITS.index(self.gait)
        if action in ("next_gait", "previous_gait"):
            self.gait = SEGMENT_GAITS[(i + (1 if action == "next_gait" else -1)) % len(SEGMENT_GAITS)]
        elif action in ("freq_up", "freq_down"):
            step = self.freq_step if action == "freq_up" else -self.freq_step
            self.freq = _clamp(round(self.freq + step, 6), self.freq_range)
        elif action in ("vx_up", "vx_down"):
            vx = _clamp(round(vx + (self.v_step if action == "vx_up" else -self.v_step), 6), self.vx_limits)
        elif action in ("vy_up", "vy_down"):
            vy = _clamp(round(vy + (self.v_step if action == "vy_up" else -self.v_step), 6), self.vy_range)
        elif action in ("wz_up", "wz_down"):
            wz = _clamp(round(wz + (self.w_step if action == "wz_up" else -self.w_step), 6), self.wz_limits)
        elif action == "stop":
            vx, vy, wz = 0.0, 0.0, 0.0
        self.command = (vx, vy, wz)
        if (self.gait, self.freq, self.command) == before:
            line = f"[viewer] {KEYS[key][1]}: at the end of the trained range, nothing changed"
        else:
            self.changed = True
            line = f"[viewer] {self.describe()}"
        self.log.append(line)
        return line

    def segment(self) -> Segment:
        """The play segment of the current gait and f (as long as play allows; the loop ends it on a change)."""
        return Segment(self.gait, MAX_PLAY_S, self.freq if self.stepping else None)

    def describe(self) -> str:
        vx, vy, wz = self.command
        f = f" {self.freq:g} Hz" if self.stepping else ""
        return f"{self.gait}{f}, command v_x {vx:+.2f} m/s, v_y {vy:+.2f} m/s, omega_z {wz:+.2f} rad/s"


def status_texts(controls: ViewerControls, stepper: PlayStepper) -> tuple[str, str]:
    """(labels, values) of the viewer's text overlay: gait, f, command, measured velocity of world 0, time."""
    vx, vy, wz = controls.command
    mvx, mvy, mwz = stepper.measured_velocity()
    labels = "gait\nf\ncommand\nmeasured\nt"
    values = "\n".join(
        [
            controls.gait,
            f"{controls.freq:g} Hz" if controls.stepping else "-",
            f"vx {vx:+.2f}  vy {vy:+.2f}  wz {wz:+.2f}",
            f"vx {mvx:+.2f}  vy {mvy:+.2f}  wz {mwz:+.2f}",
            f"{stepper.time_s:.1f} s",
        ]
    )
    return labels, values


def display_problem() -> str | None:
    """Why no viewer window can open here (no DISPLAY / WAYLAND_DISPLAY on Linux, a MUJOCO_GL that is not glfw,
    no glfw package), None if it may; the message is one line for ``--viewer``."""
    import os
    import sys

    gl = os.environ.get("MUJOCO_GL", "glfw")
    if gl != "glfw":
        return f"--viewer: MuJoCo's viewer needs MUJOCO_GL=glfw (it is {gl!r}); unset it or use --video"
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return "--viewer: no display (DISPLAY and WAYLAND_DISPLAY are not set); record a video instead: --video"
    try:
        import glfw  # noqa: F401
    except ImportError:
        return "--viewer needs the Python package 'glfw' (pip install glfw)"
    return None


def run_viewer(
    env,
    actor,
    controls: ViewerControls,
    launch: Callable[..., Any],
    height: float = 0.3,
    transition_s: float = 0.5,
    realtime: bool = True,
    max_steps: int | None = None,
    log: Callable[[str], None] = print,
) -> PlayTrace:
    """Play ``actor`` on ``env`` in a viewer from ``launch(model, data, key_callback=...)`` (a handle with
    ``is_running()``, ``sync()``, ``lock()``, ``close()`` and optionally ``cam`` / ``set_texts``; e.g.
    ``mujoco.viewer.launch_passive``) until it is closed, ``max_steps`` policy steps or a ``KeyboardInterrupt``;
    keys go through ``controls`` (see the module docstring). Returns world 0's trace (``interrupted`` set on
    Ctrl-C), one segment per change."""
    import mujoco

    from legged_gait.utils.cli import interrupt_reason

    keys: queue.Queue[int] = queue.Queue()

    def on_key(key: int) -> None:  # the viewer's thread: hand the key to the loop
        keys.put(int(key))

    model = env.mjm
    data = mujoco.MjData(model)
    stepper = PlayStepper(env, actor, controls.command, controls.freq, height, transition_s)
    handle = launch(model, data, key_callback=on_key)
    trunk = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "trunk")
    cam = getattr(handle, "cam", None)
    if cam is not None and trunk >= 0:
        cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        cam.trackbodyid, cam.distance, cam.elevation, cam.azimuth = trunk, 2.0, -15.0, 60.0
    log(f"[viewer] {key_help()}")
    interrupted = None
    try:
        while handle.is_running() and (max_steps is None or stepper.steps < max_steps):
            t0 = time.perf_counter()
            while not keys.empty():
                line = controls.handle_key(keys.get())
                if line:
                    log(line)
            if controls.changed:
                controls.changed = False
                stepper.default_freq = controls.freq
                stepper.begin(controls.segment(), controls.command)
            stepper.step()
            with handle.lock():
                data.qpos[:] = env.sim.qpos[0].cpu().numpy().astype(np.float64)
                mujoco.mj_kinematics(model, data)
                mujoco.mj_comPos(model, data)
                set_texts = getattr(handle, "set_texts", None)
                if callable(set_texts):
                    labels, values = status_texts(controls, stepper)
                    set_texts((None, None, labels, values))
            handle.sync()
            if realtime:
                time.sleep(max(0.0, env.dt - (time.perf_counter() - t0)))
    except KeyboardInterrupt as e:
        interrupted = interrupt_reason(e)
        log(f"[viewer] interrupted ({interrupted}) at t = {stepper.time_s:.2f} s")
    finally:
        close = getattr(handle, "close", None)
        if callable(close):
            close()
    trace = stepper.trace()
    trace.interrupted = interrupted
    return trace
