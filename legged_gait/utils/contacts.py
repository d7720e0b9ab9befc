"""Foot-contact gait maths, pure numpy: circular statistics, contact flags from foot forces, debouncing, touch-down
events and the measured gait of contact sequences (:func:`gait_fidelity`). The ground floor of both sides that
measure a gait: the policies' rollouts (`legged_gait.analysis.metrics` re-exports these) and the CAMP dataset's
clips (`legged_gait.motion.dataset_fidelity`).

Leg order FL, FR, RL, RR (model = paper order); phase offsets are the paper's varphi_2, varphi_3, varphi_4 of FR,
RL, RR relative to FL. Inputs may be any array-likes.

Phase convention. Leg i touches down when its phase phi_i = (phi_1 + varphi_i) mod 1 wraps to 0, i.e. when
phi_1 = -varphi_i: a leg with offset varphi lands (1 - varphi) periods after FL. With psi_i the circular mean of
``(t_onset * f) mod 1`` over the touch-downs of leg i (t in s, f the commanded stepping frequency in Hz), the
measured offset is therefore ``varphi_i = (psi_FL - psi_i) mod 1``. The resultant length R_i in [0, 1] of the
same circular mean says how phase-locked leg i is to the commanded frequency (1: every touch-down at the same
phase; ~0: no locking, the offset is then meaningless).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TWO_PI = 2.0 * np.pi


# ---------------------------------------------------------------- circular statistics


def circular_mean(
    phases: np.ndarray, axis: int = -1, weights: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Circular mean of phases in cycles (period 1) along ``axis``: (mean in [0, 1), resultant length R in [0, 1]).

    ``weights`` (same shape, >= 0) masks samples; where all weights are 0 the mean and R are NaN.
    """
    phases = np.asarray(phases, dtype=np.float64)
    w = np.ones_like(phases) if weights is None else np.asarray(weights, dtype=np.float64)
    total = w.sum(axis=axis)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = (w * np.cos(TWO_PI * phases)).sum(axis=axis) / total
        s = (w * np.sin(TWO_PI * phases)).sum(axis=axis) / total
    mean = np.mod(np.arctan2(s, c) / TWO_PI, 1.0)
    r = np.hypot(c, s)
    bad = ~(total > 0)
    return np.where(bad, np.nan, mean), np.where(bad, np.nan, r)


def circular_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Shortest distance between phases ``a`` and ``b`` in cycles, in [0, 0.5] (NaN propagates)."""
    d = np.mod(np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64), 1.0)
    return np.minimum(d, 1.0 - d)


# ---------------------------------------------------------------- gait fidelity


def contacts_from_forces(foot_forces: np.ndarray, threshold: float = 1.0) -> np.ndarray:
    """Foot contact flags: ``||F|| > threshold`` [N]. ``foot_forces (..., 4, 3)`` -> bool ``(..., 4)``."""
    return np.linalg.norm(np.asarray(foot_forces, dtype=np.float64), axis=-1) > threshold


def fill_short_gaps(contacts: np.ndarray, max_gap: int = 1) -> np.ndarray:
    """Debounce: swing gaps of at most ``max_gap`` steps between two contacts become contact (foot bounces).

    ``contacts (N, T, 4)`` bool -> same shape. ``max_gap = 0`` returns a copy.
    """
    src = np.asarray(contacts, dtype=bool)
    c = src.copy()
    t = src.shape[1]
    for gap in range(1, max_gap + 1):
        n = t - gap - 1  # pattern: contact at s, swing at s+1..s+gap, contact at s+gap+1
        if n <= 0:
            break
        hit = src[:, :n] & src[:, gap + 1 : gap + 1 + n]
        for k in range(1, gap + 1):
            hit = hit & ~src[:, k : k + n]
        for k in range(1, gap + 1):
            c[:, k : k + n] |= hit
    return c


def touchdowns(contacts: np.ndarray) -> np.ndarray:
    """Touch-down events along time: ``contacts (N, T, 4)`` bool -> bool (N, T, 4), True where a foot's contact
    starts (swing at t-1, contact at t; t = 0 never counts, the state before the window is unknown)."""
    c = np.asarray(contacts, dtype=bool)
    onset = np.zeros_like(c)
    onset[:, 1:] = c[:, 1:] & ~c[:, :-1]
    return onset


@dataclass
class GaitFidelity:
    """Measured gait per world (N worlds, 4 legs FL, FR, RL, RR; offsets of FR, RL, RR relative to FL).

    duty: (N, 4) fraction of the window in contact (the measured phi_stance per leg).
    offsets: (N, 3) measured varphi_2..4 in [0, 1) (NaN without touch-downs of FL or of that leg).
    locking: (N, 4) resultant length R of the touch-down phases per leg (NaN without touch-downs).
    step_freq: (N, 4) touch-downs per second per leg [Hz] (from the first to the last touch-down; NaN below two).
    agreement: (N,) fraction of (step, leg) samples whose contact equals ``C_des > 0.5`` (NaN if no C_des given).
    window_steps: (N,) number of steps evaluated (a whole number of commanded periods when possible).
    """

    duty: np.ndarray
    offsets: np.ndarray
    locking: np.ndarray
    step_freq: np.ndarray
    agreement: np.ndarray
    window_steps: np.ndarray


def gait_fidelity(
    contacts: np.ndarray,
    freq: np.ndarray | float,
    dt: float,
    valid: np.ndarray | None = None,
    contact_des: np.ndarray | None = None,
    whole_periods: bool = True,
    max_gap: int = 1,
) -> GaitFidelity:
    """Duty factors and phase offsets of measured foot contacts against the commanded stepping frequency.

    Args:
        contacts: (N, T, 4) bool, foot contact per policy step.
        freq: commanded stepping frequency f [Hz], scalar or (N,); must be > 0.
        dt: policy step [s].
        valid: (N, T) bool, the steps to evaluate (e.g. after the start-up transient, before a fall);
            default all. Only its first contiguous run of True is used per world.
        contact_des: (N, T, 4) desired contact C_des in [0, 1] for the agreement score (optional).
        whole_periods: trim each world's window to a whole number of commanded periods (unbiased duty factor).
        max_gap: swing gaps of at most this many steps are treated as contact (foot bounces, see
            :func:`fill_short_gaps`); 0 disables the debouncing.

    Returns:
        :class:`GaitFidelity`; the phase convention is the module docstring's. Resolution: contacts are sampled
        once per policy step, so a touch-down phase is known to within f * dt (0.04 at 2 Hz, 0.08 at 4 Hz with
        dt = 0.02 s); offsets and duty factors inherit errors of that order, which average out over many periods
        when the period is not a whole number of steps.
    """
    c = fill_short_gaps(contacts, max_gap) if max_gap > 0 else np.asarray(contacts, dtype=bool)
    n, t, legs = c.shape
    f = np.broadcast_to(np.asarray(freq, dtype=np.float64), (n,))
    if np.any(f <= 0):
        raise ValueError("gait_fidelity: the stepping frequency must be > 0 Hz (standing has no phase)")
    v = np.ones((n, t), dtype=bool) if valid is None else np.asarray(valid, dtype=bool)
    # first contiguous run of valid steps, trimmed to whole periods
    start = np.where(v.any(axis=1), v.argmax(axis=1), t)
    after = np.arange(t)[None, :] >= start[:, None]
    run_end = np.where((after & ~v).any(axis=1), (after & ~v).argmax(axis=1), t)
    length = run_end - start
    if whole_periods:
        steps_per_period = 1.0 / (f * dt)
        periods = np.floor(length / steps_per_period + 1e-9)
        length = np.where(periods >= 1, np.round(periods * steps_per_period).astype(int), length)
    idx = np.arange(t)[None, :]
    window = (idx >= start[:, None]) & (idx < (start + length)[:, None])  # (N, T)
    w3 = window[:, :, None]
    nw = window.sum(axis=1)  # (N,)
    with np.errstate(invalid="ignore", divide="ignore"):
        duty = (c & w3).sum(axis=1) / nw[:, None]
    onset = touchdowns(c) & w3
    # the first step of the window cannot be a touch-down (no previous state inside the window)
    first = np.zeros_like(window)
    first[np.arange(n), np.minimum(start, t - 1)] = start < t
    onset &= ~first[:, :, None]
    time = np.arange(t) * dt
    phase = np.mod(time[None, :] * f[:, None], 1.0)[:, :, None] * np.ones((1, 1, legs))  # (N, T, 4)
    psi, locking = circular_mean(phase, axis=1, weights=onset.astype(np.float64))  # (N, 4)
    offsets = np.mod(psi[:, :1] - psi[:, 1:], 1.0)
    # stepping frequency from the mean interval between the first and the last touch-down of each leg
    n_on = onset.sum(axis=1)  # (N, 4)
    steps_idx = np.arange(t)[None, :, None]
    first_on = np.where(onset, steps_idx, t).min(axis=1)
    last_on = np.where(onset, steps_idx, -1).max(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        step_freq = np.where(n_on >= 2, (n_on - 1) / ((last_on - first_on) * dt), np.nan)
    if contact_des is not None:
        des = np.asarray(contact_des, dtype=np.float64) > 0.5
        with np.errstate(invalid="ignore", divide="ignore"):
            agreement = ((des == c) & w3).sum(axis=(1, 2)) / (nw * legs)
    else:
        agreement = np.full(n, np.nan)
    bad = nw == 0
    duty[bad] = np.nan
    step_freq[bad] = np.nan
    agreement = np.where(bad, np.nan, agreement)
    return GaitFidelity(duty, offsets, locking, step_freq, agreement, nw)


def schedule_contacts(
    num_steps: int, offsets: tuple[float, float, float], stance: float, freq: float, dt: float, phi1: float = 0.0
) -> np.ndarray:
    """Ideal contacts of the paper's gait clock: leg i in stance while phi_i <= phi_stance.

    phi_1 advances by f dt per step from ``phi1`` (paper eq. "leg phase compute"). Returns (num_steps, 4) bool.
    """
    k = np.arange(num_steps)
    p1 = np.mod(phi1 + k * freq * dt, 1.0)
    phases = np.mod(p1[:, None] + np.array([0.0, *offsets])[None, :], 1.0)
    return phases <= stance
