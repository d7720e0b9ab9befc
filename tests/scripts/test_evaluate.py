"""evaluate.py --quick end to end on the CPU: the ablation table in the paper's layout and the gait-fidelity table."""

import csv
import json
import math
from pathlib import Path

import pytest

from legged_gait.analysis.smoke import write_random_checkpoint
from legged_gait.scripts import evaluate

PAPER_ROWS = (
    [("Normal flat", f"v_x^cmd = {v} m/s") for v in (1, 2, 3, 4)]
    + [("Rough flat", f"v_x^cmd = {v} m/s") for v in (1, 2, 3, 4)]
    + [("Stairs", f"h_stair = {h} cm") for h in (5, 10, 15, 20)]
    + [("Slopes", f"theta_slope = {d} deg") for d in (10, 20, 30, 40)]
)
GAIT_COLUMNS = ["Walking", "Trotting", "Pacing", "Pronking", "Bounding"]


@pytest.fixture(scope="session")
def random_checkpoint(tmp_path_factory):
    return write_random_checkpoint(tmp_path_factory.getbasetemp() / "random_checkpoint")


@pytest.fixture(scope="module")
def quick_eval(random_checkpoint, tmp_path_factory):
    out = tmp_path_factory.mktemp("eval")
    # the same random actor as the HRL checkpoint: exercises the second actor and the Adaptive(H) column
    results = evaluate.main(
        ["--checkpoint", str(random_checkpoint), "--hrl_checkpoint", str(random_checkpoint), "--out", str(out)]
        + "--device cpu --quick".split()
    )
    return out, results


def _number(cell: str, metric: str) -> None:
    """A cell is N/A or a finite number ("m ± s" for RMSE, a rate in [0, 100] for success)."""
    if cell == "N/A":
        return
    if metric == "rmse":
        mean, std = (float(x) for x in cell.split("±"))
        assert math.isfinite(mean) and math.isfinite(std) and mean >= 0 and std >= 0
    else:
        assert 0.0 <= float(cell) <= 100.0


def test_ablation_csv_has_the_paper_layout(quick_eval):
    out, _ = quick_eval
    with open(out / "ablation.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["Terrain", "Task parameters", "Adaptive(C)", "Adaptive(H)", *GAIT_COLUMNS]
    assert [(r[0], r[1]) for r in rows[1:]] == PAPER_ROWS
    for i, r in enumerate(rows[1:]):
        assert len(r) == 9
        for cell in r[2:]:
            _number(cell, "rmse" if i < 8 else "success")
    # the quick rollouts are long enough to define every RMSE
    assert all(c != "N/A" for r in rows[1:9] for c in r[2:])


def test_ablation_markdown_and_long_csv(quick_eval):
    out, results = quick_eval
    md = (out / "ablation.md").read_text().splitlines()[2:]  # after the "Quick evaluation" title and a blank line
    assert md[0] == "| Terrain | Task parameters | Adaptive(C) | Adaptive(H) | " + " | ".join(GAIT_COLUMNS) + " |"
    assert "Agile locomotion test" in md[2] and any("Robust locomotion test" in line for line in md)
    table = [line for line in md if line.startswith("|") and "**" not in line][2:]
    assert len(table) == 16 and all(line.count("|") == 10 for line in table)
    with open(out / "ablation_long.csv") as f:
        long = list(csv.DictReader(f))
    assert len(long) == 16 * 7
    for r in long:
        assert 0.0 <= float(r["fall_rate"]) <= 100.0
        json.loads(r["extra"])
    agile = [r for r in long if r["test"] == "agile"]
    assert {int(r["n_worlds"]) for r in agile} == {2}  # 1 run x 2 seeds in --quick
    data = json.loads((out / "results.json").read_text())
    assert (
        data["columns"][:2] == ["Adaptive(C)", "Adaptive(H)"]
        and "domain randomization off" in (data["notes"]["evaluation_env"])
    )
    assert results["settings"]["runs"] == 1


def test_fidelity_table(quick_eval):
    out, _ = quick_eval
    with open(out / "fidelity.csv") as f:
        rows = list(csv.DictReader(f))
    assert [(r["Gait"], r["f [Hz]"]) for r in rows] == [(g, f) for g in GAIT_COLUMNS for f in ("2", "3", "4")]
    for r in rows:
        assert r["phi_stance cmd"] == ("0.75" if r["Gait"] == "Walking" else "0.5")
        for key in ("offset error [cycles]", "phase locking R", "C_des agreement [%]", "step freq [Hz]"):
            assert r[key] == "N/A" or math.isfinite(float(r[key]))
        duty = r["duty meas"].split("±")[0]
        assert duty.strip() == "N/A" or 0.0 <= float(duty) <= 1.0
    assert (out / "fidelity.md").read_text().split("\n\n", 1)[1].startswith("| Gait | f [Hz] |")


def test_quick_tables_say_they_are_quick_and_its_robust_test_can_succeed(quick_eval, capsys):
    """--quick writes smoke-test numbers: the tables' title and results.json say so; its robust test is feasible at
    the commanded speed (it was 4 m in 0.4 s at 0.4 m/s)."""
    from legged_gait.analysis.conditions import EvalSettings
    from legged_gait.analysis.tables import write_evaluation

    out, results = quick_eval
    for name in ("ablation.md", "fidelity.md"):
        first = (out / name).read_text().splitlines()[0]
        assert first.startswith("**Quick evaluation (--quick: 1 run(s), 2 seed(s)") and "not results" in first
    data = json.loads((out / "results.json").read_text())
    assert data["quick"] is True and data["settings"]["is_quick"] is True
    s = data["settings"]
    assert s["robust_speed"] * s["robust_duration_s"] >= 1.5 * s["robust_distance"] > 0  # 0.4 x 3 = 1.2 >= 1.2
    assert s["robust_distance"] > 0.5  # past the track's start (stairs and slopes begin 0.5 m ahead)
    robust = [c for c in results["cells"] if c["test"] == "robust"]
    assert robust and all(c["extra"] is not None for c in robust)
    # a full evaluation's tables have no such title
    (out / "full").mkdir()
    files = write_evaluation(out / "full", {**results, "quick": False}, EvalSettings())
    assert Path(files["ablation_md"]).read_text().startswith("| Terrain |")
    assert Path(files["fidelity_md"]).read_text().startswith("| Gait |")


def test_an_infeasible_robust_test_is_refused(random_checkpoint, tmp_path, capsys):
    argv = ["--checkpoint", str(random_checkpoint), "--device", "cpu", "--quick", "--robust_duration_s", "0.4"]
    with pytest.raises(SystemExit) as e:
        evaluate.main([*argv, "--out", str(tmp_path / "eval")])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        "evaluate: error: --robust_duration_s: 0.4 s is not allowed with robust_distance 0.8 m at robust_speed 0.4 m/s "
        "(reaches 0.16 m); must be >= 2 s"
    )
    assert not (tmp_path / "eval").exists()
    with pytest.raises(SystemExit):
        evaluate.main([*argv[:-2], "--duration_s", "nan", "--out", str(tmp_path / "eval")])
    assert "--duration_s: nan is not allowed" in capsys.readouterr().err


def test_bad_checkpoint_fails_early(tmp_path):
    with pytest.raises(SystemExit):
        evaluate.main(["--checkpoint", str(tmp_path / "missing.pt"), "--device", "cpu", "--quick"])


def test_without_out_it_writes_a_new_folder_under_logs_and_lists_every_file(
    random_checkpoint, tmp_path, monkeypatch, capsys
):
    """Not into the checkpoint's folder (a shipped policy's folder before); one folder per run under the working
    directory's logs/evaluate; the last stderr line lists every file written, results.json included."""
    import shutil

    ckpt_dir = tmp_path / "policy"
    shutil.copytree(Path(random_checkpoint).parent, ckpt_dir)
    before = sorted(p.name for p in ckpt_dir.iterdir())
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    evaluate.main(["--checkpoint", str(ckpt_dir / "model_0.pt"), *"--device cpu --quick --tests fidelity".split()])
    assert sorted(p.name for p in ckpt_dir.iterdir()) == before  # nothing in the checkpoint's folder
    (run,) = (work / "logs" / "evaluate").iterdir()
    assert sorted(p.name for p in run.iterdir()) == ["fidelity.csv", "fidelity.md", "results.json"]
    captured = capsys.readouterr()
    last = captured.err.strip().splitlines()[-1]
    assert last.startswith("[evaluate] wrote ")
    for name in ("fidelity.csv", "fidelity.md", "results.json"):
        assert str(Path("logs/evaluate") / run.name / name) in last, last
    assert "| Gait |" in captured.out  # the table on stdout
