"""Issue 34: unbounded or impossible sizes are one line on stderr with exit code 2 before anything is built or written
(play, train, calibrate, evaluate), and Ctrl-C / kill -INT in play and evaluate keeps what was measured (exit 130)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from legged_gait.analysis.smoke import write_random_checkpoint
from legged_gait.envs import memory
from legged_gait.scripts import calibrate, evaluate, play, train
from legged_gait.utils import cli

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def random_checkpoint(tmp_path_factory):
    return write_random_checkpoint(tmp_path_factory.getbasetemp() / "random_checkpoint")


def _one_line_exit_2(fn, argv, message, capsys, nothing_in: Path) -> str:
    before = sorted(nothing_in.rglob("*"))
    with pytest.raises(SystemExit) as e:
        fn(argv)
    assert e.value.code == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in captured.err, captured.err
    assert message in err[0], err[0]
    assert captured.out == ""
    assert sorted(nothing_in.rglob("*")) == before  # nothing written
    return err[0]


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--schedule", "trot:nan"], "--schedule: schedule item 'trot:nan': duration nan is not a finite number"),
        (["--schedule", "trot:inf"], "duration inf is not a finite number"),
        (["--schedule", "trot:abc"], "duration 'abc' is not a number"),
        (["--schedule", "trot@nan:1"], "frequency nan is not a finite number"),
        (["--schedule", "trot:100000"], "duration must be in (0, 3600] s"),
        (["--schedule", "trot:3000,walk:3000"], "the schedule lasts 6000 s; at most 3600 s"),
        (["--video", "V/v.mp4", "--width", "0"], "--width: 0 px is outside [16, 4096] px"),
        (["--video", "V/v.mp4", "--video_height", "100000"], "--video_height: 100000 px is outside [16, 4096] px"),
        (["--video", "V/v.mp4", "--video_fps", "1000"], "--video_fps: 1000 fps is outside (0, 50] fps"),
        (["--video", "V/v.mp4", "--video_fps", "0"], "--video_fps: 0 fps is outside (0, 50] fps"),
        (["--num_envs", "0"], "--num_envs: 0 is not allowed; must be >= 1"),
        (["--num_envs", "1e8"], "--num_envs 100000000: needs about "),
    ],
)
def test_play_impossible_sizes_exit_2(argv, message, random_checkpoint, capsys, tmp_path):
    pytest.importorskip("imageio")
    argv = [a.replace("V/", f"{tmp_path}/") for a in argv]
    base = ["--checkpoint", str(random_checkpoint), "--device", "cpu", "--task", "go1_gaits_flat"]
    line = _one_line_exit_2(play.main, [*base, *argv], message, capsys, tmp_path)
    assert line.startswith("play: error: ")


def test_play_help_and_behaviour_agree_on_num_envs(random_checkpoint, capsys):
    with pytest.raises(SystemExit):
        play.parse_args(["--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    assert "--num_envs NUM_ENVS worlds, >= 1 (the env simulates at least 2;" in help_text
    base = ["--checkpoint", str(random_checkpoint), "--device", "cpu", "--task", "go1_gaits_flat"]
    out = play.main([*base, "--num_envs", "1", "--schedule", "trot:0.04"])  # 1 is what the help allows
    assert out["segments"] == [[0.0, 0.04, "trot 2Hz"]]


def test_train_negative_seed_is_one_line(tmp_path, capsys):
    for seed, shown in (("-1", "-1"), (str(2**32), str(2**32))):
        argv = ["--task", "go1_gaits_flat", "--device", "cpu", "--num_envs", "4", "--log_root", str(tmp_path)]
        line = _one_line_exit_2(
            train.main, [*argv, "--seed", seed], f"--seed: {shown} is not allowed", capsys, tmp_path
        )
        assert line.startswith("configuration error: ") and "[0, 4294967295]" in line


def test_calibrate_checks_its_outputs_and_memory_before_the_replay(random_checkpoint, tmp_path, capsys):
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    base = ["--checkpoint", str(random_checkpoint)]
    t0 = time.time()
    _one_line_exit_2(calibrate.main, [*base, "--out", str(a_file)], "--out: ", capsys, tmp_path)
    _one_line_exit_2(
        calibrate.main, [*base, "--num_envs", "1e8"], "--num_envs 100000000: needs about", capsys, tmp_path
    )
    assert time.time() - t0 < 30  # refused before any replay (an episode of 256 worlds takes about a minute)


def test_evaluate_bounds_runs_seeds_durations_and_memory(random_checkpoint, tmp_path, capsys, monkeypatch):
    base = ["--checkpoint", str(random_checkpoint), "--device", "cpu", "--quick", "--out", str(tmp_path / "out")]
    for argv, message in (
        (["--runs", "1000000"], "--runs: 1000000 is not allowed; must be in [1, 100]"),
        (["--seeds", "0"], "--seeds: 0 is not allowed; must be in [1, 100]"),
        (["--duration_s", "1e9"], "--duration_s: 1000000000.0 is not allowed; must be <= 3600"),
    ):
        _one_line_exit_2(evaluate.main, [*base, *argv], message, capsys, tmp_path)
    monkeypatch.setattr(memory, "available_memory", lambda: 2**30)  # a 1 GiB machine
    line = _one_line_exit_2(
        evaluate.main, [*base, "--runs", "100", "--seeds", "10"], "worlds in one env", capsys, tmp_path
    )
    assert "--runs 100 --seeds 10: the largest condition is 24000 worlds" in line and "use fewer runs or seeds" in line


def test_memory_estimate_of_a_tool_that_does_not_train():
    from legged_gait.tasks import task_configs

    env_cfg, train_cfg = task_configs("go1_gaits_flat", num_envs=1000)
    trained, replay = memory.memory_estimate(env_cfg, train_cfg), memory.memory_estimate(env_cfg, None)
    assert replay["storage"] == 0 and replay["per_env"] == memory.ENV_STATE_BYTES_PER_ENV
    assert replay["fixed"] == 1000 * memory.MODEL_COPY_BYTES["plane"]  # the model copies, no CAMP replay buffer
    assert trained["total"] > replay["total"]
    assert memory.memory_estimate(env_cfg, None, num_envs=10)["total"] < replay["total"]
    with pytest.raises(cli.CLIError, match=r"^--worlds 1000: needs about .* use --worlds \d+ or fewer$"):
        memory.check_memory(env_cfg, None, "cpu", available=int(replay["total"]) // 2, flag="--worlds")


def test_count_accepts_scientific_whole_numbers():
    assert cli.count("16") == 16 and cli.count("1e8") == 100_000_000 and cli.count("1_000") == 1000
    for bad in ("1.5", "abc", "inf", "nan"):
        with pytest.raises(ValueError):
            cli.count(bad)


def test_interruptible_handles_an_inherited_ignored_sigint_and_sigterm():
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)  # what a job started with `&` by a script inherits
    try:
        with pytest.raises(KeyboardInterrupt) as e, cli.interruptible():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1)
        assert cli.interrupt_reason(e.value) == "SIGINT" and cli.interrupt_exit_code(e.value) == 130
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN  # restored
        with pytest.raises(cli.Terminated) as t, cli.interruptible():
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(1)
        assert cli.interrupt_reason(t.value) == "SIGTERM" and cli.interrupt_exit_code(t.value) == 143
    finally:
        signal.signal(signal.SIGINT, previous)


def test_play_started_in_the_background_stops_on_sigint_and_keeps_what_it_measured(random_checkpoint, tmp_path):
    """`play ... &` from a script inherits SIGINT as ignored; `kill -INT` must still stop it, and the JSON and plots
    of the steps run so far are written (exit 130)."""
    pytest.importorskip("matplotlib")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}
    env["OMP_NUM_THREADS"] = "1"
    cmd = [sys.executable, str(REPO / "legged_gait/scripts/play.py"), "--checkpoint", str(random_checkpoint)]
    cmd += ["--task", "go1_gaits_flat", "--device", "cpu", "--schedule", "trot:600", "--plots", str(tmp_path / "p")]
    proc = subprocess.Popen(
        cmd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN),
    )
    assert proc.stderr is not None
    lines = []
    for line in proc.stderr:  # wait until it steps
        lines.append(line)
        if "[play] t =" in line:
            break
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, "".join(lines) + err
    assert "Traceback" not in err and "interrupted (SIGINT)" in err
    result = json.loads(out)
    assert result["interrupted"] == "SIGINT"
    (t0, t1, label), *_ = result["segments"]
    assert label == "trot 2Hz" and 0 < t1 < 600
    trace = np.load(tmp_path / "p" / "trace.npz")
    assert len(trace["time"]) == round(t1 / 0.02) and (tmp_path / "p" / "gait_diagram.png").is_file()


def test_evaluate_interrupted_writes_the_finished_conditions(random_checkpoint, tmp_path, capsys, monkeypatch):
    """Ctrl-C during the robust test: the conditions finished so far are in the tables and results.json (the rest
    N/A), ``"interrupted": "SIGINT"``, exit code 130. The rollouts are replaced by a stub (no simulation)."""
    from legged_gait.analysis import protocol

    calls = []

    def fake_condition(actors, checkpoint, terrain, specs, s, device):
        calls.append(len(specs))
        if len(calls) == 2:
            raise KeyboardInterrupt
        n = len(specs)
        ones = np.ones(n, dtype=bool)
        return {
            "success": ones,
            "time_s": np.full(n, 2.0),
            "progress": np.full(n, 1.0),
            "fell": ~ones,
            "overflowed": ~ones,
        }

    monkeypatch.setattr(protocol, "run_robust_condition", fake_condition)
    out = tmp_path / "eval"
    argv = [
        "--checkpoint",
        str(random_checkpoint),
        "--device",
        "cpu",
        "--quick",
        "--tests",
        "robust",
        "--out",
        str(out),
    ]
    with pytest.raises(SystemExit) as e:
        evaluate.main(argv)
    assert e.value.code == 130
    results = json.loads((out / "results.json").read_text())
    assert results["interrupted"] == "SIGINT" and len(calls) == 2
    assert [c["label"] for c in results["cells"]] == ["h_stair = 5 cm"] * 6  # the first condition, every column
    table = (out / "ablation.md").read_text()
    assert "| h_stair = 5 cm | 100 |" in table and "| h_stair = 10 cm | N/A |" in table
    err = capsys.readouterr().err
    assert "interrupted (SIGINT)" in err and "Traceback" not in err
