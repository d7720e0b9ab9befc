"""train.py end to end on the CPU: 16 envs, 3 iterations, checkpoint, --resume, export; bad input fails early."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from legged_gait.robots import go1
from legged_gait.scripts import export_policy, train

FAST = ["runner.num_steps_per_env=4", "algorithm.camp.batch_size=64", "runner.save_interval=1"]


@pytest.fixture(scope="module")
def first_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("logs")
    # the console-script entry point (legged-gait-train): exit status 0 on success
    status = train.cli(
        [
            "--task",
            "go1_gaits_flat",
            "--num_envs",
            "16",
            "--device",
            "cpu",
            "--max_iterations",
            "3",
            "--log_root",
            str(root),
            "--run_name",
            "first",
            "--set",
            *FAST,
        ]
    )
    assert status == 0
    (log_dir,) = (root / "go1_gaits_flat").glob("*_first")
    return root, log_dir


def test_run_dir_has_resolved_configs_events_and_checkpoints(first_run):
    _, log_dir = first_run
    env_cfg = yaml.safe_load((log_dir / "env.yaml").read_text())
    train_cfg = yaml.safe_load((log_dir / "train.yaml").read_text())
    assert env_cfg["num_envs"] == 16 and env_cfg["terrain"]["mesh_type"] == "plane"
    assert train_cfg["runner"]["num_steps_per_env"] == 4
    assert list(log_dir.glob("events.out.tfevents.*"))
    ckpt = torch.load(log_dir / "model_2.pt", weights_only=False)
    assert ckpt["iter"] == 2
    assert {"actor_state_dict", "critic_state_dict", "optimizer_state_dict", "env_state_dict"} <= set(ckpt)
    assert not list(log_dir.glob("*.tmp"))


def test_export_scalars_writes_csv_and_curves(first_run, tmp_path):
    pytest.importorskip("matplotlib")
    from legged_gait.scripts import export_scalars

    _, log_dir = first_run
    out = export_scalars.main([str(log_dir), "--out", str(tmp_path)])
    rows = (out / "scalars.csv").read_text().splitlines()
    tags = {r.split(",")[1] for r in rows[1:]}
    assert {"Loss/estimator", "Loss/disc", "Episode_Reward/tracking_lin_vel"} <= tags
    assert (out / "curves.png").stat().st_size > 10_000


def test_resume_continues_iteration_and_export_matches_actor(first_run, capfd):
    root, log_dir = first_run
    first = torch.load(log_dir / "model_2.pt", weights_only=False)
    assert first["task"] == "go1_gaits_flat" and first["tot_timesteps"] == 3 * 4 * 16
    capfd.readouterr()
    # no --task (the checkpoint's is used) and another env count (per-env curriculum state re-initialised)
    with pytest.warns(UserWarning, match="re-initialised"):
        resumed = train.main(
            [
                "--num_envs",
                "8",
                "--device",
                "cpu",
                "--max_iterations",
                "1",
                "--log_root",
                str(root),
                "--run_name",
                "resumed",
                "--resume",
                str(log_dir / "model_2.pt"),
            ]
        )
    stdout = capfd.readouterr().out
    for noise in ("Actor Model", "Critic Model", "Resolved observation sets", "Could not find git repository"):
        assert noise not in stdout
    assert "Learning iteration 3/4" in stdout  # rsl-rl's training log stays on stdout
    assert Path(resumed).parent == log_dir.parent and Path(resumed) != log_dir  # a new run directory
    ckpt = torch.load(Path(resumed) / "model_3.pt", weights_only=False)
    assert ckpt["iter"] == 3 and ckpt["task"] == "go1_gaits_flat"
    assert ckpt["tot_timesteps"] == first["tot_timesteps"] + 4 * 8  # the step count continues
    assert ckpt["env_state_dict"]["terrain_curriculum"]["levels"].shape == (8,)
    torch.testing.assert_close(  # the command grids are kept across the env-count change
        ckpt["env_state_dict"]["command_sampler"]["weights"].shape,
        first["env_state_dict"]["command_sampler"]["weights"].shape,
    )
    # the resumed run took the configs of the first run, with the new env count
    assert yaml.safe_load((Path(resumed) / "train.yaml").read_text())["runner"]["num_steps_per_env"] == 4
    assert yaml.safe_load((Path(resumed) / "env.yaml").read_text())["num_envs"] == 8

    paths = export_policy.main(["--checkpoint", str(Path(resumed) / "model_3.pt"), "--out", str(root / "exp")])
    meta = json.loads(Path(paths["json"]).read_text())
    assert meta["source_checkpoint"]["iteration"] == 3
    assert meta["files"]["deploy"] == "policy.onnx" and meta["files"]["exported_program"] == "policy.pt2"
    assert json.loads(capfd.readouterr().out) == paths  # stdout: only the JSON of the written paths
    policy = torch.jit.load(paths["jit"])
    from legged_gait.algo.export import load_program
    from legged_gait.algo.policy_io import load_actor
    from legged_gait.envs.spec import zero_observations

    program = load_program(paths["pt2"])
    actor, _ = load_actor(Path(resumed) / "model_3.pt")
    obs = zero_observations(8)
    for k in obs.keys():
        obs[k] = torch.randn_like(obs[k])
    obs["proprio"] = obs["proprio_history"][:, -42:]
    for mode in (0.0, 1.0):
        obs["group"].fill_(mode)
        expected = actor(obs)
        args = (obs["proprio_history"], obs["command"], obs["gait"], torch.full((8, 1), mode))
        torch.testing.assert_close(policy(*args), expected, atol=1e-5, rtol=1e-5)
        torch.testing.assert_close(program(*args), expected, atol=1e-5, rtol=1e-5)


def _fails_before_run_dir(argv, message, capsys, root):
    before = sorted(p for p in root.rglob("*"))
    with pytest.raises(SystemExit) as e:
        train.main(["--device", "cpu", "--log_root", str(root), *argv])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) <= 2, err
    assert sorted(p for p in root.rglob("*")) == before  # nothing created
    return err


def test_resume_of_another_task_is_refused(first_run, capsys, tmp_path):
    _, log_dir = first_run
    argv = ["--task", "go1_gaits", "--resume", str(log_dir / "model_2.pt")]
    _fails_before_run_dir(argv, "trained on task 'go1_gaits_flat'", capsys, tmp_path)


def test_broken_checkpoints_and_run_configs_fail_before_the_run_dir(first_run, capsys, tmp_path):
    _, log_dir = first_run
    root = tmp_path / "logs"
    root.mkdir()
    truncated = tmp_path / "trunc" / "model_2.pt"
    truncated.parent.mkdir()
    truncated.write_bytes((log_dir / "model_2.pt").read_bytes()[:5000])
    _fails_before_run_dir(["--resume", str(truncated)], "is not a readable checkpoint", capsys, root)
    foreign = tmp_path / "foreign" / "model.pt"
    foreign.parent.mkdir()
    torch.save({"model": {"w": torch.zeros(3)}, "epoch": 3}, foreign)
    _fails_before_run_dir(["--resume", str(foreign)], "is not a legged_gait checkpoint", capsys, root)
    wrong_net = tmp_path / "wrong_net"
    shutil.copytree(log_dir, wrong_net, ignore=shutil.ignore_patterns("events*", "git"))
    ckpt = torch.load(wrong_net / "model_2.pt", weights_only=False)
    ckpt["actor_state_dict"] = {k: (v[..., :1] if v.ndim else v) for k, v in ckpt["actor_state_dict"].items()}
    torch.save(ckpt, wrong_net / "model_2.pt")
    _fails_before_run_dir(["--resume", str(wrong_net / "model_2.pt")], "do not fit", capsys, root)
    for text, message in (("", "env.yaml: the file is empty"), ("num_envs: [1,\n", "env.yaml: malformed YAML")):
        run = tmp_path / f"run_{len(text)}"
        shutil.copytree(log_dir, run, ignore=shutil.ignore_patterns("events*", "git"))
        (run / "env.yaml").write_text(text)
        _fails_before_run_dir(["--resume", str(run / "model_2.pt")], message, capsys, root)


def _corrupt(tmp_path, name, change):
    data = dict(np.load(go1.CAMP_DATASET))
    change(data)
    path = tmp_path / f"{name}.npz"
    np.savez(path, **data)
    return path


def _nan_clips(d):
    d["states"] = d["states"].copy()
    d["states"][[1, 3, 5, 7, 9], 10] = np.nan


def _inf(d):
    d["states"] = d["states"].copy()
    d["states"][4, 50, 14] = np.inf


def _scaled(d):
    d["states"] = d["states"].copy()
    d["states"][2] *= 1000.0


@pytest.mark.parametrize(
    "name, change, message",
    [
        ("nan", _nan_clips, "clip 1 (walking): states has non-finite values (and 4 more bad clip(s)"),
        ("inf", _inf, "clip 4 (pacing): states has non-finite values"),
        ("scaled", _scaled, "clip 2 (trotting): "),
        ("no_fps_grf", lambda d: (d.pop("fps"), d.pop("grf")), "misses keys ['grf', 'fps']"),
    ],
)
def test_corrupt_camp_dataset_fails_before_the_run_dir(tmp_path, capsys, name, change, message):
    path = _corrupt(tmp_path, name, change)
    root = tmp_path / "logs"
    root.mkdir()
    argv = ["--task", "go1_gaits_flat", "--set", f"algorithm.camp.dataset_path={path}"]
    err = _fails_before_run_dir(argv, message, capsys, root)
    assert str(path) in err  # names the file


def test_run_directories_are_unique(tmp_path, monkeypatch):
    class Frozen:
        @staticmethod
        def now():
            from datetime import datetime

            return datetime(2026, 1, 2, 3, 4, 5)

    from legged_gait.utils import cli

    monkeypatch.setattr(cli, "datetime", Frozen)
    dirs = [train.make_log_dir(str(tmp_path), "go1_gaits", "x") for _ in range(3)]
    assert [d.name for d in dirs] == ["2026-01-02_03-04-05_x", "2026-01-02_03-04-05_x_2", "2026-01-02_03-04-05_x_3"]
    assert all(d.is_dir() for d in dirs)


def test_default_log_root_is_the_working_directory():
    assert train.parse_args([]).log_root == "logs"


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--task", "go1_trot"], "go1_trot"),
        (["--device", "tpu"], "--device"),
        (["--set", "algorithm.framework=hierarchical"], "framework"),
        (["--set", "env.terrain.mesh_type=trimesh"], "mesh_type"),
        (["--resume", "/nonexistent/model_1.pt"], "--resume"),
        (["--num_envs", "8", "--set", "env.num_envs=16"], "--num_envs 8 disagrees with --set env.num_envs=16"),
        (["--run_name", "../../x"], "--run_name"),
        (["--run_name", "a/b"], "--run_name"),
        (["--max_iterations", "0"], "--max_iterations"),
    ],
)
def test_bad_input_fails_before_any_simulation(argv, message, capsys, tmp_path):
    _fails_before_run_dir(argv, message, capsys, tmp_path)


@pytest.mark.slow
def test_sigterm_saves_a_checkpoint_and_exits_143(tmp_path):
    """What a cluster scheduler does before killing a job: SIGTERM -> interrupted_model_<it>.pt, exit status 143."""
    import os
    import signal
    import subprocess
    import sys
    import time

    repo = Path(__file__).resolve().parents[2]
    argv = [sys.executable, "-m", "legged_gait.scripts.train", "--task", "go1_gaits_flat", "--num_envs", "4"]
    argv += ["--device", "cpu", "--max_iterations", "1000", "--log_root", str(tmp_path), "--set", *FAST]
    env = {**os.environ, "PYTHONPATH": str(repo)}
    proc = subprocess.Popen(argv, cwd=repo, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 300
        while not list(tmp_path.glob("go1_gaits_flat/*/model_1.pt")):
            assert proc.poll() is None and time.time() < deadline, proc.communicate()[1][-2000:]
            time.sleep(0.5)
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 143, err[-2000:]
    (saved,) = tmp_path.glob("go1_gaits_flat/*/interrupted_model_*.pt")
    ckpt = torch.load(saved, weights_only=False)
    assert saved.name == f"interrupted_model_{ckpt['iter']}.pt" and ckpt["iter"] >= 1
    assert f"resume with --resume {saved}" in err
    # a fresh process: stdout has the training log, not the library chatter
    assert "Learning iteration 1/1000" in out
    for noise in ("initialized:", "Actor Model", "Resolved observation sets", "Could not find git repository"):
        assert noise not in out
    assert "Could not find git repository" not in err
    assert not list(tmp_path.rglob("*.tmp"))


@pytest.mark.slow
def test_sigint_reaches_a_training_that_inherited_it_as_ignored(tmp_path):
    """``train.py ... &`` from a non-interactive script: the shell starts it with SIGINT ignored; ``kill -INT`` must
    still save ``interrupted_model_<it>.pt`` and exit with 130."""
    import os
    import signal
    import subprocess
    import sys
    import time

    repo = Path(__file__).resolve().parents[2]
    argv = [sys.executable, "-m", "legged_gait.scripts.train", "--task", "go1_gaits_flat", "--num_envs", "4"]
    argv += ["--device", "cpu", "--max_iterations", "1000", "--log_root", str(tmp_path), "--set", *FAST]
    env = {**os.environ, "PYTHONPATH": str(repo)}

    def ignore_sigint() -> None:  # what `&` does in a shell without job control, inherited across exec
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    proc = subprocess.Popen(
        argv, cwd=repo, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=ignore_sigint
    )
    try:
        deadline = time.time() + 300
        while not list(tmp_path.glob("go1_gaits_flat/*/model_1.pt")):
            assert proc.poll() is None and time.time() < deadline, proc.communicate()[1][-2000:]
            time.sleep(0.5)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err[-2000:]
    (saved,) = tmp_path.glob("go1_gaits_flat/*/interrupted_model_*.pt")
    ckpt = torch.load(saved, weights_only=False)
    assert saved.name == f"interrupted_model_{ckpt['iter']}.pt" and ckpt["iter"] >= 1
    assert f"[train] interrupted (SIGINT); resume with --resume {saved}" in err
    assert "interrupted ()" not in err and "iteration -1" not in err
    assert f"training interrupted (SIGINT); checkpoint of iteration {ckpt['iter']} saved to {saved}" in err


def test_resume_removes_stale_temporary_files_of_a_killed_save(first_run, tmp_path, capfd):
    """SIGKILL during a save leaves ``model_<it>.pt.<pid>.tmp``; the resumed run writes a new directory, so the
    resume removes them from the checkpoint's directory (their process is gone) and says so."""
    import os
    import subprocess
    import sys

    root, log_dir = first_run
    run = tmp_path / "go1_gaits_flat" / "killed_run"
    shutil.copytree(log_dir, run, ignore=shutil.ignore_patterns("events*", "git"))
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = run / f"model_3.pt.{dead.pid}.tmp"
    stale.write_bytes((log_dir / "model_2.pt").read_bytes()[:3000])  # what a killed torch.save leaves
    live = run / f"model_3.pt.{os.getppid()}.tmp"  # a running writer's file stays
    live.write_bytes(b"being written")
    other = run / "notes.123456789.tmp"  # not a checkpoint's temporary file
    other.write_text("mine")
    capfd.readouterr()
    resumed = train.main(
        ["--device", "cpu", "--max_iterations", "1", "--log_root", str(tmp_path / "logs"), "--resume"]
        + [str(run / "model_2.pt")]
    )
    err = capfd.readouterr().err
    assert not stale.exists() and live.exists() and other.exists()
    assert f"removed 1 stale temporary checkpoint file(s) of an interrupted save in {run}: {stale.name}" in err
    assert (Path(resumed) / "model_3.pt").is_file()


def test_help_states_the_resume_semantics(capsys):
    with pytest.raises(SystemExit) as e:
        train.parse_args(["--help"])
    assert e.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "NEW run directory" in text and "ADDITIONAL iterations" in text
    assert "re-initialised for the new env count" in text and "another ``--task`` is refused" in text


def test_task_of_an_old_checkpoint_comes_from_its_run_directory(first_run, tmp_path, capsys):
    """Checkpoints written before they recorded their task: ``logs/<task>/<run>/model_<it>.pt`` names it."""
    _, log_dir = first_run
    old = tmp_path / "logs" / "go1_gaits_flat" / "old_run"
    shutil.copytree(log_dir, old, ignore=shutil.ignore_patterns("events*", "git"))
    ckpt = torch.load(old / "model_2.pt", weights_only=False)
    del ckpt["task"]
    torch.save(ckpt, old / "model_2.pt")
    _fails_before_run_dir(
        ["--task", "go1_gaits", "--resume", str(old / "model_2.pt")], "'go1_gaits_flat'", capsys, tmp_path
    )


def test_cpu_run_without_num_envs_gets_the_cpu_default(capsys):
    args = train.parse_args(["--task", "go1_gaits_flat", "--device", "cpu"])
    env_cfg, _ = train.resolve_configs(args)
    assert env_cfg.num_envs == train.CPU_DEFAULT_NUM_ENVS < 4096
    assert f"using {train.CPU_DEFAULT_NUM_ENVS} envs" in capsys.readouterr().out
    args = train.parse_args(["--task", "go1_gaits_flat", "--device", "cpu", "--num_envs", "16"])
    assert train.resolve_configs(args)[0].num_envs == 16


# ------------------------------------------------------------- what a resume trains (issues 29 item 4, 34 items 1, 3)


def test_checkpoints_carry_their_configs_and_a_copied_one_resumes_with_them(first_run, tmp_path, capsys):
    """A checkpoint copied out of its run directory resumes with the configs saved in it (the first run's 4 steps
    per env), not the task's defaults (24), and says so; one with neither says it trains the task's configs."""
    _, log_dir = first_run
    ckpt = torch.load(log_dir / "model_2.pt", weights_only=False)
    assert ckpt["configs"]["train"]["runner"]["num_steps_per_env"] == 4 and ckpt["configs"]["env"]["num_envs"] == 16
    alone = tmp_path / "alone" / "model_2.pt"
    alone.parent.mkdir()
    shutil.copy(log_dir / "model_2.pt", alone)
    args = train.parse_args(["--resume", str(alone), "--device", "cpu"])
    env_cfg, train_cfg = train.resolve_configs(args)
    assert train_cfg.runner.num_steps_per_env == 4 and env_cfg.num_envs == 16 and args.task == "go1_gaits_flat"
    assert any("configs saved in" in n for n in args.notes)
    del ckpt["configs"]
    torch.save(ckpt, alone)
    args = train.parse_args(["--resume", str(alone), "--device", "cpu", "--num_envs", "16"])
    _, train_cfg = train.resolve_configs(args)
    assert train_cfg.runner.num_steps_per_env == 24
    assert any("training task go1_gaits_flat's current configs" in n for n in args.notes)


def test_a_plain_resume_says_where_the_runs_configs_differ_from_the_tasks(first_run, tmp_path):
    _, log_dir = first_run
    run = tmp_path / "go1_gaits_flat" / "old"
    shutil.copytree(log_dir, run, ignore=shutil.ignore_patterns("events*", "git"))
    env = yaml.safe_load((run / "env.yaml").read_text())
    del env["commands"]["gait_agreement_threshold"]  # a field added after this run was written
    env["noise"]["height_scan"] = 0.1
    (run / "env.yaml").write_text(yaml.safe_dump(env))
    args = train.parse_args(["--resume", str(run / "model_2.pt"), "--device", "cpu"])
    env_cfg, _ = train.resolve_configs(args)
    (note,) = [n for n in args.notes if "differ from task" in n]
    assert "train.runner.num_steps_per_env: run 4, task 24" in note and "env.noise.height_scan: run 0.1" in note
    assert "env.commands.gait_agreement_threshold" in note and "added since" in note and "--fresh_config" in note
    assert env_cfg.noise.height_scan == 0.1  # a plain resume still trains the run's configs
    args = train.parse_args(["--resume", str(run / "model_2.pt"), "--device", "cpu", "--fresh_config"])
    train.resolve_configs(args)
    assert not any("differ from task" in n for n in args.notes)
    # the run's env.yaml / train.yaml are there but unread on purpose: no note that they are missing
    assert not any("neither env.yaml" in n for n in args.notes)


def test_the_readmes_resume_of_the_shipped_policy_resolves():
    """``train.py --resume resources/policies/go1_gaits/model.pt`` (the README): the run's condition grid predates
    the regenerated dataset, so the dataset's is taken with a note instead of exit 2."""
    shipped = go1.resource_path("policies", "go1_gaits", "model.pt")
    args = train.parse_args(["--resume", str(shipped), "--device", "cpu", "--num_envs", "16"])
    env_cfg, train_cfg = train.resolve_configs(args)
    train.preflight(args, env_cfg, train_cfg)  # no ConfigError: the grid is the dataset's
    assert any("condition grid does not match the CAMP dataset" in n for n in args.notes)
    assert any("differ from task go1_gaits" in n for n in args.notes)


def test_command_grids_restart_from_the_initial_cells_on_request(first_run, tmp_path):
    from legged_gait.envs.mdp.commands import CommandSampler

    _, log_dir = first_run
    run = tmp_path / "go1_gaits_flat" / "grown"
    shutil.copytree(log_dir, run, ignore=shutil.ignore_patterns("events*", "git"))
    ckpt = torch.load(run / "model_2.pt", weights_only=False)
    ckpt["env_state_dict"]["command_sampler"]["weights"].fill_(1.0)  # every cell enabled
    torch.save(ckpt, run / "model_2.pt")
    argv = ["--device", "cpu", "--max_iterations", "1", "--log_root", str(tmp_path / "logs"), "--resume"]
    resumed = train.main([*argv, str(run / "model_2.pt"), "--command_grids", "initial"])
    weights = torch.load(Path(resumed) / "model_3.pt", weights_only=False)["env_state_dict"]["command_sampler"]
    initial = CommandSampler(16).initial_weights()
    assert torch.equal(weights["weights"], initial)  # 4 steps per env: no 10 s segment finished to grow them
    with pytest.raises(SystemExit):
        train.main(["--task", "go1_gaits_flat", "--device", "cpu", "--command_grids", "initial"])
