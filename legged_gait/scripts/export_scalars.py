"""Export TensorBoard scalars of one or more runs to CSV and PNG curves.

    python legged_gait/scripts/export_scalars.py logs/go1_gaits/<run> [more runs] --out docs/results/training

Writes ``scalars.csv`` (columns: run, tag, step, wall_time, value) and ``curves.png`` with the tags a
person checks first (tracking rewards, style reward, D accuracy, contact reward, estimator loss,
terrain level, command range); runs given in order are concatenated (resumed training). A run directory without
TensorBoard events is an error (one line, exit code 2) and nothing is written; ``curves.png`` is written only if
one of the ``--tags`` was logged, and the final line says what was written.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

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


def read_scalars(run_dir: str | Path) -> dict[str, list[tuple[int, float, float]]]:
    """{tag: [(step, wall_time, value), ...]} from the TensorBoard event files of ``run_dir``. Tags of runs logged
    before the CAMP statistics left ``Loss/`` (``Loss/style_reward``, ``Loss/disc_accuracy``, ...) are read as
    today's (``CAMP/...``, `legged_gait.algo.train_log.LEGACY_TAGS`), so old and new pieces of a run join."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from legged_gait.algo.train_log import LEGACY_TAGS

    acc = EventAccumulator(str(run_dir), size_guidance={"scalars": 0})
    acc.Reload()
    return {
        LEGACY_TAGS.get(tag, tag): [(e.step, e.wall_time, e.value) for e in acc.Scalars(tag)]
        for tag in acc.Tags()["scalars"]
    }


def write_csv(runs: list[Path], out: Path) -> dict[str, list[tuple[int, float, float]]]:
    merged: dict[str, list[tuple[int, float, float]]] = {}
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "scalars.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["run", "tag", "step", "wall_time", "value"])
        for run in runs:
            for tag, rows in read_scalars(run).items():
                merged.setdefault(tag, []).extend(rows)
                for step, wall, value in rows:
                    w.writerow([run.name, tag, step, f"{wall:.3f}", f"{value:.6g}"])
    for rows in merged.values():
        rows.sort()
    return merged


def check_runs(runs: list[Path]) -> None:
    """Every run is a directory with TensorBoard event files, else :class:`CLIError` naming it."""
    for run in runs:
        if not run.is_dir():
            raise CLIError(f"{run}: not a directory (give run directories, e.g. logs/go1_gaits/<run>)")
        if not list(run.glob("events.out.tfevents.*")):
            raise CLIError(f"{run}: no TensorBoard event files (events.out.tfevents.*) in this directory")


def plot(merged: dict[str, list[tuple[int, float, float]]], tags: tuple[str, ...], path: Path) -> bool:
    """Write the curves of ``tags`` that were logged; False (nothing written) if none was."""
    tags = tuple(t for t in tags if t in merged)
    if not tags:
        return False
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = 3
    rows = (len(tags) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.8 * rows), squeeze=False)
    for ax, tag in zip(axes.flat, tags):
        steps = [r[0] for r in merged[tag]]
        values = [r[2] for r in merged[tag]]
        ax.plot(steps, values, lw=1.2)
        ax.set_title(tag, fontsize=9)
        ax.set_xlabel("iteration", fontsize=8)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(tags) :]:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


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
    if plot(merged, tuple(args.tags), out / "curves.png"):
        print(f"wrote {out / 'scalars.csv'} and {out / 'curves.png'} ({len(merged)} tags)")
    else:
        print(f"wrote {out / 'scalars.csv'} ({len(merged)} tags); no curves.png: none of --tags was logged")
        print(f"export_scalars: none of the tags {list(args.tags)} is in the runs", file=sys.stderr)
    return out


if __name__ == "__main__":
    main()
