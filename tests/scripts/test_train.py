"""train.py end to end on the CPU: 16 envs, 3 iterations, checkpoint, --resume, export; bad input fails early."""

import json
from pathlib import Path

import pytest
import torch
import yaml

from legged_gait.scripts import export_policy, train

FAST = ["runner.num_steps_per_env=4", "algorithm.camp.batch_size=64", "runner.save_interval=1"]


@pytest.fixture(scope="module")
def first_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("logs")
    log_dir = train.main(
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
    return root, Path(log_dir)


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
    from legged_gait.scripts import export_scalars

    _, log_dir = first_run
    out = export_scalars.main([str(log_dir), "--out", str(tmp_path)])
    rows = (out / "scalars.csv").read_text().splitlines()
    tags = {r.split(",")[1] for r in rows[1:]}
    assert {"Loss/estimator", "Loss/disc", "Episode_Reward/tracking_lin_vel"} <= tags
    assert (out / "curves.png").stat().st_size > 10_000


def test_resume_continues_iteration_and_export_matches_actor(first_run):
    root, log_dir = first_run
    resumed = train.main(
        [
            "--task",
            "go1_gaits_flat",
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
    ckpt = torch.load(Path(resumed) / "model_3.pt", weights_only=False)
    assert ckpt["iter"] == 3
    # the resumed run took the configs of the first run
    assert yaml.safe_load((Path(resumed) / "train.yaml").read_text())["runner"]["num_steps_per_env"] == 4

    paths = export_policy.main(["--checkpoint", str(Path(resumed) / "model_3.pt"), "--out", str(root / "exp")])
    meta = json.loads(Path(paths["json"]).read_text())
    assert meta["source_checkpoint"]["iteration"] == 3
    policy = torch.jit.load(paths["jit"])
    from legged_gait.algo.policy_io import load_actor
    from legged_gait.envs.spec import zero_observations

    actor, _ = load_actor(Path(resumed) / "model_3.pt")
    obs = zero_observations(8)
    for k in obs.keys():
        obs[k] = torch.randn_like(obs[k])
    obs["proprio"] = obs["proprio_history"][:, -42:]
    for mode in (0.0, 1.0):
        obs["group"].fill_(mode)
        expected = actor(obs)
        got = policy(obs["proprio_history"], obs["command"], obs["gait"], torch.full((8, 1), mode))
        torch.testing.assert_close(got, expected, atol=1e-5, rtol=1e-5)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--task", "go1_trot"], "go1_trot"),
        (["--device", "tpu"], "--device"),
        (["--set", "algorithm.framework=hierarchical"], "framework"),
        (["--set", "env.terrain.mesh_type=trimesh"], "mesh_type"),
        (["--resume", "/nonexistent/model_1.pt"], "--resume"),
    ],
)
def test_bad_input_fails_before_any_simulation(argv, message, capsys):
    with pytest.raises(SystemExit) as e:
        train.main(["--device", "cpu", *argv])
    assert e.value.code == 2
    assert message in capsys.readouterr().err


def test_cpu_run_without_num_envs_gets_the_cpu_default(capsys):
    args = train.parse_args(["--task", "go1_gaits_flat", "--device", "cpu"])
    env_cfg, _ = train.resolve_configs(args)
    assert env_cfg.num_envs == train.CPU_DEFAULT_NUM_ENVS < 4096
    assert f"using {train.CPU_DEFAULT_NUM_ENVS} envs" in capsys.readouterr().out
    args = train.parse_args(["--task", "go1_gaits_flat", "--device", "cpu", "--num_envs", "16"])
    assert train.resolve_configs(args)[0].num_envs == 16
