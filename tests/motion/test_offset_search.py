"""The per-clip offset search of issue 31: periodic PD-target offsets in each leg's own gait phase
(``TrackingCfg.target_offsets``, ``tracking.target_offset``), the cross-entropy search over them
(``tracking_dataset.offset_search``, its objective ``offset_score``), its place in ``track_dataset``
(``offset_rounds``) and in ``track_camp_dataset`` (``--offset-rounds``: conditions short of pattern recordings).
Small: clips of the shipped dataset, 0.5 s lead-in, 1 s recorded."""

from dataclasses import replace

import mujoco
import numpy as np
import pytest

from legged_gait.motion.tracking import (
    OFFSET_COLUMNS,
    ClipReference,
    TrackingCfg,
    TrackingController,
    target_offset,
    track_clip,
)
from legged_gait.motion.tracking_dataset import (
    OFFSET_POPULATION,
    TrackingRow,
    fidelity_score,
    offset_score,
    offset_search,
    track_dataset,
)
from legged_gait.scripts import track_camp_dataset as script
from legged_gait.utils.config import ConfigError, check_config

SHORT = TrackingCfg(lead_in_s=0.5, record_s=1.0)
#: every knot pushes the calves 0.6 rad and the thighs -0.4 rad off: the robot cannot follow a clip under it
BAD = tuple([-0.4, 0.6, -0.4, 0.6] * 2)


def test_target_offset_interpolates_each_leg_in_its_own_phase():
    """Two knots (phase 0 and 0.5): FL at phase 0 takes knot 0's front columns, FR at 0.25 halfway to knot 1, RL at
    0.5 knot 1's rear columns, RR at 0.75 halfway back to knot 0 (periodic); hips get nothing."""
    offsets = np.arange(8.0).reshape(2, 4)  # knot 0: 0 1 2 3, knot 1: 4 5 6 7 (front thigh, calf, rear thigh, calf)
    out = target_offset(offsets, np.array([0.0, 0.25, 0.5, 0.75])).reshape(4, 3)
    np.testing.assert_allclose(out, [[0, 0, 1], [0, 2, 3], [0, 6, 7], [0, 4, 5]])
    just_before_one = target_offset(offsets, np.full(4, 0.999999)).reshape(4, 3)  # back at knot 0: periodic
    np.testing.assert_allclose(just_before_one, [[0, 0, 1], [0, 0, 1], [0, 2, 3], [0, 2, 3]], atol=1e-4)
    assert OFFSET_COLUMNS == ("front thigh", "front calf", "rear thigh", "rear calf")


def test_target_offsets_are_checked():
    check_config(TrackingCfg(target_offsets=(0.1,) * 8))
    with pytest.raises((ConfigError, ValueError), match="target_offsets: 7 values"):
        check_config(TrackingCfg(target_offsets=(0.1,) * 7))
    with pytest.raises((ConfigError, ValueError), match=r"target_offsets\[0\]"):
        check_config(TrackingCfg(target_offsets=(1.5, 0.0, 0.0, 0.0)))


def test_the_controller_adds_the_offsets_to_its_targets(data, sim):
    """Same state, same step: the targets with offsets are those without plus ``target_offset`` at the legs' phases
    (where the band does not clip them)."""
    ref = ClipReference.from_dataset(data, 3)
    offsets = tuple(np.linspace(-0.1, 0.1, 12))  # three knots
    state = mujoco.MjData(sim.model)
    state.qpos[:], state.qvel[:] = ref.qpos[0], ref.qvel[0]
    mujoco.mj_forward(sim.model, state)
    mujoco.mj_subtreeVel(sim.model, state)
    plain, _ = TrackingController(sim, ref, SHORT).targets(state, 5)
    moved_ctl = TrackingController(sim, ref, replace(SHORT, target_offsets=offsets))
    moved, _ = moved_ctl.targets(state, 5)
    from legged_gait.motion.dataset import FPS, leg_phases

    expected = target_offset(np.reshape(offsets, (-1, 4)), leg_phases(np.array(5.5 / FPS), ref.gait_params))
    inside = (plain + expected > moved_ctl.low) & (plain + expected < moved_ctl.high)
    assert inside.sum() >= 10
    np.testing.assert_allclose((moved - plain)[inside], expected[inside], atol=1e-9)
    assert np.abs(expected[[0, 3, 6, 9]]).max() == 0.0


def test_offset_score_ranks_a_followed_clip_above_a_broken_one(data, sim):
    ref = ClipReference.from_dataset(data, 3)
    good = offset_score(track_clip(sim, ref, SHORT), ref, SHORT)
    bad_setting = replace(SHORT, target_offsets=BAD)
    bad = offset_score(track_clip(sim, ref, bad_setting), ref, bad_setting)
    assert not good[1] and bad[1]  # passes / fails the tracking checks
    assert good[0] > 1.0 > bad[0]


def test_a_short_search_repairs_a_broken_setting_and_is_reproducible(data, sim, tmp_path):
    """From a setting whose offsets break the tracking, one round (its first candidate is the mean, no offsets)
    finds a recording that passes: the score rises; the same search again (through the cache) gives the same."""
    ref = ClipReference.from_dataset(data, 3)
    start = replace(SHORT, target_offsets=BAD)
    before = offset_score(track_clip(sim, ref, start), ref, start)
    found = offset_search(sim, ref, start, rounds=1, cache=tmp_path, population=4, knots=2)
    assert found.tried == 1 + 4 and len(list(tmp_path.glob("*.pkl"))) == 5
    assert found.score > before[0] and not found.problems
    assert len(found.setting.target_offsets) == 2 * len(OFFSET_COLUMNS)
    again = offset_search(sim, ref, start, rounds=1, cache=tmp_path, population=4, knots=2)
    assert again.setting == found.setting and again.score == found.score
    assert len(list(tmp_path.glob("*.pkl"))) == 5
    with pytest.raises(ValueError, match="population"):
        offset_search(sim, ref, start, rounds=1, population=2)


def test_a_setting_that_shows_the_pattern_is_not_searched(data, sim):
    ref = ClipReference.from_dataset(data, 3)
    setting = replace(SHORT, swing_world_height=True, landing_depth=0.02, landing_window=0.5)
    tracked = track_clip(sim, ref, setting)
    assert fidelity_score(tracked, ref)[0]
    found = offset_search(sim, ref, setting, rounds=5)
    assert found.tried == 1 and found.setting == setting and found.met


def test_track_dataset_searches_offsets_only_without_a_pattern_recording(data):
    """A clip whose only setting breaks it gets the offset search and keeps its passing recording (variant = one
    past the settings, ``setting`` with the offsets); ``select="first"`` refuses the search."""
    (row,) = track_dataset(data, SHORT, ({"target_offsets": BAD},), np.array([3]), select="shortlist", offset_rounds=1)
    assert row.tried == 1 + 1 + OFFSET_POPULATION
    assert not row.problems and row.variant == 1 and "target_offsets" in row.setting
    assert row.setting["target_offsets"] != BAD
    with pytest.raises(ValueError, match="offset_rounds"):
        track_dataset(data, SHORT, ({},), np.array([3]), offset_rounds=1)


def _row(clip: int, name: str, stance: float, freq: float, problems: bool, paper: bool = False) -> TrackingRow:
    return TrackingRow(
        clip=clip,
        name=name,
        gait_params=np.array([0.0, 0.0, 0.0, stance, freq], dtype=np.float32),
        command=np.zeros(3),
        base_height=0.3,
        paper=paper,
        variant=0,
        setting={},
        metrics={},
        problems=["joint RMS error 0.5 rad"] if problems else [],
    )


def test_offset_jobs_pick_the_short_conditions_and_order_their_clips(monkeypatch):
    """Conditions holding fewer than ``target`` pattern recordings get a job: the pattern count, then the paper
    clip, the passing ones and the failing ones (source order in each), at most ``max_clips``."""
    rows = [
        _row(10, "pronking", 0.5, 2.0, problems=True),
        _row(11, "pronking", 0.5, 2.0, problems=False),
        _row(12, "pronking", 0.5, 2.0, problems=True, paper=True),
        _row(13, "pronking", 0.5, 2.0, problems=False),  # shows the pattern
        _row(20, "trotting", 0.5, 2.0, problems=False),  # shows the pattern
        _row(21, "trotting", 0.5, 2.0, problems=False),  # shows the pattern
        _row(22, "trotting", 0.5, 2.0, problems=True),
    ]
    monkeypatch.setattr(script, "_shows_pattern", lambda row, source: row.clip in (13, 20, 21))
    jobs = script.offset_jobs(rows, {}, target=2, max_clips=5)
    assert jobs == [(1, [(2, 12), (1, 11), (0, 10)])]
    assert script.offset_jobs(rows, {}, target=3, max_clips=2) == [(1, [(2, 12), (1, 11)]), (2, [(6, 22)])]
    # a condition with a paper clip may search more of its clips
    assert script.offset_jobs(rows, {}, target=3, max_clips=1, paper_clips=2) == [
        (1, [(2, 12), (1, 11)]),
        (2, [(6, 22)]),
    ]
    only = [script.parse_condition("trotting:0.5:2")]
    assert script.offset_jobs(rows, {}, target=3, max_clips=5, only=only) == [(2, [(6, 22)])]


def test_offset_pass_replaces_the_searched_rows(data):
    """End to end on one clip of the shipped dataset (as the source), one round: the broken first pass's row is
    replaced by the search's passing one, and the counts say so."""
    args = script.parse_args(
        ["--select", "shortlist", "--offset-rounds", "1", "--offset-clips", "1", "--random-tries", "0"]
    )
    small = {
        k: v[3:4] if isinstance(v, np.ndarray) and v.ndim and len(v) == len(data["gait_names"]) else v
        for k, v in data.items()
    }
    (first,) = track_dataset(small, SHORT, ({"target_offsets": BAD},), np.array([0]), select="shortlist")
    assert first.problems
    variants = ({"target_offsets": BAD, "lead_in_s": 0.5, "record_s": 1.0},)
    rows, counts = script.offset_pass(small, [first], args, variants, pool_map=map)
    assert counts["conditions"] == 1 and counts["searched"] == 1 and counts["passed"] == 1
    assert not rows[0].problems and "target_offsets" in rows[0].setting


def test_command_line_of_the_offset_search():
    assert script.parse_args([]).offset_rounds == 0
    args = script.parse_args(["--select", "shortlist", "--offset-rounds", "20", "--offset-only", "pronking:0.5:2"])
    assert args.offset_only == [("pronking", 0.5, 2.0)] and args.offset_target == 3
    for bad in (
        ["--offset-rounds", "5"],
        ["--select", "shortlist", "--offset-only", "pronk:0.5:2"],
        ["--select", "shortlist", "--offset-rounds", "-1"],
        ["--select", "shortlist", "--offset-target", "0"],
    ):
        with pytest.raises(SystemExit):
            script.parse_args(bad)
    with pytest.raises(ValueError, match="GAIT:PHI:F"):
        script.parse_condition("pronking:fast:2")


def test_a_setting_without_offsets_keeps_its_cache_key():
    """The recordings cached before ``target_offsets`` existed stay valid: without offsets the key text is the
    repr of the fields that existed then; with them the offsets are part of it."""
    from legged_gait.motion.tracking_dataset import setting_key

    plain = setting_key(SHORT)
    assert "target_offsets" not in plain and "pose_rotation_step=0.1, max_joint_rms=0.15" in plain
    assert "target_offsets=(0.1, 0.1, 0.1, 0.1)" in setting_key(replace(SHORT, target_offsets=(0.1,) * 4))
