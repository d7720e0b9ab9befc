"""Export TensorBoard scalars of one or more runs to CSV and PNG curves.

    python legged_gait/scripts/export_scalars.py logs/go1_gaits/<run> [more runs] --out docs/results/training

Writes ``scalars.csv`` (columns: run, tag, step, wall_time, value) and ``curves.png`` with the tags a
person checks first (tracking rewards, style reward, D accuracy, contact reward, estimator loss,
terrain level, command range); runs given in order are concatenated (resumed training). A run may also be the
``scalars.csv`` of an earlier export (pieces whose event files are gone keep their curves). A run directory without
TensorBoard events is an error (one line, exit code 2) and nothing is written; ``curves.png`` is written only if
one of the ``--tags`` was logged, and the final line says what was written.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from legged_gait.analysis.scalars import check_runs, plot_curves, write_csv
from legged_gait.utils.cli import CLIError, fail

DEFAULT_TAGS = (
    "Episode_Reward/tracking_lin_vel",
    "Episode_Reward/tracking_ang_vel",
    "CAMP/style_reward",
    "CAMP/disc_accuracy",
    "Episode_Reward/gait_contact",
    "Loss/estimator",
    "Curriculum/terrain_level_mean",
    "Curriculum/trot/max_vx",
    "Train/mean_reward",
    "Train/mean_episode_length",
    "Perf/collection_time",
    "Perf/learning_time",
)


def main(argv: list[str] | None = None) -> Path:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", nargs="+")
    p.add_argument("--out", required=True)
    p.add_argument("--tags", nargs="*", default=list(DEFAULT_TAGS))
    args = p.parse_args(argv)
    out = Path(args.out)
    runs = [Path(r) for r in args.runs]
    try:
        check_runs(runs)
    except CLIError as e:
        fail("export_scalars", e)
    merged = write_csv(runs, out)
    if plot_curves(merged, tuple(args.tags), out / "curves.png"):
        print(f"wrote {out / 'scalars.csv'} and {out / 'curves.png'} ({len(merged)} tags)")
    else:
        print(f"wrote {out / 'scalars.csv'} ({len(merged)} tags); no curves.png: none of --tags was logged")
        print(f"export_scalars: none of the tags {list(args.tags)} is in the runs", file=sys.stderr)
    return out


if __name__ == "__main__":
    main()
