"""Generate the CAMP motion dataset by trajectory optimization (paper Table "Motion dataset of CAMP").

For every gait x frequency: solve one periodic cycle (``legged_gait.motion.trajopt``), tile it to 2 s, sample
at 50 Hz, retarget to joint positions/velocities by inverse kinematics, validate, then write the ``.npz``
(``legged_gait.motion.dataset``), a summary table (stdout and ``summary.md``) and one gait-diagram PNG per clip.

Examples::

    python -m legged_gait.scripts.generate_camp_dataset                      # the paper's ten clips
    python -m legged_gait.scripts.generate_camp_dataset --gaits trotting gallop:0.1,0.6,0.5,0.4 --freqs 3 \\
        --speed 0.8 --out /tmp/my_dataset.npz --plots /tmp/my_plots

A gait is a name of the paper's table (walking, trotting, pacing, pronking, bounding) or
``NAME:phi_2,phi_3,phi_4,phi_stance``.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from legged_gait.motion.dataset import (
    CAMP_FREQS,
    CAMP_GAITS,
    JOINT_POS,
    JOINT_VEL,
    clip_times,
    make_clip,
    save_camp_dataset,
    stack_clips,
    stance_mask,
)
from legged_gait.motion.kinematics import forward_kinematics, joint_limit_margin, static_joint_torques
from legged_gait.motion.trajopt import TOConfig, solve_gait
from legged_gait.robots.go1 import CAMP_DATASET, FOOT_RADIUS, LEG_NAMES, REPO_ROOT, TORQUE_LIMITS, VELOCITY_LIMIT

DOCS_MOTION = REPO_ROOT / "docs" / "motion"
VELOCITY_LIMITS = np.array([VELOCITY_LIMIT[j] for j in ("hip", "thigh", "calf")] * 4)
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


def parse_gait(text: str) -> tuple[str, tuple[float, float, float, float]]:
    """``NAME`` of :data:`CAMP_GAITS` or ``NAME:phi_2,phi_3,phi_4,phi_stance`` -> (name, offsets + stance)."""
    if ":" not in text:
        if text not in CAMP_GAITS:
            known = ", ".join(CAMP_GAITS)
            raise argparse.ArgumentTypeError(f"unknown gait {text!r}; known: {known} or NAME:p2,p3,p4,ps")
        return text, CAMP_GAITS[text]
    name, values = text.split(":", 1)
    numbers = tuple(float(v) for v in values.split(","))
    if len(numbers) != 4 or not all(0.0 <= v < 1.0 for v in numbers[:3]) or not 0.0 < numbers[3] < 1.0:
        raise argparse.ArgumentTypeError(f"{text!r}: need 4 values phi_2,phi_3,phi_4 in [0, 1), phi_stance in (0, 1)")
    return name, numbers


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """Command-line options (see the module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument(
        "--gaits",
        nargs="+",
        type=parse_gait,
        default=[(g, CAMP_GAITS[g]) for g in CAMP_GAITS],
        help="table names or NAME:phi_2,phi_3,phi_4,phi_stance (default: the paper's five gaits)",
    )
    parser.add_argument("--freqs", nargs="+", type=float, default=list(CAMP_FREQS), help="step frequencies, Hz")
    parser.add_argument("--speed", type=float, default=0.5, help="commanded average forward speed, m/s")
    parser.add_argument("--swing-height", type=float, default=TOConfig.swing_height, help="swing apex, m")
    parser.add_argument("--base-height", type=float, default=TOConfig.base_height, help="target trunk height, m")
    parser.add_argument("--seed", type=int, default=0, help="seed of the initial-guess perturbation")
    parser.add_argument("--out", type=Path, default=CAMP_DATASET, help="output .npz")
    parser.add_argument("--plots", type=Path, default=DOCS_MOTION, help="folder for gait diagrams and summary.md")
    return parser.parse_args(argv)


def display_path(path: Path) -> str:
    """``path`` relative to the repository root when inside it, else absolute."""
    path = path.resolve()
    return str(path.relative_to(REPO_ROOT)) if path.is_relative_to(REPO_ROOT) else str(path)


def clip_metrics(solution, clip: dict) -> dict:
    """Summary row of one clip: solver figures, IK residual, joint-limit margin, velocity/torque use, peak GRF."""
    q = clip["states"][:, JOINT_POS]
    tau = static_joint_torques(q, clip["base_quat"], clip["grf"])
    return {
        "gait": clip["name"],
        "f [Hz]": float(clip["gait_params"][4]),
        "status": solution.status,
        "iter": solution.iterations,
        "cost": solution.cost,
        "max viol.": solution.max_violation,
        "IK err [mm]": 1e3 * float(clip["ik_error"].max()),
        "limit margin [rad]": float(joint_limit_margin(q).min()),
        "max qd/limit": float(np.max(np.abs(clip["states"][:, JOINT_VEL]) / VELOCITY_LIMITS)),
        "max tau/limit": float(np.max(np.abs(tau) / TORQUE_LIMITS)),
        "max GRF [N]": float(np.linalg.norm(clip["grf"], axis=-1).max()),
        "solve [s]": solution.solve_time,
    }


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
    ax_bar.set_title(
        f"{clip['name']}  f = {gp[4]:g} Hz  offsets ({gp[0]:g}, {gp[1]:g}, {gp[2]:g})  stance {gp[3]:g}  "
        f"v = {clip['speed']:g} m/s   (blue: FK foot height < {1e3 * CONTACT_HEIGHT:g} mm, grey: schedule)",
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


def main(argv: list[str] | None = None) -> int:
    """Generate, validate and write the dataset, the summary and the gait diagrams; returns the exit code."""
    args = parse_args(argv)
    config = replace(TOConfig(), swing_height=args.swing_height, base_height=args.base_height)
    times = clip_times()
    clips, rows = [], []
    for name, table_params in args.gaits:
        for freq in args.freqs:
            params = np.array([*table_params, freq])
            solution = solve_gait(params, args.speed, config, seed=args.seed)
            clip = make_clip(name, params, args.speed, solution.sample(times))
            clips.append(clip)
            rows.append(clip_metrics(solution, clip))
            print(f"solved {name} {freq:g} Hz: {solution.status} in {solution.solve_time:.2f} s", file=sys.stderr)
    data = stack_clips(clips)
    save_camp_dataset(args.out, data)
    for clip in clips:
        plot_gait_diagram(clip, int(data["fps"]), args.plots / f"{clip['name']}_{clip['gait_params'][4]:g}hz.png")
    table = format_table(rows, with_time=True)
    print(table)
    command = " ".join(["python -m legged_gait.scripts.generate_camp_dataset", *(argv or sys.argv[1:])]).strip()
    summary = [
        "# CAMP dataset: trajectory-optimization summary",
        "",
        f"Generated by `{command}` -> `{display_path(args.out)}`"
        f" ({len(clips)} clips x {data['states'].shape[1]} frames at {int(data['fps'])} Hz, speed {args.speed:g} m/s,"
        f" seed {args.seed}).",
        "",
        format_table(rows, with_time=False),
        "",
        "Columns: IPOPT status and iterations; cost = optimal objective; max viol. = largest constraint violation"
        " (dynamics defects, friction, reach, periodicity); IK err = largest FK(IK) foot residual over all frames;"
        " limit margin = smallest distance of a joint to its limit; qd/limit and tau/limit = largest joint speed and"
        " quasi-static torque (-J^T f through massless legs) relative to the Go1 limits; GRF = largest foot force.",
        "",
        "Gait diagrams: " + ", ".join(f"`{c['name']}_{c['gait_params'][4]:g}hz.png`" for c in clips) + ".",
        "",
    ]
    args.plots.mkdir(parents=True, exist_ok=True)
    (args.plots / "summary.md").write_text("\n".join(summary))
    failed = [f"{r['gait']} {r['f [Hz]']:g} Hz" for r in rows if r["status"] != "Solve_Succeeded"]
    if failed:
        print(f"not converged: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
