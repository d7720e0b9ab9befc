"""The production search of ``track_dataset`` (``select="shortlist"``, issue 31): settings tried in order, stopping at
the first that passes the tracking checks and meets the pattern target, else the passing one of least cost; the
rule's name is checked. Small: clips of the shipped dataset, 0.5 s lead-in, 1 s recorded."""

from dataclasses import replace

import numpy as np
import pytest

from legged_gait.motion.dataset import FPS
from legged_gait.motion.dataset_fidelity import clip_fidelity
from legged_gait.motion.tracking import ClipReference, TrackingCfg, track_clip
from legged_gait.motion.tracking_dataset import (
    CONTACT_PHASE_RANGES,
    RANDOM_KINDS,
    RANDOM_RANGES,
    RANDOM_TRIES,
    SELECTIONS,
    TRACKING_SHORTLIST,
    fidelity_cost,
    random_variant,
    search_settings,
    track_dataset,
    tracking_metrics,
    tracking_problems,
)
from legged_gait.scripts.track_camp_dataset import parse_args
from legged_gait.utils.config import ensure_checked

SHORT = TrackingCfg(lead_in_s=0.5, record_s=1.0)
#: lands the swing feet on time: on the trotting 4 Hz clip (3) the one of these settings that meets the target
LANDING = {"swing_world_height": True, "landing_depth": 0.02, "landing_window": 0.5}


def outcome(sim, data, clip: int, overrides: dict) -> tuple[list[str], bool, float]:
    """(problems, meets the pattern target, fidelity_cost) of one clip tracked with one setting, computed here."""
    ref = ClipReference.from_dataset(data, clip)
    setting = replace(SHORT, **overrides)
    tracked = track_clip(sim, ref, setting)
    problems = tracking_problems(tracking_metrics(tracked, ref), ref, setting)
    one = {"grf": tracked.grf[None], "states": tracked.states[None], "gait_params": ref.gait_params[None]}
    met = bool(clip_fidelity({**one, "fps": np.array(FPS)}).pattern_ok[0])
    return problems, met, fidelity_cost(tracked, ref)


def test_shortlist_stops_at_the_first_setting_that_meets_the_target(data, sim, tmp_path):
    """Trotting 4 Hz: the default and min_stance_force pass the checks but miss the pattern, LANDING meets it; the
    search keeps LANDING (#2), tracks nothing after it (3 tried, 3 cached recordings), while select="fidelity"
    tracks all four."""
    variants = ({}, {"min_stance_force": 15.0}, LANDING, {"stance_ik": False})
    expected = [outcome(sim, data, 3, v) for v in variants[:3]]
    assert [(not p, m) for p, m, _ in expected] == [(True, False), (True, False), (True, True)]
    (row,) = track_dataset(data, SHORT, variants, np.array([3]), cache=tmp_path, select="shortlist")
    assert (row.variant, row.tried, row.setting) == (2, 3, LANDING)
    assert not row.problems and row.tracked is not None
    assert len(list(tmp_path.glob("*.pkl"))) == 3
    (full,) = track_dataset(data, SHORT, variants, np.array([3]), select="fidelity")
    assert full.tried == 4


def test_shortlist_without_a_setting_on_target_keeps_the_passing_one_of_least_cost(data, sim):
    """Walking 2 Hz: three settings pass but none meets the pattern, a fourth fails the checks (a joint RMS error of
    1e-6 rad allowed): every setting is tried and the passing one of least fidelity_cost is kept, not the last."""
    variants = ({}, {"kp_attitude": 300.0, "kd_attitude": 30.0}, LANDING, {"max_joint_rms": 1e-6})
    expected = [outcome(sim, data, 0, v) for v in variants]
    assert [(not p, m) for p, m, _ in expected] == [(True, False)] * 3 + [(False, False)]
    costs = [c if not p else np.inf for p, _, c in expected]
    (row,) = track_dataset(data, SHORT, variants, np.array([0]), select="shortlist")
    assert row.tried == 4 and row.variant == int(np.argmin(costs)) and row.variant != 0
    assert not row.problems and row.tracked is not None


def test_require_pattern_drops_a_clip_that_no_passing_setting_makes_show_its_gait(data, sim, tmp_path):
    """Walking 2 Hz (three settings pass, none meets the pattern): kept without the requirement, dropped with it
    (every setting tried, the reason names the pattern and how many passed); trotting 4 Hz, whose LANDING setting
    meets it, is kept either way with the same recording. The requirement needs a rule that scores the gait."""
    variants = ({}, {"kp_attitude": 300.0, "kd_attitude": 30.0}, LANDING, {"max_joint_rms": 1e-6})
    clips = np.array([0, 3])
    plain = track_dataset(data, SHORT, variants, clips, cache=tmp_path, select="shortlist")
    strict = track_dataset(data, SHORT, variants, clips, cache=tmp_path, select="shortlist", require_pattern=True)
    assert not plain[0].problems and plain[0].tracked is not None
    assert strict[0].tracked is None and strict[0].tried == 4
    assert strict[0].problems == [
        "no setting shows the gait pattern (one touch-down per cycle, offsets and duty within 0.1): 3 of 4 pass the"
        " tracking checks"
    ]
    assert not strict[1].problems and strict[1].variant == plain[1].variant == 2
    np.testing.assert_array_equal(strict[1].tracked.states, plain[1].tracked.states)
    with pytest.raises(ValueError, match="require_pattern needs select"):
        track_dataset(data, SHORT, variants, clips, select="first", require_pattern=True)
    with pytest.raises(SystemExit):
        parse_args(["--require-pattern"])
    assert parse_args(["--require-pattern", "--select", "shortlist"]).require_pattern


def test_shortlist_drops_a_clip_that_no_setting_passes(data, sim):
    """Walking 4 Hz at this short lead-in: no setting passes; the clip is dropped with the last setting's
    problems."""
    variants = ({}, {"stance_ik": False})
    problems, _, _ = outcome(sim, data, 1, variants[-1])
    assert problems and outcome(sim, data, 1, variants[0])[0]
    (row,) = track_dataset(data, SHORT, variants, np.array([1]), select="shortlist")
    assert (row.variant, row.tried, row.tracked) == (1, 2, None)
    assert row.problems == problems


def test_shortlist_is_the_default_of_the_search_and_valid(data):
    """TRACKING_SHORTLIST: named, distinct, valid TrackingCfg overrides; the search's default settings."""
    settings = list(TRACKING_SHORTLIST.values())
    assert len(settings) >= 10 and len({repr(sorted(s.items())) for s in settings}) == len(settings)
    for s in settings:
        ensure_checked(replace(TrackingCfg(), **s))
    (row,) = track_dataset(data, SHORT, clips=np.array([3]), select="shortlist")
    assert row.setting == settings[row.variant] and row.tried == row.variant + 1


def test_a_bad_rule_is_refused_with_the_allowed_ones(data):
    assert SELECTIONS == ("first", "fidelity", "shortlist")
    with pytest.raises(ValueError, match="'first', 'fidelity', 'shortlist'.*got 'best'"):
        track_dataset(data, SHORT, ({},), np.array([2]), select="best")


def test_command_line_rule(capsys):
    """--select: first by default; shortlist on request (with the random tries after it, --workers processes); a
    bad value is refused naming the allowed ones."""
    first, short = parse_args([]), parse_args(["--select", "shortlist", "--workers", "2"])
    assert (first.select, first.random_tries, first.workers) == ("first", RANDOM_TRIES, 1)
    assert (short.select, short.random_tries, short.workers) == ("shortlist", RANDOM_TRIES, 2)
    with pytest.raises(SystemExit):
        parse_args(["--select", "best"])
    assert "choose from 'first', 'fidelity', 'shortlist'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        parse_args(["--workers", "0"])
    assert "--workers must be >= 1" in capsys.readouterr().err


def test_tracking_in_processes_gives_the_rows_of_one_process(data):
    """track_camp_dataset --workers: the clips split over workers (here mapped in this process) come back in order,
    the same rows as one track_dataset call."""
    from legged_gait.scripts.track_camp_dataset import track_in_processes

    clips = np.array([3, 0, 4])
    one = track_dataset(data, TrackingCfg(), ({},), clips, select="shortlist")
    split = track_in_processes(data, clips, ({},), 0, None, "shortlist", workers=2, pool_map=map)
    assert [r.clip for r in split] == clips.tolist()
    assert [(r.variant, r.tried, r.metrics, r.problems) for r in split] == [
        (r.variant, r.tried, r.metrics, r.problems) for r in one
    ]
    few = track_in_processes(data, clips[:1], ({},), 0, None, "shortlist", workers=4, pool_map=map)
    assert [r.clip for r in few] == [3] and few[0].metrics == one[0].metrics


def test_contact_phase_random_settings_add_the_landing_and_stance_force_to_the_same_gains():
    """random_variant(kind="contact-phase"): the gains-kind setting of the same seed plus a minimum stance force,
    landing and world-height swing inside their ranges; every draw a valid TrackingCfg; a bad kind is refused."""
    assert RANDOM_KINDS == ("gains", "contact-phase")
    seen_world_swing = set()
    for seed in range(20):
        gains = random_variant(np.random.default_rng(seed), TrackingCfg())
        rich = random_variant(np.random.default_rng(seed), TrackingCfg(), "contact-phase")
        assert {k: rich[k] for k in gains} == gains
        assert set(rich) - set(gains) == {*CONTACT_PHASE_RANGES, "swing_world_height"}
        for k, (lo, hi) in {**RANDOM_RANGES, **CONTACT_PHASE_RANGES}.items():
            assert lo <= rich[k] <= hi, k
        seen_world_swing.add(rich["swing_world_height"])
        ensure_checked(replace(TrackingCfg(), **rich))
    assert seen_world_swing == {True, False}
    with pytest.raises(ValueError, match="'gains', 'contact-phase'.*got 'all'"):
        random_variant(np.random.default_rng(0), TrackingCfg(), "all")


def test_phase_tries_come_after_the_same_random_settings_and_reach_the_command_line(data, capsys):
    """search_settings / track_dataset(phase_tries=N): the N contact-phase settings come after the variants and the
    gains-kind random settings, which are the same with or without them (their own stream); on the trotting clip
    a phase setting gives the recording of least cost. --phase-tries chooses N (default 0); negative counts are
    refused."""
    ref = ClipReference.from_dataset(data, 3)
    plain = search_settings(ref, SHORT, ({"kp_height": 0.0},), 2)
    more = search_settings(ref, SHORT, ({"kp_height": 0.0},), 2, phase_tries=3)
    assert len(plain) == 3 and more[:3] == plain
    assert all({"min_stance_force", "landing_depth", "swing_world_height"} <= set(s) for s in more[3:])
    assert len({repr(sorted(s.items())) for s in more}) == 6
    (row,) = track_dataset(
        data, SHORT, ({"kp_height": 0.0},), np.array([3]), random_tries=2, phase_tries=3, select="fidelity"
    )
    assert row.tried == 6 and row.variant >= 3 and not row.problems and row.setting == more[row.variant]
    with pytest.raises(ValueError, match="phase_tries must be >= 0"):
        track_dataset(data, SHORT, ({},), np.array([3]), phase_tries=-1)
    assert parse_args([]).phase_tries == 0
    assert parse_args(["--phase-tries", "18"]).phase_tries == 18
    with pytest.raises(SystemExit):
        parse_args(["--phase-tries", "-2"])
    assert "--phase-tries must be >= 0" in capsys.readouterr().err
