"""Training scalars: an exported scalars.csv reads back as its runs, pieces join, and arms of an A/B compare."""

from __future__ import annotations

import pytest

from legged_gait.analysis.scalars import read_run
from legged_gait.scripts import compare_runs, export_scalars


def fake_run(path, steps, reward, learn_s):
    from torch.utils.tensorboard import SummaryWriter

    writer = SummaryWriter(log_dir=str(path))
    for it in steps:
        writer.add_scalar("Train/mean_reward", reward(it), it)
        writer.add_scalar("Perf/collection_time", 1.0, it)
        writer.add_scalar("Perf/learning_time", learn_s, it)
    writer.close()
    return path


def test_an_exported_csv_is_a_run_of_a_later_export(tmp_path):
    pytest.importorskip("matplotlib")
    a = fake_run(tmp_path / "piece1", range(0, 5), float, 2.0)
    b = fake_run(tmp_path / "piece2", range(5, 8), float, 2.0)
    first = export_scalars.main([str(a), "--out", str(tmp_path / "out")])
    # the events of piece 1 are gone: its exported CSV stands in for it, and the output may overwrite that CSV
    export_scalars.main([str(first / "scalars.csv"), str(b), "--out", str(first)])
    runs = read_run(first / "scalars.csv")
    assert [name for name, _ in runs] == ["piece1", "piece2"]
    rewards = [v for name, series in runs for _, _, v in series["Train/mean_reward"]]
    assert rewards == [float(i) for i in range(8)]


def test_arms_compare_over_a_shared_window(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    old = fake_run(tmp_path / "old", range(100, 130), lambda it: 1.0, 5.0)
    new = fake_run(tmp_path / "new", range(100, 140), lambda it: 2.0 if it < 120 else 3.0, 2.0)
    out = compare_runs.main([f"old={old}", f"new={new}", "--out", str(tmp_path / "cmp"), "--steps", "100:130"])
    table = (out / "compare.md").read_text()
    assert "| Train/mean_reward (mean of the last 20 its.) | 1 | 2.5 |" in table  # new: its. 110-129 half 2, half 3
    assert "| iterations | 100-129 | 100-129 |" in table  # the window cuts the longer arm
    assert "| s per iteration (collection + learning, median) | 6.00 | 3.00 |" in table
    assert "| minutes of the window (collection + learning) | 3.0 | 1.5 |" in table
    assert (out / "compare.png").stat().st_size > 10_000
    assert "compare.md" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["only=x"], "at least two arms"),
        (["nolabel", "b=x"], "LABEL=RUN"),
        (["a=x", "b=y", "--steps", "one:two"], "--steps"),
    ],
)
def test_bad_arms_are_a_one_line_error(tmp_path, capsys, args, message):
    with pytest.raises(SystemExit) as e:
        compare_runs.main([*args, "--out", str(tmp_path)])
    assert e.value.code == 2 and message in capsys.readouterr().err


def test_a_csv_that_is_not_an_export_is_refused(tmp_path, capsys):
    bad = tmp_path / "other.csv"
    bad.write_text("a,b\n1,2\n")
    with pytest.raises(SystemExit):
        export_scalars.main([str(bad), "--out", str(tmp_path / "o")])
    assert "not a scalars.csv" in capsys.readouterr().err
