"""The dataset's gait fidelity (`legged_gait.motion.dataset_fidelity`, issue 31): hand-made clips whose contact
pattern is the schedule meet the pattern target, a double touch-down, a wrong offset, a short stance or a foot that
never lifts fail it; the jitter maths on sines; the coverage of the paper's conditions; the committed dataset's
tables add up."""

import numpy as np
import pytest

from legged_gait.gaits import CAMP_GAITS, GAIT_TABLE
from legged_gait.motion.dataset import FPS, NUM_FRAMES, STATE_DIM, gait_params, load_camp_dataset, stance_mask
from legged_gait.motion.dataset_fidelity import (
    PITCH_RATE,
    ROLL_RATE,
    clip_fidelity,
    cycle_touchdowns,
    fidelity_report,
    gait_rows,
    high_frequency_share,
    policy_jitter_rows,
    report_markdown,
)
from legged_gait.robots.go1 import CAMP_DATASET, JOINT_NAMES, NOMINAL_JOINT_POS

TIMES = np.arange(NUM_FRAMES) / FPS
FL, FR, RL, RR = range(4)


def dataset(
    names: list[str], params: list[np.ndarray], contacts: list[np.ndarray] | None = None, speeds=None
) -> dict[str, np.ndarray]:
    """A dataset dict of clips whose feet push 50 N down while ``contacts`` (F, 4) (default: the schedule of each
    clip's gait parameters) and float otherwise; joints at the nominal pose, trunk still."""
    params_arr = np.stack(params)
    if contacts is None:
        contacts = [stance_mask(TIMES, p) for p in params]
    n = len(names)
    grf = np.zeros((n, NUM_FRAMES, 4, 3))
    grf[..., 2] = 50.0 * np.stack(contacts)
    states = np.zeros((n, NUM_FRAMES, STATE_DIM))
    states[:, :, :12] = NOMINAL_JOINT_POS
    speed = np.zeros(n) if speeds is None else np.asarray(speeds, dtype=np.float64)
    command = np.stack([speed, np.zeros(n), np.zeros(n)], axis=1)
    quat = np.zeros((n, NUM_FRAMES, 4))
    quat[..., 0] = 1.0
    return {
        "states": states.astype(np.float32),
        "base_pos": np.zeros((n, NUM_FRAMES, 3), dtype=np.float32),
        "base_quat": quat.astype(np.float32),
        "grf": grf.astype(np.float32),
        "gait_params": params_arr.astype(np.float32),
        "gait_names": np.array(names),
        "speed": speed.astype(np.float32),
        "command": command.astype(np.float32),
        "fps": np.array(FPS),
        "joint_names": np.array(JOINT_NAMES),
    }


def trot(freq: float = 2.0, stance: float = 0.5) -> np.ndarray:
    return np.array([0.5, 0.5, 0.0, stance, freq])


@pytest.mark.parametrize("freq", [1.0, 2.0, 3.0, 4.0])
@pytest.mark.parametrize("stance", [0.25, 0.5, 0.75])
def test_the_schedule_of_every_gait_meets_the_pattern_target(freq, stance):
    names = [g.dataset_name for g in GAIT_TABLE]
    params = [np.array([*g.offsets, stance, freq]) for g in GAIT_TABLE]
    fid = clip_fidelity(dataset(names, params))
    assert fid.pattern_ok.all(), (fid.offset_error, fid.duty_error, fid.cycle_min, fid.cycle_max)
    np.testing.assert_allclose(fid.touchdowns_per_cycle, 1.0)
    assert (fid.cycle_min == 1).all() and (fid.cycle_max == 1).all()
    assert (fid.cycles >= int(2 * freq) - 1).all()  # the whole step cycles of a 2 s clip
    assert fid.offset_error.max() <= freq / FPS + 1e-9  # touch-downs known to a frame
    assert np.abs(fid.duty_error).max() <= freq / FPS + 1e-9


def test_a_perfect_trot_has_the_trot_offsets_and_duty():
    fid = clip_fidelity(dataset(["trotting"], [trot(2.0)]))
    np.testing.assert_allclose(fid.offsets[0], [0.5, 0.5, 0.0], atol=2.0 / FPS)  # touch-downs known to a frame
    np.testing.assert_allclose(fid.duty[0], 0.5, atol=0.02)
    assert fid.one_touchdown[0] and fid.offsets_ok[0] and fid.duty_ok[0] and fid.pattern_ok[0]


def test_a_double_touchdown_fails_the_target_unless_debounced():
    params = trot(2.0)
    contacts = stance_mask(TIMES, params)
    lift = 44  # one frame in the air in the middle of RL's second stance (frames 38 .. 49, phase 0.52 .. 0.98)
    assert contacts[lift - 6 : lift + 6, RL].all()
    contacts[lift, RL] = False
    fid = clip_fidelity(dataset(["trotting"], [params], [contacts]))
    assert not fid.one_touchdown[0] and not fid.pattern_ok[0]
    assert fid.cycle_max[0, RL] == 2 and fid.cycle_max[0, [FL, FR, RR]].tolist() == [1, 1, 1]
    assert fid.touchdowns_per_cycle[0, RL] == pytest.approx(1.25)  # 5 touch-downs in 4 cycles
    assert clip_fidelity(dataset(["trotting"], [params], [contacts]), max_gap=1).pattern_ok[0]


def test_a_wrong_offset_fails_the_target():
    pace = gait_params("pacing", 2.0)
    fid = clip_fidelity(dataset(["pacing"], [pace], [stance_mask(TIMES, trot(2.0))]))  # trots, labelled a pace
    assert fid.one_touchdown[0] and fid.duty_ok[0]
    assert not fid.offsets_ok[0] and not fid.pattern_ok[0]
    np.testing.assert_allclose(fid.offset_error[0], [0.0, 0.5, 0.5], atol=2.0 / FPS)


def test_a_short_stance_fails_on_duty():
    fid = clip_fidelity(dataset(["trotting"], [trot(2.0, 0.5)], [stance_mask(TIMES, trot(2.0, 0.3))]))
    assert fid.one_touchdown[0] and fid.offsets_ok[0]
    assert not fid.duty_ok[0] and not fid.pattern_ok[0]
    np.testing.assert_allclose(fid.duty_error[0], -0.2, atol=0.02)


def test_a_foot_that_never_lifts_fails_the_target():
    params = trot(2.0)
    contacts = stance_mask(TIMES, params)
    contacts[:, RR] = True
    fid = clip_fidelity(dataset(["trotting"], [params], [contacts]))
    assert fid.cycle_min[0, RR] == 0 and fid.touchdowns_per_cycle[0, RR] == 0
    assert not fid.one_touchdown[0] and not fid.offsets_ok[0] and not fid.pattern_ok[0]
    assert np.isnan(fid.offsets[0, 2])


def test_cycle_touchdowns_cut_the_cycles_at_mid_swing():
    # trot, phi_stance 0.5: a foot's cycle starts at mid-swing (leg phase 0.75). At 1 Hz FL's cycles start at
    # t = -0.25, 0.75, 1.75 s: one whole cycle inside the 2 s clip, [0.75, 1.75), holding the touch-down at 1 s; FR
    # (offset 0.5) starts at 0.25 and 1.25 s: one whole too. At 2 Hz each foot has three.
    for freq, whole_cycles in ((1.0, 1), (2.0, 3)):
        params = np.array([trot(freq)])
        counts, whole = cycle_touchdowns(stance_mask(TIMES, params[0])[None], params, FPS)
        assert whole[0].sum(axis=1).tolist() == [whole_cycles] * 4
        assert (counts[0][whole[0]] == 1).all()
    contacts = stance_mask(TIMES, trot(1.0))
    contacts[45:56, FL] = True  # FL lands early at 0.9 s instead of 1 s: still the cycle [0.75, 1.75)
    counts, whole = cycle_touchdowns(contacts[None], np.array([trot(1.0)]), FPS)
    assert counts[0, FL][whole[0, FL]].tolist() == [1]


def test_jitter_maths_on_sines():
    t = np.arange(100) / FPS
    low, high = 0.6, 0.2
    signal = low * np.sin(2 * np.pi * 2.0 * t) + high * np.sin(2 * np.pi * 20.0 * t)
    share = high_frequency_share(signal[None], FPS)
    assert share[0] == pytest.approx(high**2 / (low**2 + high**2), rel=1e-9)
    assert np.isnan(high_frequency_share(np.ones((1, 100)), FPS)[0])  # no variation

    data = dataset(["trotting", "trotting"], [trot(2.0), trot(2.0)])
    ref = dataset(["trotting", "trotting"], [trot(2.0), trot(2.0)])
    tt = np.arange(NUM_FRAMES) / FPS
    for c, amp in enumerate((1.0, 2.0)):
        data["states"][c, :, ROLL_RATE] = amp * np.sin(2 * np.pi * 20.0 * tt)
        data["states"][c, :, PITCH_RATE] = amp * np.sin(2 * np.pi * 2.0 * tt)
        ref["states"][c, :, ROLL_RATE] = 0.5 * amp * np.sin(2 * np.pi * 2.0 * tt)
        ref["states"][c, :, PITCH_RATE] = amp * np.sin(2 * np.pi * 2.0 * tt)
    fid, ref_fid = clip_fidelity(data), clip_fidelity(ref)
    np.testing.assert_allclose(fid.roll_rate_std, [1 / np.sqrt(2), 2 / np.sqrt(2)], rtol=0.02)
    np.testing.assert_allclose(fid.roll_high_share, 1.0, atol=1e-6)
    np.testing.assert_allclose(ref_fid.roll_high_share, 0.0, atol=1e-6)
    (row,) = gait_rows(data, fid, ref, ref_fid)
    assert row["roll_std"] == pytest.approx(np.sqrt((1 + 4) / 4), rel=0.02)  # pooled over both clips
    assert row["roll_ratio"] == pytest.approx(2.0, rel=1e-3)
    assert row["pitch_ratio"] == pytest.approx(1.0, rel=1e-6)


def test_policy_jitter_against_the_dataset_and_the_sources_on_the_clips_it_stayed_up():
    names = ["trotting", "trotting", "pacing"]
    data = dataset(names, [trot(2.0), trot(4.0), gait_params("pacing", 2.0)])
    data["source_clip"] = np.array([2, 0, 1])
    ref = dataset(["trotting", "pacing", "trotting"], [trot(4.0), gait_params("pacing", 2.0), trot(2.0)])
    tt = np.arange(NUM_FRAMES) / FPS
    wave = np.sqrt(2) * np.sin(2 * np.pi * 2.0 * tt)  # std about 1 (101 frames: 4 cycles and one frame)
    policy = np.zeros((3, NUM_FRAMES, STATE_DIM))
    for c, (amp_pol, amp_data, amp_ref) in enumerate(((0.6, 1.2, 0.2), (5.0, 5.0, 5.0), (0.9, 1.5, 0.3))):
        policy[c, :, ROLL_RATE] = amp_pol * wave
        data["states"][c, :, ROLL_RATE] = amp_data * wave
        ref["states"][data["source_clip"][c], :, ROLL_RATE] = amp_ref * wave
    valid = np.array([True, False, True])  # the 4 Hz trot fell: left out of all three figures
    rows = {r["gait"]: r for r in policy_jitter_rows(data, policy, valid, ref)}
    assert list(rows) == ["trotting", "pacing"]
    trotting, pacing = rows["trotting"], rows["pacing"]
    assert (trotting["clips"], trotting["valid"], pacing["valid"]) == (2, 1, 1)
    assert trotting["policy_roll_std"] == pytest.approx(0.6, rel=0.01)
    assert trotting["dataset_roll_std"] == pytest.approx(1.2, rel=0.01)
    assert trotting["ref_roll_std"] == pytest.approx(0.2, rel=0.01)
    assert trotting["policy_roll_ratio"] == pytest.approx(3.0, rel=1e-3)
    assert trotting["dataset_roll_ratio"] == pytest.approx(6.0, rel=1e-3)
    assert pacing["policy_roll_ratio"] == pytest.approx(3.0, rel=1e-3) and pacing["policy_pitch_std"] == 0.0
    report = fidelity_report(data, ref, policy={"checkpoint": "ckpt.pt", "states": policy, "valid": valid})
    text = report_markdown(report)
    assert "## The robot's own jitter under a trained policy" in text and "`ckpt.pt`" in text
    assert "| trotting | 1 of 2 | " in text and " | 3.00x / 6.00x | " in text
    with pytest.raises(ValueError, match="3 clips"):
        policy_jitter_rows(data, policy[:2], valid[:2])


def test_coverage_of_the_paper_conditions_and_the_targets():
    names = ["trotting"] * 3 + ["pacing"]
    params = [gait_params("trotting", 4.0)] * 3 + [gait_params("pacing", 2.0)]
    data = dataset(names, params, speeds=[0.0, 1.5, 3.2, 0.5])
    report = fidelity_report(data, data)
    cov = {(r["gait"], r["f"]): r for r in report["coverage"]}
    assert len(cov) == 10 and set(cov) == {(g, f) for g in CAMP_GAITS for f in (2.0, 4.0)}
    assert cov["trotting", 4.0]["clips"] == 3 and cov["trotting", 4.0]["speeds"] == 3
    assert cov["trotting", 4.0]["vx_max"] == pytest.approx(3.2) and cov["trotting", 4.0]["pattern_ok"] == 3
    assert cov["pacing", 2.0]["speeds"] == 1 and cov["walking", 2.0]["clips"] == 0
    met = {t["target"].split(" (")[0]: t["met"] for t in report["targets"]}
    assert met["clips with one touch-down per cycle per foot, offsets and duty within 0.1"] is True
    assert met["paper conditions present with >= 3 commanded v_x"] is False
    assert report["settings"]["jitter_reference"] == "all"
    assert "## Targets" in report_markdown(report)


@pytest.fixture(scope="module")
def committed():
    data = load_camp_dataset(CAMP_DATASET)
    return data, fidelity_report(data)


def test_committed_dataset_tables_add_up(committed):
    """Consistency of the tables on the shipped dataset (not whether its figures meet the targets)."""
    data, report = committed
    n = len(data["gait_names"])
    assert report["clips"] == n
    fid = clip_fidelity(data)
    assert not np.any(fid.pattern_ok & ~(fid.one_touchdown & fid.offsets_ok & fid.duty_ok))
    for key in ("gaits", "freqs", "stances"):
        rows = report[key]
        assert sum(r["clips"] for r in rows) == n, key
        for field in ("pattern_ok", "one_touchdown", "offsets_ok", "duty_ok"):
            assert sum(r[field] for r in rows) == int(getattr(fid, field).sum()), (key, field)
        assert all(r["pattern_ok"] <= min(r["one_touchdown"], r["offsets_ok"], r["duty_ok"]) for r in rows)
    pattern = report["targets"][0]
    assert pattern["value"] == pytest.approx(fid.pattern_ok.mean())
    assert f"({int(fid.pattern_ok.sum())} of {n})" in pattern["figure"]
    cov = report["coverage"]
    assert len(cov) == 10
    assert all(r["pattern_ok"] <= r["clips"] and r["speeds"] <= r["clips"] for r in cov)
    assert sum(r["clips"] for r in cov) <= n
    paper = {
        (str(g), float(p[4]))
        for g, p, is_paper in zip(data["gait_names"], data["gait_params"], data["paper"])
        if is_paper
    }
    assert all(r["clips"] > 0 for r in cov if (r["gait"], r["f"]) in paper)
    # without the optimization clips, the jitter target is not measured
    jitter = [t for t in report["targets"] if t["target"].startswith("base ")]
    assert len(jitter) == 2 and all(t["met"] is None for t in jitter)
