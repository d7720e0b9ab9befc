"""A plain (non-editable) ``pip install`` ships resources/ (Go1 model, CAMP dataset, policies) as package data."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

CHECK = """
import json, sys
from pathlib import Path
import legged_gait
from legged_gait.robots import go1
from legged_gait.algo.config import CAMPCfg
from legged_gait.algo.camp import MotionDataset
from legged_gait.scripts import train
import mujoco
mujoco.MjModel.from_xml_path(str(go1.GO1_XML))
print(json.dumps({
    "package": legged_gait.__file__,
    "xml": str(go1.GO1_XML), "xml_ok": go1.GO1_XML.is_file(),
    "dataset": CAMPCfg().resolved_dataset_path(),
    "transitions": len(MotionDataset(CAMPCfg().resolved_dataset_path())),
    "policies_ok": (go1.POLICIES_DIR / "README.md").is_file(),
    "log_root": str(Path(train.parse_args([]).log_root).resolve()),
}))
"""


@pytest.mark.slow
def test_plain_pip_install_finds_model_dataset_and_policies(tmp_path):
    pytest.importorskip("pip")
    src = tmp_path / "src"
    src.mkdir()
    for name in ("setup.py", "pyproject.toml", "README.md"):
        shutil.copy(REPO / name, src / name)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")
    for name in ("legged_gait", "resources"):
        shutil.copytree(REPO / name, src / name, ignore=ignore)
    target = tmp_path / "site"
    pip = [sys.executable, "-m", "pip", "install", "--no-deps", "--no-build-isolation", "--no-index", "-q"]
    done = subprocess.run([*pip, "--target", str(target), str(src)], capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stderr[-2000:]
    assert (target / "legged_gait" / "resources" / "robots" / "go1" / "go1.xml").is_file()
    work = tmp_path / "work"
    work.mkdir()
    env = {**os.environ, "PYTHONPATH": str(target)}
    run = subprocess.run([sys.executable, "-c", CHECK], cwd=work, env=env, capture_output=True, text=True, timeout=240)
    assert run.returncode == 0, run.stderr[-2000:]
    import json

    info = json.loads(run.stdout.strip().splitlines()[-1])
    assert info["package"].startswith(str(target))  # the installed copy, not the checkout
    assert info["xml_ok"] and info["xml"].startswith(str(target))
    assert info["dataset"].startswith(str(target)) and info["transitions"] > 0
    assert info["policies_ok"]
    assert info["log_root"] == str((work / "logs").resolve())  # runs log under the working directory
