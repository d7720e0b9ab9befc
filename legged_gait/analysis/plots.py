"""Figures (matplotlib, Agg backend, PNG): t-SNE of latents, heatmaps, gait diagrams, velocity tracking."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

LEG_LABELS = ("FL", "FR", "RL", "RR")


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path


def plot_embedding(
    points: np.ndarray,
    labels: Sequence[str] | np.ndarray,
    families: Sequence[str] | np.ndarray,
    path: str | Path,
    title: str = "t-SNE of the gait-skill latents z_t",
) -> Path:
    """Scatter of a 2-D embedding ``points (N, 2)``: one colour per family, one marker per label within it.

    ``labels (N,)``: the skill of each point (e.g. ``"Trotting 2Hz"``); ``families (N,)``: its group (``"Trotting"``).
    """
    points = np.asarray(points)
    label_arr = np.asarray(labels)
    family_arr = np.asarray(families)
    fams = list(dict.fromkeys(family_arr.tolist()))
    cmap = plt.get_cmap("tab10")
    markers = ["o", "s", "^", "D", "v", "P", "X"]
    fig, ax = plt.subplots(figsize=(7.5, 6))
    for fi, fam in enumerate(fams):
        fam_labels = list(dict.fromkeys(label_arr[family_arr == fam].tolist()))
        for li, lab in enumerate(fam_labels):
            m = label_arr == lab
            ax.scatter(
                points[m, 0], points[m, 1], s=10, color=cmap(fi % 10), marker=markers[li % len(markers)], label=lab
            )
    ax.set_title(title)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.legend(fontsize=7, markerscale=1.5, loc="center left", bbox_to_anchor=(1.01, 0.5))
    return _save(fig, path)


def plot_heatmap(
    matrix: np.ndarray,
    labels: Sequence[str],
    path: str | Path,
    title: str = "DTW distance between gait skills in the latent space",
    cbar_label: str = "DTW distance",
    annotate: bool = True,
) -> Path:
    """Square heatmap ``matrix (K, K)``, darker = smaller (closer)."""
    matrix = np.asarray(matrix, dtype=np.float64)
    k = len(labels)
    size = max(5.0, 0.45 * k + 2.0)
    fig, ax = plt.subplots(figsize=(size + 1.0, size))
    im = ax.imshow(matrix, cmap="viridis")
    ax.set_xticks(range(k), labels, rotation=90, fontsize=7)
    ax.set_yticks(range(k), labels, fontsize=7)
    if annotate and k <= 24:
        hi = np.nanmax(matrix) if np.isfinite(matrix).any() else 1.0
        for i in range(k):
            for j in range(k):
                v = matrix[i, j]
                if np.isfinite(v):
                    color = "white" if v < 0.5 * hi else "black"
                    ax.text(
                        j, i, f"{v:.0f}" if hi >= 100 else f"{v:.1f}", ha="center", va="center", fontsize=5, color=color
                    )
    fig.colorbar(im, ax=ax, label=cbar_label, fraction=0.046, pad=0.04)
    ax.set_title(title)
    return _save(fig, path)


def _segment_marks(ax, segments: Sequence[tuple[float, float, str]]) -> None:
    for t0, _t1, _name in segments:
        ax.axvline(t0, color="0.5", lw=0.8, ls="--")
    for t0, t1, name in segments:
        ax.text(0.5 * (t0 + t1), 1.01, name, transform=ax.get_xaxis_transform(), ha="center", va="bottom", fontsize=8)


def plot_gait_diagram(
    time: np.ndarray,
    contacts: np.ndarray,
    contact_des: np.ndarray | None,
    path: str | Path,
    segments: Sequence[tuple[float, float, str]] = (),
    title: str = "Gait diagram",
) -> Path:
    """Stance bars per foot over time and the commanded contact schedule C_des overlaid.

    ``time (T,)`` [s], ``contacts (T, 4)`` bool (FL, FR, RL, RR), ``contact_des (T, 4)`` in [0, 1] (drawn as a line
    inside each foot's lane); ``segments``: (t_start, t_end, label) of the schedule.
    """
    time = np.asarray(time)
    c = np.asarray(contacts, dtype=bool)
    dt = float(np.median(np.diff(time))) if len(time) > 1 else 0.02
    fig, ax = plt.subplots(figsize=(max(8.0, min(24.0, time[-1] - time[0] + 2.0)), 3.2))
    for leg in range(4):
        y = 3 - leg
        on = c[:, leg]
        edges = np.diff(np.concatenate([[0], on.astype(int), [0]]))
        starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        bars = [(time[s] - dt / 2, (e - s) * dt) for s, e in zip(starts, ends)]
        ax.broken_barh(
            bars, (y - 0.35, 0.7), facecolors="tab:blue", alpha=0.75, label="stance (measured)" if leg == 0 else None
        )
        if contact_des is not None:
            ax.plot(
                time,
                y - 0.35 + 0.7 * np.asarray(contact_des)[:, leg],
                color="tab:red",
                lw=0.9,
                label="C_des (commanded)" if leg == 0 else None,
            )
    ax.set_yticks([3, 2, 1, 0], LEG_LABELS)
    ax.set_xlabel("time [s]")
    ax.set_xlim(time[0] - dt, time[-1] + dt)
    ax.set_ylim(-0.6, 3.6)
    _segment_marks(ax, segments)
    ax.legend(loc="upper right", fontsize=7, bbox_to_anchor=(1.0, -0.18), ncol=2)
    ax.set_title(title, pad=16)
    return _save(fig, path)


def plot_velocity_tracking(
    time: np.ndarray,
    measured: np.ndarray,
    commanded: np.ndarray,
    path: str | Path,
    segments: Sequence[tuple[float, float, str]] = (),
    title: str = "Velocity tracking (base frame)",
) -> Path:
    """v_x, v_y [m/s] and omega_z [rad/s] measured vs commanded: ``measured``, ``commanded`` (T, 3)."""
    time = np.asarray(time)
    names = ("v_x [m/s]", "v_y [m/s]", "omega_z [rad/s]")
    fig, axes = plt.subplots(3, 1, figsize=(max(8.0, min(24.0, time[-1] - time[0] + 2.0)), 6.5), sharex=True)
    for i, ax in enumerate(axes):
        ax.plot(time, np.asarray(measured)[:, i], lw=1.0, label="measured")
        ax.plot(time, np.asarray(commanded)[:, i], lw=1.2, ls="--", color="k", label="command", drawstyle="steps-pre")
        ax.set_ylabel(names[i])
        ax.grid(alpha=0.3)
        for t0, _t1, _ in segments:
            ax.axvline(t0, color="0.6", lw=0.8, ls=":")
    _segment_marks(axes[0], segments)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title, y=1.0)
    return _save(fig, path)
