"""Terrain curriculum of the adaptive group: spreading, levels up/down, the top, and the agile switch."""

from __future__ import annotations

import math

import pytest
import torch

from legged_gait.envs.mdp.commands import AGILE_CID, FIXED_CID, curriculum_ids
from legged_gait.envs.mdp.curriculum import TerrainCurriculum, TerrainCurriculumCfg, commanded_displacement
from legged_gait.utils.config import ConfigError, from_dict

ROWS, COLS = 4, 5  # columns: rough_flat, slope, wave, stairs, steps


def move(tc: TerrainCurriculum, ids: torch.Tensor, well: torch.Tensor, badly: torch.Tensor | None = None) -> None:
    """Promote ``ids`` where ``well`` and demote them where ``badly`` (default: not well): the masked update."""
    promote = torch.zeros(tc.num_envs, dtype=torch.bool)
    demote = torch.zeros(tc.num_envs, dtype=torch.bool)
    promote[ids] = well
    demote[ids] = ~well if badly is None else badly
    tc.update(promote, demote)


def test_columns_equally_assigned_at_lowest_level():
    tc = TerrainCurriculum(ROWS, COLS, 10)
    assert torch.bincount(tc.types, minlength=COLS).tolist() == [2] * COLS
    assert tc.levels.tolist() == [0] * 10
    assert not bool(tc.agile.any())
    assert tc.column_types == ("rough_flat", "slope", "wave", "stairs", "steps")


def test_only_active_envs_are_spread_and_moved():
    active = torch.arange(20) % 2 == 1  # adaptive group = odd envs
    tc = TerrainCurriculum(ROWS, COLS, 20, active=active)
    assert torch.bincount(tc.types[active], minlength=COLS).tolist() == [2] * COLS
    move(tc, torch.arange(20), torch.ones(20, dtype=torch.bool))
    assert tc.levels[active].tolist() == [1] * 10
    assert tc.levels[~active].tolist() == [0] * 10


def test_up_when_tracked_well_down_otherwise_clamped_at_zero():
    tc = TerrainCurriculum(ROWS, COLS, 5)
    ids = torch.arange(5)
    move(tc, ids, torch.ones(5, dtype=torch.bool))
    move(tc, ids, torch.ones(5, dtype=torch.bool))
    assert tc.levels.tolist() == [2] * 5
    move(tc, ids, torch.tensor([True, False, True, False, False]))
    assert tc.levels.tolist() == [3, 1, 3, 1, 1]
    move(tc, torch.tensor([1]), torch.tensor([False]))
    move(tc, torch.tensor([1]), torch.tensor([False]))
    assert int(tc.levels[1]) == 0  # no level below 0
    well, badly = torch.tensor([False, False]), torch.tensor([False, True])
    move(tc, torch.tensor([3, 4]), well, badly)  # neither well nor badly: stay
    assert tc.levels[[3, 4]].tolist() == [1, 0]


def test_judge_on_distances_without_a_tracking_gate():
    """legged_gym's rule: up when the robot walked 0.8 x its commanded displacement or past half a tile (4 m), down
    when it walked less than half of it; no tracking-reward gate (a robot that got there is promoted)."""
    tc = TerrainCurriculum(ROWS, COLS, 5)
    cfg = tc.cfg
    assert tc.promote_distance == 4.0  # half of the 8 m tile
    cmd = torch.tensor([3.0, 3.0, 3.0, 20.0, 20.0])
    dist = torch.tensor([3.0 * cfg.up_distance_frac, 2.0, 1.0, 4.1, 9.0])
    up, down, judged = tc.judge(dist, cmd, torch.ones(5))
    assert judged.all()
    assert up.tolist() == [True, False, False, True, True]  # 0.8 x 3 m; past the half tile for long commands
    assert down.tolist() == [False, False, True, False, False]  # 1 m < 0.5 x 3 m


def test_early_falls_are_judged_on_the_whole_episode():
    """An episode that ended early is judged on the displacement its command would have given over the whole
    episode: a robot that falls after 1 s of a 0.4 m/s command (0.4 m commanded so far, 8 m over 20 s) is demoted;
    before, its 0.4 m fell under the 2 m needed to judge and it kept its level."""
    tc = TerrainCurriculum(ROWS, COLS, 3)
    cmd_so_far = torch.tensor([0.4, 0.4, 0.05])
    dist = torch.tensor([0.1, 4.5, 0.0])
    frac = torch.tensor([0.05, 0.05, 0.05])  # 1 s of 20 s
    up, down, judged = tc.judge(dist, cmd_so_far, frac)
    assert judged.tolist() == [True, True, False]  # 0.05 m so far -> 1 m in 20 s: too little to say anything
    assert down.tolist() == [True, False, False]
    assert up.tolist() == [False, True, False]  # got past half a tile before it fell


def test_judge_measures_from_spawn_and_ignores_near_zero_commands():
    """A near-zero command says nothing (no promotion for standing still); a robot that walked less than
    required is demoted whether or not its episode timed out (the env passes time-outs too)."""
    tc = TerrainCurriculum(ROWS, COLS, 3)
    cmd_dist = torch.tensor([0.5 * tc.cfg.min_command_distance, 20.0, 20.0])
    dist = torch.tensor([0.0, 1.0, 19.0])
    up, down, judged = tc.judge(dist, cmd_dist, torch.ones(3))
    assert up.tolist() == [False, False, True]
    assert down.tolist() == [False, True, False]
    assert judged.tolist() == [False, True, True]


def test_record_counts_per_type_and_level():
    tc = TerrainCurriculum(ROWS, COLS, 10, active=torch.arange(10) >= 0)
    tc.levels[:] = torch.tensor([0, 0, 1, 1, 2, 2, 3, 3, 0, 0])  # types 0..4 in pairs
    mask = torch.tensor([True] * 9 + [False])
    up = torch.tensor([True, False] * 5)
    down = torch.tensor([False, True] * 5)
    judged = torch.tensor([True] * 8 + [False, False])
    tc.record(mask, up & judged, down & judged, judged)
    assert tc.counts[0, 0].tolist() == [2.0, 1.0, 1.0, 0.0]  # rough_flat, level 0
    assert tc.counts[3, 3].tolist() == [2.0, 1.0, 1.0, 0.0]  # stairs, level 3
    assert tc.counts[4, 0].tolist() == [1.0, 0.0, 0.0, 1.0]  # steps: one unjudged, one outside the mask
    report = tc.report()
    assert report["stairs"] == [{"level": 3, "episodes": 2, "promoted": 0.5, "demoted": 0.5, "unjudged": 0.0}]
    stats = tc.stats()
    assert float(stats["Curriculum/terrain_promoted"]) == pytest.approx(4 / 9)
    assert float(stats["Curriculum/terrain_unjudged"]) == pytest.approx(1 / 9)


def test_passing_hardest_level_goes_to_random_level_except_rough_flats():
    torch.manual_seed(0)
    n = 200
    tc = TerrainCurriculum(ROWS, COLS, n)
    tc.levels[:] = ROWS - 1
    move(tc, torch.arange(n), torch.ones(n, dtype=torch.bool))
    rough = tc.types == 0
    assert bool(tc.agile[rough].all()) and not bool(tc.agile[~rough].any())
    assert bool((tc.levels[rough] == ROWS - 1).all())
    others = tc.levels[~rough]
    assert bool(((others >= 0) & (others < ROWS)).all())
    assert len(set(others.tolist())) == ROWS  # spread over all levels


def test_agile_is_sticky_and_switches_command_curriculum():
    tc = TerrainCurriculum(ROWS, COLS, 5)
    tc.levels[0] = ROWS - 1  # env 0 is on the roughest rough flat
    move(tc, torch.tensor([0]), torch.tensor([True]))
    assert bool(tc.agile[0])
    move(tc, torch.tensor([0]), torch.tensor([False]))  # no longer moved by the terrain curriculum
    assert bool(tc.agile[0]) and int(tc.levels[0]) == ROWS - 1
    cids = curriculum_ids(torch.ones(5, dtype=torch.long), torch.zeros(5, dtype=torch.bool), tc.agile)
    assert cids.tolist() == [AGILE_CID] + [FIXED_CID] * 4


def test_agile_switch_off_and_disabled_curriculum():
    tc = TerrainCurriculum(ROWS, COLS, 5, TerrainCurriculumCfg(agile_switch=False))
    tc.levels[0] = ROWS - 1
    move(tc, torch.tensor([0]), torch.tensor([True]))
    assert not bool(tc.agile[0])
    frozen = TerrainCurriculum(ROWS, COLS, 5, TerrainCurriculumCfg(enabled=False))
    move(frozen, torch.arange(5), torch.ones(5, dtype=torch.bool))
    assert frozen.levels.tolist() == [0] * 5


def test_custom_columns_stats_and_errors():
    tc = TerrainCurriculum(ROWS, 2, 4, column_types=["stairs", "rough_flat"])
    tc.levels[:] = torch.tensor([1, 3, 2, 2])  # types [0, 0, 1, 1]
    stats = tc.stats()
    assert float(stats["Curriculum/terrain_level_mean"]) == 2.0
    assert float(stats["Curriculum/terrain_level_stairs"]) == 2.0
    assert float(stats["Curriculum/agile_fraction"]) == 0.0
    move(tc, torch.tensor([1, 3]), torch.tensor([True, False]))  # stairs at the top: random level, not agile
    assert not bool(tc.agile.any())
    with pytest.raises(ConfigError, match="column_types"):
        TerrainCurriculum(ROWS, 2, 4, column_types=["ice", "slope"])
    with pytest.raises(ConfigError, match="down_distance_frac"):
        from_dict(TerrainCurriculumCfg, {"down_distance_frac": 0.9})
    with pytest.warns(DeprecationWarning, match="up_lin_track"):  # a run's env.yaml of before 2026-12-17
        from_dict(TerrainCurriculumCfg, {"up_lin_track": 0.906, "down_lin_track": 0.76})


def test_state_dict_round_trip():
    torch.manual_seed(1)
    a = TerrainCurriculum(ROWS, COLS, 12, active=torch.arange(12) >= 4)
    a.levels[4:] = ROWS - 1
    move(a, torch.arange(12), torch.ones(12, dtype=torch.bool))
    b = TerrainCurriculum(ROWS, COLS, 12)
    b.load_state_dict(a.state_dict())
    for name, value in a.state_dict().items():
        assert torch.equal(getattr(b, name), value), name
    with pytest.raises(ValueError, match="levels"):
        TerrainCurriculum(ROWS, COLS, 3).load_state_dict(a.state_dict())


def test_commanded_displacement_follows_the_heading_and_cancels_on_a_circle():
    """The terrain curriculum compares the walked distance with where the commands lead (not the path length): a
    robot that follows a turning command perfectly ends up near its spawn and must not be demoted for it."""
    dt = 0.02
    step = commanded_displacement(torch.tensor([0.0, math.pi / 2]), torch.tensor([[1.0, 0.0], [1.0, 0.5]]), dt)
    torch.testing.assert_close(step, torch.tensor([[0.02, 0.0], [-0.01, 0.02]]))
    wz, n = 1.0, int(round(2 * math.pi / 1.0 / dt))  # one full circle at 1 m/s: path 6.28 m, displacement ~0
    yaw = torch.arange(n) * wz * dt
    disp = commanded_displacement(yaw, torch.tensor([[1.0, 0.0]]).expand(n, 2), dt).sum(0)
    assert float(torch.linalg.norm(disp)) < 0.05
    tc = TerrainCurriculum(ROWS, COLS, 1)
    up, down, judged = tc.judge(torch.tensor([0.02]), torch.linalg.norm(disp).view(1), torch.ones(1))
    # no verdict: the commands asked for no net displacement
    assert not bool(up[0]) and not bool(down[0]) and not bool(judged[0])
