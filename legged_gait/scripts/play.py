"""Play a checkpoint with a gait / command schedule: smooth latent transitions, MP4 video, gait and velocity plots.

    python legged_gait/scripts/play.py --checkpoint logs/go1_gaits/<run>/model_5000.pt \\
        --schedule "walk:2,trot:2,pace:2,pronk:2,bound:2,adaptive:2" --command 1,0,0 --freq 2 \\
        --video play.mp4 --plots play_plots/
    python legged_gait/scripts/play.py --checkpoint C.pt --terrain stairs:0.1 --schedule "adaptive:8" --command 0.4,0,0
    python legged_gait/scripts/play.py --checkpoint C.pt --schedule "trot:2" --interactive   # then type gaits

Schedule items are ``gait[@f]:seconds`` (gaits: walk trot pace pronk bound standing adaptive). Between segments z_t
is slerped over ``--transition_s`` (see ``legged_gait.analysis.play``). ``--interactive`` reads further items from
stdin after the schedule (empty line or q stops). The video tracks world 0 with MuJoCo's offscreen renderer
(``MUJOCO_GL`` defaults to osmesa on CPU, egl on CUDA). Evaluation settings: no domain randomization, pushes or
observation noise. ``--terrain`` puts the robot on a test track (flat, rough:A [m], stairs:H [m], slope:DEG)
instead of the task's terrain.
"""

from __future__ import annotations

import argparse
import json
import sys


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="go1_gaits")
    p.add_argument("--checkpoint", required=True)
    p.add_argument("--schedule", default="walk:2,trot:2,pace:2,pronk:2,bound:2,adaptive:2")
    p.add_argument("--command", default="1,0,0", help="v_x [m/s], v_y [m/s], omega_z [rad/s] (base frame)")
    p.add_argument("--freq", type=float, default=2.0, help="stepping frequency of gait items without @f [Hz]")
    p.add_argument("--height", type=float, default=0.3, help="h_b^cmd [m]")
    p.add_argument("--transition_s", type=float, default=0.5, help="slerp time between segment latents [s]")
    p.add_argument("--num_envs", type=int, default=1, help="worlds (the env builds at least 2; world 0 is shown)")
    p.add_argument("--terrain", default=None, help="test track: flat | rough:A | stairs:H | slope:DEG")
    p.add_argument("--video", default=None, help="MP4 output path")
    p.add_argument("--video_fps", type=float, default=50.0, help="<= 50 (one frame every k policy steps)")
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--video_height", type=int, default=480)
    p.add_argument("--plots", default=None, help="directory for gait_diagram.png, velocity_tracking.png, trace.npz")
    p.add_argument("--interactive", action="store_true", help="read more gait items from stdin after the schedule")
    p.add_argument("--device", default=None, help="cpu or cuda[:N] (default: cuda:0 if available)")
    return p.parse_args(argv)


def parse_terrain(spec: str):
    from legged_gait.envs.terrain.generator import make_test_terrain

    kind, _, param = spec.partition(":")
    return make_test_terrain(kind.strip(), float(param) if param.strip() else 0.0)


def main(argv: list[str] | None = None) -> dict:
    args = parse_args(argv)
    import torch

    from legged_gait.analysis.render import default_gl_backend

    device = args.device or ("cuda:0" if torch.cuda.is_available() else "cpu")
    default_gl_backend(device)

    from legged_gait.algo.policy_io import load_actor
    from legged_gait.analysis.play import interactive_segments, parse_schedule, run_play, write_plots
    from legged_gait.analysis.rollout import eval_env_cfg, make_eval_env

    try:
        segments = parse_schedule(args.schedule)
        command = tuple(float(x) for x in args.command.split(","))
        if len(command) != 3:
            raise ValueError(f"--command: expected vx,vy,wz, got {args.command!r}")
    except ValueError as e:
        raise SystemExit(f"play: {e}") from e
    total = sum(s.duration_s for s in segments)
    duration = 3600.0 if args.interactive else total
    terrain = parse_terrain(args.terrain) if args.terrain else None
    cfg = eval_env_cfg(
        None, task=args.task, num_envs=args.num_envs, duration_s=duration, test_track=terrain is not None
    )
    env = make_eval_env(cfg, terrain, device=device)
    actor, it = load_actor(args.checkpoint, device)
    print(f"[play] {args.checkpoint} (iteration {it}) on {args.task}, {env.num_envs} worlds, {device}")

    video = None
    if args.video:
        from legged_gait.analysis.render import VideoRecorder

        every = max(1, int(round(1.0 / (env.dt * args.video_fps))))
        video = VideoRecorder(
            env.mjm, args.video, width=args.width, height=args.video_height, fps=1.0 / (env.dt * every)
        )
    else:
        every = 1
    items = interactive_segments(segments, default_duration=2.0) if args.interactive else segments
    try:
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
        )
    finally:
        if video is not None:
            video.close()
    out = {"segments": trace.segments, "fell_steps": int(trace.fell.sum())}
    if video is not None:
        out["video"] = str(video.path)
        out["video_frames"] = video.num_frames
    if args.plots:
        out.update(write_plots(trace, args.plots))
    print(json.dumps(out, indent=1), file=sys.stdout)
    return out


if __name__ == "__main__":
    main()
