"""What a new user hits with bad input (issue 26): one short line on stderr and exit code 2, no traceback, nothing
written. Checkpoint files torch cannot read, output folders that cannot be written, impossible sizes."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from legged_gait.analysis.smoke import write_random_checkpoint
from legged_gait.scripts import evaluate, export_policy, train


@pytest.fixture(scope="module")
def random_checkpoint(tmp_path_factory):
    return write_random_checkpoint(tmp_path_factory.mktemp("random_checkpoint"))


def _one_line(fn, argv, capsys) -> str:
    with pytest.raises(SystemExit) as e:
        fn(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0], err
    return err[0]


def _bad_files(tmp_path: Path, good: Path) -> dict[str, Path]:
    data = good.read_bytes()
    files = {
        "truncated": data[: len(data) // 2],
        "empty": b"",
        "text": b"not a checkpoint\n" * 20,
        "corrupted": data[:200] + b"\0" * 64 + data[264:],
    }
    out = {}
    for name, content in files.items():
        (tmp_path / name).mkdir()
        out[name] = tmp_path / name / "model_1.pt"
        out[name].write_bytes(content)
    return out


@pytest.mark.parametrize("tool", ["train", "export_policy", "evaluate"])
def test_unreadable_checkpoints_are_one_short_line(tool, random_checkpoint, tmp_path, capsys):
    """Torch's text of a bad zip archive (~200 characters of miniz advice) stays out of the line: it names the file
    and the kind of problem."""
    for kind, path in _bad_files(tmp_path, Path(random_checkpoint)).items():
        if tool == "train":
            argv = ["--device", "cpu", "--log_root", str(tmp_path / "logs"), "--resume", str(path)]
            line = _one_line(train.main, argv, capsys)
        elif tool == "export_policy":
            line = _one_line(export_policy.main, ["--checkpoint", str(path), "--out", str(tmp_path / "x")], capsys)
        else:
            argv = ["--checkpoint", str(path), "--device", "cpu", "--quick", "--out", str(tmp_path / "x")]
            line = _one_line(evaluate.main, argv, capsys)
        assert str(path) in line and "is not a readable checkpoint" in line, line
        assert "miniz" not in line and "likelihood" not in line, line
        assert len(line) - len(str(path)) < 130, line  # was ~330: torch's miniz text
        expected = {"truncated": "truncated", "empty": "empty", "text": "not a torch", "corrupted": "corrupted"}
        assert expected[kind] in line, line
        assert not (tmp_path / "logs").exists() and not (tmp_path / "x").exists()
    torch.load(random_checkpoint, weights_only=False)  # the good one still loads
