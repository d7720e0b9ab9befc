"""Evaluate a checkpoint: the paper's agile / robust ablation tests and a gait-fidelity test.

    python legged_gait/scripts/evaluate.py --checkpoint logs/go1_gaits/<run>/model_5000.pt
    python legged_gait/scripts/evaluate.py --checkpoint C.pt --hrl_checkpoint H.pt --out eval/   # + Adaptive(H)
    python legged_gait/scripts/evaluate.py --checkpoint C.pt --device cpu --quick                # CPU smoke run

Writes ``ablation.md`` / ``ablation.csv`` (the paper's table layout), ``ablation_long.csv`` (numbers per cell),
``fidelity.md`` / ``fidelity.csv`` and ``results.json`` to ``--out`` (default: a new folder per run,
``logs/evaluate/<date_time>/`` under the working directory; never the checkpoint's folder); the last line on stderr
lists them. Every condition
(terrain x parameter) is one batched env holding all its runs x seeds x gaits [x speeds]; domain randomization,
pushes, external forces and observation noise are off (see ``legged_gait.analysis.protocol``).
``--quick``: 1 run, 2 seeds, sub-second agile and fidelity rollouts and a 0.8 m / 3 s robust test (feasible at its
0.4 m/s); every row and column is still produced, the tables are titled "Quick evaluation" and ``results.json`` has
``"quick": true``.
stdout holds the result tables; progress and library messages go to stderr. Bad input (device, checkpoints, the
run's YAML files, sizes: runs and seeds 1-100, rollouts up to an hour, a largest condition that fits in the memory;
an ``--out`` that cannot be written) is one line on stderr and exit code 2, before anything is written. Ctrl-C,
``kill -INT`` (also of a job started with ``&``) and SIGTERM write the conditions finished so far (the rest of the
table reads N/A, ``results.json`` has ``"interrupted"``) and exit with 130 / 143.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

from legged_gait.algo.policy_io import check_actor_weights
from legged_gait.analysis.conditions import MAX_RUNS
from legged_gait.utils.cli import (
    EXIT_SIGINT,
    EXIT_SIGTERM,
    CLIError,
    check_checkpoint,
    check_device,
    check_output_dir,
    ended_with,
    fail,
    interrupt_exit_code,
    interrupt_reason,
    interruptible,
    new_run_dir,
    quiet_warp,
    stdout_to_stderr,
)
from legged_gait.utils.config import ConfigError, check_config

TESTS = ("agile", "robust", "fidelity")
DEFAULT_ROOT = "logs/evaluate"
"""Without ``--out``: a new folder ``<date_time>`` here per run, relative to the working directory (not the
checkpoint's folder, which may be a shipped policy's)."""


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--checkpoint", required=True, help="the concurrent-framework checkpoint (Adaptive(C), gaits)")
    p.add_argument("--hrl_checkpoint", default=None, help="HRL-ablation checkpoint: adds the Adaptive(H) column")
    p.add_argument("--device", default=None, help="cpu or cuda[:N] (default: cuda:0 if available)")
    p.add_argument("--out", default=None, help=f"output directory (default: a new {DEFAULT_ROOT}/<date_time>/)")
    p.add_argument("--runs", type=int, default=None, help="runs per seed, 1-100 (default 5; --quick 1)")
    p.add_argument("--seeds", type=int, default=None, help="seeds of the agile test, 1-100 (default 5; --quick 2)")
    p.add_argument("--seed", type=int, default=0, help="base seed of the env generator and the rough track")
    p.add_argument("--duration_s", type=float, default=None, help="agile run length [s] (default 10)")
    p.add_argument("--transient_s", type=float, default=None, help="agile start-up skipped by the RMSE [s] (2)")
    p.add_argument("--robust_duration_s", type=float, default=None, help="time limit of the robust test [s] (20)")
    p.add_argument("--fidelity_duration_s", type=float, default=None, help="gait-fidelity run length [s] (5)")
    p.add_argument("--tests", nargs="+", choices=TESTS, default=list(TESTS))
    p.add_argument("--quick", action="store_true", help="CPU smoke sizes (explicit flags still win)")
    return p.parse_args(argv)


def settings_from_args(args: argparse.Namespace):
    from legged_gait.analysis.conditions import EvalSettings

    s = EvalSettings.quick() if args.quick else EvalSettings()
    changes = {
        "runs": args.runs,
        "seeds": args.seeds,
        "agile_duration_s": args.duration_s,
        "agile_transient_s": args.transient_s,
        "robust_duration_s": args.robust_duration_s,
        "fidelity_duration_s": args.fidelity_duration_s,
    }
    s = replace(s, seed=args.seed, **{k: v for k, v in changes.items() if v is not None})
    for flag, value in (("--runs", s.runs), ("--seeds", s.seeds)):
        if not 1 <= value <= MAX_RUNS:
            raise CLIError(f"{flag}: {value} is not allowed; must be in [1, {MAX_RUNS}]")
    flags = {v: f"--{k}" for k, v in {**changes_flags()}.items()}
    try:
        check_config(s)  # finite numbers, durations > 0, a robust test that can succeed
    except ConfigError as e:
        field = str(e).split(":")[0]
        raise CLIError(f"{flags.get(field, field)}: {str(e).split(': ', 1)[1]}") from e
    return s


def changes_flags() -> dict[str, str]:
    """Command-line flag (without ``--``) -> EvalSettings field."""
    return {
        "runs": "runs",
        "seeds": "seeds",
        "duration_s": "agile_duration_s",
        "transient_s": "agile_transient_s",
        "robust_duration_s": "robust_duration_s",
        "fidelity_duration_s": "fidelity_duration_s",
    }


def check_eval_memory(args: argparse.Namespace, settings, device: str) -> None:
    """Refuse (:class:`CLIError`) sizes whose largest batched env would not fit in the CPU's memory (one env per
    condition holds all its runs x seeds x gaits [x speeds]; `legged_gait.envs.memory`)."""
    from legged_gait.analysis.rollout import eval_env_cfg
    from legged_gait.envs.memory import available_memory, memory_estimate

    if device != "cpu":
        return
    columns = 7 if args.hrl_checkpoint is not None else 6
    worlds = settings.largest_condition(args.tests, columns)
    cfg = eval_env_cfg(args.checkpoint)
    est = memory_estimate(cfg, None, worlds)
    available = available_memory()
    if available is not None and est["total"] > available:
        raise CLIError(
            f"--runs {settings.runs} --seeds {settings.seeds}: the largest condition is {worlds} worlds in one env, "
            f"about {est['total'] / 2**30:.1f} GiB of memory on the CPU ({est['per_env'] / 1e3:.0f} kB per world), "
            f"{available / 2**30:.1f} GiB available; use fewer runs or seeds"
        )


def preflight(args: argparse.Namespace) -> str:
    """Device, both checkpoints (readable, weights fit the run's train.yaml) and the run's env.yaml; the device."""
    from legged_gait.analysis.rollout import eval_run
    from legged_gait.utils.config import check_config

    device = check_device(args.device)
    for flag, path in (("--checkpoint", args.checkpoint), ("--hrl_checkpoint", args.hrl_checkpoint)):
        if path is None:
            continue
        ckpt = check_checkpoint(path, flag)
        run = eval_run(path)  # a malformed env.yaml / train.yaml beside it fails here, naming the file
        check_actor_weights(ckpt, check_config(run.train_cfg), path, flag, run.observation_groups)
    return device


def main(argv: list[str] | None = None) -> dict:
    args = parse_args(argv)
    try:
        device = preflight(args)
        settings = settings_from_args(args)
        check_eval_memory(args, settings, device)
        check_output_dir(
            args.out or DEFAULT_ROOT, "--out" if args.out else f"--out (default {DEFAULT_ROOT}/<date_time>)"
        )
    except (CLIError, ConfigError, ValueError) as e:
        fail("evaluate", e)
    quiet_warp()
    from legged_gait.analysis.protocol import evaluate

    out = Path(args.out) if args.out else new_run_dir(DEFAULT_ROOT)  # never into the checkpoint's (shipped) folder
    t0 = time.time()
    try:
        with interruptible(), stdout_to_stderr():  # Ctrl-C, kill -INT (also of a `&` job), SIGTERM
            results = evaluate(args.checkpoint, out, settings, args.hrl_checkpoint, device, tests=args.tests)
    except KeyboardInterrupt as e:  # before the first test started (loading the actors): nothing measured
        if not args.out and out.is_dir() and not any(out.iterdir()):
            out.rmdir()
        print(f"[evaluate] interrupted ({interrupt_reason(e)}) before any test began; nothing written", file=sys.stderr)
        raise SystemExit(interrupt_exit_code(e)) from e
    if "ablation_md" in results["files"]:
        print(Path(results["files"]["ablation_md"]).read_text())
    if "fidelity_md" in results["files"]:
        print(Path(results["files"]["fidelity_md"]).read_text())
    sys.stdout.flush()
    print(f"[evaluate] done in {time.time() - t0:.1f} s", file=sys.stderr)
    ended_with("evaluate", results["files"].values())
    if results.get("interrupted"):
        raise SystemExit(EXIT_SIGTERM if results["interrupted"] == "SIGTERM" else EXIT_SIGINT)
    return results


if __name__ == "__main__":
    main()
