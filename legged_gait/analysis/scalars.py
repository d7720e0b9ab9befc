"""Training scalars (TensorBoard events or an exported ``scalars.csv``): read, join the pieces of a run, write the
CSV, draw the curves, and compare arms of an A/B (`legged_gait.scripts.export_scalars`, `compare_runs`)."""

from __future__ import annotations

import csv
import statistics
from pathlib import Path

from legged_gait.utils.cli import CLIError

CSV_HEADER = ["run", "tag", "step", "wall_time", "value"]
TIME_TAGS = ("Perf/collection_time", "Perf/learning_time")
Series = dict[str, list[tuple[int, float, float]]]
"""{tag: [(step, wall_time, value), ...]}"""


def read_scalars(run_dir: str | Path) -> Series:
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


def read_run(run: Path) -> list[tuple[str, Series]]:
    """[(run name, {tag: rows})] of a run directory (its events) or of an earlier export's ``scalars.csv`` (the
    runs in it, in file order: pieces whose event files are gone stay in the curves)."""
    if run.is_dir():
        return [(run.name, read_scalars(run))]
    runs: dict[str, Series] = {}
    with open(run, newline="") as f:
        for row in csv.DictReader(f):
            series = runs.setdefault(row["run"], {})
            series.setdefault(row["tag"], []).append((int(row["step"]), float(row["wall_time"]), float(row["value"])))
    return list(runs.items())


def write_csv(runs: list[Path], out: Path) -> Series:
    loaded = [piece for run in runs for piece in read_run(run)]  # all read before scalars.csv is (re)written
    merged: Series = {}
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "scalars.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(CSV_HEADER)
        for name, series in loaded:
            for tag, rows in series.items():
                merged.setdefault(tag, []).extend(rows)
                for step, wall, value in rows:
                    w.writerow([name, tag, step, f"{wall:.3f}", f"{value:.6g}"])
    for rows in merged.values():
        rows.sort()
    return merged


def check_runs(runs: list[Path]) -> None:
    """Every run is a directory with TensorBoard event files or an exported ``scalars.csv``, else
    :class:`CLIError` naming it."""
    for run in runs:
        if run.is_file() and run.suffix == ".csv":
            with open(run, newline="") as f:
                header = next(csv.reader(f), [])
            if header != CSV_HEADER:
                raise CLIError(f"{run}: not a scalars.csv of export_scalars (header run,tag,step,wall_time,value)")
            continue
        if not run.is_dir():
            raise CLIError(
                f"{run}: not a directory (give run directories, e.g. logs/go1_gaits/<run>, or a scalars.csv)"
            )
        if not list(run.glob("events.out.tfevents.*")):
            raise CLIError(f"{run}: no TensorBoard event files (events.out.tfevents.*) in this directory")


def plot_curves(merged: Series, tags: tuple[str, ...], path: Path) -> bool:
    """Write the curves of ``tags`` that were logged; False (nothing written) if none was."""
    return plot_arms({"": merged}, tags, path)


def load_arm(runs: list[Path], steps: tuple[int, int]) -> Series:
    """{tag: [(step, wall, value)]} of the arm's runs joined, sorted by step, inside ``steps``."""
    merged: Series = {}
    for run in runs:
        for _, series in read_run(run):
            for tag, rows in series.items():
                merged.setdefault(tag, []).extend(r for r in rows if steps[0] <= r[0] < steps[1])
    return {tag: sorted(rows) for tag, rows in merged.items() if rows}


def compare_table(arms: dict[str, Series], tags: tuple[str, ...], tail: int) -> str:
    lines = ["| tag | " + " | ".join(arms) + " |", "| --- |" + " --- |" * len(arms)]
    for tag in tags:
        cells = []
        for series in arms.values():
            rows = series.get(tag, [])[-tail:]
            cells.append(f"{statistics.fmean(r[2] for r in rows):.4g}" if rows else "-")
        lines.append(f"| {tag} (mean of the last {tail} its.) | " + " | ".join(cells) + " |")
    its, per_it, wall = [], [], []
    for series in arms.values():
        steps = sorted({r[0] for tag in TIME_TAGS for r in series.get(tag, [])})
        its.append(f"{steps[0]}-{steps[-1]}" if steps else "-")
        by_tag = {t: {r[0]: r[2] for r in series.get(t, [])} for t in TIME_TAGS}
        sums = [sum(by_tag[t].get(step, 0.0) for t in TIME_TAGS) for step in steps]
        per_it.append(f"{statistics.median(sums):.2f}" if sums else "-")
        wall.append(f"{sum(sums) / 60:.1f}" if sums else "-")
    lines.append("| iterations | " + " | ".join(its) + " |")
    lines.append("| s per iteration (collection + learning, median) | " + " | ".join(per_it) + " |")
    lines.append("| minutes of the window (collection + learning) | " + " | ".join(wall) + " |")
    return "\n".join(lines) + "\n"


def plot_arms(arms: dict[str, Series], tags: tuple[str, ...], path: Path) -> bool:
    """One panel per tag that some arm logged, the arms overlaid (a legend unless the only arm is unlabelled);
    False (nothing written) if none of ``tags`` was logged."""
    tags = tuple(t for t in tags if any(t in s for s in arms.values()))
    if not tags:
        return False
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = 3
    rows = (len(tags) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.8 * rows), squeeze=False)
    for ax, tag in zip(axes.flat, tags):
        for label, series in arms.items():
            if tag in series:
                ax.plot([r[0] for r in series[tag]], [r[2] for r in series[tag]], lw=1.1, label=label or None)
        ax.set_title(tag, fontsize=9)
        ax.set_xlabel("iteration", fontsize=8)
        ax.grid(alpha=0.3)
    if any(arms):
        axes.flat[0].legend(fontsize=8)
    for ax in list(axes.flat)[len(tags) :]:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True
