"""``python -m legged_gait.scripts.dataset_fidelity``: Markdown and JSON of a small dataset file, one-line errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from legged_gait.motion.dataset import FPS, NUM_FRAMES, gait_params, save_camp_dataset, stance_mask
from legged_gait.robots.go1 import REPO_ROOT
from legged_gait.scripts import dataset_fidelity
from tests.motion.test_dataset_fidelity import dataset


def test_markdown_and_json_of_a_small_file(tmp_path, capsys):
    params = [gait_params("trotting", 4.0), gait_params("bounding", 2.0)]
    data = dataset(["trotting", "bounding"], params, speeds=[1.0, 0.5])
    contacts = stance_mask(np.arange(NUM_FRAMES) / FPS, params[1])
    contacts[:, 2:] = stance_mask(np.arange(NUM_FRAMES) / FPS, gait_params("trotting", 2.0))[:, 2:]  # rear trots
    data["grf"][1, ..., 2] = 50.0 * contacts
    path = tmp_path / "small.npz"
    save_camp_dataset(path, data, check_speed=False)
    out, js = tmp_path / "docs" / "fidelity.md", tmp_path / "fidelity.json"
    report = dataset_fidelity.main(
        ["--dataset", str(path), "--trajopt", "none", "--motion-gap", "none", "--out", str(out), "--json", str(js)]
    )
    text = out.read_text()
    assert capsys.readouterr().out == text
    assert text.startswith("# CAMP dataset") and "| clips with one touch-down per cycle" in text
    assert "0.500 (1 of 2)" in text and "**not met**" in text
    loaded = json.loads(js.read_text())
    assert loaded["clips"] == 2 and loaded["targets"][0]["value"] == pytest.approx(0.5)
    assert report["gaits"][0]["gait"] == "trotting" and report["gaits"][0]["pattern_ok"] == 1
    assert report["gaits"][1]["gait"] == "bounding" and report["gaits"][1]["offsets_ok"] == 0


def test_a_missing_dataset_is_one_line_exit_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        dataset_fidelity.main(["--dataset", str(tmp_path / "nope.npz"), "--trajopt", "none"])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("dataset_fidelity: error:")


def test_a_rewrite_keeps_the_hand_written_notes(tmp_path, capsys):
    params = [gait_params("trotting", 2.0)]
    path = tmp_path / "one.npz"
    save_camp_dataset(path, dataset(["trotting"], params), check_speed=False)
    out = tmp_path / "fidelity.md"
    argv = ["--dataset", str(path), "--trajopt", "none", "--motion-gap", "none", "--out", str(out)]
    dataset_fidelity.main(argv)
    out.write_text(out.read_text() + "\n## Notes\n\nWhy the figures differ.\n")
    dataset_fidelity.main(argv)
    text = out.read_text()
    assert text.count("## Notes") == 1 and text.endswith("\n## Notes\n\nWhy the figures differ.\n")
    assert text.count("## Targets") == 1


def test_policy_jitter_of_the_committed_cpu_policy_on_two_clips(tmp_path, capsys):
    """``--policy``: the shipped CPU policy runs under the file's two clips; the report gains its jitter rows."""
    params = [gait_params("trotting", 4.0), gait_params("bounding", 2.0)]
    path = tmp_path / "two.npz"
    save_camp_dataset(path, dataset(["trotting", "bounding"], params, speeds=[0.5, 0.5]), check_speed=False)
    checkpoint = REPO_ROOT / "resources" / "policies" / "go1_gaits_cpu" / "model.pt"
    argv = ["--dataset", str(path), "--trajopt", "none", "--motion-gap", "none", "--policy", str(checkpoint)]
    report = dataset_fidelity.main(argv)
    text = capsys.readouterr().out
    rows = {r["gait"]: r for r in report["policy_jitter"]["rows"]}
    assert set(rows) == {"trotting", "bounding"} and all(r["clips"] == 1 for r in rows.values())
    for r in rows.values():
        assert r["dataset_roll_std"] == 0.0  # the hand-made clips' trunk is still; the robot's is not
        if r["valid"]:
            assert 0.0 < r["policy_roll_std"] < 5.0 and 0.0 < r["policy_pitch_std"] < 5.0
    assert "## The robot's own jitter under a trained policy" in text
    assert "`resources/policies/go1_gaits_cpu/model.pt`" in text


def test_a_missing_policy_is_one_line_exit_2(tmp_path, capsys):
    path = tmp_path / "one.npz"
    save_camp_dataset(path, dataset(["trotting"], [gait_params("trotting", 2.0)]), check_speed=False)
    with pytest.raises(SystemExit) as e:
        dataset_fidelity.main(["--dataset", str(path), "--trajopt", "none", "--policy", str(tmp_path / "no.pt")])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--policy" in err[0]
