"""Curves of two or more training arms on the same axes, and a table of where each arm ended (an A/B of settings).

    python -m legged_gait.scripts.compare_runs old=logs/go1_gaits_flat/<run A> new=logs/go1_gaits_flat/<run B> \\
        --out docs/results/cpu_gaits/speed --steps 504:604

Each arm is ``LABEL=RUN[,RUN...]``: run directories (TensorBoard events) or ``scalars.csv`` files of
``export_scalars.py``, concatenated in order. ``--steps A:B`` keeps iterations A <= it < B of every arm (the arms of
an A/B resume the same checkpoint, so they share the iteration axis). Writes ``compare.png`` (one panel per tag, the
arms overlaid; a tag an arm did not log is left out of its panel) and ``compare.md``: per arm and tag the mean over
the window's last ``--tail`` iterations, and the median seconds per iteration (collection + learning) with the wall
time the window took.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from legged_gait.analysis.scalars import check_runs, compare_table, load_arm, plot_arms
from legged_gait.utils.cli import CLIError, fail

DEFAULT_TAGS = (
    "Train/mean_reward",
    "Train/mean_episode_length",
    "Gait_LinVelError/trot",
    "Gait_LinVelError/adaptive",
    "Gait_Contact/trot",
    "CAMP/style_reward",
    "CAMP/disc_accuracy",
    "Loss/estimator",
    "Perf/learning_time",
)


def parse_arm(text: str) -> tuple[str, list[Path]]:
    label, sep, runs = text.partition("=")
    if not sep or not label or not runs:
        raise CLIError(f"arm {text!r}: give LABEL=RUN[,RUN...] (e.g. old=logs/go1_gaits_flat/<run>)")
    return label, [Path(r) for r in runs.split(",")]


def parse_steps(text: str | None) -> tuple[int, int]:
    if text is None:
        return 0, 2**62
    lo, sep, hi = text.partition(":")
    try:
        return int(lo or 0), int(hi) if hi else 2**62
    except ValueError:
        raise CLIError(f"--steps {text!r}: give A:B (iterations A <= it < B; either side may be empty)") from None


def main(argv: list[str] | None = None) -> Path:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("arms", nargs="+", help="LABEL=RUN[,RUN...] (at least two)")
    p.add_argument("--out", required=True)
    p.add_argument("--steps", default=None, help="A:B, iterations A <= it < B")
    p.add_argument("--tail", type=int, default=20, help="iterations the table averages at the window's end")
    p.add_argument("--tags", nargs="*", default=list(DEFAULT_TAGS))
    args = p.parse_args(argv)
    try:
        arms_in = dict(parse_arm(a) for a in args.arms)
        if len(arms_in) < 2:
            raise CLIError("give at least two arms (LABEL=RUN ...) with different labels")
        if args.tail < 1:
            raise CLIError(f"--tail {args.tail}: give at least 1")
        steps = parse_steps(args.steps)
        for runs in arms_in.values():
            check_runs(runs)
    except CLIError as e:
        fail("compare_runs", e)
    arms = {label: load_arm(runs, steps) for label, runs in arms_in.items()}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    tags = tuple(args.tags)
    (out / "compare.md").write_text(compare_table(arms, tags, args.tail))
    plot_arms(arms, tags, out / "compare.png")
    print((out / "compare.md").read_text(), end="")
    print(f"wrote {out / 'compare.md'} and {out / 'compare.png'}")
    return out


if __name__ == "__main__":
    main()
