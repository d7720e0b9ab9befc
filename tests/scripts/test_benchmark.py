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


def test_learn_benchmark_times_updates_of_each_variant(capsys):
    benchmark.main(
        [
            "learn",
            "--device",
            "cpu",
            "--num_envs",
            "16",
            "--steps_per_env",
            "4",
            "--repeats",
            "1",
            "--top",
            "3",
            "--variant",
            "rsl:algorithm.optimizer_impl=default,algorithm.lr_schedule_on_device=false,algorithm.camp.batch_size=32",
            "--variant",
            "fast:algorithm.optimizer_impl=fused,algorithm.camp.batch_size=32",
        ]
    )
    rows = _last_json(capsys.readouterr().out)["results"]
    assert [r["variant"] for r in rows] == ["rsl", "fast"]
    for row in rows:
        assert row["s_per_update_median"] > 0 and row["mini_batches_per_update"] == 20
        assert row["leaf_ops"] > 0 and row["host_syncs"] >= 1
        assert {"value", "surrogate", "disc", "disc_accuracy_policy"} <= set(row["losses"])
    # the device schedule reads the learning rate once per update, rsl-rl's compares the KL on the host per step
    assert rows[1]["host_syncs"] < rows[0]["host_syncs"]
