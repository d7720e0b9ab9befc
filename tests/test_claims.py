"""The README's claims about the shipped go1_gaits policy are the measured figures of the files they cite."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "docs" / "results" / "gpu_gaits"
GAIT_ROWS = {"walk": "Walking", "trot": "Trotting", "pace": "Pacing", "pronk": "Pronking", "bound": "Bounding"}


def _numbers(cell: str) -> list[float]:
    return [float(x) for x in re.findall(r"-?\d+(?:\.\d+)?", re.sub(r"\(.*?\)", "", cell))]


def _readme_table() -> dict[str, list[str]]:
    lines = (REPO / "README.md").read_text().splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("| gait | C_des agreement"))
    rows = {}
    for ln in lines[start + 2 :]:
        if not ln.startswith("|"):
            break
        cells = [c.strip() for c in ln.strip("|").split("|")]
        rows[cells[0].split()[0]] = cells[1:]
    return rows


def _fidelity() -> dict[tuple[str, float], dict[str, str]]:
    lines = (RESULTS / "eval" / "fidelity.md").read_text().splitlines()
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    out = {}
    for ln in lines[2:]:
        row = dict(zip(header, (c.strip() for c in ln.strip("|").split("|"))))
        out[(row["Gait"], float(row["f [Hz]"]))] = row
    return out


def _close(claimed: list[float], measured: list[float], decimals: list[int]) -> bool:
    return len(claimed) == len(measured) and all(
        abs(c - m) <= 0.5 * 10.0**-d + 1e-9 for c, m, d in zip(claimed, measured, decimals)
    )


@pytest.mark.parametrize("gait", [*GAIT_ROWS, "adaptive"])
def test_readme_gait_table_matches_its_sources(gait):
    row = _readme_table()[gait]
    fid = _fidelity()
    play = {r["segment"].split()[0]: r for r in json.loads((RESULTS / "play" / "play.json").read_text())["fidelity"]}
    s2s = json.loads((RESULTS / f"sim2sim_{gait}_v1.0.json").read_text())
    assert s2s["stayed_up"] and s2s["freq"] == 2.0 and s2s["command"] == [1.0, 0.0, 0.0]
    assert _close(_numbers(row[4]), [s2s["mean_vx"], s2s["mean_wz"]], [2, 2]), row[4]
    p = play[gait]
    if gait == "adaptive":
        assert _close(_numbers(row[3]), [p["mean_vx"], p["mean_wz"]], [2, 2]), row[3]
        return
    rows = [fid[(GAIT_ROWS[gait], f)] for f in (2.0, 3.0, 4.0)]
    assert _close(_numbers(row[0]), [float(r["C_des agreement [%]"]) for r in rows], [0, 0, 0]), row[0]
    assert _close(_numbers(row[1]), [float(r["offset error [cycles]"]) for r in rows], [2, 2, 2]), row[1]
    assert _close(_numbers(row[2]), [float(r["step freq [Hz]"]) for r in rows], [1, 1, 1]), row[2]
    measured = [100 * p["c_des_agreement"], p["offset_error"], p["mean_vx"], p["mean_wz"]]
    assert _close(_numbers(row[3]), measured, [0, 2, 2, 2]), row[3]


def test_no_unqualified_gait_claims():
    for doc in ("README.md", "resources/policies/README.md"):
        text = (REPO / doc).read_text()
        assert "paces, pronks and bounds on command" not in text, doc
        assert "all five gaits and the adaptive gait on command" not in text, doc


def _sim2sim(gait: str) -> dict:
    return json.loads((RESULTS / f"sim2sim_{gait}_v1.0.json").read_text())


def _play_rows() -> dict[str, dict]:
    rows = json.loads((RESULTS / "play" / "play.json").read_text())["fidelity"]
    return {r["segment"].split()[0]: r for r in rows}


def test_readme_prose_figures_are_the_tables_sources():
    """The sentence above the table summarises columns 5 and 6: the speed range of the commanded gaits, trot's
    turn rate and how far trot ends behind its start; they follow the JSON files when those are measured again."""
    text = " ".join((REPO / "README.md").read_text().split())
    play, gaits = _play_rows(), list(GAIT_ROWS)
    speeds = [play[g]["mean_vx"] for g in gaits] + [_sim2sim(g)["mean_vx"] for g in gaits]
    m = re.search(r"The commanded gaits move at (\d\.\d\d)-(\d\.\d\d) of the commanded 1 m/s", text)
    assert m, "the README's speed-range sentence is gone"
    assert _close([float(m[1]), float(m[2])], [min(speeds), max(speeds)], [2, 2]), (m[0], min(speeds), max(speeds))
    m = re.search(r"\(the gait generator (\d\.\d\d)\)", text)
    assert m and _close([float(m[1])], [_sim2sim("adaptive")["mean_vx"]], [2]), m
    m = re.search(r"trot turns \(omega_z (-\d\.\d\d) to (-\d\.\d\d) rad/s", text)
    turn = sorted([play["trot"]["mean_wz"], _sim2sim("trot")["mean_wz"]], key=abs)
    assert m and _close([float(m[1]), float(m[2])], turn, [2, 2]), (m, turn)
    m = re.search(r"trot ends (\d\.\d) m \*behind\* its start", text)
    assert m and _close([float(m[1])], [-_sim2sim("trot")["distance_x"]], [1]), m


def test_gpu_gaits_results_page_table_is_the_json_files():
    lines = (RESULTS / "README.md").read_text().splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("| gait | stayed up | mean v_x"))
    rows = {}
    for ln in lines[start + 2 :]:
        if not ln.startswith("|"):
            break
        cells = [c.strip() for c in ln.strip("|").split("|")]
        rows[cells[0].split()[0]] = cells[1:]
    assert set(rows) == {*GAIT_ROWS, "adaptive"}
    for gait, cells in rows.items():
        s = _sim2sim(gait)
        assert cells[0] == ("yes" if s["stayed_up"] else "no"), (gait, cells)
        keys = ("mean_vx", "rmse_vx", "mean_vy", "mean_wz", "mean_base_height")
        assert _close([float(c) for c in cells[1:]], [s[k] for k in keys], [2] * 5), (gait, cells)
