"""CAMPPPO on the real physics env (go1_gaits_flat, 32 worlds on the CPU) and the committed CAMP dataset:
a short run lowers the supervised estimator loss and the discriminator loss (measured here: estimator
0.039 -> 0.010, discriminator 1.06 -> 0.16 over 15 iterations)."""

import torch

from legged_gait.algo.runner import GaitRunner
from legged_gait.envs import get_task, task_configs

ITERATIONS = 15


def test_short_training_on_the_real_env_lowers_estimator_and_discriminator_losses():
    env_cfg, train_cfg = task_configs(
        "go1_gaits_flat", ["runner.num_steps_per_env=8", "algorithm.camp.batch_size=256"], num_envs=32
    )
    torch.manual_seed(0)
    env = get_task("go1_gaits_flat").env_cls(env_cfg, device="cpu")
    runner = GaitRunner(env, train_cfg.to_rsl_rl_dict(), log_dir=None, device="cpu")
    history = []
    update = runner.alg.update

    def recording_update():
        losses = update()
        history.append(losses)
        return losses

    runner.alg.update = recording_update
    runner.learn(ITERATIONS)
    assert len(history) == ITERATIONS
    for key in ("estimator", "disc"):
        values = [h[key] for h in history]
        first, last = sum(values[:3]) / 3, sum(values[-3:]) / 3
        assert last < 0.6 * first, (key, values)
    assert history[-1]["disc_accuracy"] > 0.9
    assert all(torch.isfinite(torch.tensor(h["value"])) for h in history)
