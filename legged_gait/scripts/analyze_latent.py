"""Latent-space analysis of a checkpoint: t-SNE of the gait skills' z_t and the DTW distance matrix between them.

    python legged_gait/scripts/analyze_latent.py --checkpoint logs/go1_gaits/<run>/model_5000.pt [--out DIR]

Skills (paper, Sec. "Latent Space Analysis"): walking, trotting, pacing, pronking, bounding at 2, 3, 4 Hz and standing
(h_b^cmd 0.1 -> 0.4 m, f = 0) through the gait encoder; the gait generator's adaptive gait sprinting at 4 m/s on flat
ground and climbing 20 cm stairs (25 cm tread) at 0.4 m/s; 2 s each (``--duration_s``) after a ``--warmup_s`` start.
Writes ``latents.npz``, ``tsne.png``, ``dtw.png`` (darker = closer) and ``dtw.csv`` to ``--out`` (default
``<run dir>/latent``). stdout holds the JSON of the written files; bad input (device, checkpoint, the run's YAML
files) is one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from legged_gait.algo.policy_io import check_actor_weights
from legged_gait.utils.cli import (
    CLIError,
    check_checkpoint,
    check_device,
    ended_with,
    fail,
    json_text,
    quiet_warp,
    stdout_to_stderr,
)
from legged_gait.utils.config import ConfigError


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--checkpoint", required=True)
    p.add_argument("--out", default=None)
    p.add_argument("--duration_s", type=float, default=2.0, help="recorded time per skill [s]")
    p.add_argument("--warmup_s", type=float, default=1.0, help="start-up before recording [s]")
    p.add_argument("--common_speed", type=float, default=0.5, help="v_x^cmd of the common gaits [m/s]")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--device", default=None, help="cpu or cuda[:N] (default: cuda:0 if available)")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> dict:
    args = parse_args(argv)
    try:
        from legged_gait.analysis.rollout import eval_run
        from legged_gait.utils.config import check_config

        device = check_device(args.device)
        ckpt = check_checkpoint(args.checkpoint)
        run = eval_run(args.checkpoint)  # a malformed env.yaml / train.yaml beside it fails here, naming the file
        train_cfg = check_config(run.train_cfg)
        check_actor_weights(ckpt, train_cfg, args.checkpoint, "--checkpoint", run.observation_groups)
        if args.duration_s <= 0 or args.warmup_s < 0:
            raise CLIError("--duration_s must be > 0 and --warmup_s >= 0")
    except (CLIError, ConfigError, ValueError) as e:
        fail("analyze_latent", e)
    del ckpt
    quiet_warp()
    from legged_gait.analysis.latent_space import analyze, default_skills

    out = Path(args.out) if args.out else Path(args.checkpoint).parent / "latent"
    with stdout_to_stderr():
        actor, it = run.load_actor(device)
        files = analyze(
            actor,
            out,
            checkpoint=args.checkpoint,
            skills=default_skills(common_speed=args.common_speed),
            duration_s=args.duration_s,
            warmup_s=args.warmup_s,
            device=device,
            seed=args.seed,
        )
    print(json_text({"iteration": it, **files}), flush=True)
    ended_with("analyze_latent", files.values())
    return files


if __name__ == "__main__":
    main()
