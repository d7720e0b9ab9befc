"""Result tables as Markdown and CSV: the paper's ablation table layout and the gait-fidelity table.

Ablation table (paper, Table "Ablation study"): columns Terrain, Task parameters, Adaptive(C), [Adaptive(H)], Walking,
Trotting, Pacing, Pronking, Bounding; rows Normal flat v = 1..4 m/s, Rough flat v = 1..4 m/s (RMSE "mean ± std"
[m/s]), Stairs h = 5..20 cm, Slopes 10..40 deg (success rate [%]). Undefined or not-run cells read ``N/A``.
The CSV has the same header and one line per row (no section lines); ``ablation_long.csv`` has one line per cell
with the numbers (mean, std, worlds, fall rate and extras).
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from legged_gait.analysis.conditions import agile_conditions, agile_label, robust_conditions
from legged_gait.gaits import GAIT_LABELS
from legged_gait.utils.cli import json_text
from legged_gait.utils.cli import jsonable as _jsonable

NA = "N/A"
AGILE_TITLE = "Agile locomotion test for following longitudinal velocity commands (tracking error [RMSE, m/s])"
ROBUST_TITLE = "Robust locomotion test for climbing different terrains (success rate [%])"


def _finite(x) -> bool:
    return x is not None and isinstance(x, int | float) and math.isfinite(x)


def format_cell(cell: dict | None) -> str:
    """``"0.412 ± 0.031"`` (rmse), ``"80"`` (success) or ``N/A``."""
    if cell is None or not _finite(cell["mean"]):
        return NA
    if cell["metric"] == "rmse":
        std = cell["std"]
        return f"{cell['mean']:.3f} ± {std:.3f}" if _finite(std) else f"{cell['mean']:.3f}"
    return f"{cell['mean']:.0f}"


def ablation_rows(results: dict, settings) -> list[tuple[str, str, str, list[str]]]:
    """(section, terrain, task parameters, cells per column) in the paper's row order."""
    columns = results["columns"]
    index = {(c["terrain"], c["label"], c["column"]): c for c in results["cells"]}
    rows = []
    for terrain, _, _ in agile_conditions(settings):
        for v in settings.agile_speeds:
            label = agile_label(v)
            rows.append(("agile", terrain, label, [format_cell(index.get((terrain, label, c))) for c in columns]))
    for terrain, _, _, label in robust_conditions(settings):
        rows.append(("robust", terrain, label, [format_cell(index.get((terrain, label, c))) for c in columns]))
    return rows


def _md_line(cells: list[str]) -> str:
    return "| " + " | ".join(cells) + " |"


def ablation_markdown(results: dict, settings) -> str:
    columns = results["columns"]
    header = ["Terrain", "Task parameters", *columns]
    lines = [_md_line(header), _md_line(["---"] * len(header))]
    section, last_terrain = None, None
    for sec, terrain, label, cells in ablation_rows(results, settings):
        if sec != section:
            title = AGILE_TITLE if sec == "agile" else ROBUST_TITLE
            lines.append(_md_line([f"**{title}**", *[""] * (len(header) - 1)]))
            section, last_terrain = sec, None
        lines.append(_md_line([terrain if terrain != last_terrain else "", label, *cells]))
        last_terrain = terrain
    return "\n".join(lines) + "\n"


def write_csv(path: Path, header: list[str], rows: list[list]) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def fidelity_header() -> list[str]:
    return [
        "Gait",
        "f [Hz]",
        "phi_stance cmd",
        "duty meas",
        "duty FL/FR/RL/RR",
        "offsets cmd",
        "offsets meas",
        "offset error [cycles]",
        "phase locking R",
        "C_des agreement [%]",
        "step freq [Hz]",
        "falls [%]",
        "worlds",
    ]


def _num(x, fmt: str = "{:.2f}") -> str:
    return fmt.format(x) if _finite(x) else NA


def _tuple(xs, fmt: str = "{:.2f}") -> str:
    return "(" + ", ".join(_num(x, fmt) for x in xs) + ")"


def fidelity_rows(results: dict) -> list[list[str]]:
    rows = []
    for r in results["fidelity"]:
        duty = _num(r["duty"]) + (f" ± {r['duty_std']:.2f}" if _finite(r["duty_std"]) and _finite(r["duty"]) else "")
        rows.append(
            [
                GAIT_LABELS.get(r["gait"], r["gait"]),
                f"{r['freq']:g}",
                f"{r['stance_cmd']:g}",
                duty,
                "/".join(_num(x) for x in r["duty_per_leg"]),
                _tuple(r["offsets_cmd"], "{:g}"),
                _tuple(r["offsets"]),
                _num(r["offset_error"], "{:.3f}"),
                _num(r["locking"]),
                _num(r["agreement"], "{:.1f}"),
                _num(r["step_freq"]),
                _num(r["fall_rate"], "{:.0f}"),
                str(r["n_worlds"]),
            ]
        )
    return rows


def long_rows(results: dict) -> tuple[list[str], list[list]]:
    header = ["test", "terrain", "param", "label", "column", "metric", "mean", "std", "n_worlds", "fall_rate", "extra"]
    rows = [
        [c["test"], c["terrain"], c["param"], c["label"], c["column"], c["metric"], c["mean"], c["std"]]
        + [c["n_worlds"], c["fall_rate"], json.dumps(_jsonable(c["extra"]))]
        for c in results["cells"]
    ]
    return header, rows


def write_evaluation(out: Path, results: dict, settings) -> dict[str, str]:
    """Write the tables of ``results`` (see :func:`legged_gait.analysis.protocol.evaluate`); returns the paths."""
    out = Path(out)
    files: dict[str, str] = {}
    title = settings.quick_title() if hasattr(settings, "quick_title") else ""
    head = f"{title}\n\n" if title else ""
    if results["cells"]:
        (out / "ablation.md").write_text(head + ablation_markdown(results, settings))
        header = ["Terrain", "Task parameters", *results["columns"]]
        write_csv(out / "ablation.csv", header, [[t, p, *c] for _, t, p, c in ablation_rows(results, settings)])
        write_csv(out / "ablation_long.csv", *long_rows(results))
        files.update(
            ablation_md=str(out / "ablation.md"),
            ablation_csv=str(out / "ablation.csv"),
            ablation_long_csv=str(out / "ablation_long.csv"),
        )
    if results["fidelity"]:
        rows = fidelity_rows(results)
        header = fidelity_header()
        md = [_md_line(header), _md_line(["---"] * len(header)), *(_md_line(r) for r in rows)]
        (out / "fidelity.md").write_text(head + "\n".join(md) + "\n")
        write_csv(out / "fidelity.csv", header, rows)
        files.update(fidelity_md=str(out / "fidelity.md"), fidelity_csv=str(out / "fidelity.csv"))
    return files


def write_json(path: Path, data: dict) -> None:
    Path(path).write_text(json_text(data))


#: Issue 32's sim2sim targets per commanded gait: stays up, v_x RMSE [m/s], |mean omega_z| [rad/s], offset error
#: [cycles], duty error; the gait generator (adaptive): v_x RMSE at 1 m/s.
SIM2SIM_TARGETS = {"rmse_vx": 0.2, "abs_mean_wz": 0.1, "offset_error": 0.1, "duty_error": 0.1, "adaptive_rmse_vx": 0.15}


def _fmt(x, spec: str = "{:.2f}") -> str:
    return "-" if x is None else spec.format(x)


def sim2sim_gait_table(results: list[dict], targets: dict[str, float] | None = None) -> str:
    """Markdown table of sim2sim results (``Sim2SimResult.to_dict()`` each), one row per run, with whether each
    met ``targets`` (default `SIM2SIM_TARGETS`) and a count of the runs that met all of them."""
    t = SIM2SIM_TARGETS if targets is None else targets
    lines = [
        f"| gait | f [Hz] | v_x^cmd [m/s] | up | v_x RMSE (<= {t['rmse_vx']:g}) | mean v_x | "
        f"mean omega_z (|.| <= {t['abs_mean_wz']:g}) | offsets FR / RL / RR | "
        f"offset error (<= {t['offset_error']:g}) | "
        f"duty FL / FR / RL / RR | duty error (<= {t['duty_error']:g}) | met |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    met_all = 0
    for r in results:
        up = bool(r.get("stayed_up"))
        rmse, wz = r.get("rmse_vx"), r.get("mean_wz")
        if r.get("gait") == "adaptive":
            ok = up and rmse is not None and rmse <= t["adaptive_rmse_vx"]
        else:
            checks = [
                up,
                rmse is not None and rmse <= t["rmse_vx"],
                wz is not None and abs(wz) <= t["abs_mean_wz"],
                r.get("offset_error") is not None and r["offset_error"] <= t["offset_error"],
                r.get("duty_error") is not None and r["duty_error"] <= t["duty_error"],
            ]
            ok = all(checks)
        met_all += int(ok)
        offsets = " / ".join(_fmt(x) for x in r["offsets"]) if r.get("offsets") else "-"
        duty = " / ".join(_fmt(x) for x in r["duty"]) if r.get("duty") else "-"
        lines.append(
            f"| {r.get('gait')} | {_fmt(r.get('freq'), '{:g}')} | {_fmt(r['command'][0], '{:g}')} | "
            f"{'yes' if up else 'no'} | {_fmt(rmse, '{:.3f}')} | {_fmt(r.get('mean_vx'))} | {_fmt(wz)} | {offsets} | "
            f"{_fmt(r.get('offset_error'))} | {duty} | {_fmt(r.get('duty_error'))} | {'yes' if ok else 'no'} |"
        )
    lines += ["", f"{met_all} of {len(results)} runs meet every target."]
    return "\n".join(lines) + "\n"
