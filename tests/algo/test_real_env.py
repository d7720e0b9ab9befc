"""CAMPPPO on the real physics env (go1_gaits_flat, 32 worlds on the CPU) and the committed CAMP dataset:
a short run lowers the supervised estimator loss, measured on a fixed batch of the env's own transitions, and
the discriminator loss. (The estimator loss of each iteration's own rollout is no measure of learning: the
robots' motion, and with it the velocities to estimate, changes from one iteration to the next.)"""

import torch

from legged_gait.algo.runner import GaitRunner
from legged_gait.tasks import get_task, task_configs

ITERATIONS = 15


def test_short_training_on_the_real_env_lowers_estimator_and_discriminator_losses():
    # the paper's objective (no mirror loss, the task's extra actor term): what this test measures is the supervised
    # estimator and the discriminator of CAMPPPO (with the mirror loss 15 iterations lowered the estimator loss 13 %)
    overrides = ["runner.num_steps_per_env=8", "algorithm.camp.batch_size=256", "algorithm.symmetry.mirror_loss_coef=0"]
    env_cfg, train_cfg = task_configs("go1_gaits_flat", overrides, num_envs=32)
    torch.manual_seed(0)
    env = get_task("go1_gaits_flat").env_cls(env_cfg, device="cpu")
    runner = GaitRunner(env, train_cfg.to_rsl_rl_dict(), log_dir=None, device="cpu")
    held_out = torch.cat([env.step(0.2 * torch.randn(32, 12))[0].clone() for _ in range(20)])  # (640,) obs

    def estimator_mse() -> float:
        with torch.no_grad():
            v_hat = runner.alg.actor.features(held_out).velocity
        return float((v_hat - held_out["base_lin_vel"]).square().mean())

    before = estimator_mse()
    history = []
    update = runner.alg.update

    def recording_update():
        losses = update()
        history.append(losses)
        return losses

    runner.alg.update = recording_update
    runner.learn(ITERATIONS)
    assert len(history) == ITERATIONS
    after = estimator_mse()
    assert after < 0.85 * before, (before, after)  # measured: 0.071 -> 0.057 m^2/s^2
    disc = [h["disc"] for h in history]
    assert sum(disc[-3:]) / 3 < 0.6 * sum(disc[:3]) / 3, disc
    assert history[-1]["disc_accuracy"] > 0.9
    assert all(torch.isfinite(torch.tensor(h["value"])) for h in history)
