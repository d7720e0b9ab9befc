"""Does a CAMP dataset show the gaits it is labelled with? Measured from the clips' own foot forces (issue 31).

Per clip (``legged_gait.motion.dataset`` format: ``grf`` (C, F, 4, 3), ``states``, ``gait_params``, ``fps``):

* contact: a foot is in stance while the vertical force of the ground on it exceeds ``threshold``
  (:data:`CONTACT_THRESHOLD`, 1 N), sampled at the clip's frames (50 Hz); ``max_gap`` > 0 debounces swing gaps of
  at most that many frames (`legged_gait.utils.contacts.fill_short_gaps`; 0, the default, counts every lift);
* touch-downs per cycle per foot: touch-downs (swing at frame k-1, contact at k, so frame 0 never counts) in the
  clip's F - 1 transitions, over the f (F - 1) / fps cycles they span (:attr:`ClipFidelity.touchdowns_per_cycle`,
  1 for the schedule);
* one touch-down per cycle: each foot's time line is cut into its step cycles at mid-swing (leg phase
  (1 + phi_stance) / 2, so each cycle holds one scheduled touch-down, early or late); every cycle that lies inside
  the clip must hold exactly one touch-down (at the middle of its transition, (k - 1/2) / fps) and the two cycles
  cut by the clip's ends at most one, for every foot (:func:`cycle_touchdowns`);
* duty per foot and phase offsets (varphi_2..4 of FR, RL, RR against FL, from the circular mean of the touch-down
  phases): `legged_gait.utils.contacts.gait_fidelity` over whole cycles; an offset must be within
  ``tolerance`` (0.1 cycle, circular distance) of the clip's gait, a duty within ``tolerance`` of its phi_stance;
* the pattern target (:attr:`ClipFidelity.pattern_ok`): one touch-down per cycle, every offset and every duty
  within the tolerance;
* jitter: base roll- and pitch-rate std (the CAMP state's base angular velocity, body x / y) and the share of the
  roll rate's power above :data:`HIGH_FREQUENCY` (12.5 Hz, half the 50 Hz frames' Nyquist rate; the F - 1 frames
  of whole cycles, mean removed).

Per gait, the jitter is the std of the rates over all frames of the gait's clips (pooled) against the same figure
of the trajectory-optimization clips (the tracking's source; the sources of the dataset's clips, paired by
``source_clip``, when the file has it), and the median clip's high-frequency share. :func:`coverage_rows` lists
the paper's ten conditions (five gaits at 2 and 4 Hz, each gait's CAMP stance ``legged_gait.gaits.CAMP_STANCE``)
with their clips and commanded speeds. :func:`fidelity_report` puts it together against issue 31's targets
(:data:`TARGETS`), :func:`report_markdown` writes it (``python -m legged_gait.scripts.dataset_fidelity``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from legged_gait.gaits import GAIT_TABLE
from legged_gait.motion.dataset import BASE_ANG_VEL, CAMP_FREQS
from legged_gait.utils.contacts import circular_distance, fill_short_gaps, gait_fidelity, touchdowns

CONTACT_THRESHOLD = 1.0  # N, vertical ground force of a foot in stance
PATTERN_TOLERANCE = 0.1  # cycles (offsets, circular) and duty
HIGH_FREQUENCY = 12.5  # Hz, the roll-rate power above this counts as jitter
ROLL_RATE = BASE_ANG_VEL.start  # CAMP state column of the base roll rate (body x), rad/s
PITCH_RATE = BASE_ANG_VEL.start + 1  # body y
#: issue 31's targets of the dataset's own measurements
PATTERN_TARGET = 0.95  # share of clips meeting the pattern target
JITTER_TARGET = 1.5  # roll- / pitch-rate std per gait <= this x the optimization clips'
MIN_SPEEDS = 3  # distinct commanded v_x per paper condition ("several speeds")
FAST_GAITS = ("trotting", "pacing", "bounding")  # at 4 Hz, up to the fastest speed the robot can hold ...
FAST_FREQ = 4.0  # Hz
FAST_SPEED = 3.0  # m/s ... goal
SPEED_DECIMALS = 2  # commanded speeds are told apart to 0.01 m/s
FRONT, REAR = [0, 1], [2, 3]  # feet FL, FR / RL, RR


@dataclass
class ClipFidelity:
    """Measured gait and jitter of C clips (feet FL, FR, RL, RR; offsets of FR, RL, RR against FL; the module
    docstring says how each is measured)."""

    touchdowns_per_cycle: np.ndarray  # (C, 4) touch-downs in the clip over the cycles it spans
    cycle_min: np.ndarray  # (C, 4) int, fewest touch-downs in one whole step cycle of the foot
    cycle_max: np.ndarray  # (C, 4) int, most in one step cycle, those cut by the clip's ends included
    cycles: np.ndarray  # (C, 4) int, whole step cycles of the foot inside the clip
    duty: np.ndarray  # (C, 4) share of the whole cycles in contact
    offsets: np.ndarray  # (C, 3) measured varphi_2..4 in [0, 1) (NaN without touch-downs)
    offset_error: np.ndarray  # (C, 3) circular distance to the clip's offsets, cycles (NaN: not measured)
    duty_error: np.ndarray  # (C, 4) measured duty minus the clip's phi_stance
    one_touchdown: np.ndarray  # (C,) bool, every whole cycle of every foot holds exactly one touch-down
    offsets_ok: np.ndarray  # (C,) bool, every offset error <= tolerance
    duty_ok: np.ndarray  # (C,) bool, every |duty error| <= tolerance
    roll_rate_std: np.ndarray  # (C,) rad/s
    pitch_rate_std: np.ndarray  # (C,) rad/s
    roll_high_share: np.ndarray  # (C,) share of the roll-rate power above HIGH_FREQUENCY (NaN: no variation)

    @property
    def pattern_ok(self) -> np.ndarray:
        """(C,) bool: the clip meets the pattern target (one touch-down per cycle, offsets and duty)."""
        return self.one_touchdown & self.offsets_ok & self.duty_ok


def contact_flags(grf: np.ndarray, threshold: float = CONTACT_THRESHOLD, max_gap: int = 0) -> np.ndarray:
    """Stance flags (..., F, 4) bool from foot forces ``grf`` (..., F, 4, 3) [N]: vertical force > ``threshold``;
    swing gaps of at most ``max_gap`` frames filled (0: none)."""
    grf = np.asarray(grf, dtype=np.float64)
    contacts = grf[..., 2] > threshold
    if max_gap > 0:
        shape = contacts.shape
        contacts = fill_short_gaps(contacts.reshape(-1, *shape[-2:]), max_gap).reshape(shape)
    return contacts


def all_offsets(gait_params: np.ndarray) -> np.ndarray:
    """(C, 4) phase offsets of FL, FR, RL, RR (FL's is 0) of gait parameters (C, 5)."""
    gp = np.asarray(gait_params, dtype=np.float64)
    return np.concatenate([np.zeros((gp.shape[0], 1)), gp[:, :3]], axis=1)


def cycle_touchdowns(contacts: np.ndarray, gait_params: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Touch-downs per step cycle: (counts (C, 4, K) int, whole (C, 4, K) bool) for contacts (C, F, 4) of clips
    with gait parameters (C, 5) sampled at ``fps``, frame 0 at phase 0 of FL.

    Foot i's unwrapped leg phase is u_i(t) = f t + varphi_i; its cycle j spans u_i in [j0 + j + m, j0 + j + 1 + m)
    with m = (1 + phi_stance) / 2 the middle of the swing and j0 the cycle of t = 0, so each cycle holds the
    scheduled touch-down at u_i = j0 + j + 1. A touch-down seen at frame k happened in ((k - 1) / fps, k / fps] and
    counts at (k - 1/2) / fps; a cycle is ``whole`` if it lies inside (0, (F - 1) / fps], where touch-downs can be
    seen. K is the largest number of cycles of any clip (padding: ``whole`` False)."""
    c = np.asarray(contacts, dtype=bool)
    gp = np.asarray(gait_params, dtype=np.float64)
    n, frames, legs = c.shape
    freq = gp[:, 4][:, None]  # (C, 1)
    offsets = all_offsets(gp)  # (C, 4)
    mid = (1.0 + gp[:, 3])[:, None] / 2.0
    first = np.floor(offsets - mid)  # (C, 4) cycle index at t = 0
    duration = (frames - 1) / fps
    k = int(np.ceil(freq.max(initial=0.0) * duration)) + 2
    j = np.arange(k)[None, None, :]
    start = (first[..., None] + j + mid[..., None] - offsets[..., None]) / freq[..., None]  # s, (C, 4, K)
    end = start + 1.0 / freq[..., None]
    whole = (start >= -1e-9) & (end <= duration + 1e-9)
    onset = touchdowns(c)  # (C, F, 4), frame 0 never
    clip_idx, frame_idx, leg_idx = np.nonzero(onset)
    t_on = (frame_idx - 0.5) / fps
    u = freq[clip_idx, 0] * t_on + offsets[clip_idx, leg_idx]
    cyc = (np.floor(u - mid[clip_idx, 0]) - first[clip_idx, leg_idx]).astype(np.int64)
    counts = np.zeros((n, legs, k), dtype=np.int64)
    inside = (cyc >= 0) & (cyc < k)
    np.add.at(counts, (clip_idx[inside], leg_idx[inside], cyc[inside]), 1)
    return counts, whole


def high_frequency_share(signal: np.ndarray, fps: float, cutoff: float = HIGH_FREQUENCY) -> np.ndarray:
    """(C,) share of the power of ``signal`` (C, T) (mean removed, one period: no window) above ``cutoff`` Hz;
    NaN where the signal is constant."""
    x = np.asarray(signal, dtype=np.float64)
    x = x - x.mean(axis=1, keepdims=True)
    power = np.abs(np.fft.rfft(x, axis=1)) ** 2
    freqs = np.fft.rfftfreq(x.shape[1], 1.0 / fps)
    total = power.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total > 0, power[:, freqs > cutoff].sum(axis=1) / total, np.nan)


def clip_fidelity(
    data: dict[str, np.ndarray],
    threshold: float = CONTACT_THRESHOLD,
    max_gap: int = 0,
    tolerance: float = PATTERN_TOLERANCE,
) -> ClipFidelity:
    """:class:`ClipFidelity` of every clip of a dataset dict (``grf``, ``states``, ``gait_params``, ``fps``)."""
    fps = float(data["fps"])
    gp = np.asarray(data["gait_params"], dtype=np.float64)
    contacts = contact_flags(data["grf"], threshold, max_gap)
    n, frames, _ = contacts.shape
    cycles_spanned = gp[:, 4] * (frames - 1) / fps
    per_cycle = touchdowns(contacts)[:, 1:].sum(axis=1) / cycles_spanned[:, None]
    counts, whole = cycle_touchdowns(contacts, gp, fps)
    big = np.iinfo(np.int64).max
    n_whole = whole.sum(axis=2)
    cycle_min = np.where(n_whole > 0, np.where(whole, counts, big).min(axis=2), 0)
    cycle_max = counts.max(axis=2)  # the cycles cut by the clip's ends included
    one = np.all((n_whole > 0) & (cycle_min == 1) & (cycle_max == 1), axis=1)
    fid = gait_fidelity(contacts, gp[:, 4], 1.0 / fps, max_gap=0)
    offset_error = circular_distance(fid.offsets, gp[:, :3])
    duty_error = fid.duty - gp[:, 3:4]
    with np.errstate(invalid="ignore"):
        offsets_ok = np.all(offset_error <= tolerance + 1e-9, axis=1)
        duty_ok = np.all(np.abs(duty_error) <= tolerance + 1e-9, axis=1)
    states = np.asarray(data["states"], dtype=np.float64)
    return ClipFidelity(
        touchdowns_per_cycle=per_cycle,
        cycle_min=cycle_min,
        cycle_max=cycle_max,
        cycles=n_whole,
        duty=fid.duty,
        offsets=fid.offsets,
        offset_error=offset_error,
        duty_error=duty_error,
        one_touchdown=one,
        offsets_ok=offsets_ok,
        duty_ok=duty_ok,
        roll_rate_std=states[:, :, ROLL_RATE].std(axis=1),
        pitch_rate_std=states[:, :, PITCH_RATE].std(axis=1),
        roll_high_share=high_frequency_share(states[:, :-1, ROLL_RATE], fps),
    )


# ---------------------------------------------------------------- tables


def _names(data: dict[str, np.ndarray]) -> np.ndarray:
    return np.array([str(n) for n in data["gait_names"]])


def _gait_order(names: np.ndarray) -> list[str]:
    """The table's gaits (dataset names, table order) present in ``names``, then any other name."""
    table = [g.dataset_name for g in GAIT_TABLE]
    return [g for g in table if g in names] + sorted(set(names.tolist()) - set(table))


def _pooled_std(values: np.ndarray) -> float:
    return float(np.std(values)) if values.size else float("nan")


def _median(values: np.ndarray) -> float:
    values = values[np.isfinite(values)]
    return float(np.median(values)) if values.size else float("nan")


def _share(mask: np.ndarray) -> float:
    return float(mask.mean()) if mask.size else float("nan")


def _counts(fid: ClipFidelity, m: np.ndarray) -> dict[str, Any]:
    return {
        "clips": int(m.sum()),
        "pattern_ok": int(fid.pattern_ok[m].sum()),
        "one_touchdown": int(fid.one_touchdown[m].sum()),
        "offsets_ok": int(fid.offsets_ok[m].sum()),
        "duty_ok": int(fid.duty_ok[m].sum()),
        "touchdowns_front": _median(fid.touchdowns_per_cycle[m][:, FRONT].mean(axis=1)),
        "touchdowns_rear": _median(fid.touchdowns_per_cycle[m][:, REAR].mean(axis=1)),
        "duty_front": float(fid.duty[m][:, FRONT].mean()) if m.any() else float("nan"),
        "duty_rear": float(fid.duty[m][:, REAR].mean()) if m.any() else float("nan"),
    }


def gait_rows(
    data: dict[str, np.ndarray],
    fid: ClipFidelity,
    ref: dict[str, np.ndarray] | None = None,
    ref_fid: ClipFidelity | None = None,
) -> list[dict[str, Any]]:
    """One row per gait: :func:`_counts` figures, pooled roll / pitch-rate std and the median clip's roll-rate
    power share above :data:`HIGH_FREQUENCY`; with the optimization clips ``ref`` (and their ``ref_fid``), the same
    jitter figures of its clips of the gait and the ratios."""
    names = _names(data)
    states = np.asarray(data["states"], dtype=np.float64)
    ref_names = _names(ref) if ref is not None else None
    rows = []
    for gait in _gait_order(names):
        m = names == gait
        row: dict[str, Any] = {"gait": gait, **_counts(fid, m)}
        row["roll_std"] = _pooled_std(states[m][:, :, ROLL_RATE])
        row["pitch_std"] = _pooled_std(states[m][:, :, PITCH_RATE])
        row["roll_high_share"] = _median(fid.roll_high_share[m])
        if ref is not None and ref_fid is not None and ref_names is not None:
            r = ref_names == gait
            ref_states = np.asarray(ref["states"], dtype=np.float64)[r]
            row["ref_clips"] = int(r.sum())
            row["ref_roll_std"] = _pooled_std(ref_states[:, :, ROLL_RATE])
            row["ref_pitch_std"] = _pooled_std(ref_states[:, :, PITCH_RATE])
            row["ref_roll_high_share"] = _median(ref_fid.roll_high_share[r])
            with np.errstate(invalid="ignore", divide="ignore"):
                row["roll_ratio"] = float(np.divide(row["roll_std"], row["ref_roll_std"]))
                row["pitch_ratio"] = float(np.divide(row["pitch_std"], row["ref_pitch_std"]))
        rows.append(row)
    return rows


def condition_rows(data: dict[str, np.ndarray], fid: ClipFidelity, column: int) -> list[dict[str, Any]]:
    """One row per (gait, value of ``gait_params[:, column]``), e.g. column 4 (f) or 3 (phi_stance):
    :func:`_counts` figures."""
    names = _names(data)
    values = np.round(np.asarray(data["gait_params"], dtype=np.float64)[:, column], 4)
    key = "f" if column == 4 else "stance" if column == 3 else f"param_{column}"
    rows = []
    for gait in _gait_order(names):
        for v in np.unique(values[names == gait]):
            m = (names == gait) & (values == v)
            rows.append({"gait": gait, key: float(v), **_counts(fid, m)})
    return rows


def coverage_rows(data: dict[str, np.ndarray], fid: ClipFidelity) -> list[dict[str, Any]]:
    """The paper's ten conditions (each gait of the table at 2 and 4 Hz, its CAMP stance, its offsets): clips, of
    them meeting the pattern target, distinct commanded v_x (to 0.01 m/s), the commanded v_x range and the fastest
    forward command (NaN: none)."""
    names = _names(data)
    gp = np.asarray(data["gait_params"], dtype=np.float64)
    command = np.asarray(data["command"], dtype=np.float64) if "command" in data else None
    vx = command[:, 0] if command is not None else np.asarray(data["speed"], dtype=np.float64)
    rows = []
    for g in GAIT_TABLE:
        for f in CAMP_FREQS:
            target = np.array([*g.offsets, g.camp_stance, f])
            m = (names == g.dataset_name) & np.all(np.abs(gp - target) < 1e-4, axis=1)
            speeds = np.unique(np.round(vx[m], SPEED_DECIMALS))
            rows.append(
                {
                    "gait": g.dataset_name,
                    "stance": g.camp_stance,
                    "f": f,
                    "clips": int(m.sum()),
                    "pattern_ok": int(fid.pattern_ok[m].sum()),
                    "speeds": int(speeds.size),
                    "vx_min": float(vx[m].min()) if m.any() else float("nan"),
                    "vx_max": float(vx[m].max()) if m.any() else float("nan"),
                    "vx_max_pattern_ok": float(vx[m & fid.pattern_ok].max())
                    if (m & fid.pattern_ok).any()
                    else float("nan"),
                }
            )
    return rows


def paired_reference(data: dict[str, np.ndarray], ref: dict[str, np.ndarray]) -> tuple[dict[str, np.ndarray], str]:
    """The optimization clips to compare ``data`` with: the sources of its clips (``source_clip``) if the file has
    them and they match (gait name and parameters), else every clip of ``ref``; and which it is."""
    if "source_clip" in data:
        idx = np.asarray(data["source_clip"], dtype=np.int64)
        if idx.size and idx.min() >= 0 and idx.max() < len(ref["gait_names"]):
            same = np.array_equal(_names(ref)[idx], _names(data)) and np.allclose(
                np.asarray(ref["gait_params"])[idx], data["gait_params"], atol=1e-5
            )
            if same:
                per_clip = ("states", "grf", "gait_params", "gait_names")
                return {**{k: np.asarray(ref[k])[idx] for k in per_clip}, "fps": ref["fps"]}, "sources"
    return ref, "all"


def policy_jitter_rows(
    data: dict[str, np.ndarray],
    policy_states: np.ndarray,
    valid: np.ndarray,
    ref: dict[str, np.ndarray] | None = None,
) -> list[dict[str, Any]]:
    """Per gait, the jitter a trained policy shows on the robot: the pooled base roll / pitch-rate std of its
    states ``policy_states`` (C, F', 30) run under each clip's condition, command and height
    (`legged_gait.analysis.policy_clips`), over the clips where it stayed up (``valid`` (C,)), beside the same figure
    of the dataset's clips and (``ref``, paired by :func:`paired_reference`) of their optimization clips, on the
    same clips, and the ratios to the optimization clips. It tells how far the jitter target (:data:`JITTER_TARGET`
    x the optimization clips') is from what the PD robot does under a learned controller at 50 Hz."""
    names = _names(data)
    states = np.asarray(data["states"], dtype=np.float64)
    pol = np.asarray(policy_states, dtype=np.float64)
    ok = np.asarray(valid, dtype=bool)
    if pol.shape[0] != len(names) or ok.shape != (len(names),):
        raise ValueError(f"policy_jitter_rows: {len(names)} clips, policy states {pol.shape}, valid {ok.shape}")
    paired = None
    if ref is not None:
        paired, kind = paired_reference(data, ref)
        paired = paired if kind == "sources" else None  # ratios only against each clip's own source
    rows = []
    for gait in _gait_order(names):
        m = (names == gait) & ok
        row: dict[str, Any] = {"gait": gait, "clips": int((names == gait).sum()), "valid": int(m.sum())}
        for axis, col in (("roll", ROLL_RATE), ("pitch", PITCH_RATE)):
            row[f"policy_{axis}_std"] = _pooled_std(pol[m][:, :, col])
            row[f"dataset_{axis}_std"] = _pooled_std(states[m][:, :, col])
            if paired is not None:
                ref_std = _pooled_std(np.asarray(paired["states"], dtype=np.float64)[m][:, :, col])
                row[f"ref_{axis}_std"] = ref_std
                with np.errstate(invalid="ignore", divide="ignore"):
                    row[f"policy_{axis}_ratio"] = float(np.divide(row[f"policy_{axis}_std"], ref_std))
                    row[f"dataset_{axis}_ratio"] = float(np.divide(row[f"dataset_{axis}_std"], ref_std))
        rows.append(row)
    return rows


# ---------------------------------------------------------------- the report


def _pattern_targets(fid: ClipFidelity, tolerance: float) -> list[tuple[str, np.ndarray, bool]]:
    """(name, per-clip mask, is the target) of the pattern rows of the report."""
    return [
        (f"clips with one touch-down per cycle per foot, offsets and duty within {tolerance:g}", fid.pattern_ok, True),
        ("... of them: one touch-down per cycle per foot", fid.one_touchdown, False),
        (f"... every phase offset within {tolerance:g} cycle", fid.offsets_ok, False),
        (f"... every foot's duty within {tolerance:g}", fid.duty_ok, False),
        (f"... offsets and duty within {tolerance:g} (touch-downs not counted)", fid.offsets_ok & fid.duty_ok, False),
    ]


def _share_text(mask: np.ndarray) -> str:
    return f"{_share(mask):.3f} ({int(mask.sum())} of {mask.size})"


def _coverage_text(coverage: list[dict[str, Any]]) -> tuple[str, int]:
    present = [r for r in coverage if r["clips"] > 0 and r["speeds"] >= MIN_SPEEDS]
    short = [f"{r['gait']} {r['f']:g} Hz ({r['speeds']})" for r in coverage if r not in present]
    return f"{len(present)} of {len(coverage)}" + (f"; short: {', '.join(short)}" if short else ""), len(present)


def _fast_text(coverage: list[dict[str, Any]]) -> tuple[str, float]:
    fast = {r["gait"]: r["vx_max"] for r in coverage if r["gait"] in FAST_GAITS and abs(r["f"] - FAST_FREQ) < 1e-6}
    slowest = min(fast.values(), default=float("nan"))
    return f"{_fmt(slowest)} m/s; " + ", ".join(f"{k} {_fmt(v)}" for k, v in fast.items()), slowest


def fidelity_report(
    data: dict[str, np.ndarray],
    ref: dict[str, np.ndarray] | None = None,
    threshold: float = CONTACT_THRESHOLD,
    max_gap: int = 0,
    tolerance: float = PATTERN_TOLERANCE,
    motion_gap: dict[str, Any] | None = None,
    policy: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The dataset ``data`` against issue 31's targets.

    Returns ``targets`` (one row per target: ``figure`` of the dataset, ``reference`` the same figure of the
    optimization clips, ``goal``, ``met`` True / False / None when not measured here, ``value``), ``gaits``
    (:func:`gait_rows`), ``freqs`` and ``stances`` (:func:`condition_rows`), ``coverage`` (:func:`coverage_rows`),
    ``reference_coverage`` and the settings. ``ref``: the trajectory-optimization clips, measured the same way (all
    of them; the jitter reference is the sources of the dataset's clips where :func:`paired_reference` finds them).
    ``motion_gap``: the JSON of ``legged_gait.scripts.motion_gap`` for the classifier-gap target (used if its clip
    count is the dataset's). ``policy``: ``{"checkpoint": name, "states": (C, F', 30), "valid": (C,)}``, a trained
    policy's states under the dataset's clips, for the ``policy_jitter`` rows (:func:`policy_jitter_rows`)."""
    fid = clip_fidelity(data, threshold, max_gap, tolerance)
    n = len(fid.pattern_ok)
    paired, paired_kind, paired_fid, ref_fid = None, None, None, None
    if ref is not None:
        ref_fid = clip_fidelity(ref, threshold, max_gap, tolerance)
        paired, paired_kind = paired_reference(data, ref)
        paired_fid = ref_fid if paired is ref else clip_fidelity(paired, threshold, max_gap, tolerance)
    gaits = gait_rows(data, fid, paired, paired_fid)
    coverage = coverage_rows(data, fid)
    ref_coverage = coverage_rows(ref, ref_fid) if ref is not None and ref_fid is not None else None
    targets: list[dict[str, Any]] = []

    def add(name: str, figure: str, reference: str, goal: str, met: bool | None, value: float | None) -> None:
        targets.append(
            {"target": name, "figure": figure, "reference": reference, "goal": goal, "met": met, "value": value}
        )

    ref_rows = _pattern_targets(ref_fid, tolerance) if ref_fid is not None else None
    for i, (name, mask, is_target) in enumerate(_pattern_targets(fid, tolerance)):
        share = _share(mask)
        add(
            name,
            _share_text(mask),
            "-" if ref_rows is None else _share_text(ref_rows[i][1]),
            f">= {PATTERN_TARGET:g}" if is_target else "-",
            bool(share >= PATTERN_TARGET) if is_target else None,
            share,
        )
    for axis in ("roll", "pitch"):
        name = f"base {axis}-rate std per gait / the optimization clips' (worst gait)"
        if paired is None:
            add(name, "not measured (no optimization clips)", "-", f"<= {JITTER_TARGET:g}", None, None)
            continue
        ratios = {r["gait"]: r[f"{axis}_ratio"] for r in gaits}
        finite = {k: v for k, v in ratios.items() if np.isfinite(v)}
        worst = max(finite, key=lambda k: finite[k]) if finite else None
        add(
            name,
            (f"{finite[worst]:.2f} ({worst}); " if worst else "")
            + ", ".join(f"{k} {_fmt(v)}" for k, v in ratios.items()),
            "1 (" + ("the sources of the clips" if paired_kind == "sources" else "all clips") + ")",
            f"<= {JITTER_TARGET:g}",
            bool(finite) and len(finite) == len(ratios) and all(v <= JITTER_TARGET for v in finite.values()),
            None if worst is None else float(finite[worst]),
        )
    text, present = _coverage_text(coverage)
    add(
        f"paper conditions present with >= {MIN_SPEEDS} commanded v_x",
        text,
        "-" if ref_coverage is None else _coverage_text(ref_coverage)[0],
        f"{len(coverage)} of {len(coverage)}",
        present == len(coverage),
        float(present),
    )
    text, slowest = _fast_text(coverage)
    add(
        f"fastest forward command at {FAST_FREQ:g} Hz, " + " / ".join(FAST_GAITS) + " (slowest of them)",
        text,
        "-" if ref_coverage is None else _fast_text(ref_coverage)[0],
        f">= {FAST_SPEED:g} m/s",
        bool(np.isfinite(slowest) and slowest >= FAST_SPEED),
        slowest,
    )
    gap = None
    if motion_gap is not None and int(motion_gap.get("clips", -1)) == n:
        pairs = motion_gap.get("pairs", {})
        pair = next((v for k, v in pairs.items() if k.startswith("after: tracked clips vs the robot")), None)
        gap = None if pair is None else float(pair["accuracy"]["all"])
    add(
        "classifier gap vs re-tracking (held-out balanced accuracy, motion_gap.py)",
        "not measured here" if gap is None else f"{gap:.3f} (motion_gap JSON)",
        "-",
        "<= 0.75",
        None if gap is None else bool(gap <= 0.75),
        gap,
    )
    return {
        "clips": n,
        "settings": {
            "contact_threshold_n": threshold,
            "max_gap_frames": max_gap,
            "tolerance": tolerance,
            "high_frequency_hz": HIGH_FREQUENCY,
            "reference_clips": None if ref is None else len(ref["gait_names"]),
            "jitter_reference": paired_kind,
            "jitter_reference_clips": None if paired is None else len(paired["gait_names"]),
        },
        "targets": targets,
        "gaits": gaits,
        "freqs": condition_rows(data, fid, 4),
        "stances": condition_rows(data, fid, 3),
        "coverage": coverage,
        "reference_coverage": ref_coverage,
        "policy_jitter": None
        if policy is None
        else {
            "checkpoint": str(policy["checkpoint"]),
            "rows": policy_jitter_rows(data, policy["states"], policy["valid"], ref),
        },
    }


def _fmt(value: Any, spec: str = ".2f") -> str:
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return "-"
    return format(value, spec)


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)] + ["| " + " | ".join(r) + " |" for r in rows]


def _count_cells(r: dict[str, Any]) -> list[str]:
    return [
        f"{r['clips']}",
        f"{r['pattern_ok']}",
        f"{r['one_touchdown']}",
        f"{r['offsets_ok']}",
        f"{r['duty_ok']}",
        _fmt(r["touchdowns_front"]),
        _fmt(r["touchdowns_rear"]),
        _fmt(r["duty_front"]),
        _fmt(r["duty_rear"]),
    ]


COUNT_HEADER = [
    "clips",
    "pattern met",
    "one touch-down",
    "offsets ok",
    "duty ok",
    "touch-downs / cycle front",
    "rear",
    "duty front",
    "rear",
]


def report_markdown(report: dict[str, Any]) -> str:
    """Markdown of :func:`fidelity_report`: the targets (met / not met), then the tables per gait, per (gait, f),
    per (gait, phi_stance) and the paper conditions."""
    s = report["settings"]
    met = {True: "met", False: "**not met**", None: "-"}
    lines = ["## Targets", ""]
    lines += _table(
        ["target", "this dataset", "optimization clips", "goal", ""],
        [[t["target"], t["figure"], t["reference"], t["goal"], met[t["met"]]] for t in report["targets"]],
    )
    jitter = s["jitter_reference"] is not None
    lines += [
        "",
        "## Per gait",
        "",
        "Columns: clips, and of them those meeting the pattern target and each of its parts; touch-downs per cycle of"
        " the median clip (mean of the front pair FL, FR / the rear pair RL, RR; 1 is the schedule's); mean duty of"
        " the front / rear feet; the rates' std over all frames of the gait's clips and the median clip's share of"
        " roll-rate power above 12.5 Hz" + (", this dataset / the optimization clips (ratio)." if jitter else "."),
        "",
    ]
    header = ["gait", *COUNT_HEADER, "roll-rate std [rad/s]", "pitch-rate std [rad/s]", "roll power > 12.5 Hz"]
    rows = []
    for r in report["gaits"]:
        cells = [r["gait"], *_count_cells(r)]
        if jitter:
            cells += [
                f"{_fmt(r['roll_std'])} / {_fmt(r['ref_roll_std'])} ({_fmt(r['roll_ratio'])}x)",
                f"{_fmt(r['pitch_std'])} / {_fmt(r['ref_pitch_std'])} ({_fmt(r['pitch_ratio'])}x)",
                f"{_fmt(r['roll_high_share'])} / {_fmt(r['ref_roll_high_share'])}",
            ]
        else:
            cells += [_fmt(r["roll_std"]), _fmt(r["pitch_std"]), _fmt(r["roll_high_share"])]
        rows.append(cells)
    lines += _table(header, rows)
    lines += ["", "## Per gait and stepping frequency", ""]
    lines += _table(
        ["gait", "f [Hz]", *COUNT_HEADER], [[r["gait"], f"{r['f']:g}", *_count_cells(r)] for r in report["freqs"]]
    )
    lines += ["", "## Per gait and stance ratio", ""]
    lines += _table(
        ["gait", "phi_stance", *COUNT_HEADER],
        [[r["gait"], f"{r['stance']:g}", *_count_cells(r)] for r in report["stances"]],
    )
    lines += ["", "## The paper's ten conditions", ""]
    lines += _table(
        [
            "gait",
            "phi_stance",
            "f [Hz]",
            "clips",
            "pattern met",
            "commanded v_x",
            "v_x [m/s]",
            "fastest v_x, pattern met",
        ],
        [
            [
                r["gait"],
                f"{r['stance']:g}",
                f"{r['f']:g}",
                f"{r['clips']}",
                f"{r['pattern_ok']}",
                f"{r['speeds']}",
                "-" if not r["clips"] else f"{r['vx_min']:+.2f} .. {r['vx_max']:+.2f}",
                _fmt(r["vx_max_pattern_ok"], "+.2f"),
            ]
            for r in report["coverage"]
        ],
    )
    pj = report.get("policy_jitter")
    if pj is not None:
        lines += [
            "",
            "## The robot's own jitter under a trained policy",
            "",
            f"`{pj['checkpoint']}` run under each clip's condition, command and trunk height (flat ground, 1 s lead-in,"
            " then the clip's frames; `legged_gait.analysis.policy_clips`), on the clips where it stayed up: base"
            " roll / pitch-rate std over all frames of a gait's clips, the policy / this dataset / the clips' own"
            " optimization sources, and the policy's and the dataset's ratios to the sources.",
            "",
        ]
        rows = []
        for r in pj["rows"]:
            cells = [r["gait"], f"{r['valid']} of {r['clips']}"]
            for axis in ("roll", "pitch"):
                cells.append(
                    f"{_fmt(r[f'policy_{axis}_std'])} / {_fmt(r[f'dataset_{axis}_std'])} / "
                    f"{_fmt(r.get(f'ref_{axis}_std'))}"
                )
                cells.append(f"{_fmt(r.get(f'policy_{axis}_ratio'))}x / {_fmt(r.get(f'dataset_{axis}_ratio'))}x")
            rows.append(cells)
        lines += _table(
            [
                "gait",
                "clips (policy up)",
                "roll-rate std: policy / dataset / sources [rad/s]",
                "ratio to sources: policy / dataset",
                "pitch-rate std: policy / dataset / sources [rad/s]",
                "ratio to sources: policy / dataset",
            ],
            rows,
        )
    return "\n".join(lines) + "\n"
