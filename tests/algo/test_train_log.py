"""The training log (issue 34): a compact line per iteration by default, rsl-rl's block behind --log_format full; the
discriminator's statistics filed under CAMP/, not Loss/; no terrain rows on the flat task; no escape codes when
stdout is not a terminal; the final checkpoint's path at the end."""

from __future__ import annotations

from pathlib import Path

import pytest

from legged_gait.algo.train_log import LEGACY_TAGS, compact_line, eta_seconds, full_block, split_statistics

STATS = {"value": 0.61, "surrogate": -0.01, "disc": 1.42, "disc_accuracy": 0.84, "style_reward": 0.795}
EXTRAS = {
    "Gait_LinVelError/walk": 0.2,
    "Gait_LinVelError/trot": 0.4,
    "Gait_LinVelError/adaptive": 0.5,
    "Gait_LinVelError/pace": 0.0,  # no pace episode has ended: its running means read 0
    "Gait_Length_s/pace": 0.0,
    "Gait_Length_s/trot": 3.2,
    "Curriculum/terrain_level_mean": 1.25,
    "Episode_Reward/tracking_lin_vel": 0.3,
}


def test_statistics_that_are_not_losses_go_to_camp():
    losses, other = split_statistics({**STATS, "disc_expert": 0.2, "hrl_phase": 1.0})
    assert set(losses) == {"value", "surrogate", "disc"}
    assert other == {
        "CAMP/disc_accuracy": 0.84,
        "CAMP/style_reward": 0.795,
        "CAMP/disc_expert": 0.2,
        "Train/hrl_phase": 1.0,
    }
    assert LEGACY_TAGS["Loss/style_reward"] == "CAMP/style_reward"


def test_compact_line_has_the_fields_a_person_checks_first():
    eta = eta_seconds(total_time=10.0, it=4, start_it=0, total_it=100)  # 5 done in 10 s, 95 to go
    assert eta == pytest.approx(190.0)
    line = compact_line(4, 100, 2.0, eta, STATS, EXTRAS, mean_reward=3.214, mean_length=412.4)
    assert "\n" not in line and "\033" not in line
    assert line == (
        "Learning iteration 4/100 | reward 3.21 | ep_len 412 | v_err 0.30 m/s (adaptive 0.50) | terrain 1.25 | "
        "style 0.80 | D_acc 0.84 | 2.00 s/it | ETA 0:03:10"
    )
    # nothing logged yet (no finished episode), flat task (no terrain), discriminator off: those fields are left out
    bare = compact_line(0, 10, 1.0, 9.0, {"value": 1.0}, {}, None, None)
    assert bare == "Learning iteration 0/10 | 1.00 s/it | ETA 0:00:09"


def test_full_block_names_camp_statistics_and_uses_escape_codes_only_on_a_terminal():
    args = (3, 10, "run", 384, 376.0, 0.3, 0.7, 4.0, 6.0, STATS, EXTRAS, 3.2, 400.0, 0.2)
    plain, bold = full_block(*args, tty=False), full_block(*args, tty=True)
    assert "\033" not in plain and "\033[1m" in bold
    assert "Mean value loss: 0.6100" in " ".join(plain.split()) and "Mean disc loss:" in plain
    assert "D accuracy: 0.8400" in " ".join(plain.split()) and "Style reward: 0.7950" in " ".join(plain.split())
    assert "disc_accuracy loss" not in plain and "style_reward loss" not in plain
    assert "Curriculum/terrain_level_mean: 1.2500" in " ".join(plain.split())


def test_the_flat_task_logs_no_terrain_rows(flat_env):
    import torch

    flat_env.reset()
    _, _, _, extras = flat_env.step(torch.zeros(flat_env.num_envs, 12))
    keys = set(extras["log"])
    assert "Episode/length_s" in keys and not [k for k in keys if k.startswith("Curriculum/terrain")]


@pytest.fixture
def flat_env():
    from legged_gait.tasks import make_env

    return make_env("go1_gaits_flat", num_envs=4, device="cpu", overrides=["noise.enabled=false"])


def test_a_training_run_prints_one_line_per_iteration_and_its_final_checkpoint(tmp_path, capsys):
    """stdout is not a terminal here (pytest captures it): no escape codes; the CAMP statistics reach TensorBoard
    under CAMP/, not Loss/."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from legged_gait.scripts import train

    argv = ["--task", "go1_gaits_flat", "--num_envs", "8", "--device", "cpu", "--max_iterations", "2"]
    fast = ["runner.num_steps_per_env=4", "algorithm.camp.batch_size=16", "runner.save_interval=10"]
    run = train.main([*argv, "--log_root", str(tmp_path), "--set", *fast])
    out = capsys.readouterr().out
    lines = [ln for ln in out.splitlines() if ln.startswith("Learning iteration")]
    assert [ln.split(" |")[0] for ln in lines] == ["Learning iteration 0/2", "Learning iteration 1/2"]
    assert all("s/it | ETA" in ln and "D_acc" in ln and "style" in ln for ln in lines), lines
    assert "\033" not in out and "terrain" not in out and "####" not in out and "Mean value loss" not in out
    final = Path(run) / "model_1.pt"
    assert out.strip().splitlines()[-1] == f"[train] done; final checkpoint: {final}" and final.is_file()
    acc = EventAccumulator(str(run), size_guidance={"scalars": 0})
    acc.Reload()
    tags = set(acc.Tags()["scalars"])
    assert {"CAMP/disc_accuracy", "CAMP/style_reward", "Loss/disc", "Loss/value"} <= tags
    assert not {"Loss/disc_accuracy", "Loss/style_reward"} & tags
    assert not [t for t in tags if t.startswith("Curriculum/terrain")]


def test_log_format_full_prints_rsl_rls_block(tmp_path, capsys):
    from legged_gait.scripts import train

    argv = ["--task", "go1_gaits_flat", "--num_envs", "8", "--device", "cpu", "--max_iterations", "1"]
    fast = ["runner.num_steps_per_env=4", "algorithm.camp.batch_size=16"]
    train.main([*argv, "--log_root", str(tmp_path), "--log_format", "full", "--set", *fast])
    out = " ".join(capsys.readouterr().out.split())
    assert "Learning iteration 0/1" in out and "Mean value loss:" in out and "D accuracy:" in out
    assert "Mean disc_accuracy loss" not in out and "\033" not in out and "terrain_level" not in out


def test_export_scalars_reads_an_old_runs_loss_tags_under_the_new_names(tmp_path):
    from torch.utils.tensorboard import SummaryWriter

    from legged_gait.analysis.scalars import read_scalars
    from legged_gait.scripts import export_scalars

    writer = SummaryWriter(log_dir=str(tmp_path))
    for it in range(3):  # a run logged before the split
        writer.add_scalar("Loss/style_reward", 0.5 + it, it)
        writer.add_scalar("Loss/disc", 1.0, it)
    writer.close()
    scalars = read_scalars(tmp_path)
    assert [v for _, _, v in scalars["CAMP/style_reward"]] == [0.5, 1.5, 2.5]
    assert "Loss/style_reward" not in scalars and "Loss/disc" in scalars
    assert "CAMP/style_reward" in export_scalars.DEFAULT_TAGS and "CAMP/disc_accuracy" in export_scalars.DEFAULT_TAGS
