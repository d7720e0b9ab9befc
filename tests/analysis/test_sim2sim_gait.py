"""sim2sim measures the gait it ran (issue 32's targets: phase offsets and duty per foot in native MuJoCo)."""

from __future__ import annotations

import pytest

from legged_gait.analysis.sim2sim import load_policy, run_sim2sim
from legged_gait.robots.go1 import resource_path

TROT = resource_path("policies", "go1_trot_cpu", "policy.pt")


def test_the_shipped_cpu_trot_measures_as_a_trot():
    """The shipped CPU trot (offset error 0.03-0.08 cycle in the env's fidelity table) keeps FR and RL in antiphase
    to FL and RR with it, at a duty near its phi_stance 0.5, in sim2sim too."""
    res = run_sim2sim(load_policy(TROT), gait="trot", freq=2.0, command=(0.5, 0.0, 0.0), duration_s=4.0)
    assert res.stayed_up and res.duty is not None and res.offsets is not None
    assert res.offsets[0] == pytest.approx(0.5, abs=0.15) and res.offsets[1] == pytest.approx(0.5, abs=0.15)
    assert min(res.offsets[2], 1.0 - res.offsets[2]) < 0.15  # RR with FL
    assert res.offset_error is not None and res.offset_error < 0.15
    assert res.duty_error is not None and res.duty_error < 0.15
    assert res.step_freq == pytest.approx(2.0, abs=0.3)
    d = res.to_dict()
    assert len(d["duty"]) == 4 and len(d["offsets"]) == 3


def test_standing_and_the_gait_generator_have_no_commanded_pattern():
    policy = load_policy(TROT)
    stand = run_sim2sim(policy, gait="standing", duration_s=1.0)
    assert stand.duty is None and stand.offset_error is None
    adaptive = run_sim2sim(policy, gait="adaptive", command=(0.5, 0.0, 0.0), duration_s=2.0)
    assert adaptive.offset_error is None and adaptive.duty_error is None


def test_the_table_checks_every_target():
    from legged_gait.analysis.tables import sim2sim_gait_table

    good = {
        "gait": "trot", "freq": 2.0, "command": [1.0, 0.0, 0.0], "stayed_up": True, "rmse_vx": 0.1, "mean_vx": 0.95,
        "mean_wz": 0.02, "offsets": [0.5, 0.5, 0.02], "offset_error": 0.02, "duty": [0.5] * 4, "duty_error": 0.03,
    }  # fmt: skip
    turning = {**good, "mean_wz": -0.4}
    off_pattern = {**good, "offset_error": 0.3}
    adaptive = {**good, "gait": "adaptive", "rmse_vx": 0.12, "offset_error": None, "duty_error": None}
    text = sim2sim_gait_table([good, turning, off_pattern, adaptive])
    rows = [line for line in text.splitlines() if line.startswith("| trot") or line.startswith("| adaptive")]
    assert [r.rstrip(" |").endswith("yes") for r in rows] == [True, False, False, True]
    assert "2 of 4 runs meet every target." in text
