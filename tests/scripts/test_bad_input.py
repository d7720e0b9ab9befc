"""What a new user hits with bad input (issue 26): one short line on stderr and exit code 2, no traceback, nothing
written. Checkpoint files torch cannot read, output folders that cannot be written, impossible sizes."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from legged_gait.analysis.smoke import write_random_checkpoint
from legged_gait.scripts import benchmark, evaluate, export_policy, train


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


def _read_only_dir(tmp_path: Path) -> Path | None:
    """A folder this process cannot create files in: chmod 555 (not for root, who writes anyway), else /sys."""
    d = tmp_path / "read_only"
    d.mkdir()
    d.chmod(0o555)
    candidates = [d / "out", Path("/sys/legged_gait_out")]
    for c in candidates:
        try:
            c.mkdir()
        except OSError:
            return c
        c.rmdir()
    return None


def _unwritable_outputs(tmp_path: Path) -> list[tuple[Path, str]]:
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    out = [(a_file, "exists and is not a directory"), (a_file / "sub", "is a file, not a directory")]
    ro = _read_only_dir(tmp_path)
    if ro is not None:
        out.append((ro, "is not writable"))
    return out


def test_an_unwritable_log_root_is_one_line_before_anything(tmp_path, capsys):
    for path, message in _unwritable_outputs(tmp_path):
        argv = ["--task", "go1_gaits_flat", "--device", "cpu", "--num_envs", "4", "--log_root", str(path)]
        line = _one_line(train.main, argv, capsys)
        assert line.startswith("configuration error: --log_root: ") and message in line and str(path) in line, line


def test_an_unwritable_out_is_one_line_for_export_and_evaluate(random_checkpoint, tmp_path, capsys):
    for path, message in _unwritable_outputs(tmp_path):
        line = _one_line(export_policy.main, ["--checkpoint", str(random_checkpoint), "--out", str(path)], capsys)
        assert line.startswith("export_policy: error: --out: ") and message in line, line
        argv = ["--checkpoint", str(random_checkpoint), "--device", "cpu", "--quick", "--out", str(path)]
        line = _one_line(evaluate.main, argv, capsys)
        assert line.startswith("evaluate: error: --out: ") and message in line, line


def test_more_envs_than_the_cpu_memory_holds_are_refused_before_allocating(tmp_path, capsys):
    argv = ["--task", "go1_gaits_flat", "--device", "cpu", "--num_envs", "10000000", "--log_root", str(tmp_path)]
    line = _one_line(train.main, argv, capsys)
    assert line.startswith("configuration error: --num_envs 10000000: needs about ") and "TiB of memory" in line
    assert "kB per env: rollout storage" in line and "available; use --num_envs" in line
    fits = int(line.split("use --num_envs ")[1].split()[0])
    assert 0 < fits < 10_000_000
    assert list(tmp_path.iterdir()) == []


def test_the_memory_estimate_follows_the_env_count_and_the_rollout():
    from legged_gait.tasks import task_configs

    env_cfg, train_cfg = task_configs("go1_gaits_flat", num_envs=1000)
    est = train.memory_estimate(env_cfg, train_cfg)
    # rollout storage per env: 24 steps x (510 observation floats + 3 x 12 action floats + 5 scalars) x 4 B + dones
    assert est["storage"] == 24 * (4 * (510 + 36 + 5) + 1)
    assert est["per_env"] == est["storage"] + train.ENV_STATE_BYTES_PER_ENV
    assert est["total"] == 1000 * est["per_env"] + est["fixed"]
    assert est["fixed"] > 4 * 1_000_001 * 65  # the CAMP replay: 1 M transitions of (30 + 30 + 5) floats
    train.check_memory(env_cfg, train_cfg, "cpu", available=int(est["total"]) + 1)  # fits: no error
    with pytest.raises(train.CLIError, match=r"^--num_envs 1000: needs about .* use --num_envs 99[0-9] or fewer$"):
        train.check_memory(env_cfg, train_cfg, "cpu", available=int(est["total"]) - 5 * int(est["per_env"]))
    train.check_memory(env_cfg, train_cfg, "cuda:0", available=1)  # the CPU's memory only


@pytest.mark.parametrize(
    "argv, message",
    [
        (["env", "--task", "nope"], "--task: 'nope' is not registered"),
        (["env", "--task", "go1_gaits_flat", "--num_envs", "0"], "--num_envs: 0 is not allowed; must be >= 1"),
        (["env", "--task", "go1_gaits_flat", "--set", "env.gait.standing_prob=nan"], "--set: gait.standing_prob"),
        (["physics", "--nworld", "-1"], "--nworld: -1 is not allowed; must be >= 1"),
        (["physics", "--nworld", "2", "--steps", "0"], "--steps: 0 is not allowed"),
        (["physics", "--native_seconds", "inf"], "--native_seconds: inf is not allowed"),
        (["physics", "--reset_fraction", "2"], "--reset_fraction: 2.0 is not allowed; must be a finite number in"),
        (["learn", "--variant", "x:algorithm.clip_param=inf"], "--variant: algorithm.clip_param: inf is not allowed"),
        (["profile", "--torch_threads", "0"], "--torch_threads: 0 is not allowed"),
    ],
)
def test_benchmark_bad_input_is_one_line(argv, message, capsys):
    line = _one_line(benchmark.main, [*argv, "--device", "cpu"], capsys)
    assert line.startswith("benchmark: error: ") and message in line, line
