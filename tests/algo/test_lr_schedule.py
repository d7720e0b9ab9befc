"""rsl-rl's adaptive-KL rule (`legged_gait.algo.lr_schedule`): host and device paths give the same rates."""

from __future__ import annotations

import torch

from legged_gait.algo.lr_schedule import LR_MAX, LR_MIN, AdaptiveKLRate

DESIRED_KL = 0.01


def run(kls: list[float], active: bool, start: float = 1e-3) -> list[float]:
    param = torch.nn.Parameter(torch.zeros(3))
    opt = torch.optim.Adam([param], lr=start)
    rate = AdaptiveKLRate(opt, start, "cpu")
    rate.bind(active)
    seen = []
    for kl in kls:
        rate.step(torch.tensor(kl), DESIRED_KL, active, rank=0, world_size=1)
        seen.append(rate.read(active))
        assert float(opt.param_groups[0]["lr"]) == seen[-1]  # the optimizer steps with the schedule's rate
    return seen


def test_the_rule_lowers_on_a_large_kl_raises_on_a_small_one_and_clamps():
    rates = run([0.03, 0.01, 0.001, 0.0], active=False)
    assert rates[0] == 1e-3 / 1.5  # KL > 2 * desired
    assert rates[1] == rates[0]  # within [desired / 2, 2 * desired]
    assert rates[2] == rates[1] * 1.5  # 0 < KL < desired / 2
    assert rates[3] == rates[2]  # KL == 0 leaves it
    assert run([0.001] * 40, active=False)[-1] == LR_MAX
    assert run([1.0] * 40, active=False)[-1] == LR_MIN


def test_the_device_schedule_gives_rsl_rl_host_rates():
    kls = [0.03, 0.001, 0.001, 0.05, 0.004, 0.02, 0.0001] * 5
    assert run(kls, active=True) == run(kls, active=False)


def test_setting_the_rate_sets_host_and_device_copies():
    param = torch.nn.Parameter(torch.zeros(3))
    opt = torch.optim.Adam([param], lr=1e-3)
    rate = AdaptiveKLRate(opt, 1e-3, "cpu")
    rate.set(2e-4, active=True)
    assert rate.host == 2e-4 and float(rate.rate) == 2e-4 and opt.param_groups[0]["lr"] == 2e-4
