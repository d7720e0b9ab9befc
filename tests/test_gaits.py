"""The gait table and the layouts derived from it (legged_gait/gaits.py)."""

from __future__ import annotations

import math
from typing import get_args

import numpy as np
import pytest
import torch

from legged_gait import gaits
from legged_gait.gaits import (
    CAMP_GAITS,
    CAMP_STANCE,
    ENV_GAIT_NAMES,
    GAIT_LABELS,
    GAIT_NAMES,
    GAITS,
    WORLD_GAITS,
    GaitName,
    WorldGait,
    camp_condition,
    condition_grid,
    gait_vector,
    leg_phases,
)


def test_gait_table_matches_paper():
    assert list(GAITS) == ["walk", "trot", "pace", "pronk", "bound"]
    assert GAITS["walk"] == (0.5, 0.25, 0.75)
    assert GAITS["trot"] == (0.5, 0.5, 0.0)
    assert GAITS["pace"] == (0.5, 0.0, 0.5)
    assert GAITS["pronk"] == (0.0, 0.0, 0.0)
    assert GAITS["bound"] == (0.0, 0.5, 0.5)
    assert CAMP_STANCE == {"walk": 0.75, "trot": 0.5, "pace": 0.5, "pronk": 0.5, "bound": 0.5}
    assert CAMP_GAITS["walking"] == (0.5, 0.25, 0.75, 0.75) and ENV_GAIT_NAMES["bounding"] == "bound"
    assert GAIT_LABELS["pronk"] == "Pronking"


def test_every_name_and_literal_comes_from_the_table():
    assert get_args(GaitName) == GAIT_NAMES == tuple(g.name for g in gaits.GAIT_TABLE)
    assert get_args(WorldGait) == WORLD_GAITS == (*GAIT_NAMES, "standing")
    assert gaits.STANDING_ID == gaits.NUM_GAITS == len(GAIT_NAMES)
    assert gaits.gait("pace").offsets == GAITS["pace"]
    with pytest.raises(ValueError, match="gallop.*walk"):
        gaits.gait("gallop")


def test_leg_phases_torch_and_numpy_agree():
    rng = np.random.default_rng(0)
    phi1, offsets = rng.uniform(0, 3, size=7), rng.uniform(0, 1, size=(7, 3))
    ours = leg_phases(phi1, offsets)
    torch_out = leg_phases(torch.tensor(phi1), torch.tensor(offsets))
    np.testing.assert_allclose(torch_out.numpy(), ours, atol=1e-12)
    np.testing.assert_allclose(ours[:, 0], np.mod(phi1, 1.0))
    np.testing.assert_allclose(ours[:, 1:], np.mod(phi1[:, None] + offsets, 1.0))
    assert leg_phases(np.asarray(0.25), np.array(GAITS["walk"])).shape == (4,)


def test_gait_vector_layout_on_both_sides():
    phi1 = torch.tensor([0.0, 0.25, 0.6])
    out = gait_vector(phi1, torch.tensor(GAITS["walk"]), 2.0, torch.tensor([0.5, 0.6, 0.7]), 0.3)
    assert out.shape == (3, 8)
    torch.testing.assert_close(out[:, 0], torch.sin(2 * math.pi * phi1))
    torch.testing.assert_close(out[:, 1], torch.cos(2 * math.pi * phi1))
    torch.testing.assert_close(out[:, 2:5], torch.tensor([GAITS["walk"]] * 3))
    torch.testing.assert_close(out[:, 5:], torch.tensor([[2.0, 0.5, 0.3], [2.0, 0.6, 0.3], [2.0, 0.7, 0.3]]))
    deploy = gait_vector(0.6, GAITS["walk"], 2.0, 0.7, 0.3)
    assert deploy.dtype == np.float32 and deploy.shape == (8,)
    np.testing.assert_allclose(deploy, out[2].numpy(), atol=1e-6)


def test_camp_condition_is_the_dataset_layout():
    off = torch.tensor([GAITS["bound"]])
    torch.testing.assert_close(
        camp_condition(off, torch.tensor([0.5]), torch.tensor([3.0])), torch.tensor([[0.0, 0.5, 0.5, 0.5, 3.0]])
    )
    np.testing.assert_array_equal(camp_condition(GAITS["bound"], 0.5, 3.0), [0.0, 0.5, 0.5, 0.5, 3.0])


def test_condition_grid_of_clips_uses_the_table_names():
    names = np.array(["trotting", "trotting", "bounding", "trotting"])
    params = np.array(
        [[0.5, 0.5, 0, 0.5, 2.0], [0.5, 0.5, 0, 0.5, 2.0], [0, 0.5, 0.5, 0.375, 4.0], [0.5, 0.5, 0, 0.25, 3.0]]
    )
    assert condition_grid(names, params) == {"trot": [(0.25, 3.0), (0.5, 2.0)], "bound": [(0.375, 4.0)]}
