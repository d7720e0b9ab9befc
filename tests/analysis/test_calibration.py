"""The curriculum calibration replay (issue 21, item 9) on the shipped checkpoint, at toy sizes."""

from __future__ import annotations

import json

import pytest
import torch

from legged_gait.analysis.calibration import (
    CalibrationCfg,
    calibrate,
    report_markdown,
    spread_levels,
    terrain_summary_rows,
)
from legged_gait.robots.go1 import resource_path

SHIPPED = resource_path("policies", "go1_gaits", "model.pt")
# 1 s episodes, 0.5 s command segments, a 2-level grid: 2 whole segments per episode, every episode judged
TOY = ["terrain.num_rows=2", "termination.episode_length_s=1.0", "commands.resample_time_s=0.5"]


@pytest.fixture(scope="module")
def report():
    cfg = CalibrationCfg(num_envs=12, episodes=2, levels="spread", seed=1)
    return calibrate(SHIPPED, cfg, task="go1_gaits", overrides=TOY, log=lambda m: None)


def test_every_episode_and_segment_is_counted_once(report):
    adaptive, common = 6, 6  # half of 12
    episodes = sum(r["episodes"] for levels in report["terrain"].values() for r in levels)
    assert episodes == adaptive * 2  # two whole episodes per adaptive world, none cut short
    segments = sum(r["segments"] for r in report["segments"].values())
    assert segments <= (adaptive + common) * 2 * 2  # a fall ends a segment early (judged), nothing else is lost
    assert report["segments"]["fixed"]["segments"] == adaptive * 2 * 2  # the terrain group: 2 per episode
    for r in report["segments"].values():
        assert 0.0 <= r["pass_rate"] <= min(r["lin_ok_rate"], r["ang_ok_rate"]) <= 1.0
    samples = report["segment_samples"]["fixed"]
    assert len(samples) == report["segments"]["fixed"]["segments"]
    mean_lin = sum(s[0] for s in samples) / len(samples)
    assert mean_lin == pytest.approx(report["segments"]["fixed"]["mean_lin_error"], rel=1e-3)


def test_levels_are_spread_and_curricula_frozen(report):
    levels = {r["level"] for rows in report["terrain"].values() for r in rows}
    assert levels == {0, 1}  # spread over both rows of the toy grid, and judged where they were put
    for _, n, up, down, unjudged in terrain_summary_rows(report["terrain"]):
        assert n > 0 and up + down + unjudged <= 1.0 + 1e-9
    assert spread_levels(torch.tensor([False, True, True, True, False, True]), 3).tolist() == [0, 0, 1, 2, 0, 0]


def test_style_probe_splits_in_and_out_of_range(report):
    style = report["style"]
    # the shipped discriminator was trained on the optimization clips, the committed dataset is their simulated
    # tracking (issue 24): it is a probe of this checkpoint against today's data, not of a trained pair
    assert 0.0 <= style["expert_accuracy"] <= 1.0
    n = style["in_range"]["transitions"] + style["out_of_range"]["transitions"]
    assert n > 0
    for key in ("in_range", "out_of_range"):
        r = style[key]
        if r["transitions"]:
            assert 0.0 <= r["style_reward"] <= 1.0 and 0.0 <= r["policy_accuracy"] <= 1.0


def test_markdown_and_cli(report, tmp_path, capsys):
    text = report_markdown(report)
    assert "| fixed |" in text and "| stairs |" in text and "in range" in text
    json.dumps(report)  # JSON-serialisable as written by the script
    from legged_gait.scripts import calibrate as script

    with pytest.raises(SystemExit) as e:
        script.main(["--checkpoint", str(tmp_path / "missing.pt")])
    assert e.value.code == 2
    assert "--checkpoint" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        script.main(["--checkpoint", str(SHIPPED), "--num_envs", "1"])
    assert e.value.code == 2
    assert "calibration.num_envs" in capsys.readouterr().err


def test_gait_adherence_and_the_pass_rates_with_and_without_the_gate(report):
    """Per gait grid: the mean C_des agreement, and the pass rate with the gait gate is at most the rate of the
    velocity thresholds alone (and of the gate alone); the quartiles and samples carry the agreement."""
    gaits = [g for g in ("walk", "trot", "pace", "pronk", "bound") if g in report["segments"]]
    assert gaits
    for g in gaits:
        r = report["segments"][g]
        assert 0.0 <= r["mean_agreement"] <= 1.0
        assert r["pass_rate"] <= min(r["speed_pass_rate"], r["gait_ok_rate"]) + 1e-9
        agree = [s[2] for s in report["segment_samples"][g]]
        assert sum(agree) / len(agree) == pytest.approx(r["mean_agreement"], rel=1e-3)
        q = report["segment_errors"][g]["agreement"]
        assert 0.0 <= q[0] <= q[1] <= q[2] <= 1.0
    assert report["segments"]["fixed"]["gait_ok_rate"] == 1.0  # no gait commanded: no gate
    assert "passed, no gate" in report_markdown(report)


def test_json_on_stdout_is_json_alone(capsys):
    """``calibrate.py --json > f`` is a JSON file: rsl-rl's "Resolved observation sets" table (printed when the
    actor is built) and the progress lines go to stderr."""
    from legged_gait.scripts import calibrate as script

    argv = ["--checkpoint", str(SHIPPED), "--task", "go1_gaits", "--num_envs", "2", "--json", "--set"]
    script.main([*argv, "terrain.num_rows=2", "termination.episode_length_s=0.2", "commands.resample_time_s=0.1"])
    captured = capsys.readouterr()
    report = json.loads(captured.out)  # the whole of stdout
    assert report["settings"]["num_envs"] == 2
    assert "[calibrate] episode 1/1 done" in captured.err


def test_building_an_actor_prints_nothing_on_stdout(capsys):
    from legged_gait.algo.config import TrainCfg
    from legged_gait.algo.policy_io import build_actor

    build_actor(TrainCfg())
    assert capsys.readouterr().out == ""
