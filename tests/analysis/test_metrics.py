"""Metrics on synthetic data: gait fidelity of ideal contact schedules, circular statistics, RMSE, DTW."""

import itertools

import numpy as np
import pytest

from legged_gait.analysis.metrics import (
    circular_distance,
    circular_mean,
    dtw_distance,
    dtw_matrix,
    fill_short_gaps,
    gait_fidelity,
    rmse,
    schedule_contacts,
)
from legged_gait.gaits import CAMP_STANCE, GAITS

DT = 0.02


@pytest.mark.parametrize("freq", [2.0, 3.0, 4.0])
def test_perfect_trot_gives_paper_offsets_and_half_duty(freq):
    rng = np.random.default_rng(int(freq))
    c = np.stack([schedule_contacts(250, GAITS["trot"], 0.5, freq, DT, phi1=rng.uniform()) for _ in range(4)])
    fid = gait_fidelity(c, freq, DT)
    np.testing.assert_allclose(circular_distance(fid.offsets, np.array([0.5, 0.5, 0.0])), 0.0, atol=0.02 + 1e-9)
    np.testing.assert_allclose(fid.duty, 0.5, atol=0.02 + 1e-9)
    np.testing.assert_allclose(fid.locking, 1.0, atol=0.01)
    np.testing.assert_allclose(fid.step_freq, freq, atol=0.3)


@pytest.mark.parametrize("gait,freq", list(itertools.product(GAITS, [2.0, 3.0, 4.0])))
def test_every_common_gait_schedule_is_recovered_within_the_sampling_resolution(gait, freq):
    c = schedule_contacts(300, GAITS[gait], CAMP_STANCE[gait], freq, DT, phi1=0.123)[None]
    fid = gait_fidelity(c, freq, DT)
    resolution = freq * DT  # a touch-down is only known to within one policy step
    assert np.all(circular_distance(fid.offsets[0], np.array(GAITS[gait])) <= resolution + 1e-9)
    assert np.all(np.abs(fid.duty[0] - CAMP_STANCE[gait]) <= resolution + 1e-9)


def test_offsets_follow_the_paper_convention_for_a_custom_gait():
    # FR lands 0.3 periods after FL <=> varphi_2 = 0.7 (phi_2 = phi_1 + 0.7 wraps to 0 when phi_1 = 0.3)
    c = schedule_contacts(400, (0.7, 0.0, 0.5), 0.5, 2.5, DT, phi1=0.0)[None]
    fid = gait_fidelity(c, 2.5, DT)
    assert circular_distance(fid.offsets[0, 0], 0.7) < 0.03


def test_window_mask_standing_and_undefined_offsets():
    t = 200
    standing = np.ones((1, t, 4), dtype=bool)  # all feet down: no touch-downs, duty 1
    fid = gait_fidelity(standing, 2.0, DT)
    assert np.all(fid.duty == 1.0) and np.all(np.isnan(fid.offsets)) and np.all(np.isnan(fid.locking))
    # only the valid window counts: the trot contacts in the second half, garbage (all swing) before
    trot = schedule_contacts(t, GAITS["trot"], 0.5, 2.0, DT)
    mixed = trot.copy()
    mixed[:100] = False
    valid = np.zeros((1, t), dtype=bool)
    valid[0, 100:] = True
    fid = gait_fidelity(mixed[None], 2.0, DT, valid=valid)
    assert fid.window_steps[0] == 100  # 4 whole periods of 25 steps
    assert np.all(circular_distance(fid.offsets[0], np.array([0.5, 0.5, 0.0])) <= 0.02 + 1e-9)
    no_window = gait_fidelity(mixed[None], 2.0, DT, valid=np.zeros((1, t), dtype=bool))
    assert np.isnan(no_window.duty).all() and np.isnan(no_window.agreement).all()
    with pytest.raises(ValueError):
        gait_fidelity(mixed[None], 0.0, DT)


def test_agreement_with_the_desired_schedule_and_debouncing():
    c = schedule_contacts(150, GAITS["pace"], 0.5, 3.0, DT)
    des = c.astype(float)[None]
    assert gait_fidelity(c[None], 3.0, DT, contact_des=des).agreement[0] == pytest.approx(1.0)
    assert gait_fidelity(~c[None], 3.0, DT, contact_des=des).agreement[0] == pytest.approx(0.0)
    # one-step bounces in stance are not touch-downs once debounced
    bouncy = c.copy()
    stance_mid = np.flatnonzero(c[:-2, 0] & c[1:-1, 0] & c[2:, 0])[::7] + 1
    bouncy[stance_mid, 0] = False
    assert np.array_equal(fill_short_gaps(bouncy[None], 1)[0], c)
    clean = gait_fidelity(bouncy[None], 3.0, DT)
    raw = gait_fidelity(bouncy[None], 3.0, DT, max_gap=0)
    assert clean.step_freq[0, 0] == pytest.approx(3.0, abs=0.3) and raw.step_freq[0, 0] > clean.step_freq[0, 0] + 1.0


def test_circular_mean_wraps_and_masks():
    mean, r = circular_mean(np.array([0.95, 0.05]))
    assert circular_distance(mean, 0.0) < 1e-9 and r == pytest.approx(np.cos(np.pi * 0.1))
    mean, r = circular_mean(np.array([[0.2, 0.7]]), weights=np.array([[1.0, 0.0]]))
    assert mean[0] == pytest.approx(0.2) and r[0] == pytest.approx(1.0)
    mean, r = circular_mean(np.array([[0.2, 0.7]]), weights=np.zeros((1, 2)))
    assert np.isnan(mean[0]) and np.isnan(r[0])


def test_rmse_with_mask():
    e = np.array([[3.0, 4.0, 100.0]])
    assert rmse(e, mask=np.array([[True, True, False]]))[0] == pytest.approx(np.sqrt(12.5))
    assert np.isnan(rmse(e, mask=np.zeros((1, 3), dtype=bool))[0])


def _dtw_reference(a, b):
    """Textbook O(T S) double loop."""
    t, s = len(a), len(b)
    acc = np.full((t + 1, s + 1), np.inf)
    acc[0, 0] = 0.0
    for i in range(1, t + 1):
        for j in range(1, s + 1):
            cost = np.linalg.norm(a[i - 1] - b[j - 1])
            acc[i, j] = cost + min(acc[i - 1, j], acc[i, j - 1], acc[i - 1, j - 1])
    return acc[t, s]


def test_dtw_known_sequences():
    a = np.array([[0.0], [1.0], [2.0]])
    b = np.array([[0.0], [2.0]])
    assert dtw_distance(a, b) == pytest.approx(1.0)  # path (0,0) (1,0|1) (2,1): 0 + 1 + 0
    # a time-warped copy (every sample repeated) is at distance 0; a shifted copy is not
    x = np.sin(np.linspace(0, 2 * np.pi, 20))[:, None]
    assert dtw_distance(x, np.repeat(x, 2, axis=0)) == pytest.approx(0.0)
    assert dtw_distance(np.zeros((20, 2)), np.ones((15, 2))) == pytest.approx(20 * np.sqrt(2))  # >= max(T, S) steps
    rng = np.random.default_rng(0)
    pa, pb = rng.normal(size=(3, 12, 4)), rng.normal(size=(3, 9, 4))
    np.testing.assert_allclose(dtw_distance(pa, pb), [_dtw_reference(p, q) for p, q in zip(pa, pb)])


def test_dtw_matrix_symmetric_with_mixed_lengths():
    rng = np.random.default_rng(1)
    seqs = [rng.normal(size=(n, 3)) for n in (10, 10, 7, 12)]
    d = dtw_matrix(seqs)
    assert np.allclose(d, d.T) and np.all(np.diag(d) == 0.0)
    assert d[0, 2] == pytest.approx(_dtw_reference(seqs[0], seqs[2]))
    assert d[1, 3] == pytest.approx(_dtw_reference(seqs[1], seqs[3]))
