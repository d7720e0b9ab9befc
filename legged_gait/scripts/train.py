"""Train a registered task with CAMP-PPO.

    python legged_gait/scripts/train.py --task go1_gaits
    python legged_gait/scripts/train.py --task go1_gaits_flat --num_envs 16 --device cpu --max_iterations 3
    python legged_gait/scripts/train.py --task go1_gaits --resume logs/go1_gaits/<run>/model_500.pt
    python legged_gait/scripts/train.py --task go1_gaits --set env.terrain.num_rows=5 algorithm.camp.batch_size=2048

Every run writes ``logs/<task>/<date_time>_<run_name>/`` with ``env.yaml`` and ``train.yaml`` (the resolved
configs), TensorBoard events and atomically written checkpoints. Ctrl-C (SIGINT) saves a checkpoint.
``--resume`` takes the configs of the checkpoint's run unless ``--fresh_config``; ``--set`` applies on top.
All configuration is validated before the simulator or the GPU is touched.

Several GPUs (one process per GPU, see docs/training.md):

    torchrun --nproc_per_node=4 legged_gait/scripts/train.py --task go1_gaits --distributed --num_envs 4096

Each process simulates ``--num_envs`` envs on ``cuda:<LOCAL_RANK>`` (``--device cpu``: gloo, for tests) with the
seeds ``seed``, ``env.seed`` and ``env.terrain.seed`` offset by its RANK; gradients are averaged over the processes;
rank 0 alone writes the run directory, logs and checkpoints; with ``--resume`` every rank loads the same checkpoint.
"""

from __future__ import annotations

import argparse
import os
import random
import sys
import time
from datetime import datetime
from pathlib import Path

import numpy as np
import torch

from legged_gait.utils.config import ConfigError, apply_overrides, dump_yaml, load_yaml

DEFAULT_LOG_ROOT = Path(__file__).resolve().parents[2] / "logs"
# --device cpu without --num_envs: the task's 4096 envs would take minutes per iteration on a few cores; 512 envs
# gave the most env steps/s on the 2-core dev machine (native MuJoCo backend, docs/benchmarks.md)
CPU_DEFAULT_NUM_ENVS = 512


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="go1_gaits")
    p.add_argument("--num_envs", type=int, default=None, help="number of envs (per process with --distributed)")
    p.add_argument(
        "--device",
        default="cuda:0" if torch.cuda.is_available() else "cpu",
        help="cpu or cuda[:N]; with --distributed any cuda device becomes cuda:<LOCAL_RANK>",
    )
    p.add_argument("--max_iterations", type=int, default=None)
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--run_name", default="")
    p.add_argument("--resume", default=None, help="checkpoint to continue from (optimizer, D, curricula, iteration)")
    p.add_argument("--fresh_config", action="store_true", help="with --resume: use the task's configs, not the run's")
    p.add_argument("--set", dest="overrides", nargs="*", default=[], help="key=value overrides (env.* for the env)")
    p.add_argument("--log_root", default=str(DEFAULT_LOG_ROOT))
    p.add_argument(
        "--distributed",
        action="store_true",
        help="one process per GPU under torchrun (reads WORLD_SIZE, RANK, LOCAL_RANK); seeds are offset by the rank, "
        "rank 0 alone logs and saves",
    )
    return p.parse_args(argv)


TORCHRUN_VARS = ("WORLD_SIZE", "RANK", "LOCAL_RANK")


def resolve_distributed(args: argparse.Namespace) -> None:
    """Set ``args.world_size``, ``args.rank``, ``args.local_rank`` (1, 0, 0 unless ``--distributed``).

    With ``--distributed`` they come from torchrun's environment variables and a CUDA ``--device`` becomes
    ``cuda:<LOCAL_RANK>``; without it, a multi-process environment (WORLD_SIZE > 1) is refused.
    """
    args.world_size, args.rank, args.local_rank = 1, 0, 0
    if not args.distributed:
        if int(os.environ.get("WORLD_SIZE", "1") or "1") > 1:
            raise ConfigError("WORLD_SIZE > 1 (launched by torchrun?): pass --distributed for multi-process training")
        return
    missing = [v for v in TORCHRUN_VARS if v not in os.environ]
    if missing:
        raise ConfigError(
            f"--distributed: environment variable(s) {', '.join(missing)} not set; launch with "
            "torchrun --nproc_per_node=<num GPUs> legged_gait/scripts/train.py --distributed ..."
        )
    try:
        world_size, rank, local_rank = (int(os.environ[v]) for v in TORCHRUN_VARS)
    except ValueError as e:
        raise ConfigError(f"--distributed: {', '.join(TORCHRUN_VARS)} must be integers ({e})") from e
    if world_size < 1 or not 0 <= rank < world_size or not 0 <= local_rank < world_size:
        raise ConfigError(f"--distributed: bad WORLD_SIZE={world_size}, RANK={rank}, LOCAL_RANK={local_rank}")
    if world_size > 1:
        missing = [v for v in ("MASTER_ADDR", "MASTER_PORT") if v not in os.environ]
        if missing:
            raise ConfigError(f"--distributed: environment variable(s) {', '.join(missing)} not set (use torchrun)")
    if args.device.startswith("cuda"):
        if torch.cuda.is_available() and local_rank >= torch.cuda.device_count():
            raise ConfigError(
                f"--distributed: LOCAL_RANK {local_rank} but only {torch.cuda.device_count()} CUDA device(s) visible"
            )
        args.device = f"cuda:{local_rank}"
    args.world_size, args.rank, args.local_rank = world_size, rank, local_rank


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)
    if torch.cuda.is_available():
        torch.cuda.manual_seed_all(seed)


def resolve_configs(args: argparse.Namespace):
    """(env_cfg, train_cfg) from the task (or the resumed run), CLI flags and overrides; validated."""
    from legged_gait.algo.config import TrainCfg
    from legged_gait.envs import split_overrides, task_configs
    from legged_gait.envs.config import EnvCfg

    resolve_distributed(args)
    if args.device != "cpu" and not args.device.startswith("cuda"):
        raise ConfigError(f"--device: {args.device!r} is not allowed; use 'cpu' or 'cuda[:N]'")
    if args.device.startswith("cuda") and not torch.cuda.is_available():
        raise ConfigError(f"--device: {args.device!r} requested but CUDA is not available; use --device cpu")
    if args.resume is not None and not Path(args.resume).is_file():
        raise ConfigError(f"--resume: no checkpoint file at {args.resume!r}")
    if args.num_envs is None and args.resume is None and args.device == "cpu":
        args.num_envs = CPU_DEFAULT_NUM_ENVS
        print(f"[train] --device cpu and no --num_envs: using {args.num_envs} envs (CPU-sized default)", flush=True)
    run_dir = Path(args.resume).parent if args.resume else None
    if run_dir is not None and not args.fresh_config and (run_dir / "env.yaml").is_file():
        env_cfg = load_yaml(EnvCfg, run_dir / "env.yaml")
        train_cfg = load_yaml(TrainCfg, run_dir / "train.yaml")
        env_o, train_o = split_overrides(args.overrides)
        apply_overrides(env_cfg, env_o)
        apply_overrides(train_cfg, train_o)
        if args.num_envs is not None:
            env_cfg.num_envs = args.num_envs
    else:
        env_cfg, train_cfg = task_configs(args.task, args.overrides, num_envs=args.num_envs)
    if args.max_iterations is not None:
        train_cfg.runner.max_iterations = args.max_iterations
    if args.seed is not None:
        train_cfg.seed = args.seed
        env_cfg.seed = args.seed
    if args.run_name:
        train_cfg.runner.run_name = args.run_name
    if args.rank:  # distributed: every rank its own action noise, env randomization and terrain
        train_cfg.seed += args.rank
        env_cfg.seed += args.rank
        env_cfg.terrain.seed += args.rank
    env_cfg.validate()
    train_cfg.validate()
    return env_cfg, train_cfg


def make_log_dir(log_root: str, task: str, run_name: str) -> Path:
    stamp = datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
    d = Path(log_root) / task / (f"{stamp}_{run_name}" if run_name else stamp)
    d.mkdir(parents=True, exist_ok=True)
    return d


def main(argv: list[str] | None = None) -> Path | None:
    """Train; returns the run directory (None on the ranks > 0 of a distributed run, which write nothing)."""
    args = parse_args(argv)
    try:
        env_cfg, train_cfg = resolve_configs(args)
    except ConfigError as e:
        print(f"configuration error: {e}", file=sys.stderr)
        raise SystemExit(2) from e

    from legged_gait.algo.runner import GaitRunner
    from legged_gait.envs import get_task

    seed_everything(train_cfg.seed)
    log_dir = None
    if args.rank == 0:  # the configs written are rank 0's (seeds without offset)
        log_dir = make_log_dir(args.log_root, args.task, train_cfg.runner.run_name)
        dump_yaml(env_cfg, log_dir / "env.yaml")
        dump_yaml(train_cfg, log_dir / "train.yaml")
    tag = f"[train rank {args.rank}/{args.world_size}]" if args.distributed else "[train]"
    where = f"logging to {log_dir}" if log_dir is not None else "rank 0 logs"
    print(f"{tag} task {args.task}, {env_cfg.num_envs} envs on {args.device}; {where}", flush=True)

    t0 = time.time()
    env = get_task(args.task).env_cls(env_cfg, device=args.device)
    print(f"{tag} env ready in {time.time() - t0:.1f} s (includes kernel compilation)", flush=True)
    try:
        runner = GaitRunner(
            env, train_cfg.to_rsl_rl_dict(), log_dir=None if log_dir is None else str(log_dir), device=args.device
        )
        if args.resume:
            # distributed: every rank loads the same checkpoint onto its own device
            runner.load(args.resume, map_location=args.device if args.distributed else None)
            print(f"{tag} resumed from {args.resume} at iteration {runner.current_learning_iteration}", flush=True)
        runner.learn(train_cfg.runner.max_iterations, init_at_random_ep_len=not args.resume)
    finally:
        if args.distributed and torch.distributed.is_initialized():
            torch.distributed.destroy_process_group()
    return log_dir


if __name__ == "__main__":
    main()
