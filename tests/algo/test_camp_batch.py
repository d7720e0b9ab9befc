"""CAMP's discriminator batch follows the env count (issue 26, item 10): at most one PPO mini-batch of transitions
(num_envs x num_steps_per_env / num_mini_batches), the paper's 4096 wherever a mini-batch holds that many."""

from __future__ import annotations

import pytest

from legged_gait.algo.config import CAMPCfg, TrainCfg
from legged_gait.algo.runner import GaitRunner
from legged_gait.tasks import task_configs
from tests.algo.dummy_env import DummyEnv, small_train_cfg, write_synthetic_camp_dataset


@pytest.mark.parametrize(
    "num_envs, steps, mini_batches, expected",
    [
        (4096, 24, 4, 4096),  # the paper's scale: a mini-batch holds 24576 transitions, the paper's 4096 stays
        (683, 24, 4, 4096),  # 4098 >= 4096
        (512, 24, 4, 3072),  # train.py's CPU default env count
        (16, 24, 4, 96),  # the README's small CPU run
        (16, 4, 4, 16),
        (1, 1, 4, 1),  # never 0
    ],
)
def test_the_discriminator_batch_is_at_most_one_ppo_mini_batch(num_envs, steps, mini_batches, expected):
    cfg = CAMPCfg()
    assert cfg.batch_size == 4096 and cfg.batch_scaling == "mini_batch"  # the defaults
    assert cfg.resolved_batch_size(num_envs, steps, mini_batches) == expected
    assert CAMPCfg(batch_size=64).resolved_batch_size(num_envs, steps, mini_batches) == min(64, expected)
    assert CAMPCfg(batch_scaling="fixed").resolved_batch_size(num_envs, steps, mini_batches) == 4096


def test_the_task_configs_keep_the_paper_batch_and_can_fix_it():
    _, train_cfg = task_configs("go1_gaits")
    camp, runner, alg = train_cfg.algorithm.camp, train_cfg.runner, train_cfg.algorithm
    assert camp.resolved_batch_size(4096, runner.num_steps_per_env, alg.num_mini_batches) == 4096
    _, fixed = task_configs("go1_gaits_flat", ["algorithm.camp.batch_scaling=fixed"])
    assert fixed.algorithm.camp.resolved_batch_size(16, 24, 4) == 4096
    assert TrainCfg().to_rsl_rl_dict()["algorithm"]["camp_cfg"]["batch_scaling"] == "mini_batch"


@pytest.mark.parametrize("scaling, expected", [("mini_batch", 8 * 24 // 4), ("fixed", 128)])
def test_the_runner_trains_the_discriminator_on_the_resolved_batch(scaling, expected, tmp_path, capfd):
    dataset = write_synthetic_camp_dataset(tmp_path / "camp_dataset.npz")
    cfg = small_train_cfg(dataset)  # 8 envs x 24 steps, 4 mini-batches, batch_size 128
    cfg["algorithm"]["camp_cfg"]["batch_scaling"] = scaling
    runner = GaitRunner(DummyEnv(num_envs=8, seed=0), cfg, log_dir=None)
    alg = runner.alg
    assert alg.disc_batch_size == expected
    sizes = []
    sample = alg.motion_data.sample

    def recorded(n, *args, **kwargs):
        sizes.append(n)
        return sample(n, *args, **kwargs)

    alg.motion_data.sample = recorded
    runner.learn(2)
    assert sizes and set(sizes) == {expected}  # one expert batch per discriminator step, of the resolved size
    err = capfd.readouterr().err
    if scaling == "mini_batch":
        assert "[CAMPPPO] discriminator batch 48 (algorithm.camp.batch_size 128 scaled to one PPO mini-batch" in err
    else:
        assert "[CAMPPPO] discriminator batch" not in err
