"""Impossible input to play.py and sim2sim.py is one line on stderr with exit code 2, before anything is built or
written: non-finite or out-of-range commands, frequencies, heights and durations, outputs that cannot be written."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest

from legged_gait.analysis.smoke import write_random_checkpoint
from legged_gait.scripts import export_policy, play, sim2sim


@pytest.fixture(scope="session")
def random_checkpoint(tmp_path_factory):
    return write_random_checkpoint(tmp_path_factory.getbasetemp() / "random_checkpoint")


@pytest.fixture(scope="module")
def exported(random_checkpoint, tmp_path_factory):
    return export_policy.main(["--checkpoint", str(random_checkpoint), "--out", str(tmp_path_factory.mktemp("exp"))])


def _exit_2(fn, argv, message, capsys, nothing_in: Path | None = None) -> str:
    before = sorted(nothing_in.rglob("*")) if nothing_in is not None else None
    with pytest.raises(SystemExit) as e:
        fn(argv)
    assert e.value.code == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert err and message in err[-1], captured.err
    assert sum("error" in line for line in err) == 1, captured.err
    assert captured.out == ""
    if nothing_in is not None:
        assert sorted(nothing_in.rglob("*")) == before
    return err[-1]


def _unwritable_dir() -> str | None:
    """A directory this process cannot create files in (root writes through file modes: a read-only mount)."""
    for d in ("/sys", "/proc/self"):
        try:
            with tempfile.TemporaryFile(dir=d):
                pass
        except OSError:
            return d
    return None


@pytest.mark.parametrize(
    "flag, value, message",
    [
        ("--command", "nan,0,0", "--command: vx = nan is not a finite number"),
        ("--command", "inf,0,0", "--command: vx = inf is not a finite number"),
        ("--command", "0,-inf,0", "--command: vy = -inf is not a finite number"),
        ("--command", "1e9,0,0", "--command vx: 1e+09 m/s is outside [-2, 4.5] m/s"),
        ("--command", "0,0,7", "--command wz: 7 rad/s is outside [-3, 3] rad/s"),
        ("--freq", "0", "--freq: 0 Hz is outside [1, 4] Hz"),
        ("--freq", "nan", "--freq: nan is not a finite number"),
        ("--height", "nan", "--height: nan is not a finite number"),
        ("--height", "2", "--height: 2 m is outside [0.1, 0.4] m"),
        ("--schedule", "trot@40:1", "--schedule trot@: 40 Hz is outside [1, 4] Hz"),
        ("--transition_s", "nan", "--transition_s"),
    ],
)
def test_play_impossible_numbers_exit_2(flag, value, message, random_checkpoint, capsys, tmp_path):
    argv = ["--checkpoint", str(random_checkpoint), "--device", "cpu", flag, value, "--plots", str(tmp_path / "p")]
    _exit_2(play.main, argv, message, capsys, nothing_in=tmp_path)


def test_play_outputs_that_cannot_be_written_exit_2(random_checkpoint, capsys, tmp_path):
    pytest.importorskip("imageio")
    pytest.importorskip("matplotlib")
    base = ["--checkpoint", str(random_checkpoint), "--device", "cpu"]
    (tmp_path / "a_file").write_text("x")
    _exit_2(play.main, [*base, "--video", str(tmp_path / "a_file/v.mp4")], "is not a directory", capsys, tmp_path)
    _exit_2(play.main, [*base, "--video", str(tmp_path)], "is a directory", capsys, tmp_path)
    _exit_2(play.main, [*base, "--plots", str(tmp_path / "a_file")], "is not a directory", capsys, tmp_path)
    ro = _unwritable_dir()
    if ro is not None:
        line = _exit_2(play.main, [*base, "--video", f"{ro}/v.mp4"], "cannot write into", capsys)
        assert line.startswith("play: error: --video")
    if os.geteuid() != 0:  # file modes bind non-root users only
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o555)
        _exit_2(play.main, [*base, "--video", str(locked / "v.mp4")], "cannot write into", capsys)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--command", "nan,0,0"], "--command: vx = nan is not a finite number"),
        (["--command", "1e9,0,0"], "--command vx: 1e+09 m/s is outside"),
        (["--command", "1,0"], "--command: expected vx,vy,wz (3 numbers)"),
        (["--freq", "nan"], "--freq: nan is not a finite number"),
        (["--freq", "0"], "--freq: 0 Hz is outside [1, 4] Hz"),
        (["--gait", "standing", "--freq", "nan"], "--freq: nan is not a finite number"),
        (["--duration", "-1"], "--duration: -1 s is outside"),
        (["--duration", "nan"], "--duration: nan is not a finite number"),
        (["--duration", "0"], "--duration: 0 s is outside"),
        (["--height", "inf"], "--height: inf is not a finite number"),
        (["--stance", "1.5"], "--stance: 1.5 is outside"),
        (["--transient", "-1"], "--transient: -1 s is outside"),
        (["--transient", "20"], "--transient: 20 s is outside [0, 10] s"),
    ],
)
def test_sim2sim_impossible_numbers_exit_2(argv, message, exported, capsys, tmp_path):
    out = tmp_path / "r.json"
    _exit_2(sim2sim.main, ["--policy", exported["jit"], *argv, "--out", str(out)], message, capsys, tmp_path)


def test_sim2sim_outputs_that_cannot_be_written_exit_2(exported, capsys, tmp_path):
    (tmp_path / "a_file").write_text("x")
    base = ["--policy", exported["jit"], "--duration", "0.1"]
    _exit_2(sim2sim.main, [*base, "--out", str(tmp_path / "a_file/r.json")], "is not a directory", capsys, tmp_path)
    _exit_2(sim2sim.main, [*base, "--out", str(tmp_path)], "is a directory", capsys, tmp_path)
