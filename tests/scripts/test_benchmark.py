"""benchmark.py runs on the CPU at tiny sizes and prints the figures it promises (no timing assertions)."""

import json

from legged_gait.scripts import benchmark


def _last_json(text: str) -> dict:
    """stdout is exactly one JSON object (``benchmark.py ... > out.json`` then ``json.load``)."""
    return json.loads(text)


def test_physics_benchmark_prints_steps_per_second_and_native_baseline(capsys):
    benchmark.main(
        ["physics", "--device", "cpu", "--nworld", "2", "--steps", "3", "--graph", "off", "--native_seconds", "0.2"]
    )
    captured = capsys.readouterr()
    out = _last_json(captured.out)
    assert '"nworld": 2' in captured.err  # per-result progress goes to stderr
    assert out["native_mujoco_steps_per_s_1_thread"] > 0
    native, warp = out["results"]  # on the CPU both backends run side by side
    assert native["backend"] == "mujoco" and warp["backend"] == "warp"
    for row in (native, warp):
        assert row["nworld"] == 2 and row["graph"] is False
        assert row["physics_steps_per_s"] > 0 and row["overflowed_worlds"] == 0
    assert native["threads"] >= 1 and native["x_native_threads"] > 0 and native["x_native_per_cpu_s"] > 0
    assert out["solver"]["iterations"] == 4 and out["solver"]["cone"] == "mjCONE_PYRAMIDAL"


def test_env_benchmark_counts_overflows(capsys):
    benchmark.main(
        ["env", "--task", "go1_gaits_flat", "--device", "cpu", "--num_envs", "4", "--steps", "3", "--backend", "mujoco"]
    )
    (row,) = _last_json(capsys.readouterr().out)["results"]
    assert row["backend"] == "mujoco"
    assert row["env_steps_per_s"] > 0
    assert row["physics_steps_per_s"] == row["env_steps_per_s"] * 4
    assert row["overflowed_world_steps"] == 0 and row["ngeom"] > 20
