"""Sim-to-sim check of an exported policy in native MuJoCo on the CPU with deploy-time observations only.

    python legged_gait/scripts/export_policy.py --checkpoint logs/go1_gaits/<run>/model_5000.pt
    python legged_gait/scripts/sim2sim.py --policy logs/go1_gaits/<run>/exported/policy.pt \\
        --gait trot --freq 2 --command 1,0,0 --duration 10 [--video sim2sim.mp4] [--out result.json]

Gaits: walk trot pace pronk bound standing adaptive (gait generator). The policy runs at 50 Hz, physics at 200 Hz, PD
in the model's position actuators; its inputs are the IMU orientation (-> projected gravity), gyro, joint encoders,
previous action and the controller's own gait clock (see ``legged_gait.analysis.sim2sim``). Prints (and with ``--out``
writes) whether the robot stayed up and the velocity-tracking RMSE (true base velocity, scoring only).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policy", required=True, help="exported TorchScript policy (policy.pt)")
    p.add_argument("--gait", default="trot", help="walk trot pace pronk bound standing adaptive")
    p.add_argument("--freq", type=float, default=2.0, help="stepping frequency [Hz]")
    p.add_argument("--stance", type=float, default=None, help="phi_stance (default: the CAMP ratio of the gait)")
    p.add_argument("--height", type=float, default=0.3, help="h_b^cmd [m]")
    p.add_argument("--command", default="1,0,0", help="v_x [m/s], v_y [m/s], omega_z [rad/s] (base frame)")
    p.add_argument("--duration", type=float, default=10.0, help="[s]")
    p.add_argument("--transient", type=float, default=None, help="start skipped by the RMSE [s] (min(1, T/2))")
    p.add_argument("--video", default=None, help="MP4 output path")
    p.add_argument("--out", default=None, help="JSON output path")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> dict:
    args = parse_args(argv)
    from legged_gait.analysis.render import default_gl_backend

    default_gl_backend("cpu")
    from legged_gait.analysis.sim2sim import load_policy, run_sim2sim

    try:
        command = tuple(float(x) for x in args.command.split(","))
        if len(command) != 3:
            raise ValueError(f"--command: expected vx,vy,wz, got {args.command!r}")
        policy = load_policy(args.policy)
        res = run_sim2sim(
            policy,
            gait=args.gait,
            freq=args.freq,
            command=command,
            duration_s=args.duration,
            stance=args.stance,
            height=args.height,
            transient_s=args.transient,
            video_path=args.video,
        )
    except (ValueError, FileNotFoundError) as e:
        raise SystemExit(f"sim2sim: {e}") from e
    out = res.to_dict()
    text = json.dumps(out, indent=1)
    print(text)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(text)
    return out


if __name__ == "__main__":
    main()
