"""The shipped policies' configs (resources/policies/*/env.yaml, train.yaml) load without deprecation warnings
(issue 34: go1_gaits/env.yaml was upgraded in place by loading and re-saving it, the loaded values unchanged)."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

from legged_gait.algo.config import TrainCfg
from legged_gait.envs.config import EnvCfg
from legged_gait.utils.config import dump_yaml, load_yaml

POLICIES = Path(__file__).resolve().parents[1] / "resources" / "policies"
FILES = sorted((p, cls) for p in POLICIES.glob("*/*.yaml") for cls in [EnvCfg if p.name == "env.yaml" else TrainCfg])


@pytest.mark.parametrize("path, cls", FILES, ids=[f"{p.parent.name}/{p.name}" for p, _ in FILES])
def test_shipped_config_loads_without_warnings(path, cls):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a DeprecationWarning (an old key) fails here
        cfg = load_yaml(cls, path)
    assert load_yaml(cls, dump_yaml(cfg)) == cfg  # what a re-save writes is the same config


def test_every_shipped_policy_has_both_configs():
    folders = sorted(p for p in POLICIES.iterdir() if p.is_dir())
    assert folders and all((f / "env.yaml").is_file() and (f / "train.yaml").is_file() for f in folders)
