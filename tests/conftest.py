"""Shared test setup: everything runs on the CPU (Warp's CPU device), few worlds, short horizons.

MuJoCo writes its warnings (a NaN control, a lost contact) to ``MUJOCO_LOG.TXT`` in the working directory; a test
that provokes one runs in its ``tmp_path`` (``monkeypatch.chdir``). :func:`_no_mujoco_log_in_the_repository` fails
the test that leaves one in the repository root.
"""

import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "osmesa")

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def _no_mujoco_log_in_the_repository():
    log = REPO / "MUJOCO_LOG.TXT"
    existed = log.exists()
    yield
    if not existed and log.exists():
        log.unlink()
        pytest.fail(
            "the test made MuJoCo write MUJOCO_LOG.TXT into the repository root; run it in tmp_path "
            "(monkeypatch.chdir(tmp_path))"
        )
