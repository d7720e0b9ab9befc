"""Reports of the tracked CAMP dataset (``legged_gait.scripts.track_camp_dataset``): its ``summary.md`` (the
clips, the tracking figures, the stance pose table, the per-condition and dropped-clip tables) and
``grid_coverage.png`` (the coverage plot of `camp_report`, kept / source clips per condition)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from legged_gait.gaits import ENV_GAIT_NAMES
from legged_gait.motion.camp_report import GridPoint, display_path, plot_condition_grid
from legged_gait.motion.dataset import JOINT_POS, speed_errors, stance_mask
from legged_gait.motion.dataset_fidelity import fidelity_report
from legged_gait.motion.tracking import TrackingCfg
from legged_gait.motion.tracking_dataset import (
    COMPOSED_DROP,
    MIN_PER_CONDITION,
    MIN_PER_PAPER_CONDITION,
    TRACKING_SHORTLIST,
    TRACKING_VARIANTS,
    TrackingRow,
)
from legged_gait.robots.go1 import NOMINAL_JOINT_POS

#: issue 24's two pacing clips, found by their condition (phi_stance, f), command and trunk height (their index
#: in the optimization file moves when the grid gains clips: 346 and 355 of the 777-clip file)
ISSUE24_CLIPS = (
    ("pacing", 0.25, 1.0, (0.162, 0.0, 0.9), 0.25),
    ("pacing", 0.375, 1.0, (-0.112, -0.2987, 0.0), 0.2),
)
ISSUE24_TEXT = "pacing at 1 Hz / 0.25 turning at 0.16 m/s, 0.9 rad/s, and 1 Hz / 0.375 at (-0.11, -0.30) m/s"


def issue24_rows(rows: list[TrackingRow]) -> list[TrackingRow]:
    """The rows (not mirror images) of :data:`ISSUE24_CLIPS`, in that order (those the run tracked)."""
    out = []
    for name, stance, freq, command, height in ISSUE24_CLIPS:
        out += [
            r
            for r in rows
            if not r.mirrored
            and r.name == name
            and np.allclose(r.gait_params[3:5], (stance, freq))
            and np.allclose(r.command, command, atol=1e-3)
            and abs(r.base_height - height) < 1e-3
        ]
    return out


def mean_stance_pose(states: np.ndarray, params: np.ndarray) -> np.ndarray:
    """(12,) mean joint positions over the scheduled stance frames of each leg, clips (C, F, 30), params (C, 5)."""
    frames = states.shape[1]
    total, count = np.zeros(12), np.zeros(12)
    for s, p in zip(states, params):
        stance = np.repeat(stance_mask(np.arange(frames) / 50.0, p), 3, axis=1)  # (F, 12)
        total += (s[:, JOINT_POS] * stance).sum(0)
        count += stance.sum(0)
    return total / np.maximum(count, 1)


def pose_table(source: dict, data: dict) -> list[str]:
    """Markdown lines: mean stance pose of the source and the tracked clips by trunk height, against the nominal."""
    legs = {"front": [0, 3], "rear": [6, 9]}
    lines = [
        "| clips | trunk height [m] | n | front hip / thigh / calf [rad] | rear hip / thigh / calf [rad] |",
        "|---|---|---|---|---|",
    ]

    def row(label, height, sel, d):
        pose = mean_stance_pose(d["states"][sel], d["gait_params"][sel])
        cells = []
        for idx in legs.values():
            hip = np.mean([abs(pose[i]) for i in idx])
            thigh = np.mean([pose[i + 1] for i in idx])
            calf = np.mean([pose[i + 2] for i in idx])
            cells.append(f"{hip:.2f} / {thigh:.2f} / {calf:.2f}")
        lines.append(f"| {label} | {height} | {int(sel.sum())} | " + " | ".join(cells) + " |")

    n = NOMINAL_JOINT_POS
    lines.append(
        f"| `NOMINAL_JOINT_POS` | - | - | {abs(n[0]):.2f} / {n[1]:.2f} / {n[2]:.2f} | "
        f"{abs(n[6]):.2f} / {n[7]:.2f} / {n[8]:.2f} |"
    )
    for height in sorted({round(float(h), 2) for h in data["base_height"]}):
        for label, d in (("trajectory optimization", source), ("tracked (this file)", data)):
            sel = np.abs(d["base_height"] - height) < 1e-3
            if label.startswith("trajectory"):
                sel &= np.isin(np.arange(len(sel)), data["source_clip"])
            row(label, f"{height:g}", sel, d)
    row("tracked, all heights", "all", np.ones(len(data["base_height"]), dtype=bool), data)
    return lines


def tracking_conditions(rows: list[TrackingRow]) -> list[dict]:
    """Per (gait, phi_stance, f): clips in the source, kept (mirror images of ``compose_rows`` included), and the
    dropped clips."""
    out: dict[tuple, dict] = {}
    for r in rows:
        key = (r.name, round(float(r.gait_params[3]), 4), round(float(r.gait_params[4]), 4))
        empty = {"gait": r.name, "stance": key[1], "freq": key[2], "source": 0, "kept": [], "dropped": []}
        c = out.setdefault(key, empty)
        c["source"] += not r.mirrored  # a mirror image is kept, not a source clip
        (c["dropped"] if r.problems else c["kept"]).append(r)
    return list(out.values())


def plot_tracking_coverage(conditions: list[dict], path: Path) -> None:
    """``grid_coverage.png`` of the tracked dataset: one panel per gait, kept / source clips per (phi_stance, f)
    condition of :func:`tracking_conditions` (x: none kept); drawn by `camp_report.plot_condition_grid`."""
    points = [
        GridPoint(
            c["gait"],
            c["stance"],
            c["freq"],
            len(c["kept"]) / max(c["source"], 1) if c["kept"] else None,
            f"{len(c['kept'])}/{c['source']}",
        )
        for c in conditions
    ]
    plot_condition_grid(points, path, vmax=1, colorbar_label="kept / source clips", marker_size=300, fontsize=7)


def _stats(rows: list[TrackingRow], key: str) -> str:
    v = np.array([r.metrics[key] for r in rows], dtype=np.float64)
    return f"{np.median(v):.3f} / {np.percentile(v, 95):.3f} / {v.max():.3f}"


def fidelity_paragraph(data: dict, source: dict) -> str:
    """The summary's line on whether the clips show their gaits (issue 31; the tables: ``fidelity.md``)."""
    report = fidelity_report(data, source)
    figures = {t["target"].split(" (")[0]: t for t in report["targets"]}
    pattern = report["targets"][0]
    roll = figures["base roll-rate std per gait / the optimization clips'"]
    return (
        "Gait fidelity, from the file's own foot forces (stance: vertical force > 1 N; issue 31): share of the clips"
        " with one touch-down per cycle per foot, every phase offset and every foot's duty within 0.1 of the clip's"
        f" gait {pattern['figure']} (the optimization clips: {pattern['reference']}); base roll-rate std per gait"
        f" up to {roll['value']:.1f} x the optimization clips'; tables, jitter and the paper's conditions in"
        " [`fidelity.md`](fidelity.md)"
        " (`python -m legged_gait.scripts.dataset_fidelity --out docs/motion/fidelity.md`)."
    )


def composition_paragraph(rows: list[TrackingRow]) -> list[str]:
    """The summary's lines on the ``pattern-first`` composition (`tracking_dataset.compose_rows`), if it ran."""
    composed = [r for r in rows if r.problems and r.problems[0].startswith(COMPOSED_DROP)]
    mirrors = [r for r in rows if r.mirrored]
    if not composed and not mirrors:
        return []
    kept = [r for r in rows if not r.problems and not r.mirrored]
    per_gait = ", ".join(f"{n} {sum(m.name == n for m in mirrors)}" for n in dict.fromkeys(r.name for r in mirrors))
    return [
        f"Composition `pattern-first` (`tracking_dataset.compose_rows`): of the clips that pass the tracking checks,"
        f" {len(composed)} that miss the gait pattern were dropped and {len(kept)} stay: every clip that meets it,"
        f" every paper clip, and those that miss it only where their (gait, phi_stance, f) condition would hold fewer"
        f" than {MIN_PER_CONDITION} clips ({MIN_PER_PAPER_CONDITION} in a condition of the paper's table) or where"
        " they are the gait's most extreme clip in v_x, v_y, omega_z or trunk height or their condition's fastest"
        f" forward clip. {len(mirrors)} left-right mirror images of pattern clips that turn or step sideways were added"
        f" ({per_gait or 'none'}; only pronk and bound mirror onto themselves in time).",
        "",
    ]


#: the summary's name for the clips kept by the offset search (``target_offsets`` in their setting)
OFFSET_KEY = "offset search"


def _offset_text(offset: dict) -> str:
    """The summary's sentence on the offset search (``track_camp_dataset.offset_pass``)."""
    return (
        f" Then the offset search (`--offset-rounds {offset['rounds']}`, `tracking_dataset.offset_search`: the"
        " cross-entropy method over periodic PD-target offsets of the thighs and calves in each leg's own gait"
        f" phase, {offset['population']} candidates a round, on the setting of least cost) for the clips of the"
        f" {offset['conditions']} conditions that held fewer than {offset['target']} recordings showing the gait"
        f" pattern, up to {offset['clips']} clips each ({offset['paper_clips']} in a condition of the paper's table)"
        f" until a condition held that many: {offset['searched']} clips"
        f" searched, {offset['passed']} of them came to pass the tracking checks and {offset['pattern']} to show the"
        " pattern (kept clips by the offset search: `offset search` above)."
    )


def _search_text(select: str, n_settings: int | None, random_tries: int, phase_tries: int = 0) -> str:
    """The summary's sentence on how a clip's controller setting was chosen (``track_dataset(select=...)``)."""
    phase = (
        f", then with up to {phase_tries} more with the contact-phase-aware settings too (`random_variant` of kind"
        " `contact-phase`: a minimum stance force, the landing and the world-height swing)"
        if phase_tries
        else ""
    )
    if select == "shortlist":
        n = len(TRACKING_SHORTLIST) if n_settings is None else n_settings
        return (
            f"Each clip was tried with the settings of `TRACKING_SHORTLIST` ({n} in all) in order"
            + (f", then with up to {random_tries} seeded random settings" if random_tries else "")
            + phase
            + ", stopping at the first that passes and meets the pattern target (one touch-down per cycle per foot,"
            " every phase offset and duty within 0.1), else keeping of those that pass the one of least"
            " `fidelity_cost`; kept clips by the setting kept (index into that list)"
        )
    n = len(TRACKING_VARIANTS) if n_settings is None else n_settings
    head = (
        "A rejected clip is retried with the other controller settings of `TRACKING_VARIANTS`"
        if select == "first"
        else "Each clip was tried with every controller setting of `TRACKING_VARIANTS`"
    )
    tail = (
        "kept clips by the setting that passed"
        if select == "first"
        else "of those that pass, the one of least `fidelity_cost` kept; kept clips by the setting kept"
    )
    index = f"#0 the default, #1-{n - 1} the variants, #{n}+ random" if n > 1 else "#0 the default, #1+ random"
    return (
        f"{head} ({n} in all), then with up to {random_tries} seeded random settings (`random_variant`: gains x"
        f" 1/2 .. 2, step correction, touch-down and lead-in ranges){phase}; {tail} ({index})"
    )


def tracking_summary(
    rows: list[TrackingRow],
    source: dict,
    data: dict,
    paths: tuple[Path, Path],
    random_tries: int,
    command: str,
    minutes: float,
    select: str = "first",
    n_settings: int | None = None,
    phase_tries: int = 0,
    cached: bool = False,
    offset: dict | None = None,
) -> str:
    """``summary.md`` of a tracking run: ``rows`` (every source clip's outcome), the ``source`` clips, the kept
    ``data``; ``paths`` = (source file, written dataset), ``random_tries``, ``command``, the rule ``select`` of
    ``track_dataset``, the number of fixed settings it tried (``n_settings``) and its ``phase_tries`` as run;
    ``cached``: the run read earlier recordings from a ``--cache`` (its minutes are then not a from-scratch time);
    ``offset``: the offset search's rounds, target and counts (``track_camp_dataset.offset_pass``), if it ran."""
    source_path, out_path = paths
    cfg = TrackingCfg()
    recorded = [r for r in rows if not r.mirrored]
    mirrors = [r for r in rows if r.mirrored]
    kept = [r for r in recorded if not r.problems]
    dropped = [r for r in recorded if r.problems]
    names = list(dict.fromkeys(str(n) for n in source["gait_names"]))
    counts = ", ".join(f"{n} {sum(r.name == n for r in kept)}/{sum(r.name == n for r in recorded)}" for n in names)
    variants: dict = {}
    for r in kept:
        key = OFFSET_KEY if "target_offsets" in r.setting else r.variant
        variants[key] = variants.get(key, 0) + 1
    conditions = tracking_conditions(rows)
    size = out_path.stat().st_size if out_path.is_file() else 0
    err, allowed = speed_errors(data)
    lines = [
        "# CAMP dataset: the simulated Go1 tracking the trajectory-optimization clips",
        "",
        f"Generated by `{command}` from `{display_path(source_path)}` (the trajectory-optimization clips of"
        " `python -m legged_gait.scripts.generate_camp_dataset`, summary in `trajopt_summary.md`) ->"
        f" `{display_path(out_path)}` ({len(kept)} of {len(recorded)} clips kept"
        + (f" + {len(mirrors)} mirror images" if mirrors else "")
        + f" x {data['states'].shape[1]} frames at"
        f" 50 Hz, {size / 1e6:.1f} MB; kept/source per gait: {counts}). This run: {minutes:.0f} min"
        + (
            " (with `--cache`: recordings tracked by an earlier run were read, not tracked again; the times from"
            " scratch are in `fidelity.md`'s notes)."
            if cached
            else " (every recording tracked, no cache)."
        ),
        "",
        "## What the clips are",
        "",
        "Each clip is what the MuJoCo Go1 (`resources/robots/go1/go1.xml`, flat floor, friction"
        f" {cfg.floor_friction:g}, 200 Hz physics) did while `legged_gait.motion.tracking` tracked the trajectory-"
        "optimization clip of the same condition g^p, command and trunk height. The robot is driven only as a"
        " policy drives it: one PD target per joint per 50 Hz step (Kp 20 / Kd 0.5 actuators, torque limits of the"
        " model), `target = NOMINAL_JOINT_POS + ACTION_SCALE * a` with |a| <= 1 (the actor's tanh range; the"
        " env's `_pre_physics` mapping), and no external force at any time. The controller is a state feedback"
        " (whole-body inverse-dynamics feed-forward of the clip, stance-force distribution with a base PD wrench,"
        " stance legs by IK over the planted feet, swing feet with a capture-point step correction; module"
        f" docstring). Recorded: 2 s after a lead-in of >= {cfg.lead_in_s:g} s (whole gait cycles), states, trunk"
        " pose and the foot contact forces of the simulation, stored with 12 mantissa bits (relative 1.2e-4; the"
        " trunk position with 16, the forces with 8) so the non-repeating simulated clips fit in a few MB (LZMA).",
        "",
        "A clip is kept if its recording follows the clip: joint RMS error <="
        f" {cfg.max_joint_rms:g} rad, mean trunk height error <= {100 * cfg.max_height_error:g} cm, RMS roll/pitch"
        f" error <= {cfg.max_attitude_error:g} rad, contact = schedule on >= {100 * cfg.min_contact_match:g} % of"
        " the (frame, foot) pairs away from a scheduled touch-down / lift-off, mean base-frame (v_x, v_y) within"
        " 10 % of the command (at least 0.05 m/s: the dataset's speed check), yaw rate within"
        f" max({cfg.yaw_rate_tolerance:g} rad/s, 10 %), trunk >= {100 * cfg.min_trunk_clearance:g} cm above the"
        " ground, no thigh, calf or trunk contact, joints inside their range (up to 0.02 rad of MuJoCo's soft"
        " limit) and below the motors' speed limits. "
        + _search_text(select, n_settings, random_tries, phase_tries)
        + ": "
        + ", ".join(
            f"#{k} {v}" if k != OFFSET_KEY else f"{k} {v}"
            for k, v in sorted(variants.items(), key=lambda kv: (kv[0] == OFFSET_KEY, str(kv[0]).zfill(4)))
        )
        + "."
        + (_offset_text(offset) if offset else ""),
        "",
        "Tracking of the kept clips (median / 95th percentile / max): "
        f"joint RMS error {_stats(kept, 'joint_rms')} rad, trunk height error {_stats(kept, 'height_error')} m,"
        f" roll/pitch RMS error {_stats(kept, 'attitude_error')} rad, speed error {_stats(kept, 'speed_error')} m/s,"
        f" contact match {_stats(kept, 'contact_match')}, largest |a| {_stats(kept, 'max_action')}, share of"
        f" targets at the band's edge {_stats(kept, 'saturation')}. Speed check of the file: largest error"
        f" {err.max():.3f} m/s (allowed {allowed[np.argmax(err)]:.3f} for that clip); the two pacing clips of issue"
        f" 24 ({ISSUE24_TEXT}) "
        + ", ".join(
            f"source clip {r.clip}: "
            + (
                f"kept at ({r.metrics['mean_vx']:+.2f}, {r.metrics['mean_vy']:+.2f}) m/s for a command of"
                f" ({r.command[0]:+.2f}, {r.command[1]:+.2f})"
                if not r.problems
                else f"dropped ({r.problems[0]})"
            )
            for r in issue24_rows(rows)
        )
        + ".",
        "",
        *composition_paragraph(rows),
        fidelity_paragraph(data, source),
        "",
        "## Nominal pose and the clips' stance pose",
        "",
        "Mean joint positions over the scheduled stance frames (hip as |q|, legs of a pair averaged), per trunk"
        " height, of the trajectory-optimization clips that were kept and of their tracked recordings, against"
        " `go1.NOMINAL_JOINT_POS` (unchanged: the shipped checkpoint depends on it). The optimization places the"
        " feet at the nominal pose's foot xy (`trajopt.nominal_feet`), so the stance pose differs from the nominal"
        " by the knee bend its trunk height needs (the nominal pose stands the trunk at 0.33 m with straight PD"
        " targets, 0.27 m once the soft PD sags); the tracked clips keep that, plus the PD robot's own sag.",
        "",
        *pose_table(source, data),
        "",
        "## Conditions",
        "",
        "`grid_coverage.png`: kept / source clips per (phi_stance, f). A condition with no kept clip is left out of"
        " the condition grid of a run that trains with this dataset (`legged_gait.tasks.resolve_condition_grid`).",
        "",
        "| gait | stance | f [Hz] | source | kept | v_x kept [m/s] | dropped source clips |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in conditions:
        vx = [r.command[0] for r in c["kept"]]
        span = f"{min(vx):+.2f} .. {max(vx):+.2f}" if vx else "-"
        reasons = ", ".join(str(r.clip) for r in c["dropped"]) or "-"
        lines.append(
            f"| {c['gait']} | {c['stance']:g} | {c['freq']:g} | {c['source']} | {len(c['kept'])} | {span} | {reasons} |"
        )
    lines += [
        "",
        f"## Dropped clips ({len(dropped)})",
        "",
        "| source clip | gait | stance | f [Hz] | command (v_x, v_y, w_z) | trunk [m] | first problems (last try) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in dropped:
        cmd = ", ".join(f"{v:+.2f}" for v in r.command)
        lines.append(
            f"| {r.clip} | {r.name} | {r.gait_params[3]:g} | {r.gait_params[4]:g} | ({cmd}) | {r.base_height:.2f} |"
            f" {'; '.join(r.problems[:2])}{'; ...' if len(r.problems) > 2 else ''} |"
        )
    lines.append("")
    return "\n".join(lines)


def infeasible_conditions(rows: list[TrackingRow]) -> dict[str, list[tuple[float, float]]]:
    """Per env gait name: the (phi_stance, f) conditions of the source without a kept clip."""
    out: dict[str, list[tuple[float, float]]] = {}
    for c in tracking_conditions(rows):
        if not c["kept"]:
            out.setdefault(ENV_GAIT_NAMES[c["gait"]], []).append((c["stance"], c["freq"]))
    return out


def tracking_rows(rows: list[TrackingRow]) -> list[dict]:
    """The per-clip outcomes as JSON-ready dicts (``track_camp_dataset --rows``)."""
    return [
        {
            "clip": r.clip,
            "gait": r.name,
            "gait_params": np.asarray(r.gait_params).tolist(),
            "command": np.asarray(r.command).tolist(),
            "base_height": r.base_height,
            "variant": r.variant,
            "tried": r.tried,
            "metrics": r.metrics,
            "problems": r.problems,
            "mirrored": r.mirrored,
        }
        for r in rows
    ]
