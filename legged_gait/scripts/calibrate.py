"""Calibrate the curricula on the CPU: replay a checkpoint in a task's training env and report what they would do.

    python legged_gait/scripts/calibrate.py --checkpoint resources/policies/go1_gaits/model.pt --task go1_gaits
    python legged_gait/scripts/calibrate.py --checkpoint C.pt --levels spread --episodes 2 --out calib/
    python legged_gait/scripts/calibrate.py --checkpoint C.pt --set env.commands.lin_error_threshold=0.3

``--task`` replays the task's current training config (what ``train.py --resume C.pt --fresh_config`` trains); without
it, the run's ``env.yaml`` beside the checkpoint. The curricula judge every episode and command segment as in
training and move nothing (``legged_gait.analysis.calibration``). stdout: the report as Markdown tables (``--json``:
the JSON); ``--out``: ``calibration.md`` and ``calibration.json`` there. About a minute per episode at 256 worlds
on one CPU core.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from legged_gait.envs.memory import check_memory
from legged_gait.utils.cli import (
    CLIError,
    check_checkpoint,
    check_device,
    check_output_dir,
    count,
    ended_with,
    fail,
    json_text,
    quiet_warp,
    stdout_to_stderr,
)
from legged_gait.utils.config import ConfigError


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--checkpoint", required=True, help="the checkpoint to replay (its env.yaml / train.yaml beside it)")
    p.add_argument("--task", default=None, help="replay this task's current training config (default: the run's)")
    p.add_argument("--num_envs", type=count, default=256, help="worlds, >= 2; at most what the memory holds")
    p.add_argument("--episodes", type=int, default=1, help="whole episodes per world")
    p.add_argument("--levels", choices=("zero", "spread"), default="zero", help="adaptive robots' terrain levels")
    p.add_argument(
        "--grids", choices=("checkpoint", "initial"), default="checkpoint", help="command grids to sample from"
    )
    p.add_argument("--deterministic", action="store_true", help="the actor's mean action (default: sampled)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--device", default="cpu")
    p.add_argument("--set", dest="overrides", nargs="*", default=[], help="env config overrides (env. prefix optional)")
    p.add_argument("--out", default=None, help="directory for calibration.md / calibration.json")
    p.add_argument("--json", action="store_true", help="print the JSON report instead of the Markdown tables")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> dict:
    args = parse_args(argv)
    from legged_gait.analysis.calibration import CalibrationCfg, calibrate, calibration_env_cfg, report_markdown
    from legged_gait.utils.config import from_dict

    try:
        device = check_device(args.device)
        check_checkpoint(args.checkpoint, "--checkpoint", required=("actor_state_dict",))
        if args.task is not None:
            from legged_gait.tasks import get_task

            get_task(args.task)
        cfg = from_dict(
            CalibrationCfg,
            {
                "num_envs": args.num_envs,
                "episodes": args.episodes,
                "levels": args.levels,
                "grids": args.grids,
                "deterministic": args.deterministic,
                "seed": args.seed,
            },
            prefix="calibration",
        )
        overrides = [o[4:] if o.startswith("env.") else o for o in args.overrides]
        env_cfg = calibration_env_cfg(args.checkpoint, args.task, cfg.num_envs, overrides, cfg.seed)
        check_memory(env_cfg, None, device)
        if args.out is not None:  # before the replay, not after it
            check_output_dir(args.out, "--out")
    except (CLIError, ConfigError) as e:
        fail("calibrate", e)
    if device == "cpu" and "OMP_NUM_THREADS" not in os.environ:
        import torch

        torch.set_num_threads(1)  # small tensors: intra-op threads only add overhead (as train.py)
    quiet_warp()
    try:
        with stdout_to_stderr():  # stdout: the report only (rsl-rl prints its observation sets)
            report = calibrate(
                args.checkpoint,
                cfg,
                task=args.task,
                overrides=overrides,
                device=device,
                log=lambda m: print(m, file=sys.stderr, flush=True),
            )
    except ConfigError as e:
        fail("calibrate", e)
    text = report_markdown(report)
    written = []
    if args.out is not None:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "calibration.md").write_text(text)
        (out / "calibration.json").write_text(json_text(report))
        written = [out / "calibration.md", out / "calibration.json"]
    print(json_text(report) if args.json else text, end="" if not args.json else "\n", flush=True)
    ended_with("calibrate", written)
    return report


if __name__ == "__main__":
    main()
