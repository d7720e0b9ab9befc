"""Command sampling and the grid-adaptive curriculum."""

from __future__ import annotations

import pytest
import torch
from torch import Tensor

from legged_gait.envs.mdp.commands import (
    AGILE_CID,
    CURRICULUM_NAMES,
    FIXED_CID,
    STANDING_CID,
    CommandCfg,
    CommandSampler,
    curriculum_ids,
    gait_agreement,
)
from legged_gait.utils.config import ConfigError, from_dict


def cell_of(s: CommandSampler, vx: float, wz: float) -> int:
    """Index of the cell whose centre is (vx, wz)."""
    hit = ((s.cell_vx - vx).abs() < 1e-6) & ((s.cell_wz - wz).abs() < 1e-6)
    return int(hit.nonzero()[0, 0])


def test_grid_layout_and_initial_cells():
    s = CommandSampler(4)
    assert (s.n_vx, s.n_wz) == (13, 12)  # [-2, 4.5] and [-3, 3] in 0.5 cells
    enabled = s.weights > 0
    assert enabled.shape == (8, 13 * 12)
    assert int(enabled[0].sum()) == 16  # 4 x 4 cells around zero in [-1, 1]^2
    assert bool((s.cell_vx[enabled[0]].abs() < 1).all() and (s.cell_wz[enabled[0]].abs() < 1).all())
    assert int(enabled[FIXED_CID].sum()) == 16


def test_samples_stay_in_enabled_cells():
    torch.manual_seed(0)
    n = 3000
    s = CommandSampler(n)
    cmd = s.sample_where(torch.ones(n, dtype=torch.bool), torch.zeros(n, dtype=torch.long))
    assert cmd.shape == (n, 3)
    assert float(cmd[:, 0].abs().max()) <= 1.0 and float(cmd[:, 2].abs().max()) <= 1.0
    assert float(cmd[:, 1].abs().max()) <= 0.6
    assert bool((s.weights[0, s.cells] > 0).all())
    speed = torch.linalg.norm(cmd[:, :2], dim=1)
    assert bool(((speed == 0) | (speed >= 0.2)).all())  # small commands are zeroed
    assert 0.0 < float((speed == 0).float().mean()) < 0.2
    assert float(cmd[:, 0].max()) > 0.95 and float(cmd[:, 2].min()) < -0.95  # the whole box is reached


def test_standing_gets_zero_and_fixed_group_its_range():
    torch.manual_seed(1)
    n = 2000
    s = CommandSampler(n)
    cids = torch.where(torch.arange(n) < 1000, STANDING_CID, FIXED_CID)
    cmd = s.sample_where(torch.ones(n, dtype=torch.bool), cids)
    assert torch.equal(cmd[:1000], torch.zeros(1000, 3))
    fixed = cmd[1000:]
    assert float(fixed[:, 0].abs().max()) <= 1.0 and float(fixed[:, 2].abs().max()) <= 1.0
    assert float(fixed[:, 1].abs().max()) <= 0.6 and float(fixed[:, 1].abs().max()) > 0.55


def test_good_tracking_enables_neighbours_of_that_grid_only():
    s = CommandSampler(2)
    c = cell_of(s, 0.75, 0.75)  # corner of the initial box
    new = cell_of(s, 1.25, 1.25)
    assert float(s.weights[0, new]) == 0.0
    ok = s.update(torch.tensor([0]), torch.tensor([c]), torch.tensor([True]))
    assert bool(ok[0])
    assert float(s.weights[0, new]) == pytest.approx(0.2)
    assert float(s.weights[0, cell_of(s, 1.25, 0.25)]) == pytest.approx(0.2)
    assert float(s.weights[0, cell_of(s, 1.25, -0.25)]) == 0.0  # two omega cells away
    assert float(s.weights[0, cell_of(s, 1.75, 0.75)]) == 0.0  # two cells away
    assert float(s.weights[0, c]) == 1.0  # clipped at 1
    assert torch.equal(s.weights[1:], CommandSampler(2).weights[1:])
    for _ in range(10):
        s.update(torch.tensor([0]), torch.tensor([c]), torch.tensor([True]))
    assert float(s.weights[0, new]) == 1.0


def _run_segment(s: CommandSampler, lin_err: float, ang_err: float, steps: int | None = None) -> Tensor:
    """Accumulate constant errors (m/s, rad/s) over ``steps`` (default: a whole segment) and finish it."""
    for _ in range(s.segment_steps if steps is None else steps):
        s.accumulate(torch.full((s.num_envs,), lin_err), torch.full((s.num_envs,), ang_err))
    return s.finish_segment_where(torch.ones(s.num_envs, dtype=torch.bool))


@pytest.mark.parametrize("lin, ang", [(0.25, 0.1), (0.1, 0.31), (0.5, 0.5)])
def test_errors_above_the_thresholds_change_nothing(lin, ang):
    """The curriculum judges velocity errors [m/s, rad/s], whatever the reward kernel: above either threshold
    (0.24 m/s, 0.30 rad/s) the cell does not grow."""
    s = CommandSampler(1, dt=0.02)
    s.sample_where(torch.ones(1, dtype=torch.bool), torch.tensor([2]))
    s.cells[:] = cell_of(s, 0.75, 0.75)
    assert lin >= s.cfg.lin_error_threshold or ang >= s.cfg.ang_error_threshold
    before = s.weights.clone()
    ok = _run_segment(s, lin, ang)
    assert not bool(ok[0])
    assert torch.equal(s.weights, before)
    # judged, not passed; no agreement given (1): the gait gate is met, the speed is not
    expected = [1.0, 0.0, lin, ang, float(lin < 0.24), float(ang < 0.3), 0.0, 1.0, 1.0]
    assert s.segment_counts[2].tolist() == pytest.approx(expected, rel=1e-5)


def test_errors_below_the_thresholds_grow_the_cell():
    s = CommandSampler(1, dt=0.02)
    s.sample_where(torch.ones(1, dtype=torch.bool), torch.tensor([2]))
    s.cells[:] = cell_of(s, 0.75, 0.75)
    ok = _run_segment(s, 0.2, 0.25)
    assert bool(ok[0]) and float(s.weights[2, cell_of(s, 1.25, 1.25)]) == pytest.approx(0.2)
    report = s.segment_report()
    assert report["pace"]["pass_rate"] == 1.0 and report["pace"]["mean_lin_error"] == pytest.approx(0.2, rel=1e-5)
    assert float(s.range_stats()["Curriculum/pace/segment_pass_rate"]) == pytest.approx(1.0)


def test_frozen_grids_and_disabled_curriculum_do_not_grow():
    s = CommandSampler(2)
    before = s.weights.clone()
    c = torch.tensor([cell_of(s, 0.75, 0.75)] * 2)
    good = torch.ones(2, dtype=torch.bool)
    s.update(torch.tensor([STANDING_CID, FIXED_CID]), c, good)
    assert torch.equal(s.weights, before)
    off = CommandSampler(1, CommandCfg(curriculum=False))
    off.update(torch.tensor([0]), c[:1], good[:1])
    assert torch.equal(off.weights, before)


def test_neighbours_do_not_wrap_across_grid_rows():
    s = CommandSampler(1)
    edge = cell_of(s, 0.75, 2.75)  # last omega cell of its v_x row
    s.weights[0, edge] = 1.0
    s.update(torch.tensor([0]), torch.tensor([edge]), torch.ones(1, dtype=torch.bool))
    assert float(s.weights[0, cell_of(s, 1.25, -2.75)]) == 0.0  # next flat index, other side of the grid
    assert float(s.weights[0, cell_of(s, 1.25, 2.75)]) == pytest.approx(0.2)


def test_batched_updates_and_sampling_after_growth():
    torch.manual_seed(2)
    s = CommandSampler(4)
    cells = torch.tensor([cell_of(s, 0.75, 0.25)] * 3 + [cell_of(s, 0.75, 0.25)])
    cids = torch.tensor([0, 0, AGILE_CID, 1])
    s.update(cids, cells, torch.tensor([True, True, True, False]))
    assert float(s.weights[0, cell_of(s, 1.25, 0.25)]) == pytest.approx(0.2)  # duplicates count once
    assert float(s.weights[AGILE_CID, cell_of(s, 1.25, 0.25)]) == pytest.approx(0.2)
    assert float(s.weights[1, cell_of(s, 1.25, 0.25)]) == 0.0
    n = 4000
    big = CommandSampler(n)
    big.weights.copy_(s.weights)
    cmd = big.sample_where(torch.ones(n, dtype=torch.bool), torch.zeros(n, dtype=torch.long))
    assert bool((big.weights[0, big.cells] > 0).all())
    assert float(cmd[:, 0].max()) > 1.0 and float(cmd[:, 0].max()) <= 1.5


def test_range_stats():
    s = CommandSampler(1)
    stats = s.range_stats()
    assert float(stats["Curriculum/walk/max_vx"]) == 1.0 and float(stats["Curriculum/agile/min_vx"]) == -1.0
    c = cell_of(s, 0.75, 0.75)
    s.update(torch.tensor([0]), torch.tensor([c]), torch.ones(1, dtype=torch.bool))
    stats = s.range_stats()
    assert float(stats["Curriculum/walk/max_vx"]) == 1.5
    assert float(stats["Curriculum/walk/max_abs_wz"]) == 1.5
    assert float(stats["Curriculum/trot/max_vx"]) == 1.0
    assert "Curriculum/fixed/max_vx" not in stats and "Curriculum/standing/max_vx" not in stats


def test_accumulate_and_finish_segment():
    """A whole segment within the thresholds passes; one cut short by a fall is judged and fails; one cut short
    otherwise (a random initial episode length) is not judged; envs outside the mask keep their sums."""
    s = CommandSampler(4, dt=0.02)  # 500 steps per 10 s segment
    s.sample_where(torch.ones(4, dtype=torch.bool), torch.tensor([0, 0, 0, 0]))
    s.cells[:] = cell_of(s, 0.75, 0.75)
    for _ in range(250):
        s.accumulate(torch.full((4,), 0.1), torch.full((4,), 0.1))
    s.set_fell(torch.tensor([False, True, False, False]))  # env 1 falls half-way, env 3's segment is cut short
    ok = s.finish_segment_where(torch.tensor([False, True, False, True]))
    assert ok.tolist() == [False, False, False, False]
    assert s.segment_counts[0, :2].tolist() == [1.0, 0.0]  # env 1 judged (failed), env 3 not judged
    s.set_fell(torch.zeros(4, dtype=torch.bool))
    for _ in range(250):
        s.accumulate(torch.full((4,), 0.1), torch.full((4,), 0.1))
    ok = s.finish_segment_where(torch.tensor([True, False, False, False]))
    assert ok.tolist() == [True, False, False, False]  # env 2 is outside the mask: no verdict
    assert s.steps.tolist() == [0.0, 250.0, 500.0, 250.0] and float(s.lin_sum[0]) == 0.0
    assert float(s.lin_sum[2]) == pytest.approx(50.0, rel=1e-5)  # kept for its own segment end
    assert float(s.weights[0, cell_of(s, 1.25, 1.25)]) == pytest.approx(0.2)
    assert s.segment_counts[0, :2].tolist() == [2.0, 1.0]


def test_heading_commands_of_the_terrain_group():
    """The fixed (terrain-curriculum) grid gets heading commands: omega_z^cmd = clip(0.5 wrap(heading - yaw),
    +-1 rad/s); other grids keep their sampled yaw rate."""
    torch.manual_seed(4)
    s = CommandSampler(3)
    s.sample_where(torch.ones(3, dtype=torch.bool), torch.tensor([FIXED_CID, FIXED_CID, 0]))
    assert s.heading_mode.tolist() == [True, True, False]
    s.heading.copy_(torch.tensor([0.5, 3.0, 0.0]))
    yaw = torch.tensor([0.0, -3.0, 1.0])
    wz = s.heading_yaw_rate(yaw, torch.tensor([0.7, 0.7, 0.7]))
    wrapped = 6.0 - 2.0 * torch.pi  # 3 - (-3) wraps to -0.283 rad
    assert wz.tolist() == pytest.approx([0.25, 0.5 * wrapped, 0.7], abs=1e-5)
    assert float(s.heading_yaw_rate(torch.tensor([-2.0, 0.0, 0.0]), torch.zeros(3))[0]) == pytest.approx(1.0)
    off = CommandSampler(1, CommandCfg(adaptive_heading=False))
    off.sample_where(torch.ones(1, dtype=torch.bool), torch.tensor([FIXED_CID]))
    assert not bool(off.heading_mode[0])


def test_curriculum_ids_mapping():
    gait_id = torch.tensor([0, 3, 5, 1, 1])
    is_common = torch.tensor([True, True, True, False, False])
    agile = torch.tensor([False, True, False, True, False])
    assert curriculum_ids(gait_id, is_common, agile).tolist() == [0, 3, STANDING_CID, AGILE_CID, FIXED_CID]


def test_state_dict_round_trip():
    torch.manual_seed(3)
    a = CommandSampler(8)
    a.sample_where(torch.ones(8, dtype=torch.bool), torch.arange(8))
    a.update(a.curriculum_ids, a.cells, torch.ones(8, dtype=torch.bool))
    a.accumulate(torch.rand(8), torch.rand(8))
    b = CommandSampler(8)
    b.load_state_dict(a.state_dict())
    for name, value in a.state_dict().items():
        assert torch.equal(getattr(b, name), value), name
    with pytest.raises(ValueError, match="cells"):
        CommandSampler(4).load_state_dict(a.state_dict())


def test_empty_mask_records_nothing_and_config_validation():
    s = CommandSampler(2)
    s.accumulate(torch.ones(2), torch.ones(2))
    before = {k: v.clone() for k, v in s.state_dict().items()}
    cmd = s.sample_where(torch.zeros(2, dtype=torch.bool), torch.zeros(2, dtype=torch.long))
    assert cmd.shape == (2, 3)  # drawn for everyone; an empty mask records nothing
    for name, value in s.state_dict().items():
        assert torch.equal(value, before[name]), name
    with pytest.raises(ConfigError, match="adaptive_vx"):
        from_dict(CommandCfg, {"adaptive_vx": [-1.2, 1.0]})
    with pytest.raises(ConfigError, match="vx_limits"):
        from_dict(CommandCfg, {"vx_limits": [-2.0, 4.3]})
    with pytest.raises(ConfigError, match="lin_error_threshold"):
        from_dict(CommandCfg, {"lin_error_threshold": -0.1})
    with pytest.warns(DeprecationWarning, match="lin_threshold"):  # a run's env.yaml of before 2026-12-17
        old = from_dict(CommandCfg, {"lin_threshold": 0.906, "ang_threshold": 0.841})
    assert old.lin_error_threshold == CommandCfg().lin_error_threshold


def test_cell_sampling_follows_weights_without_multinomial():
    """Inverse-CDF sampling: zero-weight cells are never drawn, the others in proportion to their weight."""
    from legged_gait.envs.mdp.commands import sample_cells

    torch.manual_seed(0)
    w = torch.tensor([[0.0, 1.0, 0.0, 3.0, 0.0]]).expand(40000, -1)
    cells = sample_cells(w)
    counts = torch.bincount(cells, minlength=5).float() / cells.numel()
    assert counts[[0, 2, 4]].sum() == 0.0
    assert abs(float(counts[1]) - 0.25) < 0.01 and abs(float(counts[3]) - 0.75) < 0.01


def _run_gait_segment(s: CommandSampler, agreement: float, lin_err: float = 0.1, ang_err: float = 0.1) -> Tensor:
    """A whole segment with constant velocity errors and per-step C_des agreement, finished."""
    n = s.num_envs
    for _ in range(s.segment_steps):
        s.accumulate(torch.full((n,), lin_err), torch.full((n,), ang_err), torch.full((n,), agreement))
    return s.finish_segment_where(torch.ones(n, dtype=torch.bool))


@pytest.mark.parametrize("cid", [0, 2, 4])
def test_gait_gate_a_tracked_segment_with_the_wrong_pattern_does_not_grow_the_grid(cid):
    """Issue 29: a gait's grid grows only when the command is tracked *with that gait*: the same velocity errors
    pass at a C_des agreement of 0.9 and fail at 0.6 (below the 0.70 gate), and the report counts both sides."""
    s = CommandSampler(1, dt=0.02)
    s.sample_where(torch.ones(1, dtype=torch.bool), torch.tensor([cid]))
    s.cells[:] = cell_of(s, 0.75, 0.75)
    before = s.weights.clone()
    assert not bool(_run_gait_segment(s, 0.6)[0])
    assert torch.equal(s.weights, before)
    assert bool(_run_gait_segment(s, 0.9)[0])
    assert float(s.weights[cid, cell_of(s, 1.25, 1.25)]) == pytest.approx(0.2)
    r = s.segment_report()[CURRICULUM_NAMES[cid]]
    assert r["segments"] == 2 and r["passed"] == 1
    assert r["speed_pass_rate"] == 1.0 and r["gait_ok_rate"] == 0.5  # without the gate both would have passed
    assert r["mean_agreement"] == pytest.approx(0.75, abs=1e-5)


def test_gait_gate_spares_the_agile_grid_and_can_be_switched_off():
    """The agile grid (adaptive group, no commanded gait) ignores the agreement; threshold 0 disables the gate."""
    s = CommandSampler(1, dt=0.02)
    s.sample_where(torch.ones(1, dtype=torch.bool), torch.tensor([AGILE_CID]))
    s.cells[:] = cell_of(s, 0.75, 0.75)
    assert bool(_run_gait_segment(s, 0.0)[0])
    off = CommandSampler(1, CommandCfg(gait_agreement_threshold=0.0), dt=0.02)
    off.sample_where(torch.ones(1, dtype=torch.bool), torch.tensor([1]))
    off.cells[:] = cell_of(off, 0.75, 0.75)
    assert bool(_run_gait_segment(off, 0.0)[0])


def test_gait_agreement_on_hand_made_contacts():
    """Per-step C_des agreement: the fraction of legs whose contact (||f|| > 1 N) equals C_des > 0.5."""
    force = torch.zeros(2, 4, 3)
    force[0, :, 2] = torch.tensor([50.0, 0.0, 0.0, 50.0])  # a trot pair down
    force[1, :, 2] = torch.tensor([50.0, 50.0, 50.0, 0.5])  # 0.5 N: not a contact
    c_des = torch.tensor([[0.99, 0.01, 0.02, 0.97], [0.99, 0.01, 0.02, 0.97]])
    assert gait_agreement(force, c_des).tolist() == pytest.approx([1.0, 0.25])
    assert gait_agreement(force, c_des, force_threshold=0.1).tolist() == pytest.approx([1.0, 0.5])
