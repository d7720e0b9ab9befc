"""Play a checkpoint with a gait / command schedule: smooth latent transitions, MP4 video, gait and velocity plots.

    python legged_gait/scripts/play.py --checkpoint logs/go1_gaits/<run>/model_5000.pt \\
        --schedule "walk:2,trot:2,pace:2,pronk:2,bound:2,adaptive:2" --command 1,0,0 --freq 2 --video --plots
    python legged_gait/scripts/play.py --checkpoint C.pt --terrain stairs:0.1 --schedule "adaptive:8" --command 0.4,0,0
    python legged_gait/scripts/play.py --checkpoint C.pt --schedule "trot:2" --interactive   # then type gaits
    python legged_gait/scripts/play.py --checkpoint C.pt --schedule "trot:1" --command 0.5,0,0 --viewer  # live, keys

Schedule items are ``gait[@f]:seconds`` (gaits: walk trot pace pronk bound standing adaptive). Between segments z_t
is slerped over ``--transition_s`` (see ``legged_gait.analysis.play``). ``--interactive`` reads further items from
stdin after the schedule (empty line or q stops). ``--viewer`` plays live in MuJoCo's viewer (a display needed):
keys switch gait, f and command (``legged_gait.analysis.viewer``) until the window is closed. The video tracks
world 0 with MuJoCo's offscreen renderer (``MUJOCO_GL`` defaults to osmesa on CPU, egl on CUDA, glfw for
``--viewer``; chosen before mujoco is imported). ``--video`` and
``--plots`` without a value write into a new folder per run, ``logs/play/<date_time>/`` under the working directory
(``play.mp4``, ``gait_diagram.png``, ``velocity_tracking.png``, ``trace.npz``): a second run overwrites nothing. The
last line on stderr lists the files written. Evaluation settings: no domain randomization, pushes or observation
noise. ``--terrain`` puts the robot on a test track (flat, rough:A [m], stairs:H [m], slope:DEG) instead of the
task's terrain.

The env is the run's: ``env.yaml`` beside the checkpoint (as ``evaluate.py`` does), so a run trained with
``--set env.*`` is played in its own env; ``--task`` only gives the configs of a checkpoint without ``env.yaml``.
The JSON result is the only thing on stdout (progress, the interactive prompt and library messages go to stderr):
the segments, and per segment the gait measured after the latent transition (``fidelity``: C_des agreement, phase
offsets, step frequency, mean velocity; see ``legged_gait.analysis.play.segment_fidelity``; null: not defined).
Bad input (device, checkpoint, schedule, command, frequency and height outside the run's trained ranges or not
finite, terrain, an output path that cannot be written, the run's YAML files; sizes: a schedule longer than an hour,
a video frame outside 16-4096 px or faster than the 50 Hz policy, more worlds than the memory holds) is one line on
stderr and exit code 2. Ctrl-C, ``kill -INT`` (also of a job started with ``&``, which inherits SIGINT as ignored)
and SIGTERM stop the rollout: the JSON, plots and video of the steps run so far are written (``"interrupted"`` in
the JSON) and the exit code is 130 / 143.
"""

from __future__ import annotations

import argparse
import sys

from legged_gait.envs.memory import check_memory
from legged_gait.utils.cli import (
    EXIT_SIGINT,
    EXIT_SIGTERM,
    CLIError,
    check_checkpoint,
    check_device,
    check_extra,
    check_number,
    check_output_dir,
    check_output_file,
    count,
    ended_with,
    fail,
    interrupt_exit_code,
    interrupt_reason,
    interruptible,
    json_text,
    jsonable,
    new_run_dir,
    parse_numbers,
    quiet_warp,
    stdout_to_stderr,
)
from legged_gait.utils.config import ConfigError

DEFAULT_ROOT = "logs/play"
"""Where ``--video`` / ``--plots`` without a value write: a new folder ``<date_time>`` per run (as train.py's runs),
relative to the working directory."""
RUN_DIR = "<run folder>"
"""The ``const`` of ``--video`` / ``--plots`` without a value, resolved to ``logs/play/<date_time>/`` in main()."""
DEFAULT_VIDEO = f"{DEFAULT_ROOT}/<date_time>/play.mp4"
DEFAULT_PLOTS = f"{DEFAULT_ROOT}/<date_time>/"
MIN_PIXELS, MAX_PIXELS = 16, 4096
"""Bounds of ``--width`` / ``--video_height`` (MuJoCo's offscreen buffer and the H.264 macro blocks)."""


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument(
        "--task",
        default=None,
        help="task of a checkpoint without env.yaml beside it or configs saved in it (default: its recorded task, "
        "else go1_gaits)",
    )
    p.add_argument("--checkpoint", required=True)
    p.add_argument(
        "--schedule",
        default="walk:2,trot:2,pace:2,pronk:2,bound:2,adaptive:2",
        help="gait[@f]:seconds items, comma-separated; durations finite, at most 3600 s together",
    )
    p.add_argument("--command", default="1,0,0", help="v_x [m/s], v_y [m/s], omega_z [rad/s] (base frame)")
    p.add_argument("--freq", type=float, default=2.0, help="stepping frequency of gait items without @f [Hz]")
    p.add_argument("--height", type=float, default=0.3, help="h_b^cmd [m]")
    p.add_argument("--transition_s", type=float, default=0.5, help="slerp time between segment latents [s]")
    p.add_argument(
        "--num_envs",
        type=count,
        default=1,
        help="worlds, >= 1 (the env simulates at least 2; world 0 is shown and measured); at most what the memory "
        "holds",
    )
    p.add_argument("--terrain", default=None, help="test track: flat | rough:A | stairs:H | slope:DEG")
    p.add_argument(
        "--video", nargs="?", const=RUN_DIR, default=None, help=f"MP4 output path (no value: {DEFAULT_VIDEO})"
    )
    p.add_argument(
        "--video_fps",
        type=float,
        default=50.0,
        help="frames per second, in (0, 50]: one frame every k policy steps (50 Hz policy), k = round(50 / fps)",
    )
    p.add_argument("--width", type=int, default=640, help=f"video width [px], {MIN_PIXELS}-{MAX_PIXELS}")
    p.add_argument("--video_height", type=int, default=480, help=f"video height [px], {MIN_PIXELS}-{MAX_PIXELS}")
    p.add_argument(
        "--plots",
        nargs="?",
        const=RUN_DIR,
        default=None,
        help=f"directory for gait_diagram.png, velocity_tracking.png, trace.npz (no value: {DEFAULT_PLOTS})",
    )
    p.add_argument("--interactive", action="store_true", help="read more gait items from stdin after the schedule")
    p.add_argument(
        "--viewer",
        action="store_true",
        help="live in MuJoCo's viewer (needs a display): starts with the schedule's first gait and --command; keys "
        "switch gait (Page Up/Down), f (= -), v_x (Up/Down), v_y (, .), omega_z (Left/Right), zero command (Home); "
        "runs until the window is closed",
    )
    p.add_argument("--device", default=None, help="cpu or cuda[:N] (default: cuda:0 if available)")
    return p.parse_args(argv)


def parse_terrain(spec: str):
    from legged_gait.envs.terrain.generator import make_test_terrain

    kind, _, param = spec.partition(":")
    try:
        return make_test_terrain(kind.strip(), float(param) if param.strip() else 0.0)
    except (ValueError, KeyError) as e:
        raise CLIError(f"--terrain: {spec!r}: {e} (flat | rough:A | stairs:H | slope:DEG)") from e


def resolve_run(args: argparse.Namespace, duration_s: float, test_track: bool):
    """The played run (`legged_gait.tasks.run.Run`: task, observation table, train config) with its env config: its
    ``env.yaml`` beside the checkpoint, else the configs saved in it, else ``--task``'s defaults (the checkpoint's
    recorded task without ``--task``), for playing (`analysis.rollout.eval_run`)."""
    from legged_gait.analysis.rollout import eval_run

    return eval_run(
        args.checkpoint, task=args.task, num_envs=args.num_envs, duration_s=duration_s, test_track=test_track
    )


def resolve_env_cfg(args: argparse.Namespace, duration_s: float, test_track: bool):
    """The env config of :func:`resolve_run`."""
    return resolve_run(args, duration_s, test_track).env_cfg


def check_play_inputs(args: argparse.Namespace, cfg, segments=()) -> tuple[float, float, float]:
    """The command (v_x, v_y, omega_z) if it, ``--freq``, ``--height`` and the schedule's ``@f`` are finite and inside
    the ranges the run was trained on (``cfg``: its env config: ``commands.vx_limits / vy_range / wz_limits``,
    ``gait.freq_range / height_range``), else :class:`CLIError`."""
    vx, vy, wz = parse_numbers(args.command, "--command", ("vx", "vy", "wz"))
    command = (vx, vy, wz)
    c, g = cfg.commands, cfg.gait
    why = "the run's commands.{} (env.yaml)"
    for name, v, (lo, hi), key in zip(
        ("vx", "vy", "wz"), command, (c.vx_limits, c.vy_range, c.wz_limits), ("vx_limits", "vy_range", "wz_limits")
    ):
        check_number(v, f"--command {name}", lo, hi, " rad/s" if name == "wz" else " m/s", why.format(key))
    check_number(args.freq, "--freq", g.freq_range[0], g.freq_range[1], " Hz", "the run's gait.freq_range (env.yaml)")
    for seg in segments:
        if seg.freq is not None:
            check_number(
                seg.freq,
                f"--schedule {seg.gait}@",
                g.freq_range[0],
                g.freq_range[1],
                " Hz",
                "the run's gait.freq_range",
            )
    check_number(
        args.height, "--height", g.height_range[0], g.height_range[1], " m", "the run's gait.height_range (env.yaml)"
    )
    check_number(args.transition_s, "--transition_s", 0.0, None, " s")
    if args.video:
        policy_hz = 1.0 / cfg.dt
        fps = check_number(args.video_fps, "--video_fps")
        if not 0 < fps <= policy_hz + 1e-9:
            raise CLIError(
                f"--video_fps: {fps:g} fps is outside (0, {policy_hz:g}] fps (at most one frame per policy step)"
            )
        for flag, px in (("--width", args.width), ("--video_height", args.video_height)):
            check_number(px, flag, MIN_PIXELS, MAX_PIXELS, " px")
    return command


def _in_freq_range(items, freq_range, log):
    """The interactive segments whose ``@f`` lies in the run's ``gait.freq_range``; the others are reported, skipped."""
    for seg in items:
        try:
            if seg.freq is not None:
                check_number(seg.freq, f"{seg.gait}@", freq_range[0], freq_range[1], " Hz", "the run's gait.freq_range")
        except CLIError as e:
            log(f"[play] {e}; skipped")
            continue
        yield seg


def check_viewer(args: argparse.Namespace) -> None:
    """``--viewer``: a display and MuJoCo's GLFW backend (set here if ``MUJOCO_GL`` is unset, before mujoco is
    imported), and none of the options it does not combine with; else :class:`CLIError` (one line)."""
    import os

    for flag, used in (("--interactive", args.interactive), ("--video", args.video)):
        if used:
            raise CLIError(f"--viewer and {flag} do not combine (the keys drive the viewer; record with --video alone)")
    os.environ.setdefault("MUJOCO_GL", "glfw")
    from legged_gait.analysis.viewer import display_problem

    problem = display_problem()
    if problem:
        raise CLIError(problem)


def main(argv: list[str] | None = None) -> dict:
    args = parse_args(argv)

    try:
        device = check_device(args.device)  # torch only: mujoco is not imported yet
        if args.viewer:
            check_viewer(args)
    except CLIError as e:
        fail("play", e)
    from legged_gait.analysis.render import default_gl_backend

    default_gl_backend(device)  # before anything imports mujoco (the env, the policy's configs)
    try:
        if args.video:
            check_extra("--video", "imageio")
            if args.video == RUN_DIR:
                check_output_dir(DEFAULT_ROOT, f"--video (default {DEFAULT_VIDEO})")
            else:
                check_output_file(args.video, "--video")
        if args.plots:
            check_extra("--plots", "matplotlib")
            check_output_dir(DEFAULT_ROOT if args.plots == RUN_DIR else args.plots, "--plots")
        ckpt = check_checkpoint(args.checkpoint)
        from legged_gait.algo.policy_io import check_actor_weights  # imports mujoco: after the GL choice
        from legged_gait.analysis.play import parse_schedule
        from legged_gait.tasks.run import Run
        from legged_gait.utils.config import check_config

        saved = Run.from_checkpoint(args.checkpoint, args.task, state=ckpt)  # its train config and table
        train_cfg = check_config(saved.train_cfg)
        check_actor_weights(ckpt, train_cfg, args.checkpoint, "--checkpoint", saved.observation_groups)
        try:
            segments = parse_schedule(args.schedule)
        except ValueError as e:
            raise CLIError(f"--schedule: {e}") from e
        parse_numbers(args.command, "--command", ("vx", "vy", "wz"))  # its form, before the configs are read
        if args.num_envs < 1:
            raise CLIError(f"--num_envs: {args.num_envs} is not allowed; must be >= 1")
        total = sum(s.duration_s for s in segments)
        duration = 3600.0 if args.interactive or args.viewer else total  # the env's episode: no time-out
        terrain = parse_terrain(args.terrain) if args.terrain else None
        run = resolve_run(args, duration, test_track=terrain is not None)
        run.train_cfg = train_cfg
        cfg = run.env_cfg
        command = check_play_inputs(args, cfg, segments)
        check_memory(cfg, None, device)
    except (CLIError, ConfigError, ValueError) as e:
        fail("play", e)
    source = run.describe_source()
    del ckpt
    quiet_warp()

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    run_dir = None
    if RUN_DIR in (args.video, args.plots):  # outputs without a path: a new folder of this run, nothing overwritten
        run_dir = new_run_dir(DEFAULT_ROOT)
        args.video = str(run_dir / "play.mp4") if args.video == RUN_DIR else args.video
        args.plots = str(run_dir) if args.plots == RUN_DIR else args.plots
    try:
        with interruptible():  # Ctrl-C, kill -INT (also of a job started with `&`), SIGTERM
            out = _play(args, run, terrain, segments, command, device, source, log)
    except KeyboardInterrupt as e:  # before the first policy step: nothing measured, nothing written
        if run_dir is not None and not any(run_dir.iterdir()):
            run_dir.rmdir()
        log(f"[play] interrupted ({interrupt_reason(e)}) before the first policy step; nothing written")
        raise SystemExit(interrupt_exit_code(e)) from e
    ended_with("play", [out.get(k) for k in ("video", "gait_diagram", "velocity_tracking", "trace")])
    if out.get("interrupted"):
        raise SystemExit(EXIT_SIGTERM if out["interrupted"] == "SIGTERM" else EXIT_SIGINT)
    return out


def _play(args: argparse.Namespace, run, terrain, segments, command, device: str, source: str, log) -> dict:
    """Build the env of ``run`` (`legged_gait.tasks.run.Run`), run the schedule (a ``KeyboardInterrupt`` during the
    rollout keeps what was measured), write the outputs and print the JSON result; returns it (``interrupted``: the
    signal that stopped the rollout, if any)."""
    from legged_gait.analysis.play import interactive_segments, run_play
    from legged_gait.analysis.rollout import make_eval_env

    cfg = run.env_cfg
    with stdout_to_stderr():
        env = make_eval_env(run, terrain, device=device)
        actor, it = run.load_actor(device)
    log(f"[play] {args.checkpoint} (iteration {it}), env of {source}, {env.num_envs} worlds, {device}")

    video = None
    every = 1
    if args.video:
        from legged_gait.analysis.render import VideoRecorder

        every = max(1, int(round(1.0 / (env.dt * args.video_fps))))
        fps = 1.0 / (env.dt * every)
        if abs(fps - args.video_fps) > 1e-6:
            log(f"[play] video at {fps:g} fps (one frame every {every} policy steps; --video_fps {args.video_fps:g})")
        video = VideoRecorder(env.mjm, args.video, width=args.width, height=args.video_height, fps=fps)
    if args.viewer:
        trace = _view(args, cfg, env, actor, segments, command, log)
        return _result(args, trace, None)
    items = interactive_segments(segments, default_duration=2.0, write=log) if args.interactive else segments
    if args.interactive:
        items = _in_freq_range(items, cfg.gait.freq_range, log)
    trace = None
    try:
        with stdout_to_stderr():  # stdout: the JSON result only
            trace = run_play(
                env,
                actor,
                items,
                command=command,
                default_freq=args.freq,
                height=args.height,
                transition_s=args.transition_s,
                video=video,
                video_every=every,
                log=log,
            )
    finally:
        if video is not None:
            video.close()
            if trace is None and video.num_frames == 0:
                video.path.unlink(missing_ok=True)  # interrupted before the first frame: no empty MP4 left
    return _result(args, trace, video)


def _view(args: argparse.Namespace, cfg, env, actor, segments, command, log):
    """``--viewer``: the live loop in MuJoCo's passive viewer (`legged_gait.analysis.viewer.run_viewer`)."""
    import mujoco.viewer

    from legged_gait.analysis.viewer import ViewerControls, run_viewer

    first = segments[0]
    controls = ViewerControls.from_env_cfg(cfg, gait=first.gait, freq=first.freq or args.freq, command=command)
    try:
        with stdout_to_stderr():
            return run_viewer(
                env,
                actor,
                controls,
                mujoco.viewer.launch_passive,
                height=args.height,
                transition_s=args.transition_s,
                log=log,
            )
    except Exception as e:  # GLFW could not open a window (no usable display): one line, no traceback
        if "glfw" in f"{type(e).__module__} {e}".lower() or "display" in str(e).lower():
            fail("play", f"--viewer: MuJoCo's viewer could not open a window ({type(e).__name__}: {e})")
        raise


def _result(args: argparse.Namespace, trace, video) -> dict:
    """The JSON result of a trace (and the video and plots written), printed on stdout; returns it."""
    from legged_gait.analysis.play import segment_fidelity, write_plots

    out: dict = {
        "segments": trace.segments,
        "fell_steps": int(trace.fell.sum()),
        "fidelity": segment_fidelity(trace, skip_s=args.transition_s),
    }
    if trace.interrupted:
        out["interrupted"] = trace.interrupted
    if video is not None:
        out["video"] = str(video.path)
        out["video_frames"] = video.num_frames
    if args.plots:
        out.update(write_plots(trace, args.plots))
    out = jsonable(out)  # what is printed: NaN (not measured) -> None
    print(json_text(out), file=sys.stdout, flush=True)
    return out


def cli(argv: list[str] | None = None) -> int:
    """Console-script entry point (``legged-gait-play``): exit status 0 on success."""
    main(argv)
    return 0


if __name__ == "__main__":
    sys.exit(cli())
