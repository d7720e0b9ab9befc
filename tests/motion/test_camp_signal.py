"""The CAMP style reward carries signal on the committed dataset (issue 13): a discriminator trained with the real
``DiscriminatorTrainer`` (gradient penalty) scores held-out expert transitions under their training conditions
clearly above policy-like negatives, and does not penalise speed itself. Small: two gaits, a small network.

On the tracked (simulated) clips the noisy negatives (0.5 x the state std) come closer to the expert than on the
optimization's clips (their own motion varies from cycle to cycle): 0.18 below it here, the time-shifted and
other-gait negatives 0.44 and 0.49 below."""

import numpy as np
import pytest

from legged_gait.analysis.camp_signal import SignalCfg, run
from legged_gait.motion.dataset import load_camp_dataset


@pytest.fixture(scope="module")
def signal():
    import torch

    torch.set_num_threads(1)
    data = load_camp_dataset()
    names = data["gait_names"].astype(str)
    freq, stance = data["gait_params"][:, 4], data["gait_params"][:, 3]
    keep = np.isin(names, ["trotting", "bounding"]) & np.isin(freq, [2.0, 4.0]) & (stance == 0.5) & ~data["paper"]
    small = {k: (v[keep] if v.ndim and v.shape[0] == len(names) else v) for k, v in data.items()}
    cfg = SignalCfg(steps=500, batch_size=256, hidden_dims=(128, 64), learning_rate=1e-3, holdout_every=3)
    result, _ = run(small, cfg, baseline=False)
    return result


def test_held_out_expert_scores_above_negatives(signal):
    expert = signal["held_out_expert"]
    assert signal["held_out_clips"] >= 6 and signal["train_clips"] >= 12
    assert expert > 0.7
    margins = {"noisy": 0.15, "time-shifted": 0.3, "other gait": 0.3}
    for kind, value in signal["negatives"].items():
        assert expert > value + margins[kind], (kind, value, expert)


def test_no_penalty_for_speed_itself(signal):
    vx = np.array(signal["per_clip"]["vx"])
    rs = np.array(signal["per_clip"]["r_s"])
    fast_or_backward = np.abs(vx - 0.5) > 0.4
    assert fast_or_backward.sum() >= 2
    assert rs[fast_or_backward].mean() > 0.6
    assert rs[fast_or_backward].mean() > rs.mean() - 0.15
