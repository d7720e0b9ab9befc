"""tools/gpu/iteration_times.py reads both of train.py's console formats (the throughput script's training stages
read 0 iterations on 2026-12-24 because it knew only rsl-rl's full block)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

_PATH = Path(__file__).resolve().parents[2] / "tools" / "gpu" / "iteration_times.py"
_spec = importlib.util.spec_from_file_location("iteration_times", _PATH)
assert _spec is not None and _spec.loader is not None
iteration_times = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(iteration_times)

COMPACT = """[train] task go1_gaits, 4096 envs on cuda:0
Learning iteration 1377/101377 | terrain 0.00 | style 0.39 | D_acc 0.94 | 1.20 s/it | ETA 1 day, 9:25:24
Learning iteration 1378/101377 | reward 0.15 | ep_len 38 | v_err - (adaptive 0.18) | 0.89 s/it | ETA 1 day, 5:00:40
"""

FULL = """\x1b[1m Learning iteration 3/8 \x1b[0m
                       Computation: 104194 steps/s (collection: 0.489s, learning 0.455s)
               Steps per second: 104194
                Collection time: 0.489s
                  Learning time: 0.455s
"""


def test_compact_log_gives_seconds_per_iteration():
    series = iteration_times.parse(COMPACT)
    assert series["s_per_it"] == [1.20, 0.89]
    assert series["steps_per_s"] == []


def test_full_block_gives_steps_collection_and_learning():
    series = iteration_times.parse(FULL)
    assert series["steps_per_s"] == [104194.0]
    assert series["collection_s"] == [0.489]
    assert series["learning_s"] == [0.455]
    assert series["s_per_it"] == []
