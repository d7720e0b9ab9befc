"""TensorState: restore in place, reject shape mismatches, re-initialise per-env state on another env count."""

import pytest
import torch

from legged_gait.envs.mdp.commands import CommandSampler
from legged_gait.envs.mdp.curriculum import TerrainCurriculum
from legged_gait.envs.mdp.gait import GaitClock


def test_same_env_count_restores_everything_in_place():
    a = TerrainCurriculum(5, 5, 16)
    a.levels.fill_(3)
    b = TerrainCurriculum(5, 5, 16)
    ref = b.levels
    assert b.load_state_dict(a.state_dict()) == []
    assert b.levels is ref and torch.equal(b.levels, a.levels)


@pytest.mark.parametrize("old_n, new_n", [(16, 8), (8, 64)])
def test_another_env_count_reinitialises_per_env_state_and_keeps_the_grids(old_n, new_n):
    old = CommandSampler(old_n)
    old.weights.uniform_()  # curriculum progress (per curriculum, not per env)
    old.steps.fill_(7.0)
    new = CommandSampler(new_n)
    fresh_steps = new.steps.clone()
    with pytest.warns(UserWarning, match=rf"saved state has {old_n} envs, this one {new_n}"):
        names = new.load_state_dict(old.state_dict(), per_env="reinit")
    assert set(names) == {
        "cells",
        "curriculum_ids",
        "lin_sum",
        "ang_sum",
        "gait_sum",
        "steps",
        "heading",
        "heading_mode",
    }
    assert torch.equal(new.weights, old.weights)  # kept
    assert torch.equal(new.steps, fresh_steps) and new.steps.shape == (new_n,)  # re-initialised

    terrain_old, terrain_new = TerrainCurriculum(5, 5, old_n), TerrainCurriculum(5, 5, new_n)
    with pytest.warns(UserWarning, match="levels, types, agile, active re-initialised"):
        terrain_new.load_state_dict(terrain_old.state_dict(), per_env="reinit")
    assert terrain_new.levels.shape == (new_n,)

    clock_old, clock_new = GaitClock(old_n), GaitClock(new_n)
    with pytest.warns(UserWarning):
        clock_new.load_state_dict(clock_old.state_dict(), per_env="reinit")
    assert clock_new.offsets.shape == (new_n, 3)


def test_other_shape_mismatches_still_fail_by_name():
    a, b = TerrainCurriculum(5, 5, 16), TerrainCurriculum(5, 5, 16)
    state = a.state_dict()
    state["levels"] = torch.zeros(16, 2, dtype=torch.long)  # not a different env count: a different layout
    with pytest.raises(ValueError, match="levels has shape"):
        b.load_state_dict(state, per_env="reinit")
    s1, s2 = CommandSampler(8), CommandSampler(8)
    state = s1.state_dict()
    state["weights"] = state["weights"][:, :-1]  # another command grid
    with pytest.raises(ValueError, match="weights has shape"):
        s2.load_state_dict(state, per_env="reinit")


def test_another_env_count_is_an_error_by_default():
    with pytest.raises(ValueError, match="levels has shape"):
        TerrainCurriculum(5, 5, 8).load_state_dict(TerrainCurriculum(5, 5, 16).state_dict())


def test_state_of_an_older_checkpoint_without_new_tensors_loads():
    """State added after a checkpoint was written (the heading commands of 2026-12-17) keeps the constructor's value,
    with a warning naming it; everything the checkpoint has is restored."""
    old = CommandSampler(8)
    old.weights.uniform_()
    state = {k: v for k, v in old.state_dict().items() if k not in ("heading", "heading_mode")}
    new = CommandSampler(8)
    fresh = new.heading.clone()
    with pytest.warns(UserWarning, match="lacks heading, heading_mode"):
        assert new.load_state_dict(state) == []
    assert torch.equal(new.weights, old.weights) and torch.equal(new.heading, fresh)
