"""motion_gap pairs each tracked clip with the optimization clip it came from (``source_clip``) and refuses an
optimization file of another grid instead of pairing other clips."""

import numpy as np
import pytest

from legged_gait.scripts.motion_gap import paired_source_states


def _source(names, stances):
    params = np.array([[0.5, 0.5, 0.0, s, 2.0] for s in stances], dtype=np.float32)
    states = np.arange(len(names), dtype=np.float32)[:, None, None] * np.ones((1, 3, 30), dtype=np.float32)
    return {"gait_names": np.array(names), "gait_params": params, "states": states}


def test_sources_are_paired_by_source_clip():
    source = _source(["trotting", "pacing", "trotting"], [0.5, 0.5, 0.25])
    data = {
        "source_clip": np.array([2, 0]),
        "gait_names": np.array(["trotting", "trotting"]),
        "gait_params": source["gait_params"][[2, 0]],
    }
    np.testing.assert_array_equal(paired_source_states(data, source, "d.npz", "s.npz")[:, 0, 0], [2.0, 0.0])


@pytest.mark.parametrize("clips", [[1, 0], [2, 5]])
def test_another_grid_is_refused(clips):
    """Index 1 is a pacing clip (another gait); index 5 is past the file's end."""
    source = _source(["trotting", "pacing", "trotting"], [0.5, 0.5, 0.25])
    data = {
        "source_clip": np.array(clips),
        "gait_names": np.array(["trotting", "trotting"]),
        "gait_params": source["gait_params"][[2, 0]],
    }
    with pytest.raises(SystemExit, match="s.npz: not the optimization file d.npz was tracked from"):
        paired_source_states(data, source, "d.npz", "s.npz")
