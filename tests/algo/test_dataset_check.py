"""The training loader (MotionDataset) validates a CAMP dataset on load: corrupt copies of the shipped dataset fail
naming the file and the bad clip; the shipped dataset and bare states + gait_params files still load."""

from __future__ import annotations

import numpy as np
import pytest

from legged_gait.algo.camp import MotionDataset, check_camp_dataset_file
from legged_gait.robots import go1


def corrupt_copy(tmp_path, name, **changes):
    data = dict(np.load(go1.CAMP_DATASET))
    for key, fn in changes.items():
        if fn is None:
            data.pop(key)
        else:
            data[key] = fn(data[key].copy())
    path = tmp_path / f"{name}.npz"
    np.savez(path, **data)
    return path


def _nan_half(s):
    s[::2, 3] = np.nan
    return s


def _one_inf(s):
    s[6, 20, 0] = np.inf
    return s


def _scaled_velocities(s):
    s[8, :, 12:] *= 1000.0  # velocities only: joint positions stay inside the limits
    return s


@pytest.mark.parametrize(
    "name, changes, message",
    [
        ("nan", {"states": _nan_half}, r"clip 0 \(walking\): states has non-finite values \(and \d+ more bad clip"),
        ("inf", {"states": _one_inf}, r"clip 6 \(pronking\): states has non-finite values"),
        ("scaled", {"states": _scaled_velocities}, r"clip 8 \(bounding\): .*joint velocities up to .* wrong units"),
        ("missing", {"fps": None, "grf": None}, r"misses keys \['grf', 'fps'\]"),
        ("fps", {"fps": lambda f: np.array(100)}, r"fps is 100, expected 50"),
    ],
)
def test_corrupt_dataset_fails_on_load_naming_file_and_clip(tmp_path, name, changes, message):
    path = corrupt_copy(tmp_path, name, **changes)
    with pytest.raises(ValueError, match=message) as e:
        MotionDataset(path, expected_fps=50.0)
    assert str(e.value).startswith(f"{path}: ") and "\n" not in str(e.value)


def _one_clip_too_fast(command):
    command[5, 0] = command[5, 0] * 1.2 + 0.06  # 20 % + 6 cm/s faster than the clip moves
    return command


def test_a_clip_off_its_command_speed_fails_naming_the_clip(tmp_path):
    """The speed check: a clip whose mean base-frame speed is off its command by more than 10 % (at least 5 cm/s)."""
    path = corrupt_copy(tmp_path, "speed", command=_one_clip_too_fast)
    data = dict(np.load(path))
    data["speed"] = data["command"][:, 0].copy()
    np.savez(path, **data)
    with pytest.raises(ValueError, match=r"clip 5 \(\w+\): base speed off the command by more than 10 %") as e:
        MotionDataset(path, expected_fps=50.0)
    assert str(e.value).startswith(f"{path}: ")


def test_shipped_and_bare_files_load(tmp_path):
    check_camp_dataset_file(go1.CAMP_DATASET)
    data = np.load(go1.CAMP_DATASET)
    clips, frames = data["states"].shape[:2]
    assert len(MotionDataset(go1.CAMP_DATASET, expected_fps=50.0)) == clips * (frames - 1)
    states = np.zeros((2, 5, 30), dtype=np.float32)
    states[1, 2:] = np.nan  # a bare states + gait_params file is the loader's minimal format: not validated
    np.savez(tmp_path / "bare.npz", states=states, gait_params=np.zeros((2, 5)))
    assert len(MotionDataset(tmp_path / "bare.npz")) == 5
    with pytest.raises(ValueError, match="misses keys"):
        MotionDataset(tmp_path / "bare.npz", validate=True)


def test_unreadable_file_names_the_file(tmp_path):
    bad = tmp_path / "camp.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(ValueError, match=r"camp.npz: not a readable CAMP dataset"):
        MotionDataset(bad)
