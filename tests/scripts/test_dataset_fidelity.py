"""``python -m legged_gait.scripts.dataset_fidelity``: Markdown and JSON of a small dataset file, one-line errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from legged_gait.motion.dataset import FPS, NUM_FRAMES, gait_params, save_camp_dataset, stance_mask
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
