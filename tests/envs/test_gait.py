"""Gait clock against the paper's leg-phase and contact-schedule equations."""

from __future__ import annotations

import math

import pytest
import torch

from legged_gait.envs.mdp.gait import (
    GaitCfg,
    GaitClock,
    advance_phase,
    contact_schedule,
    default_condition_grid,
)
from legged_gait.gaits import CUSTOM_ID, GAIT_NAMES, GAITS, STANDING_ID, leg_phases
from legged_gait.utils.config import ConfigError, apply_overrides, from_dict


def circ_dist(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Distance on the unit circle of phases."""
    d = torch.remainder(a - b, 1.0)
    return torch.minimum(d, 1.0 - d)


def paper_contact(phi: float, stance: float, sigma: float = 0.05) -> float:
    """C^des of one leg written directly from the paper with math.erf (scalar reference)."""
    pb = 0.5 * phi / stance if phi <= stance else 0.5 + 0.5 * (phi - stance) / (1.0 - stance)

    def cdf(x: float) -> float:
        return 0.5 * (1.0 + math.erf(x / (sigma * math.sqrt(2.0))))

    return cdf(pb) * (1 - cdf(pb - 0.5)) + cdf(pb - 1) * (1 - cdf(pb - 1.5))


def test_advance_phase_equation_and_wrap():
    phi = torch.tensor([0.0, 0.5, 0.95, 0.99, 0.3])
    f = torch.tensor([1.0, 4.0, 3.0, 0.5, 0.0])
    out = advance_phase(phi, f, 0.02)
    expected = torch.tensor([(p + q * 0.02) % 1.0 for p, q in zip(phi.tolist(), f.tolist())])
    torch.testing.assert_close(out, expected, atol=1e-6, rtol=0)
    assert out[2] == pytest.approx(0.01, abs=1e-6)  # 0.95 + 0.06 wraps
    assert bool(((out >= 0) & (out < 1)).all())


def test_leg_phases_follow_offsets():
    phi1 = torch.tensor([0.8])
    out = leg_phases(phi1, torch.tensor([[0.5, 0.25, 0.75]]))
    torch.testing.assert_close(out, torch.tensor([[0.8, 0.3, 0.05, 0.55]]), atol=1e-6, rtol=0)


def test_clock_full_cycle_returns_to_start():
    clock = GaitClock(3)
    clock.set(None, "trot", freq=2.0, phi1=0.1)
    for _ in range(25):  # 0.5 s at 2 Hz = one cycle
        clock.step()
    assert float(circ_dist(clock.phi1, torch.full((3,), 0.1)).max()) < 1e-5
    clock.step()
    assert float(circ_dist(clock.phi1, torch.full((3,), 0.14)).max()) < 1e-5


@pytest.mark.parametrize(
    "gait, same, opposite",
    [
        ("trot", [(0, 3), (1, 2)], [(0, 1)]),  # FL-RR and FR-RL in phase, the diagonals opposite
        ("pace", [(0, 2), (1, 3)], [(0, 1)]),  # left legs together, right legs together
        ("pronk", [(0, 1), (0, 2), (0, 3)], []),
        ("bound", [(0, 1), (2, 3)], [(0, 2)]),  # front pair, rear pair
    ],
)
def test_leg_phase_relations(gait, same, opposite):
    clock = GaitClock(2)
    clock.set(None, gait, freq=3.0, phi1=0.37)
    for _ in range(7):
        clock.step()
    ph = clock.phases()
    for i, j in same:
        assert float(circ_dist(ph[:, i], ph[:, j]).max()) < 1e-6
    for i, j in opposite:
        assert float((circ_dist(ph[:, i], ph[:, j]) - 0.5).abs().max()) < 1e-6


def test_walk_leg_sequence():
    clock = GaitClock(1)
    clock.set(None, "walk", phi1=0.0)
    ph = clock.phases()[0]
    # FL, then RL a quarter later, FR half, RR three quarters
    torch.testing.assert_close(ph, torch.tensor([0.0, 0.5, 0.25, 0.75]))


@pytest.mark.parametrize("stance", [0.25, 0.5, 0.75])
def test_contact_schedule_stance_swing_boundary(stance):
    s = torch.tensor([stance])
    mid_stance = torch.full((1, 4), stance / 2)
    mid_swing = torch.full((1, 4), stance + (1 - stance) / 2)
    at_liftoff = torch.full((1, 4), stance)
    at_touchdown = torch.zeros(1, 4)
    assert float(contact_schedule(mid_stance, s, 0.05).min()) > 0.99
    assert float(contact_schedule(mid_swing, s, 0.05).max()) < 0.01
    assert float((contact_schedule(at_liftoff, s, 0.05) - 0.5).abs().max()) < 1e-3
    assert float((contact_schedule(at_touchdown, s, 0.05) - 0.5).abs().max()) < 1e-3


@pytest.mark.parametrize("stance", [0.3, 0.5, 0.7])
def test_contact_schedule_matches_scalar_reference(stance):
    phis = torch.linspace(0, 0.999, 37)
    out = contact_schedule(phis.view(-1, 1).expand(-1, 4), torch.full((37,), stance), 0.05)
    ref = torch.tensor([paper_contact(p, stance) for p in phis.tolist()])
    torch.testing.assert_close(out[:, 0], ref, atol=1e-5, rtol=0)
    torch.testing.assert_close(out, out[:, :1].expand(-1, 4))


def test_contact_schedule_is_continuous_including_wrap():
    phis = torch.arange(0, 1, 1e-4)
    stance = torch.full((phis.shape[0],), 0.6)
    c = contact_schedule(phis.view(-1, 1).expand(-1, 4), stance, 0.05)[:, 0]
    assert float(c.diff().abs().max()) < 0.01
    assert float((c[-1] - c[0]).abs()) < 0.01  # 1 - eps continues into 0
    assert float(c.min()) >= 0.0 and float(c.max()) <= 1.0


def test_standing_contact_is_all_ones_and_phase_frozen():
    clock = GaitClock(4)
    clock.set(None, "standing")
    phases0 = clock.phases().clone()
    for _ in range(10):
        clock.step()
    torch.testing.assert_close(clock.contact_des(), torch.ones(4, 4))
    torch.testing.assert_close(clock.phases(), phases0)
    assert bool((clock.gait_id == STANDING_ID).all())
    assert bool(clock.is_standing().all())


def test_gait_obs_and_camp_cond_layout():
    clock = GaitClock(2)
    clock.set(None, "bound", freq=3.0, stance=0.6, height=0.25, phi1=0.125)
    obs = clock.gait_obs()
    r = math.sqrt(0.5)
    expected = torch.tensor([r, r, 0.0, 0.5, 0.5, 3.0, 0.6, 0.25])
    assert obs.shape == (2, 8)
    torch.testing.assert_close(obs[0], expected)
    torch.testing.assert_close(clock.camp_cond()[1], torch.tensor([0.0, 0.5, 0.5, 0.6, 3.0]))


def test_resample_common_group_ranges_and_standing_share():
    torch.manual_seed(0)
    n = 4000
    clock = GaitClock(n, GaitCfg(standing_prob=0.1, condition_sampling="uniform"))
    clock.resample_where(torch.ones(n, dtype=torch.bool), torch.ones(n, dtype=torch.bool))
    stepping = clock.gait_id < STANDING_ID
    standing = ~stepping
    assert 0.08 < float(standing.float().mean()) < 0.12
    counts = torch.bincount(clock.gait_id[stepping], minlength=5)
    assert int(counts.min()) > 0.8 * n * 0.9 / 5  # every gait drawn about equally often
    f, s, h = clock.freq[stepping], clock.stance[stepping], clock.height_cmd
    assert float(f.min()) >= 1.0 and float(f.max()) <= 4.0 and float(f.max() - f.min()) > 2.9
    assert float(s.min()) >= 0.25 and float(s.max()) <= 0.75 and float(s.max() - s.min()) > 0.49
    assert float(h.min()) >= 0.1 and float(h.max()) <= 0.4
    assert float(clock.phi1[stepping].std()) > 0.25  # uniform in [0, 1) has std 0.289
    table = torch.tensor([*GAITS.values(), (0.0, 0.0, 0.0)])
    torch.testing.assert_close(clock.offsets, table[clock.gait_id])
    assert bool((clock.freq[standing] == 0).all())
    torch.testing.assert_close(clock.contact_des()[standing], torch.ones(int(standing.sum()), 4))


def test_resample_adaptive_group_fixed_parameters():
    clock = GaitClock(6)
    is_common = torch.tensor([True, False, True, False, False, True])
    clock.resample_where(torch.ones(6, dtype=torch.bool), is_common)
    adaptive = ~is_common
    assert bool((clock.gait_id[adaptive] == GAIT_NAMES.index("trot")).all())
    torch.testing.assert_close(clock.freq[adaptive], torch.full((3,), 2.0))
    torch.testing.assert_close(clock.stance[adaptive], torch.full((3,), 0.5))
    torch.testing.assert_close(clock.height_cmd[adaptive], torch.full((3,), 0.3))
    torch.testing.assert_close(clock.is_common, is_common)


def test_resample_subset_leaves_others_untouched():
    clock = GaitClock(4)
    clock.set(None, "pace", freq=3.3, stance=0.4, height=0.2, phi1=0.6)
    before = clock.state_dict()
    clock.resample_where(torch.tensor([False, True, False, True]), torch.ones(4, dtype=torch.bool))
    for name in ("freq", "stance", "height_cmd", "phi1"):
        torch.testing.assert_close(getattr(clock, name)[[0, 2]], before[name][[0, 2]])


def test_periodic_resample_keeps_phase_and_adaptive_params():
    torch.manual_seed(1)
    cfg = GaitCfg(resample_time_s=0.1, standing_prob=0.0, condition_sampling="uniform")  # continuous f
    clock = GaitClock(64, cfg)
    is_common = torch.arange(64) < 32
    clock.resample_where(torch.ones(64, dtype=torch.bool), is_common)
    f0, phi0 = clock.freq.clone(), clock.phi1.clone()
    for _ in range(4):
        clock.step()
    torch.testing.assert_close(clock.freq, f0)  # not yet due
    expected_phi = advance_phase(clock.phi1, clock.freq, cfg.dt)
    clock.step()  # 5th step: 0.1 s
    torch.testing.assert_close(clock.phi1, expected_phi)
    assert bool((clock.freq[:32] != f0[:32]).all())
    torch.testing.assert_close(clock.freq[32:], f0[32:])
    assert float(clock.time_since_resample[:32].abs().max()) < 1e-6
    assert phi0.shape == clock.phi1.shape


def test_set_custom_offsets_and_errors():
    clock = GaitClock(2)
    clock.set(torch.tensor([1]), (0.1, 1.2, -0.3), freq=1.5)
    assert int(clock.gait_id[1]) == CUSTOM_ID
    torch.testing.assert_close(clock.offsets[1], torch.tensor([0.1, 0.2, 0.7]))
    with pytest.raises(ValueError, match="unknown gait"):
        clock.set(None, "gallop")
    with pytest.raises(ValueError, match="standing"):
        clock.set(None, "standing", freq=2.0)


def test_state_dict_round_trip():
    torch.manual_seed(2)
    a = GaitClock(16)
    a.resample_where(torch.ones(16, dtype=torch.bool), torch.arange(16) % 2 == 0)
    a.step()
    b = GaitClock(16)
    b.load_state_dict(a.state_dict())
    for name, value in a.state_dict().items():
        assert torch.equal(getattr(b, name), value), name
    with pytest.raises(ValueError, match="phi1"):
        GaitClock(8).load_state_dict(a.state_dict())


def test_config_validation_names_field():
    with pytest.raises(ConfigError, match="freq_range"):
        from_dict(GaitCfg, {"freq_range": [0.0, 4.0]})
    with pytest.raises(ConfigError, match="standing_prob"):
        from_dict(GaitCfg, {"standing_prob": 1.5})
    with pytest.raises(ConfigError, match="adaptive_gait"):
        from_dict(GaitCfg, {"adaptive_gait": "gallop"})
    with pytest.raises(ConfigError, match="unknown key"):
        from_dict(GaitCfg, {"sigmaa": 0.1})
    cfg = apply_overrides(GaitCfg(), ["stance_range=[0.3, 0.7]", "resample_time_s=5.0"])
    assert cfg.stance_range == (0.3, 0.7) and cfg.resample_time_s == 5.0


def test_grid_sampling_draws_only_dataset_conditions_of_the_gait():
    torch.manual_seed(3)
    n = 20000
    clock = GaitClock(n, GaitCfg(standing_prob=0.1))
    assert clock.cfg.condition_sampling == "grid"
    clock.resample_where(torch.ones(n, dtype=torch.bool), torch.ones(n, dtype=torch.bool))
    stepping = clock.gait_id < STANDING_ID
    assert 0.08 < float((~stepping).float().mean()) < 0.12
    torch.testing.assert_close(clock.freq[~stepping], torch.zeros(int((~stepping).sum())))
    for gid, gait in enumerate(GAIT_NAMES):
        mine = clock.gait_id == gid
        pairs = torch.stack([clock.stance[mine], clock.freq[mine]], -1)
        grid = torch.tensor(default_condition_grid()[gait], dtype=torch.float32)
        # every draw is one of the gait's pairs, and every pair is drawn about equally often
        hits = (pairs[:, None, :] - grid[None]).abs().amax(-1) < 1e-6  # (draws, pairs)
        assert bool(hits.any(1).all()), gait
        counts = hits.sum(0).float()
        assert float(counts.min()) > 0.6 * float(mine.sum()) / len(grid), gait
    # the adaptive group keeps its fixed gait
    first4 = torch.arange(n) < 4
    clock.resample_where(first4, ~first4)
    torch.testing.assert_close(clock.freq[:4], torch.full((4,), 2.0))


def test_grid_sampling_in_the_masked_reset_path_has_no_host_sync():
    clock = GaitClock(64, GaitCfg())
    mask = torch.arange(64) % 2 == 0
    with torch.autograd.profiler.profile() as prof:
        clock.resample_where(mask, torch.ones(64, dtype=torch.bool))
    names = {e.name for e in prof.function_events}
    assert not names & {"aten::item", "aten::_local_scalar_dense", "aten::nonzero", "aten::multinomial"}


def test_default_condition_grid_is_the_committed_dataset_grid():
    from legged_gait.motion.dataset import condition_grid, load_camp_dataset

    assert GaitCfg().condition_grid is None  # no hand-kept copy: the grid is read from the dataset
    grid = condition_grid(load_camp_dataset())
    assert default_condition_grid() == grid and sorted(grid) == sorted(GAIT_NAMES)
    clock = GaitClock(4, GaitCfg())
    for gid, gait in enumerate(GAIT_NAMES):
        k = int(clock._grid_count[gid])
        pairs = torch.stack([clock._grid_stance[gid, :k], clock._grid_freq[gid, :k]], -1)
        torch.testing.assert_close(pairs, torch.tensor(grid[gait], dtype=torch.float32))


def test_condition_grid_validation_names_field():
    with pytest.raises(ConfigError, match="condition_sampling"):
        from_dict(GaitCfg, {"condition_sampling": "random"})
    with pytest.raises(ConfigError, match="condition_grid"):
        from_dict(GaitCfg, {"condition_grid": {"trot": [[0.5, 2.0]]}})
    grid = {g: [[0.5, 2.0]] for g in GAITS}
    grid["walk"] = [[1.5, 2.0]]
    with pytest.raises(ConfigError, match="condition_grid.walk"):
        from_dict(GaitCfg, {"condition_grid": grid})
    grid["walk"] = []
    with pytest.raises(ConfigError, match="condition_grid.walk"):
        from_dict(GaitCfg, {"condition_grid": grid})
    cfg = from_dict(GaitCfg, {"condition_grid": {g: [[0.4, 3.0], [0.6, 1.0]] for g in GAITS}})
    clock = GaitClock(200, cfg)
    clock.resample_where(torch.ones(200, dtype=torch.bool), torch.ones(200, dtype=torch.bool))
    stepping = clock.gait_id < STANDING_ID
    assert set(clock.freq[stepping].tolist()) == {3.0, 1.0}
    uniform = from_dict(GaitCfg, {"condition_sampling": "uniform", "condition_grid": {}})
    assert uniform.condition_sampling == "uniform"
