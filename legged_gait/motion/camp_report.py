"""Reports of the CAMP dataset pipeline (`camp_pipeline.py`): the summary tables, gait diagrams and the coverage
plot, which the tracked dataset's report (`tracking_report.py`) draws too (`plot_condition_grid`; matplotlib is
imported where a plot is drawn)."""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np

from legged_gait.motion.dataset import JOINT_POS, PAPER_HEIGHT, stance_mask
from legged_gait.motion.kinematics import forward_kinematics
from legged_gait.robots.go1 import FOOT_RADIUS, LEG_NAMES, REPO_ROOT

CONTACT_HEIGHT = 0.005  # m above the stance height: the gait diagram counts a foot as in contact below this

COLUMNS = (
    ("gait", "{}"),
    ("f [Hz]", "{:.1f}"),
    ("status", "{}"),
    ("iter", "{}"),
    ("cost", "{:.4f}"),
    ("max viol.", "{:.1e}"),
    ("IK err [mm]", "{:.1e}"),
    ("limit margin [rad]", "{:.3f}"),
    ("max qd/limit", "{:.2f}"),
    ("max tau/limit", "{:.2f}"),
    ("max GRF [N]", "{:.0f}"),
)


def display_path(path: Path) -> str:
    """``path`` relative to the repository root when inside it, else absolute."""
    path = path.resolve()
    return str(path.relative_to(REPO_ROOT)) if path.is_relative_to(REPO_ROOT) else str(path)


def format_table(rows: list[dict], with_time: bool) -> str:
    """Markdown table of :func:`clip_metrics` rows; solve time (machine dependent) only if ``with_time``."""
    columns = list(COLUMNS) + ([("solve [s]", "{:.2f}")] if with_time else [])
    lines = ["| " + " | ".join(c for c, _ in columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(fmt.format(row[c]) for c, fmt in columns) + " |" for row in rows]
    return "\n".join(lines)


def plot_gait_diagram(clip: dict, fps: int, path: Path) -> None:
    """Gait diagram PNG of one clip: per foot, contact bars from FK of the joint positions (foot height below
    ``CONTACT_HEIGHT``) over the scheduled stance (light), and the foot heights over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    times = np.arange(clip["states"].shape[0]) / fps
    feet = forward_kinematics(clip["base_pos"], clip["base_quat"], clip["states"][:, JOINT_POS])
    height = feet[..., 2] - FOOT_RADIUS
    contact = height < CONTACT_HEIGHT
    scheduled = stance_mask(times, clip["gait_params"])
    fig, (ax_bar, ax_h) = plt.subplots(2, 1, figsize=(8, 4.5), sharex=True, gridspec_kw={"height_ratios": [1.2, 1]})
    for row, leg in enumerate(LEG_NAMES):
        y = len(LEG_NAMES) - 1 - row
        for mask, style in ((scheduled, {"color": "0.85"}), (contact, {"color": "tab:blue"})):
            on = np.flatnonzero(mask[:, row])
            runs = np.split(on, np.flatnonzero(np.diff(on) > 1) + 1) if on.size else []
            bars = [(times[r[0]] - 0.5 / fps, len(r) / fps) for r in runs]
            height_frac = 0.8 if style["color"] == "0.85" else 0.5
            ax_bar.broken_barh(bars, (y - height_frac / 2, height_frac), **style)
        ax_h.plot(times, 100 * height[:, row], label=leg)
    ax_bar.set_yticks(range(len(LEG_NAMES)), LEG_NAMES[::-1])
    gp = clip["gait_params"]
    cmd = clip.get("command", (clip["speed"], 0.0, 0.0))
    height = clip.get("base_height", PAPER_HEIGHT)
    ax_bar.set_title(
        f"{clip['name']}  f = {gp[4]:g} Hz  offsets ({gp[0]:g}, {gp[1]:g}, {gp[2]:g})  stance {gp[3]:g}"
        f"\ncommand (v_x, v_y, w_z) = ({cmd[0]:.2f} m/s, {cmd[1]:.2f} m/s, {cmd[2]:.2f} rad/s), trunk {height:.2f} m"
        f"   (blue: FK foot height < {1e3 * CONTACT_HEIGHT:g} mm, grey: schedule)",
        fontsize=9,
    )
    ax_h.set_ylabel("foot height [cm]")
    ax_h.set_xlabel("time [s]")
    ax_h.legend(ncol=4, fontsize=8, loc="upper right")
    ax_h.set_xlim(times[0] - 0.5 / fps, times[-1] + 0.5 / fps)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80, metadata={"Software": None})
    plt.close(fig)


CONDITION_COLUMNS = (
    "gait",
    "f [Hz]",
    "stance",
    "clips",
    "v_x [m/s]",
    "max abs v_y",
    "max abs w_z",
    "heights [m]",
    "max qd/limit",
    "max tau/limit",
    "min margin [rad]",
    "rejected",
)


def condition_table(conditions: list[dict]) -> str:
    """Markdown table, one row per grid condition."""
    lines = ["| " + " | ".join(CONDITION_COLUMNS) + " |", "|" + "---|" * len(CONDITION_COLUMNS)]
    for c in conditions:
        rows = c["rows"]
        if rows:
            vx = [r["vx"] for r in rows]
            heights = sorted({round(r["height"], 2) for r in rows})
            cells = [
                f"{len(rows)}",
                f"{min(vx):+.2f} .. {max(vx):+.2f}",
                f"{max(abs(r['vy']) for r in rows):.2f}",
                f"{max(abs(r['wz']) for r in rows):.2f}",
                ", ".join(f"{h:g}" for h in heights),
                f"{max(r['max qd/limit'] for r in rows):.2f}",
                f"{max(r['max tau/limit'] for r in rows):.2f}",
                f"{min(r['limit margin [rad]'] for r in rows):.2f}",
            ]
        else:
            cells = ["0", "-", "-", "-", "-", "-", "-", "-"]
        rejected = "; ".join(f"{role}: {problems[0]}" for role, _, problems in c["rejected"]) or "-"
        lines.append(f"| {c['name']} | {c['freq']:g} | {c['stance']:g} | " + " | ".join(cells) + f" | {rejected} |")
    return "\n".join(lines)


class GridPoint(NamedTuple):
    """One condition of a coverage plot: its gait (panel), (phi_stance, f), the colour value (None: drawn as a
    red x) and the text written on the marker."""

    gait: str
    stance: float
    freq: float
    value: float | None
    label: str


def plot_condition_grid(
    points: list[GridPoint],
    path: Path,
    *,
    vmax: float,
    colorbar_label: str,
    marker_size: float,
    fontsize: float | None = None,
) -> None:
    """The coverage plot (``grid_coverage.png``) of both dataset stages: one panel per gait (in order of
    appearance), a marker per (phi_stance, f) condition coloured by its value in [0, ``vmax``] and labelled, a red
    x where the condition has no value."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(dict.fromkeys(p.gait for p in points))
    fig, axes = plt.subplots(1, len(names), figsize=(3.2 * len(names), 3.2), sharey=True, squeeze=False)
    for ax, name in zip(axes[0], names):
        for p in (p for p in points if p.gait == name):
            if p.value is not None:
                sc = ax.scatter(p.stance, p.freq, c=[p.value], vmin=0, vmax=vmax, s=marker_size, cmap="viridis")
                ax.annotate(p.label, (p.stance, p.freq), ha="center", va="center", color="w", fontsize=fontsize)
            else:
                ax.scatter(p.stance, p.freq, marker="x", color="tab:red", s=80)
        ax.set_title(name)
        ax.set_xlabel("phi_stance")
        ax.set_xlim(0.18, 0.82)
        ax.set_ylim(0.5, 4.5)
    axes[0][0].set_ylabel("f [Hz]")
    if any(p.value is not None for p in points):
        fig.colorbar(sc, ax=axes[0].tolist(), label=colorbar_label, shrink=0.8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80, bbox_inches="tight", metadata={"Software": None})
    plt.close(fig)


def plot_coverage(conditions: list[dict], path: Path) -> None:
    """The optimization's coverage plot: the grid conditions (phi_stance, f) per gait, coloured by the fastest
    forward speed found, annotated with the number of clips (x: no clip)."""
    vmax_all = max([max([r["vx"] for r in c["rows"]], default=0.0) for c in conditions] + [0.1])
    points = [
        GridPoint(
            c["name"],
            c["stance"],
            c["freq"],
            max(r["vx"] for r in c["rows"]) if c["rows"] else None,
            str(len(c["rows"])),
        )
        for c in conditions
    ]
    plot_condition_grid(points, path, vmax=vmax_all, colorbar_label="fastest forward v_x [m/s]", marker_size=260)
