"""Sim-to-sim check of an exported policy in native MuJoCo on the CPU with deploy-time observations only.

    python legged_gait/scripts/export_policy.py --checkpoint logs/go1_gaits/<run>/model_5000.pt
    python legged_gait/scripts/sim2sim.py --policy logs/go1_gaits/<run>/exported/policy.pt \\
        --gait trot --freq 2 --command 1,0,0 --duration 10 [--video sim2sim.mp4] [--out result.json]

Gaits: walk trot pace pronk bound standing adaptive (gait generator). The policy runs at 50 Hz, physics at 200 Hz, PD
in the model's position actuators; its inputs are the IMU orientation (-> projected gravity), gyro, joint encoders,
previous action and the controller's own gait clock (see ``legged_gait.analysis.sim2sim``). Prints (and with ``--out``
writes) whether the robot stayed up and the velocity-tracking RMSE (true base velocity, scoring only). ``--policy``
takes the TorchScript ``policy.pt`` or the ``torch.export`` program ``policy.pt2`` of ``export_policy.py``. stdout
holds the JSON result; bad input is one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from legged_gait.utils.cli import CLIError, check_extra, fail


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policy", required=True, help="exported policy: TorchScript policy.pt or torch.export policy.pt2")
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


def load_any_policy(path: str):
    """TorchScript (``.pt``) or ``torch.export`` program (``.pt2``) of ``export_policy.py``, on the CPU."""
    from legged_gait.analysis.sim2sim import load_policy

    if not Path(path).is_file():
        raise FileNotFoundError(f"--policy: no file at {path}")
    try:
        if str(path).endswith(".pt2"):
            from legged_gait.algo.export import load_program

            return load_program(path)
        return load_policy(path)
    except Exception as e:
        first = (str(e).strip().splitlines() or [""])[0][:200]
        raise ValueError(f"--policy: {path} is not an exported policy ({type(e).__name__}: {first})") from e


def _policy_action_scale(policy_path: str) -> list[float] | None:
    """``action_scale`` of the ``policy.json`` exported next to the policy (None without one: Go1's default)."""
    meta = Path(policy_path).with_suffix(".json")
    return json.loads(meta.read_text()).get("action_scale") if meta.is_file() else None


def main(argv: list[str] | None = None) -> dict:
    args = parse_args(argv)
    from legged_gait.analysis.render import default_gl_backend

    default_gl_backend("cpu")
    from legged_gait.analysis.sim2sim import run_sim2sim

    try:
        try:
            command = tuple(float(x) for x in args.command.split(","))
        except ValueError:
            command = ()
        if len(command) != 3:
            raise ValueError(f"--command: expected vx,vy,wz (three numbers), got {args.command!r}")
        if args.video:
            check_extra("--video", "imageio")
        policy = load_any_policy(args.policy)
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
            log=lambda msg: print(msg, file=sys.stderr),
            action_scale=_policy_action_scale(args.policy),
        )
    except (CLIError, ValueError, FileNotFoundError) as e:
        fail("sim2sim", e)
    out = res.to_dict()
    text = json.dumps(out, indent=1)
    print(text)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(text)
    return out


if __name__ == "__main__":
    main()
