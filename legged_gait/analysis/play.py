"""Scheduled play rollouts: a sequence of gait segments with smooth latent transitions, traced for plots and video.

A schedule is a comma-separated list of ``gait[@f]:seconds`` items, gait one of ``walk trot pace pronk bound standing
adaptive`` (``adaptive``: z_t from the gait generator), ``f`` the stepping frequency [Hz] (default ``--freq``), e.g.
``"walk:2,trot@3:2,pace:2,pronk:2,bound:2,adaptive:2"``.

Transitions. z_t of a gait segment is the gait encoder's latent of the commanded g_t, of an adaptive segment the gait
generator's. For ``transition_s`` after a segment boundary, z_t = slerp(z_old, z_new, alpha) with alpha rising
linearly from 0 to 1, where z_old is the previous segment's latent source evaluated now (the encoder on g_t with the
previous gait's offsets, f, phi_stance, h_b at the current phi_1, or the generator on the current state) and z_new
the new one; the env's gait clock switches at the boundary (phi_1 continues). z_t enters the actor's own low-level
network through :func:`~legged_gait.analysis.rollout.low_level_actions` (the model is not modified).

A segment is a world of the env (:func:`segment_world`, a `legged_gait.envs.worlds.WorldCfg` given to every world, its
command held): :func:`run_play` applies it at the segment's start with `legged_gait.envs.worlds.apply_worlds`, the
one mid-run change of an env's worlds.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from legged_gait.analysis.metrics import circular_distance, gait_fidelity
from legged_gait.analysis.rollout import encode_gait, generate_latent, low_level_actions, slerp
from legged_gait.envs.worlds import WorldCfg, apply_worlds, world_gait
from legged_gait.gaits import GAITS, WORLD_GAITS, gait_vector
from legged_gait.utils.math import vec3

SEGMENT_GAITS = (*WORLD_GAITS, "adaptive")


@dataclass
class Segment:
    """One schedule item: ``gait`` in :data:`SEGMENT_GAITS`, ``duration_s`` [s], ``freq`` [Hz] (None: default)."""

    gait: str
    duration_s: float
    freq: float | None = None

    @property
    def adaptive(self) -> bool:
        return self.gait == "adaptive"

    def label(self, default_freq: float) -> str:
        if self.gait in ("adaptive", "standing"):
            return self.gait
        return f"{self.gait} {self.freq or default_freq:g}Hz"


MAX_PLAY_S = 3600.0
"""The longest schedule [s] (all segments together; also each interactive item): an hour of policy steps."""


def _number(text: str, token: str, what: str) -> float:
    """``text`` as a finite float, else ValueError naming the schedule item."""
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"schedule item {token!r}: {what} {text.strip()!r} is not a number") from None
    if not math.isfinite(value):
        raise ValueError(f"schedule item {token!r}: {what} {value} is not a finite number")
    return value


def parse_segment(token: str, default_duration: float | None = None) -> Segment:
    """``"gait[@f][:seconds]"`` -> :class:`Segment`; ValueError on bad input (an unknown gait, a duration or
    frequency that is not a finite number, a duration outside (0, :data:`MAX_PLAY_S`] s)."""
    token = token.strip()
    if not token:
        raise ValueError("empty schedule item")
    head, _, dur = token.partition(":")
    gait, _, freq = head.partition("@")
    gait = gait.strip().lower()
    if gait not in SEGMENT_GAITS:
        raise ValueError(f"schedule item {token!r}: gait {gait!r} is not one of {list(SEGMENT_GAITS)}")
    if dur.strip():
        duration = _number(dur, token, "duration")
    elif default_duration is not None:
        duration = default_duration
    else:
        raise ValueError(f"schedule item {token!r}: no duration (write gait:seconds)")
    if not 0 < duration <= MAX_PLAY_S:
        raise ValueError(f"schedule item {token!r}: duration must be in (0, {MAX_PLAY_S:g}] s")
    f = _number(freq, token, "frequency") if freq.strip() else None
    if f is not None and (f <= 0 or gait in ("standing", "adaptive")):
        raise ValueError(f"schedule item {token!r}: a frequency > 0 Hz is only for stepping gaits")
    return Segment(gait, duration, f)


def parse_schedule(text: str) -> list[Segment]:
    """Comma-separated ``gait[@f]:seconds`` items -> segments, at most :data:`MAX_PLAY_S` seconds together."""
    segs = [parse_segment(t) for t in text.split(",") if t.strip()]
    if not segs:
        raise ValueError("the schedule is empty")
    total = sum(s.duration_s for s in segs)
    if total > MAX_PLAY_S:
        raise ValueError(f"the schedule lasts {total:g} s; at most {MAX_PLAY_S:g} s")
    return segs


def _stderr(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _read_stdin(prompt: str) -> str:
    """One line of stdin, the prompt on stderr (stdout stays the tool's result); EOFError at the end of input."""
    print(prompt, end="", file=sys.stderr, flush=True)
    line = sys.stdin.readline()
    if not line:
        raise EOFError
    return line.rstrip("\n")


def interactive_segments(
    first: Iterable[Segment],
    default_duration: float,
    read: Callable[[str], str] = _read_stdin,
    write: Callable[[str], None] = _stderr,
) -> Iterator[Segment]:
    """The segments of ``first``, then one per line read from ``read`` (stdin, prompt on stderr, by default) until an
    empty line, ``q`` or end of input; a line is ``gait[@f][:seconds]`` (``default_duration`` if no seconds are
    given); a bad line is reported through ``write`` (stderr) and skipped."""
    yield from first
    prompt = f"next gait {list(SEGMENT_GAITS)}[@f][:seconds] (empty or q to stop): "
    while True:
        try:
            line = read(prompt)
        except EOFError:
            return
        if line.strip().lower() in ("", "q", "quit", "exit"):
            return
        try:
            yield parse_segment(line, default_duration)
        except ValueError as e:
            write(f"[play] {e}")


@dataclass
class PlayTrace:
    """World 0 per policy step: ``time (T,)`` [s], ``contacts (T, 4)`` bool (FL, FR, RL, RR), ``contact_des (T, 4)``
    (NaN during adaptive segments: no commanded schedule), ``velocity (T, 3)`` measured (v_x, v_y [m/s], omega_z
    [rad/s], base frame), ``command (T, 3)``, ``latent (T, D)``, ``fell (T,)`` bool; ``segments`` (t0, t1, label)."""

    time: np.ndarray
    contacts: np.ndarray
    contact_des: np.ndarray
    velocity: np.ndarray
    command: np.ndarray
    latent: np.ndarray
    fell: np.ndarray
    segments: list[tuple[float, float, str]] = field(default_factory=list)
    segment_gaits: list[tuple[str, float]] = field(default_factory=list)  # (gait, f [Hz]; 0: standing, adaptive)
    interrupted: str | None = None  # the signal that ended the rollout early (SIGINT, SIGTERM), None: it ran out

    def save(self, path: str | Path) -> Path:
        np.savez(
            path,
            time=self.time,
            contacts=self.contacts,
            contact_des=self.contact_des,
            velocity=self.velocity,
            command=self.command,
            latent=self.latent,
            fell=self.fell,
            segment_start=np.array([s[0] for s in self.segments]),
            segment_end=np.array([s[1] for s in self.segments]),
            segment_label=np.array([s[2] for s in self.segments]),
            segment_gait=np.array([g[0] for g in self.segment_gaits]),
            segment_freq=np.array([g[1] for g in self.segment_gaits], dtype=np.float64),
        )
        return Path(path)


def segment_world(
    seg: Segment, command: tuple[float, float, float], default_freq: float = 2.0, height: float = 0.3
) -> WorldCfg:
    """The world of a segment: adaptive (gait generator, the config's adaptive gait) or a common gait at f (the
    segment's, else ``default_freq``), h_b^cmd ``height``, the CAMP stance ratio; ``command`` held (standing: zero)."""
    if seg.adaptive:
        return WorldCfg(group="adaptive", command=vec3(command), hold_command=True)
    if seg.gait == "standing":
        return WorldCfg(group="common", gait="standing", height=height, command=(0.0, 0.0, 0.0), hold_command=True)
    freq = seg.freq or default_freq
    return WorldCfg(group="common", gait=seg.gait, freq=freq, height=height, command=vec3(command), hold_command=True)


class PlayStepper:
    """Play's rollout one policy step at a time: the current segment's world on every world of ``env``, the latent
    transition into it, and world 0's trace. :func:`run_play` drives it through a schedule, the live viewer
    (`legged_gait.analysis.viewer`) from key presses.

    :meth:`begin` starts a segment (the env's worlds get its gait and command at once; z_t is slerped from the
    previous segment's latent source over ``transition_s``), :meth:`step` runs one policy step, :meth:`trace` returns
    what was recorded so far (also after an interrupt between any two statements: the records are cut to the
    shortest).
    """

    def __init__(
        self,
        env,
        actor,
        command: tuple[float, float, float] = (1.0, 0.0, 0.0),
        default_freq: float = 2.0,
        height: float = 0.3,
        transition_s: float = 0.5,
        contact_threshold: float = 1.0,
    ):
        self.env, self.actor = env, actor
        self.command = vec3(command)
        self.default_freq, self.height, self.transition_s = float(default_freq), float(height), float(transition_s)
        self.contact_threshold = contact_threshold
        self.obs = env.get_observations()
        self.rec: dict[str, list] = {k: [] for k in ("contacts", "des", "vel", "cmd", "z", "fell")}
        self.starts: list[tuple[int, Segment, tuple[str, float, float, float]]] = []
        self.segment: Segment | None = None
        self._gait: tuple[str, float, float, float] | None = None
        self._prev: tuple[Segment, tuple[str, float, float, float]] | None = None
        self._k = 0  # steps into the current segment
        self._cmd: torch.Tensor | None = None
        self.steps = 0

    @property
    def time_s(self) -> float:
        """Simulated time since the start [s]."""
        return self.steps * self.env.dt

    @torch.inference_mode()
    def begin(self, seg: Segment, command: tuple[float, float, float] | None = None) -> WorldCfg:
        """Start segment ``seg`` now (``command``: v_x, v_y, omega_z; default the stepper's); returns its world."""
        if command is not None:
            self.command = vec3(command)
        env = self.env
        world = segment_world(seg, self.command, self.default_freq, self.height)
        gait_of_world = world_gait(world, env.cfg.gait)
        assert gait_of_world is not None  # a play segment names its gait (adaptive: the config's)
        if self.segment is not None and self._gait is not None:
            self._prev = (self.segment, self._gait)
        apply_worlds(env, [world])  # every world: group, gait (fixed), command (held across resets)
        self._cmd = torch.tensor(world.command, dtype=torch.float32, device=env.device).expand(env.num_envs, 3)
        self.obs = env.get_observations()  # the current observation shows the segment's group, gait and command
        self.segment, self._gait, self._k = seg, gait_of_world, 0
        self.starts.append((self.steps, seg, gait_of_world))
        return world

    def _latent(self) -> torch.Tensor:
        actor, obs, env = self.actor, self.obs, self.env
        assert self.segment is not None
        z_new = generate_latent(actor, obs) if self.segment.adaptive else encode_gait(actor, obs["gait"])
        dt = env.dt
        if self._prev is None or (self._k + 1) * dt > self.transition_s + 1e-9:
            return z_new
        pseg, (pname, pf, pst, ph) = self._prev
        if pseg.adaptive:
            z_old = generate_latent(actor, obs)
        else:
            offsets = torch.tensor(GAITS.get(pname, (0.0, 0.0, 0.0)), dtype=torch.float32, device=env.device)
            z_old = encode_gait(actor, gait_vector(env.gait.phi1, offsets, pf, pst, ph))
        return slerp(z_old, z_new, (self._k + 1) * dt / self.transition_s)

    @torch.inference_mode()
    def step(self) -> None:
        """One policy step of every world; world 0's contacts, commanded contacts, velocity, command, latent and
        termination are recorded."""
        if self.segment is None or self._cmd is None:
            raise RuntimeError("PlayStepper.step: begin() a segment first")
        env = self.env
        z = self._latent()
        self.obs, _, dones, _ = env.step(low_level_actions(self.actor, self.obs, z))
        contacts = (torch.linalg.norm(env.data.foot_force_w[0], dim=-1) > self.contact_threshold).cpu().numpy()
        des = np.full(4, np.nan) if self.segment.adaptive else env.gait.contact_des()[0].cpu().numpy()
        d = env.data
        vel = torch.stack([d.base_lin_vel_b[0, 0], d.base_lin_vel_b[0, 1], d.base_ang_vel_b[0, 2]]).cpu().numpy()
        row = (contacts, des, vel, self._cmd[0].cpu().numpy(), z[0].cpu().numpy(), bool(dones[0]))
        for key, value in zip(("contacts", "des", "vel", "cmd", "z", "fell"), row):
            self.rec[key].append(value)
        self._k += 1
        self.steps += 1

    def measured_velocity(self) -> tuple[float, float, float]:
        """World 0's last measured (v_x, v_y [m/s], omega_z [rad/s]) in the base frame; zeros before a step."""
        return vec3(self.rec["vel"][-1]) if self.rec["vel"] else (0.0, 0.0, 0.0)

    def trace(self) -> PlayTrace:
        """World 0's :class:`PlayTrace` of the steps so far (segments cut at the last recorded step)."""
        n = min(len(v) for v in self.rec.values())
        if n == 0:
            raise ValueError("run_play: no policy step was run (empty schedule, or interrupted before the first)")
        dt = self.env.dt
        marks: list[tuple[float, float, str]] = []
        gaits: list[tuple[str, float]] = []
        for i, (k0, seg, (_, f, _, _)) in enumerate(self.starts):
            k1 = min(self.starts[i + 1][0] if i + 1 < len(self.starts) else n, n)
            if k1 <= k0:
                continue
            marks.append((k0 * dt, k1 * dt, seg.label(self.default_freq)))
            gaits.append((seg.gait, 0.0 if seg.gait in ("standing", "adaptive") else float(f)))
        r = {k: v[:n] for k, v in self.rec.items()}
        return PlayTrace(
            time=np.arange(1, n + 1) * dt,
            contacts=np.array(r["contacts"]),
            contact_des=np.array(r["des"]),
            velocity=np.array(r["vel"]),
            command=np.array(r["cmd"]),
            latent=np.array(r["z"]),
            fell=np.array(r["fell"]),
            segments=marks,
            segment_gaits=gaits,
        )


def run_play(
    env,
    actor,
    segments: Iterable[Segment],
    command: tuple[float, float, float] = (1.0, 0.0, 0.0),
    default_freq: float = 2.0,
    height: float = 0.3,
    transition_s: float = 0.5,
    video=None,
    video_every: int = 1,
    contact_threshold: float = 1.0,
    log: Callable[[str], None] = _stderr,
) -> PlayTrace:
    """Run ``segments`` on every world of ``env`` with ``actor`` (all worlds get the same gait and command).

    ``command`` (v_x, v_y, omega_z) applies to stepping and adaptive segments, standing gets zero. ``video``: a
    :class:`~legged_gait.analysis.render.VideoRecorder` of ``env.mjm`` fed world 0's qpos every ``video_every``
    steps, with the text of :func:`overlay_lines` drawn into each frame. ``log``: progress lines (default stderr).
    Returns world 0's :class:`PlayTrace`. A ``KeyboardInterrupt`` (Ctrl-C, SIGINT, SIGTERM as
    `legged_gait.utils.cli.Terminated`) ends the rollout: the trace of the steps so far is returned with
    ``interrupted`` set to the signal's name.
    """
    from legged_gait.utils.cli import interrupt_reason

    stepper = PlayStepper(env, actor, command, default_freq, height, transition_s, contact_threshold)
    interrupted = None
    try:
        for seg in segments:
            stepper.begin(seg)
            steps = max(1, int(round(seg.duration_s / env.dt)))
            log(f"[play] t = {stepper.time_s:5.2f} s: {seg.label(default_freq)} for {steps * env.dt:g} s")
            for _ in range(steps):
                stepper.step()
                if video is not None and stepper.steps % video_every == 0:
                    video.overlay = overlay_lines(stepper)
                    video.frame_from_qpos(env.sim.qpos[0].cpu().numpy().astype(np.float64))
    except KeyboardInterrupt as e:
        if min(len(v) for v in stepper.rec.values()) == 0:
            raise  # nothing measured yet
        interrupted = interrupt_reason(e)
        log(f"[play] interrupted ({interrupted}) at t = {stepper.time_s:.2f} s: keeping what was measured")
    trace = stepper.trace()
    trace.interrupted = interrupted
    return trace


def overlay_lines(stepper: PlayStepper) -> list[tuple[str, str]]:
    """(label, value) rows drawn into a video frame: gait, f, time, the command and the measured velocity (v_x,
    v_y [m/s], omega_z [rad/s], base frame) of world 0 at the stepper's last step."""
    seg = stepper.segment
    gait = "-" if seg is None else seg.gait
    freq = "-" if seg is None or seg.gait in ("standing", "adaptive") else f"{seg.freq or stepper.default_freq:g} Hz"
    cmd = (0.0, 0.0, 0.0) if seg is not None and seg.gait == "standing" else stepper.command
    v = stepper.measured_velocity()
    return [
        ("gait", gait),
        ("f", freq),
        ("t", f"{stepper.time_s:.2f} s"),
        ("cmd", f"vx {cmd[0]:+.2f} vy {cmd[1]:+.2f} wz {cmd[2]:+.2f}"),
        ("meas", f"vx {v[0]:+.2f} vy {v[1]:+.2f} wz {v[2]:+.2f}"),
    ]


def segment_fidelity(trace: PlayTrace, skip_s: float = 0.5) -> list[dict]:
    """World 0's gait per segment, as in the evaluation's fidelity test (`legged_gait.analysis.metrics.gait_fidelity`)
    but over the segment's steps after its first ``skip_s`` [s] (the latent transition): C_des agreement, measured
    phase offsets of FR, RL, RR against FL with the largest circular distance to the commanded ones
    (``offset_error`` [cycles]), duty factor, touch-downs per second; and for every segment (adaptive, standing too)
    the mean v_x [m/s] / omega_z [rad/s]. NaN where not defined (no commanded schedule, too few touch-downs)."""
    dt = float(trace.time[0]) if len(trace.time) else 0.0
    rows = []
    for (t0, t1, label), (gait, f) in zip(trace.segments, trace.segment_gaits):
        m = (trace.time > t0 + skip_s + 1e-9) & (trace.time <= t1 + 1e-9)
        if m.sum() < 2:
            continue
        row = {
            "segment": label,
            "window_s": [float(t0 + skip_s), float(t1)],
            "c_des_agreement": float("nan"),
            "offsets_cmd": None,
            "offsets_meas": None,
            "offset_error": float("nan"),
            "duty": float(trace.contacts[m].mean()),
            "step_freq": float("nan"),
            "mean_vx": float(trace.velocity[m, 0].mean()),
            "mean_wz": float(trace.velocity[m, 2].mean()),
        }
        if gait in GAITS and f > 0:
            fid = gait_fidelity(trace.contacts[m][None], f, dt, contact_des=trace.contact_des[m][None])
            cmd = np.asarray(GAITS[gait], dtype=np.float64)
            err = circular_distance(fid.offsets[0], cmd)
            freqs = fid.step_freq[0]
            row.update(
                c_des_agreement=float(fid.agreement[0]),
                offsets_cmd=cmd.tolist(),
                offsets_meas=fid.offsets[0].tolist(),
                offset_error=float(err.max()) if np.isfinite(err).all() else float("nan"),
                duty=float(np.nanmean(fid.duty[0])),
                step_freq=float(np.nanmean(freqs)) if np.isfinite(freqs).any() else float("nan"),
            )
        rows.append(row)
    return rows


def write_plots(trace: PlayTrace, out_dir: str | Path) -> dict[str, str]:
    """``gait_diagram.png``, ``velocity_tracking.png`` and ``trace.npz`` in ``out_dir``."""
    from legged_gait.analysis.plots import plot_gait_diagram, plot_velocity_tracking

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return {
        "gait_diagram": str(
            plot_gait_diagram(trace.time, trace.contacts, trace.contact_des, out / "gait_diagram.png", trace.segments)
        ),
        "velocity_tracking": str(
            plot_velocity_tracking(
                trace.time, trace.velocity, trace.command, out / "velocity_tracking.png", trace.segments
            )
        ),
        "trace": str(trace.save(out / "trace.npz")),
    }
