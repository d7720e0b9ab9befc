"""Adding a gait is one row of the gait table plus a dataset with clips of it (issue 25, "done when").

A subprocess loads `legged_gait/gaits.py` with one more row (a toy "gallop"), writes a toy "regenerated" CAMP dataset
(the committed one plus clips labelled with the new gait and its parameters) and checks that every name, Literal,
table column, condition grid and the env pick the gait up, and that a dataset without its clips is refused where the
configs are resolved. The condition grid of a run comes from the dataset it trains with (`tasks.resolve_condition_grid`,
train preflight: `tasks.check_condition_grid_matches`).
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

from legged_gait.motion.dataset import read_condition_grid
from legged_gait.robots.go1 import CAMP_DATASET
from legged_gait.tasks import check_condition_grid_matches, task_configs
from legged_gait.utils.config import ConfigError

TOY_GAIT = """
import pathlib, sys, types

import legged_gait

path = pathlib.Path(legged_gait.__file__).parent / "gaits.py"
src = path.read_text()
last = '    Gait("bound", (0.0, 0.5, 0.5), 0.5, "Bounding", "bounding"),\\n'
assert src.count(last) == 1
src = src.replace(last, last + '    Gait("gallop", (0.1, 0.6, 0.7), 0.4, "Galloping", "galloping"),\\n')  # the one row
mod = types.ModuleType("legged_gait.gaits")
mod.__file__ = str(path)
sys.modules["legged_gait.gaits"] = mod
exec(compile(src, str(path), "exec"), mod.__dict__)
legged_gait.gaits = mod

import numpy as np
import torch
from typing import get_args

from legged_gait.analysis.conditions import COMMON_COLUMNS
from legged_gait.analysis.latent_space import default_skills
from legged_gait.envs.worlds import WORLD_GAITS, WorldCfg
from legged_gait.gaits import ENV_GAIT_NAMES, GAIT_NAMES, NUM_GAITS, GaitName
from legged_gait.motion.dataset import CAMP_GAITS
from legged_gait.robots.go1 import CAMP_DATASET
from legged_gait.tasks import make_env, task_configs
from legged_gait.utils.config import ConfigError, check_config

assert GAIT_NAMES[-1] == "gallop" and NUM_GAITS == 6 and get_args(GaitName) == GAIT_NAMES
assert "gallop" in WORLD_GAITS and CAMP_GAITS["galloping"] == (0.1, 0.6, 0.7, 0.4)
assert ENV_GAIT_NAMES["galloping"] == "gallop"
assert COMMON_COLUMNS[-1].name == "Galloping" and COMMON_COLUMNS[-1].gait == "gallop"
assert "Galloping 2Hz" in [s.label for s in default_skills()]
check_config(WorldCfg(gait="gallop", freq=2.0))

# the committed dataset has no clips of the new gait: refused where the configs are resolved
try:
    task_configs("go1_gaits_flat")
    raise AssertionError("a gait without clips was accepted")
except ConfigError as e:
    assert "gallop" in str(e), e

# the "regenerated" dataset: the committed clips plus gallop clips (bound's motion, the new gait's parameters)
with np.load(CAMP_DATASET) as f:
    data = {k: f[k] for k in f.files}
src_clips = np.flatnonzero(data["gait_names"] == "bounding")
gp = data["gait_params"][src_clips].copy()
gp[:, :4] = (0.1, 0.6, 0.7, 0.4)
out = {}
for k, v in data.items():
    if v.ndim >= 1 and v.shape[0] == len(data["gait_names"]) and k != "joint_names":
        if k == "gait_names":
            out[k] = np.concatenate([v, np.full(len(src_clips), "galloping")])
        else:
            out[k] = np.concatenate([v, (gp if k == "gait_params" else v[src_clips]).astype(v.dtype)])
    else:
        out[k] = v
path = sys.argv[1]
np.savez(path, **out)

env_cfg, train_cfg = task_configs(
    "go1_gaits_flat",
    [f"algorithm.camp.dataset_path={path}", "env.gait.common_gaits=[gallop]", "env.gait.standing_prob=0"],
    num_envs=4,
)
assert sorted(env_cfg.gait.condition_grid["gallop"]) == sorted({(0.4, round(float(f), 4)) for f in gp[:, 4]})
env = make_env("go1_gaits_flat", device="cpu", env_cfg=env_cfg)
env.reset()
for _ in range(3):
    env.step(torch.zeros(4, 12))
common = env.is_common
assert common.any() and (env.gait.gait_id[common] == NUM_GAITS - 1).all(), env.gait.gait_id
torch.testing.assert_close(env.gait.offsets[common], torch.tensor([[0.1, 0.6, 0.7]]).expand(int(common.sum()), 3))
assert (env.gait.stance[common] == 0.4).all()
print("ok")
"""


@pytest.mark.slow
def test_a_toy_gait_is_one_table_row_plus_its_clips(tmp_path):
    out = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(TOY_GAIT), str(tmp_path / "toy_camp.npz")],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert out.returncode == 0 and out.stdout.strip().endswith("ok"), out.stderr[-4000:]


def _subset_dataset(path) -> dict:
    """The committed dataset with only the clips of the first condition of each gait."""
    with np.load(CAMP_DATASET) as f:
        data = {k: f[k] for k in f.files}
    names, params = data["gait_names"], data["gait_params"]
    keep = np.zeros(len(names), bool)
    for g in np.unique(names):
        rows = np.flatnonzero(names == g)
        first = params[rows[0], 3:5]
        keep[rows[(np.abs(params[rows, 3:5] - first) < 1e-6).all(-1)]] = True
    n = len(names)
    np.savez(
        path, **{k: (v[keep] if v.ndim >= 1 and v.shape[0] == n and k != "joint_names" else v) for k, v in data.items()}
    )
    return read_condition_grid(path)


def test_condition_grid_comes_from_the_dataset_the_run_trains_with(tmp_path):
    path = tmp_path / "few.npz"
    grid = _subset_dataset(path)
    assert all(len(p) == 1 for p in grid.values()) and grid != read_condition_grid(CAMP_DATASET)
    env_cfg, train_cfg = task_configs("go1_gaits_flat", [f"algorithm.camp.dataset_path={path}"])
    assert env_cfg.gait.condition_grid == grid
    check_condition_grid_matches(env_cfg, train_cfg)
    # the default task: the committed dataset's
    env_cfg, _ = task_configs("go1_gaits_flat")
    assert env_cfg.gait.condition_grid == read_condition_grid(CAMP_DATASET)


def test_preflight_refuses_a_grid_the_dataset_has_no_clips_of(tmp_path):
    path = tmp_path / "few.npz"
    _subset_dataset(path)
    # e.g. a resumed run's env.yaml (the committed dataset's grid) with another dataset
    env_cfg, _ = task_configs("go1_gaits_flat")
    _, train_cfg = task_configs("go1_gaits_flat", [f"algorithm.camp.dataset_path={path}"])
    with pytest.raises(
        ConfigError, match=r"env\.gait\.condition_grid\.\w+: .* is not a condition of the CAMP dataset"
    ) as e:
        check_condition_grid_matches(env_cfg, train_cfg)
    assert "\n" not in str(e.value)
