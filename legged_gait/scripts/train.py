"""Train a registered task with CAMP-PPO.

    python legged_gait/scripts/train.py --task go1_gaits
    python legged_gait/scripts/train.py --task go1_gaits_flat --num_envs 16 --device cpu --max_iterations 3
    python legged_gait/scripts/train.py --task go1_gaits --resume logs/go1_gaits/<run>/model_500.pt
    python legged_gait/scripts/train.py --task go1_gaits --set env.terrain.num_rows=5 algorithm.camp.batch_size=2048

Every run writes a new directory ``<log_root>/<task>/<date_time>_<run_name>/`` (``--log_root`` defaults to
``./logs`` under the working directory; a run started in the same second gets a ``_2``, ``_3``, ... suffix) with
``env.yaml`` and ``train.yaml`` (the resolved configs), TensorBoard events and atomically written checkpoints.
Ctrl-C / ``kill -INT`` (SIGINT, also for a run started with ``&`` from a script, which inherits SIGINT as ignored) and
SIGTERM (cluster schedulers) save ``interrupted_model_<it>.pt`` (``<it>``: the last completed iteration;
``interrupted_model_before_<start>.pt`` if none completed) and exit with 130 / 143.

Resuming (``--resume <run>/model_<it>.pt``):
  * the resumed run is a NEW run directory (the old one is left untouched); the iteration numbers, checkpoint names,
    TensorBoard steps and the total step count continue from the checkpoint (it + 1, it + 2, ...);
  * ``--max_iterations N`` counts ADDITIONAL iterations: the run stops after iteration it + N;
  * the configs are the checkpoint run's ``env.yaml`` / ``train.yaml`` unless ``--fresh_config`` (the task's);
    ``--set`` and ``--num_envs`` apply on top;
  * the task is the checkpoint's: ``--task`` may be left out; another ``--task`` is refused, unless
    ``--fresh_config`` (start the other task's configs from these weights);
  * another ``--num_envs`` works: per-env curriculum state (terrain levels, gait clocks, command-tracking
    accumulators) is re-initialised for the new env count, the command-curriculum grids are kept;
  * temporary files ``model_<it>.pt.<pid>.tmp`` that a killed save left in the checkpoint's directory (their
    process is gone) are removed, with a line on stderr.

Checkpoint, dataset, configs, device and names are checked before the run directory is created; a problem is one
line on stderr and exit code 2. All configuration is validated before the simulator or the GPU is touched.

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
import shutil
import signal
import sys
import time
from pathlib import Path

import numpy as np
import torch

from legged_gait.algo.policy_io import check_actor_weights
from legged_gait.envs.memory import (  # noqa: F401  (re-exported: train.memory_estimate, train.check_memory, ...)
    ENV_STATE_BYTES_PER_ENV,
    MODEL_COPY_BYTES,
    MODEL_POOL_BYTES,
    available_memory,
    check_memory,
    memory_estimate,
)
from legged_gait.tasks import DEFAULT_TASK  # noqa: F401  (re-exported: the task without --task)
from legged_gait.utils.cli import (
    CLIError,
    check_checkpoint,
    check_output_dir,
    check_plain_name,
    new_run_dir,
    quiet_warp,
)
from legged_gait.utils.config import (
    ConfigError,
    to_dict,
)

DEFAULT_LOG_ROOT = "logs"
"""Relative to the working directory (not inside the installed package)."""
CHECKPOINT_KEYS = ("actor_state_dict", "critic_state_dict", "optimizer_state_dict", "iter")
# --device cpu without --num_envs: the task's 4096 envs would take minutes per iteration on a few cores; 512 envs
# gave the most env steps/s on the 2-core dev machine (native MuJoCo backend, docs/benchmarks.md)
CPU_DEFAULT_NUM_ENVS = 512
MAX_SEED = 2**32 - 1
"""numpy's ``np.random.seed`` range (``seed_everything``): a negative seed used to end in its ValueError traceback."""


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument(
        "--task", default=None, help=f"registered task (default {DEFAULT_TASK}; with --resume: the checkpoint's)"
    )
    p.add_argument(
        "--num_envs",
        type=int,
        default=None,
        help="number of envs (per process with --distributed); same as --set env.num_envs=N",
    )
    p.add_argument(
        "--device",
        default="cuda:0" if torch.cuda.is_available() else "cpu",
        help="cpu or cuda[:N]; with --distributed any cuda device becomes cuda:<LOCAL_RANK>",
    )
    p.add_argument(
        "--max_iterations",
        type=int,
        default=None,
        help="iterations to run; with --resume ADDITIONAL iterations after the checkpoint's",
    )
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--run_name", default="", help="suffix of the run directory name (a plain name, no '/')")
    p.add_argument(
        "--resume",
        default=None,
        help="checkpoint to continue from (optimizer, D, curricula, iteration, total steps) in a NEW run directory",
    )
    p.add_argument("--fresh_config", action="store_true", help="with --resume: use the task's configs, not the run's")
    p.add_argument(
        "--command_grids",
        choices=("checkpoint", "initial"),
        default="checkpoint",
        help="with --resume: keep the checkpoint's command-curriculum grids, or restart them from the task's initial "
        "cells (continuing a policy on a task whose curriculum changed: docs/training.md)",
    )
    p.add_argument("--set", dest="overrides", nargs="*", default=[], help="key=value overrides (env.* for the env)")
    p.add_argument("--log_root", default=DEFAULT_LOG_ROOT, help="root of the run directories (default ./logs)")
    p.add_argument(
        "--log_format",
        choices=("compact", "full"),
        default=None,
        help="console log per iteration: compact (one line: reward, episode length, tracking error, terrain level, "
        "style reward, D accuracy, s/it, ETA; the default) or full (rsl-rl's block); same as --set "
        "runner.log_format=...",
    )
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


def _num_envs_override(overrides: list[str]) -> int | None:
    """The value of the last ``env.num_envs=N`` override, if any (as YAML)."""
    import yaml

    value = None
    for o in overrides:
        key, sep, raw = o.partition("=")
        if sep and key.strip() == "env.num_envs":
            value = yaml.safe_load(raw)
    return value


#: Fields that differ between runs of one task by design (sizes, seeds, names, evaluation worlds): not reported as a
#: difference between a resumed run's configs and its task's.
PER_RUN_FIELDS = (
    "env.num_envs",
    "env.seed",
    "env.terrain.seed",
    "env.worlds",
    "env.gait.condition_grid",
    "train.seed",
    "train.runner.max_iterations",
    "train.runner.run_name",
)


def _flat(data, prefix: str) -> dict[str, object]:
    if isinstance(data, dict):
        out: dict[str, object] = {}
        for k, v in data.items():
            out.update(_flat(v, f"{prefix}.{k}"))
        return out
    return {prefix: data}


def config_differences(run_env, run_train, task: str, run_raw: dict | None = None) -> tuple[list[str], list[str]]:
    """(differences, missing) of a resumed run's configs against ``task``'s current ones: ``"key: run X, task Y"`` for
    every field whose value differs (``PER_RUN_FIELDS`` aside), and the fields the run's saved files lack (added to
    the configs after the run was written; they take their defaults). ``run_raw``: the saved mappings as read
    ({"env": ..., "train": ...}), for the missing fields."""
    from legged_gait.tasks import task_configs

    task_env, task_train = task_configs(task, [], validate=False)
    run = {**_flat(to_dict(run_env), "env"), **_flat(to_dict(run_train), "train")}
    cur = {**_flat(to_dict(task_env), "env"), **_flat(to_dict(task_train), "train")}
    skip = lambda k: any(k == f or k.startswith(f + ".") for f in PER_RUN_FIELDS)  # noqa: E731
    diffs = [f"{k}: run {run.get(k)!r}, task {v!r}" for k, v in cur.items() if not skip(k) and run.get(k) != v]
    missing: list[str] = []
    if run_raw is not None:
        saved = {**_flat(run_raw.get("env") or {}, "env"), **_flat(run_raw.get("train") or {}, "train")}
        missing = [k for k in cur if not skip(k) and k not in saved and not any(s.startswith(k + ".") for s in saved)]
    return diffs, missing


def _note_stale_configs(args: argparse.Namespace, env_cfg, train_cfg, raw: dict | None) -> None:
    """A plain resume trains the run's configs: say where they differ from the task's current ones."""
    diffs, missing = config_differences(env_cfg, train_cfg, args.task, raw)
    if not diffs and not missing:
        return
    shown = "; ".join(diffs[:6]) + (f"; ... ({len(diffs) - 6} more)" if len(diffs) > 6 else "")
    text = f"--resume: training the run's configs, which differ from task {args.task}'s current ones"
    if diffs:
        text += f" in {len(diffs)} field(s) ({shown})"
    if missing:
        text += (
            f"{' and' if diffs else ''} lack {len(missing)} field(s) added since ({', '.join(missing[:6])}"
            + (", ..." if len(missing) > 6 else "")
            + "; they take their defaults)"
        )
    args.notes.append(text + f"; add --fresh_config to train task {args.task}'s current configs from these weights")


def _grid_of_the_dataset(args: argparse.Namespace, env_cfg, train_cfg) -> None:
    """A resumed run's saved condition grid that the CAMP dataset no longer has (the dataset was regenerated) is
    replaced by the dataset's, with a note (unless the grid was set on the command line)."""
    from legged_gait.tasks import check_condition_grid_matches, resolve_condition_grid

    if any(o.split("=", 1)[0].strip() in ("env.gait.condition_grid", "gait.condition_grid") for o in args.overrides):
        return
    try:
        check_condition_grid_matches(env_cfg, train_cfg)
    except ConfigError as e:
        env_cfg.gait.condition_grid = None
        resolve_condition_grid(env_cfg, train_cfg)
        args.notes.append(
            f"--resume: the run's condition grid does not match the CAMP dataset ({e}); using the dataset's"
        )


def resolve_configs(args: argparse.Namespace):
    """(env_cfg, train_cfg) from the task (or the resumed run), CLI flags and overrides; checked once, at the end.

    Also checks the resumed checkpoint (``args.checkpoint`` holds it, loaded on the CPU) and sets ``args.task`` and
    ``args.run`` (the `legged_gait.tasks.run.Run` whose configs these are: the env it builds, its files).
    """
    from legged_gait.tasks import get_task, resolve_condition_grid
    from legged_gait.tasks.run import Run, task_of_run_dir

    resolve_distributed(args)
    if args.device != "cpu" and not args.device.startswith("cuda"):
        raise ConfigError(f"--device: {args.device!r} is not allowed; use 'cpu' or 'cuda[:N]'")
    if args.device.startswith("cuda") and not torch.cuda.is_available():
        raise ConfigError(f"--device: {args.device!r} requested but CUDA is not available; use --device cpu")
    if args.run_name:
        check_plain_name(args.run_name, "--run_name")
    if args.max_iterations is not None and args.max_iterations < 1:
        raise ConfigError(f"--max_iterations: {args.max_iterations} must be >= 1")
    if args.seed is not None and not 0 <= args.seed <= MAX_SEED:
        raise ConfigError(f"--seed: {args.seed} is not allowed; must be in [0, {MAX_SEED}] (numpy's seed range)")
    set_n = _num_envs_override(args.overrides)
    if args.num_envs is not None and set_n is not None and set_n != args.num_envs:
        raise ConfigError(f"--num_envs {args.num_envs} disagrees with --set env.num_envs={set_n}; give one of them")
    if args.num_envs is None and isinstance(set_n, int) and not isinstance(set_n, bool):
        args.num_envs = set_n
    if args.num_envs is None and args.resume is None and args.device == "cpu":
        args.num_envs = CPU_DEFAULT_NUM_ENVS
        print(f"[train] --device cpu and no --num_envs: using {args.num_envs} envs (CPU-sized default)", flush=True)
    if args.device == "cpu" and "OMP_NUM_THREADS" not in os.environ:
        # the env's tensors are small: torch's intra-op threads only add overhead, and on a shared or small CPU
        # every op then waits for a busy core (measured: 80 s vs 7 s per iteration of tools/cpu_trot.sh)
        torch.set_num_threads(1)
        print("[train] --device cpu: one torch thread (set OMP_NUM_THREADS to choose)", flush=True)
    if args.command_grids != "checkpoint" and args.resume is None:
        raise ConfigError("--command_grids: only with --resume (a fresh run starts from the initial cells)")
    args.checkpoint, args.notes = None, []
    task = args.task
    if args.resume is not None:
        args.checkpoint = check_checkpoint(args.resume, "--resume", required=CHECKPOINT_KEYS)
        ckpt_task = args.checkpoint.get("task") or task_of_run_dir(args.resume)
        if args.task is None:
            if ckpt_task:
                args.notes.append(f"--resume: task {ckpt_task} (from the checkpoint)")
        elif ckpt_task is not None and ckpt_task != args.task:
            if not args.fresh_config:
                raise ConfigError(
                    f"--resume: {args.resume} was trained on task {ckpt_task!r}, not --task {args.task!r}; "
                    f"leave --task out (or pass --task {ckpt_task}), or add --fresh_config to train {args.task}'s "
                    "configs from these weights"
                )
            args.notes.append(f"--resume: weights of task {ckpt_task}, configs of --task {args.task} (--fresh_config)")
    if task is not None:
        get_task(task)  # unknown task: ConfigError naming it
    if args.resume is not None:
        run = Run.from_checkpoint(
            args.resume,
            task,
            args.overrides,
            args.num_envs,
            fresh_config=args.fresh_config,
            state=args.checkpoint,
            pair=True,
        )
        if run.source == "checkpoint":
            args.notes.append(f"--resume: the configs saved in {args.resume} (no env.yaml / train.yaml beside it)")
        elif run.source == "none" and not args.fresh_config:  # --fresh_config reads no run configs on purpose
            args.notes.append(
                f"--resume: neither env.yaml / train.yaml beside {args.resume} nor configs saved in it (a "
                f"checkpoint before 2026-12-18): training task {run.task}'s current configs"
            )
    else:
        run = Run.from_task(task, args.overrides, num_envs=args.num_envs, validate=False)
    args.task, args.run = run.task, run
    env_cfg, train_cfg = run.env_cfg, run.train_cfg
    if args.max_iterations is not None:
        train_cfg.runner.max_iterations = args.max_iterations
    if args.seed is not None:
        train_cfg.seed = args.seed
        env_cfg.seed = args.seed
    if args.run_name:
        train_cfg.runner.run_name = args.run_name
    if args.log_format is not None:
        train_cfg.runner.log_format = args.log_format
    if args.rank:  # distributed: every rank its own action noise, env randomization and terrain
        train_cfg.seed += args.rank
        env_cfg.seed += args.rank
        env_cfg.terrain.seed += args.rank
    resolve_condition_grid(env_cfg, train_cfg)
    if run.source in ("run_dir", "checkpoint"):
        _grid_of_the_dataset(args, env_cfg, train_cfg)
        _note_stale_configs(args, env_cfg, train_cfg, run.raw)
    run.check()
    return env_cfg, train_cfg


def preflight(args: argparse.Namespace, env_cfg, train_cfg) -> None:
    """Checks that need the resolved configs: the log root, the memory of a CPU run (`legged_gait.envs.memory`),
    the CAMP dataset and the resumed actor's weights."""
    from legged_gait.algo.camp import check_camp_dataset_file
    from legged_gait.tasks import check_condition_grid_matches

    check_output_dir(args.log_root, "--log_root")
    check_memory(env_cfg, train_cfg, args.device)
    path = train_cfg.algorithm.camp.resolved_dataset_path()
    try:
        check_camp_dataset_file(path)
    except (ValueError, FileNotFoundError) as e:
        raise CLIError(f"algorithm.camp.dataset_path: {e}") from e
    check_condition_grid_matches(env_cfg, train_cfg)
    if args.checkpoint is not None:
        check_actor_weights(args.checkpoint, train_cfg, args.resume, "--resume")


def make_log_dir(log_root: str, task: str, run_name: str) -> Path:
    """A new run directory ``<log_root>/<task>/<date_time>[_<run_name>]``; ``_2``, ``_3``, ... if that exists
    (e.g. two runs started in the same second). Created with ``exist_ok=False``: never shared by two processes."""
    return new_run_dir(Path(log_root) / task, run_name)


def main(argv: list[str] | None = None) -> Path | None:
    """Train; returns the run directory (None on the ranks > 0 of a distributed run, which write nothing).

    Bad input exits with code 2 before anything is created; Ctrl-C / SIGTERM save a checkpoint and exit with
    130 / 143 (``SystemExit``). Console scripts call :func:`cli` (exit status 0 on success).
    """
    args = parse_args(argv)
    try:
        env_cfg, train_cfg = resolve_configs(args)
        preflight(args, env_cfg, train_cfg)
    except (ConfigError, CLIError) as e:
        print(f"configuration error: {e}", file=sys.stderr)
        raise SystemExit(2) from e

    for note in args.notes:
        print(f"[train] {note}", file=sys.stderr)
    args.checkpoint = None  # loaded again by the runner, onto the device
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        # started with `&` by a non-interactive shell: SIGINT arrives ignored; `kill -INT` must still stop the run
        signal.signal(signal.SIGINT, signal.default_int_handler)
    quiet_warp()
    from legged_gait.algo.runner import GaitRunner, Terminated, interrupt_reason, remove_stale_tmp

    if args.resume is not None and args.rank == 0:
        # a run killed (SIGKILL, OOM) while saving leaves <name>.pt.<pid>.tmp; the resumed run writes elsewhere
        resumed_dir = Path(args.resume).parent
        removed = remove_stale_tmp(resumed_dir)
        if removed:
            names = ", ".join(sorted(Path(p).name for p in removed))
            print(
                f"[train] removed {len(removed)} stale temporary checkpoint file(s) of an interrupted save in "
                f"{resumed_dir}: {names}",
                file=sys.stderr,
            )
    run = args.run
    seed_everything(train_cfg.seed)
    log_dir = None
    if args.rank == 0:  # the configs written are rank 0's (seeds without offset)
        log_dir = make_log_dir(args.log_root, args.task, train_cfg.runner.run_name)
        run.write(log_dir)
    tag = f"[train rank {args.rank}/{args.world_size}]" if args.distributed else "[train]"
    where = f"logging to {log_dir}" if log_dir is not None else "rank 0 logs"
    print(f"{tag} task {args.task}, {env_cfg.num_envs} envs on {args.device}; {where}", flush=True)

    started = False
    try:
        try:
            t0 = time.time()
            env = run.make_env(args.device)
            print(f"{tag} env ready in {time.time() - t0:.1f} s (includes kernel compilation)", flush=True)
            runner = GaitRunner(
                env, train_cfg.to_rsl_rl_dict(), log_dir=None if log_dir is None else str(log_dir), device=args.device
            )
            runner.task_name, runner.run_configs = run.task, run.configs()
            if args.resume:
                # distributed: every rank loads the same checkpoint onto its own device
                try:
                    runner.load(args.resume, map_location=args.device if args.distributed else None)
                except (RuntimeError, KeyError, ValueError) as e:
                    first = (str(e).strip().splitlines() or [type(e).__name__])[0]
                    first = first if len(first) <= 160 else first[:157] + "..."
                    raise CLIError(f"--resume: {args.resume} does not fit this run's networks: {first}") from e
                if args.command_grids == "initial":
                    sampler = env.command_sampler
                    sampler.weights.copy_(sampler.initial_weights())
                    print(f"{tag} command grids restarted from the task's initial cells (--command_grids)", flush=True)
                end = runner.current_learning_iteration + train_cfg.runner.max_iterations - 1
                print(
                    f"{tag} resumed from {args.resume} at iteration {runner.current_learning_iteration} "
                    f"({train_cfg.runner.max_iterations} more, up to {end}; total steps so far "
                    f"{runner.logger.tot_timesteps})",
                    flush=True,
                )
        except BaseException as e:
            _remove_unstarted(log_dir)
            if isinstance(e, CLIError):
                print(f"configuration error: {e}".splitlines()[0], file=sys.stderr)
                raise SystemExit(2) from e
            raise
        started = True
        runner.learn(train_cfg.runner.max_iterations, init_at_random_ep_len=not args.resume)
        if runner.last_checkpoint is not None:
            print(f"{tag} done; final checkpoint: {runner.last_checkpoint}", flush=True)
    except KeyboardInterrupt as e:
        if not started:  # nothing to save yet; the run directory was removed
            print(f"{tag} interrupted before training started", file=sys.stderr)
            raise SystemExit(130) from e
        code = 143 if isinstance(e, Terminated) else 130
        saved = runner.last_interrupt_checkpoint
        print(
            f"{tag} interrupted ({interrupt_reason(e)}); "
            + (f"resume with --resume {saved}" if saved else "no checkpoint saved"),
            file=sys.stderr,
        )
        raise SystemExit(code) from e
    finally:
        if args.distributed and torch.distributed.is_initialized():
            torch.distributed.destroy_process_group()
    return log_dir


def _remove_unstarted(log_dir: Path | None) -> None:
    """Remove a run directory whose training never started (env, runner or checkpoint load failed)."""
    if log_dir is not None and log_dir.is_dir() and not list(log_dir.glob("*.pt")):
        shutil.rmtree(log_dir, ignore_errors=True)
        print(f"[train] removed the unstarted run directory {log_dir}", file=sys.stderr)


def cli(argv: list[str] | None = None) -> int:
    """Console-script entry point (``legged-gait-train``): exit status 0 on success."""
    main(argv)
    return 0


if __name__ == "__main__":
    sys.exit(cli())
