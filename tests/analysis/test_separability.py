"""The held-out classifier test of the motion prior's gap: it cannot tell a set from a noisy copy of itself, it
tells clips apart whose joint positions differ, and only on the part of the state that differs. Small network."""

import numpy as np
import pytest
import torch

from legged_gait.analysis.separability import ClassifierCfg, separability
from legged_gait.motion.dataset import JOINT_POS, load_camp_dataset

SMALL = ClassifierCfg(hidden_dims=(64, 64), steps=300, batch_size=256, holdout_every=3)


@pytest.fixture(scope="module")
def clips():
    torch.set_num_threads(1)
    data = load_camp_dataset()
    keep = np.arange(0, len(data["gait_names"]), max(len(data["gait_names"]) // 45, 1))[:45]
    return data["states"][keep], data["gait_params"][keep], data["gait_names"][keep]


def test_a_set_and_its_noisy_copy_are_indistinguishable(clips):
    states, params, names = clips
    rng = np.random.default_rng(0)
    noisy = states + rng.normal(0.0, 1e-3, states.shape).astype(np.float32)
    result = separability(states, noisy, params, names, SMALL, parts=("all",))
    assert result["held_out_clips"] == 15 and result["train_clips"] == 30
    assert result["accuracy"]["all"] < 0.6


def test_shifted_joint_positions_are_told_apart_on_the_joints_only(clips):
    states, params, names = clips
    shifted = states.copy()
    shifted[..., JOINT_POS] += 0.15
    valid = np.ones(len(states), dtype=bool)
    valid[:3] = False  # left out of both sets
    result = separability(states, shifted, params, names, SMALL, valid=valid, parts=("joint_pos", "base_vel"))
    assert result["accuracy"]["joint_pos"] > 0.9
    assert result["accuracy"]["base_vel"] < 0.6
    assert result["train_clips"] + result["held_out_clips"] == len(states) - 3


def test_sets_must_be_paired(clips):
    states, params, names = clips
    with pytest.raises(ValueError, match="paired"):
        separability(states, states[:-1], params, names, SMALL)
    with pytest.raises(ValueError, match="unknown state parts"):
        separability(states, states, params, names, SMALL, parts=("feet",))
