"""The dataset reports in the package (issue 33, item 5): both stages' coverage plots are one drawing
(`camp_report.plot_condition_grid`), and the tracked dataset's conditions, pose and rows come from
`motion/tracking_report.py` (what ``scripts/track_camp_dataset.py`` writes)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from legged_gait.gaits import ENV_GAIT_NAMES
from legged_gait.motion import camp_report, tracking_report
from legged_gait.motion.dataset import JOINT_POS, gait_params
from legged_gait.motion.tracking_dataset import TrackingRow


def _row(clip: int, name: str, freq: float, kept: bool) -> TrackingRow:
    return TrackingRow(
        clip=clip,
        name=name,
        gait_params=gait_params(name, freq),
        command=np.array([0.5, 0.0, 0.0]),
        base_height=0.3,
        paper=False,
        variant=0,
        setting={},
        metrics={"joint_rms": 0.01},
        problems=[] if kept else ["joint RMS error 0.5 rad"],
    )


ROWS = [_row(0, "trotting", 2.0, True), _row(1, "trotting", 2.0, False), _row(2, "bounding", 3.0, False)]


@pytest.fixture
def drawn(monkeypatch):
    calls = []
    for module in (camp_report, tracking_report):
        monkeypatch.setattr(module, "plot_condition_grid", lambda points, path, **kw: calls.append((points, kw)))
    return calls


def test_tracking_conditions_and_their_coverage_plot(drawn, tmp_path):
    conditions = tracking_report.tracking_conditions(ROWS)
    assert [(c["gait"], c["source"], len(c["kept"]), len(c["dropped"])) for c in conditions] == [
        ("trotting", 1 + 1, 1, 1),
        ("bounding", 1, 0, 1),
    ]
    bounding = gait_params("bounding", 3.0)
    assert tracking_report.infeasible_conditions(ROWS) == {
        ENV_GAIT_NAMES["bounding"]: [(round(float(bounding[3]), 4), 3.0)]
    }
    tracking_report.plot_tracking_coverage(conditions, tmp_path / "grid_coverage.png")
    ((points, kw),) = drawn
    assert [(p.gait, p.value, p.label) for p in points] == [("trotting", 0.5, "1/2"), ("bounding", None, "0/1")]
    assert kw["vmax"] == 1 and kw["colorbar_label"] == "kept / source clips"


def test_the_optimization_coverage_plot_is_the_same_drawing(drawn, tmp_path):
    conditions = [
        {"name": "trotting", "freq": 2.0, "stance": 0.5, "rows": [{"vx": 0.4}, {"vx": 1.2}]},
        {"name": "trotting", "freq": 4.0, "stance": 0.5, "rows": []},
    ]
    camp_report.plot_coverage(conditions, tmp_path / "grid_coverage.png")
    ((points, kw),) = drawn
    assert [(p.gait, p.value, p.label) for p in points] == [("trotting", 1.2, "2"), ("trotting", None, "0")]
    assert kw["vmax"] == 1.2 and kw["colorbar_label"] == "fastest forward v_x [m/s]"


def test_coverage_plot_is_written(tmp_path):
    points = [
        camp_report.GridPoint("trotting", 0.5, 2.0, 0.5, "1/2"),
        camp_report.GridPoint("pacing", 0.5, 1.0, None, "0"),
    ]
    camp_report.plot_condition_grid(points, tmp_path / "c.png", vmax=1, colorbar_label="x", marker_size=300)
    assert (tmp_path / "c.png").stat().st_size > 1000


def test_mean_stance_pose_and_rows():
    params = gait_params("pronking", 2.0)[None]  # every foot in stance together
    states = np.zeros((1, 51, 30))
    states[0, :, JOINT_POS] = np.arange(12)
    pose = tracking_report.mean_stance_pose(states, params)
    np.testing.assert_allclose(pose, np.arange(12))
    rows = json.loads(json.dumps(tracking_report.tracking_rows(ROWS[:1])))
    assert rows[0]["gait"] == "trotting" and rows[0]["problems"] == [] and len(rows[0]["gait_params"]) == 5


def test_search_and_composition_sentences_give_their_numbers():
    """The summary's search sentence names the contact-phase tries when there are some; the composition paragraph
    counts the dropped clips and the mirror images (per gait) with numbers, not placeholders."""
    from dataclasses import replace

    from legged_gait.motion.tracking_dataset import COMPOSED_DROP

    short = tracking_report._search_text("shortlist", 18, 12, phase_tries=18)
    assert "up to 12 seeded random settings" in short and "up to 18 more with the contact-phase-aware" in short
    assert "contact-phase" not in tracking_report._search_text("shortlist", 18, 12)
    rows = [
        _row(0, "bounding", 2.0, True),
        replace(_row(1, "trotting", 2.0, False), problems=[COMPOSED_DROP + ")"]),
        replace(_row(0, "bounding", 2.0, True), mirrored=True),
    ]
    text = " ".join(tracking_report.composition_paragraph(rows))
    assert "1 that miss the gait pattern were dropped and 1 stay" in text
    assert "1 left-right mirror images" in text and "(bounding 1;" in text and "{" not in text


def test_issue24_clips_are_found_by_condition_not_by_index():
    """Issue 24's two pacing clips are named by condition, command and trunk height: in the 1126-clip optimization
    file (both turn directions at every height) they are clips 497 and 508, not 346 and 355 as in the 777-clip one."""
    import dataclasses

    def pacing(clip: int, stance: float, command, height: float, mirrored: bool = False) -> TrackingRow:
        params = np.array([0.5, 0.0, 0.5, stance, 1.0], dtype=np.float32)
        row = dataclasses.replace(_row(clip, "pacing", 1.0, True), gait_params=params, base_height=height)
        return dataclasses.replace(row, command=np.array(command, dtype=np.float32), mirrored=mirrored)

    rows = [
        pacing(346, 0.25, (0.2, 0.0, 0.0), 0.3),  # the old index, another clip now
        pacing(508, 0.375, (-0.112, -0.29866666, 0.0), 0.2),
        pacing(497, 0.25, (0.162, 0.0, 0.9), 0.25),
        pacing(497, 0.25, (0.162, 0.0, -0.9), 0.25, mirrored=True),
        pacing(600, 0.25, (0.162, 0.0, 0.9), 0.3),  # another trunk height
    ]
    assert [r.clip for r in tracking_report.issue24_rows(rows)] == [497, 508]
    assert tracking_report.issue24_rows(ROWS) == []


def test_offset_search_sentence_gives_its_numbers():
    text = tracking_report._offset_text(
        {
            "rounds": 20,
            "population": 24,
            "target": 3,
            "clips": 3,
            "paper_clips": 10,
            "conditions": 18,
            "searched": 40,
            "passed": 9,
            "pattern": 7,
        }
    )
    assert "`--offset-rounds 20`" in text and "24 candidates a round" in text
    assert (
        "18 conditions that held fewer than 3 recordings" in text
        and "up to 3 clips each (10 in a condition of the paper's table)" in text
    )
    assert "40 clips searched, 9 of them came to pass the tracking checks and 7 to show the pattern" in text
    assert "{" not in text
