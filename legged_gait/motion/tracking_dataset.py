"""Tracking of a whole CAMP source dataset (`legged_gait.motion.tracking` tracks one clip): the per-clip metrics and
checks, the controller variants tried per clip, and the tracked dataset that ships
(``legged_gait.scripts.track_camp_dataset``).
"""

from __future__ import annotations

import hashlib
import pickle
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from legged_gait.motion.dataset import (
    BASE_LIN_VEL,
    FPS,
    JOINT_POS,
    JOINT_VEL,
    LIMIT_TOLERANCE,
    MIRROR_FEET,
    SPEED_TOLERANCE,
    STATE_DIM,
    mirror_clips,
    mirrors_onto_itself,
    speed_errors,
    stance_mask,
)
from legged_gait.motion.dataset_fidelity import PATTERN_TOLERANCE, clip_fidelity, contact_flags, cycle_touchdowns
from legged_gait.motion.kinematics import joint_limit_margin, quat_to_rotmat
from legged_gait.motion.tracking import (
    MAX_TARGET_OFFSET,
    OFFSET_COLUMNS,
    VELOCITY_LIMITS,
    ClipReference,
    Go1Sim,
    TrackedClip,
    TrackingCfg,
    track_clip,
)
from legged_gait.robots import go1

DEFAULT_TRACKING = TrackingCfg()  # the default of track_dataset (one instance, as a default argument is)


def _roll_pitch(quat: np.ndarray) -> np.ndarray:
    rot = quat_to_rotmat(quat)
    return np.stack([np.arctan2(rot[..., 2, 1], rot[..., 2, 2]), -np.arcsin(np.clip(rot[..., 2, 0], -1, 1))], -1)


def tracking_metrics(tracked: TrackedClip, ref: ClipReference) -> dict[str, float]:
    """Errors of the recorded window against the reference's frames at the same phase (frame j <-> j)."""
    frames = tracked.states.shape[0]
    idx = np.arange(frames) % ref.period
    q_ref = ref.qpos[idx, 7:]
    err_q = tracked.states[:, JOINT_POS] - q_ref
    err_h = tracked.base_pos[:, 2] - ref.qpos[idx, 2]
    err_rp = _roll_pitch(tracked.base_quat) - _roll_pitch(ref.qpos[idx, 3:7])
    mean_v = tracked.states[:-1, BASE_LIN_VEL].mean(0)
    mean_wz = float(tracked.states[:-1, 29].mean())
    schedule = stance_mask(np.arange(frames) / FPS, ref.gait_params)
    cmd = ref.command
    return {
        "joint_rms": float(np.sqrt(np.mean(err_q**2))),
        "height_error": float(np.abs(err_h).mean()),
        "attitude_error": float(np.sqrt(np.mean(err_rp**2))),
        "mean_vx": float(mean_v[0]),
        "mean_vy": float(mean_v[1]),
        "mean_wz": mean_wz,
        "speed_error": float(np.linalg.norm(mean_v[:2] - cmd[:2])),
        "yaw_rate_error": float(abs(mean_wz - cmd[2])),
        "contact_match": contact_match(tracked.contact, schedule),
        "trunk_clearance": tracked.trunk_clearance,
        "body_contact": tracked.body_contact,
        "joint_margin": float(joint_limit_margin(tracked.states[:, JOINT_POS]).min()),
        "max_action": float(np.abs(tracked.actions[tracked.start :]).max()),
        "joint_speed": float(np.max(np.abs(tracked.states[:, JOINT_VEL]) / VELOCITY_LIMITS)),
        "saturation": tracked.saturation,
    }


def contact_match(contact: np.ndarray, schedule: np.ndarray) -> float:
    """Fraction of (frame, foot) where the foot's contact (F, 4) is the schedule's (F, 4), over the frames that are
    not next to a scheduled touch-down or lift-off of that foot (at 50 Hz a transition is only known to a frame)."""
    steady = np.ones_like(schedule)
    steady[1:] &= schedule[1:] == schedule[:-1]
    steady[:-1] &= schedule[:-1] == schedule[1:]
    return float(np.mean(contact[steady] == schedule[steady]))


def _planar_state(mean_v: np.ndarray) -> np.ndarray:
    """(C, 2, 30) two-frame states whose first frame carries the planar velocities ``mean_v`` (C, 2)."""
    states = np.zeros((mean_v.shape[0], 2, STATE_DIM))
    states[:, 0, BASE_LIN_VEL.start : BASE_LIN_VEL.start + 2] = mean_v
    return states


def tracking_problems(metrics: dict[str, float], ref: ClipReference, cfg: TrackingCfg) -> list[str]:
    """Why a tracked clip is rejected (empty: kept)."""
    out = []
    checks = [
        (metrics["trunk_clearance"] >= cfg.min_trunk_clearance, f"trunk {metrics['trunk_clearance']:.3f} m high"),
        (not metrics["body_contact"], "a thigh, calf or the trunk touched the ground"),
        (metrics["joint_rms"] <= cfg.max_joint_rms, f"joint RMS error {metrics['joint_rms']:.3f} rad"),
        (metrics["height_error"] <= cfg.max_height_error, f"height error {metrics['height_error']:.3f} m"),
        (metrics["attitude_error"] <= cfg.max_attitude_error, f"roll/pitch error {metrics['attitude_error']:.3f} rad"),
        (metrics["contact_match"] >= cfg.min_contact_match, f"contact schedule match {metrics['contact_match']:.2f}"),
        (metrics["joint_margin"] >= -LIMIT_TOLERANCE, f"joint limit exceeded by {-metrics['joint_margin']:.3f} rad"),
        (metrics["joint_speed"] <= 1.0, f"joint speed {metrics['joint_speed']:.2f} x the motor's limit"),
    ]
    out += [msg for ok, msg in checks if not ok]
    mean_v = np.array([[metrics["mean_vx"], metrics["mean_vy"]]])
    err, allowed = speed_errors({"states": _planar_state(mean_v), "command": ref.command[None]})
    if err[0] > allowed[0]:
        out.append(
            f"base speed ({metrics['mean_vx']:+.3f}, {metrics['mean_vy']:+.3f}) m/s off the command "
            f"({ref.command[0]:+.3f}, {ref.command[1]:+.3f}) by {err[0]:.3f} m/s (> {allowed[0]:.3f})"
        )
    allowed_wz = max(cfg.yaw_rate_tolerance, SPEED_TOLERANCE * abs(float(ref.command[2])))
    if metrics["yaw_rate_error"] > allowed_wz:
        out.append(f"yaw rate {metrics['mean_wz']:+.3f} rad/s off the command {ref.command[2]:+.3f}")
    return out


#: what :func:`fidelity_cost` adds for a recording that misses the pattern target (above any passing one's rest)
PATTERN_MISS_COST = 10.0


def pattern_scores(data: dict[str, np.ndarray], tolerance: float = PATTERN_TOLERANCE) -> tuple[np.ndarray, np.ndarray]:
    """(met (C,) bool, cost (C,)) of the clips of a dataset dict (``grf``, ``states``, ``gait_params``, ``fps``):
    whether each meets the pattern target (`dataset_fidelity.clip_fidelity`'s ``pattern_ok``: one touch-down per
    cycle per foot, every phase offset and every foot's duty within ``tolerance``) and its :func:`fidelity_cost`."""
    fid = clip_fidelity(data, tolerance=tolerance)
    counts, whole = cycle_touchdowns(contact_flags(data["grf"]), data["gait_params"], float(data["fps"]))
    off_cycles = (np.where(whole, np.abs(counts - 1), 0).sum(axis=2) / np.maximum(whole.sum(axis=2), 1)).sum(axis=1)
    offset = np.nan_to_num(fid.offset_error, nan=0.5).max(axis=1) / tolerance
    duty = np.abs(fid.duty_error).max(axis=1) / tolerance
    jitter = fid.roll_rate_std + fid.pitch_rate_std
    met = fid.pattern_ok
    return met, PATTERN_MISS_COST * ~met + off_cycles + offset + duty + jitter


def fidelity_score(
    tracked: TrackedClip, ref: ClipReference, tolerance: float = PATTERN_TOLERANCE
) -> tuple[bool, float]:
    """:func:`pattern_scores` of one recording: (meets the pattern target, :func:`fidelity_cost`)."""
    clip = {
        "grf": tracked.grf[None],
        "states": tracked.states[None],
        "gait_params": ref.gait_params[None],
        "fps": np.array(FPS),
    }
    met, cost = pattern_scores(clip, tolerance)
    return bool(met[0]), float(cost[0])


def fidelity_cost(tracked: TrackedClip, ref: ClipReference, tolerance: float = PATTERN_TOLERANCE) -> float:
    """How far a recording is from showing its gait (`legged_gait.motion.dataset_fidelity`, from its own foot
    forces; 0 is best): 10 if it misses the pattern target, plus the touch-downs off one per whole step cycle (per
    cycle, summed over the feet), the largest offset error and the largest |duty error| in units of ``tolerance``,
    and the base roll- and pitch-rate std in rad/s (jitter)."""
    return fidelity_score(tracked, ref, tolerance)[1]


#: Controller settings tried in turn for a clip until one passes :func:`tracking_problems` (overrides of
#: :class:`TrackingCfg`; the closed loop is sensitive to them, so a clip that one setting loses another may keep).
TRACKING_VARIANTS: tuple[dict, ...] = (
    {},
    {"kp_attitude": 300.0, "kd_attitude": 30.0},
    {"early_touchdown": 0.3},
    {"target_limit_margin": 0.02},
    {"step_position_gain": 0.3, "raibert_gain": 0.2},
    {"stance_ik": False},
    {"kp_attitude": 300.0, "kd_attitude": 30.0, "target_limit_margin": 0.02, "lead_in_s": 1.5},
)


#: ranges of the seeded random controller settings tried after :data:`TRACKING_VARIANTS` (``track_dataset``'s
#: ``random_tries``): gains scaled log-uniformly by 1/2 .. 2 from the defaults, the rest uniform in these bounds
RANDOM_GAINS = ("kp_height", "kd_height", "kp_planar", "kd_planar", "kp_attitude", "kd_attitude", "kp_yaw", "kd_yaw")
RANDOM_RANGES = {
    "raibert_gain": (0.0, 0.3),
    "step_position_gain": (0.0, 1.0),
    "early_touchdown": (0.2, 0.8),
    "target_limit_margin": (0.0, 0.08),
    "lead_in_s": (0.5, 2.0),
    "max_step_correction": (0.04, 0.14),
}


#: the random settings a dataset run tries after the variants (``track_camp_dataset --random-tries``, motion_gap)
RANDOM_TRIES = 12

#: ``random_variant``'s kinds: ``"gains"`` draws :data:`RANDOM_GAINS` / :data:`RANDOM_RANGES`; ``"contact-phase"``
#: also the contact-phase-aware settings (:data:`CONTACT_PHASE_RANGES` and ``swing_world_height``), the ones most
#: of :data:`TRACKING_SHORTLIST` use (issue 31: on 12 clips of dataset 4 that miss the pattern, 40 such settings
#: made 3 show it after the shortlist and 12 gain-only settings had made none; ``track_dataset``'s ``phase_tries``)
RANDOM_KINDS = ("gains", "contact-phase")
CONTACT_PHASE_RANGES = {
    "min_stance_force": (0.0, 25.0),
    "landing_depth": (0.0, 0.03),
    "landing_window": (0.3, 0.6),
}


#: The production search's settings (``track_dataset(select="shortlist")``), tried in this order until one passes
#: :func:`tracking_problems` and meets the pattern target: name -> overrides of :class:`TrackingCfg` (issue 31).
#: Chosen on the 20-clip sample of ``tools/fidelity_sample.py`` (``docs/motion/fidelity_sample.md``) from its part-B
#: settings (``TRACKING_VARIANTS`` x the contact-phase-aware ones, random settings with and without them) by
#: ``tools/shortlist_from_sample.py``: first, greedily, the settings that meet the pattern target on the most sample
#: clips not met yet (3 meet it on all 13 clips that any setting does), then every other setting that part B kept
#: for a clip, by the number of sample clips it meets the target on. Random values rounded to 4 significant
#: digits. Names: ``randomN`` part B's random setting #N, ``clipC_random`` the ``random_variant`` drawn for source
#: clip C, ``pressF`` ``min_stance_force`` F N, ``world_swing`` ``swing_world_height``, ``land`` ``landing_depth``.
TRACKING_SHORTLIST: dict[str, dict] = {
    # part B #44, kept for clip 751; meets the target on 10 of 20 sample clips, passes on 14
    "random44_press22_land": {
        "kp_height": 330.1,
        "kd_height": 47.14,
        "kp_planar": 31.37,
        "kd_planar": 18.53,
        "kp_attitude": 1195.0,
        "kd_attitude": 16.26,
        "kp_yaw": 19.01,
        "kd_yaw": 6.884,
        "raibert_gain": 0.2259,
        "step_position_gain": 0.4392,
        "early_touchdown": 0.553,
        "target_limit_margin": 0.01019,
        "lead_in_s": 1.589,
        "max_step_correction": 0.06801,
        "stance_ik": True,
        "min_stance_force": 21.57,
        "swing_world_height": False,
        "landing_depth": 0.02422,
        "landing_window": 0.5595,
    },
    # part B #24, kept for no clip; meets the target on 7 of 20 sample clips, passes on 12
    "stiff_attitude_long_lead": {
        "kp_attitude": 300.0,
        "kd_attitude": 30.0,
        "target_limit_margin": 0.02,
        "lead_in_s": 1.5,
    },
    # part B #33, kept for clip 316; meets the target on 7 of 20 sample clips, passes on 10
    "random33_press15_world_swing_land": {
        "kp_height": 565.4,
        "kd_height": 18.44,
        "kp_planar": 57.77,
        "kd_planar": 20.6,
        "kp_attitude": 938.1,
        "kd_attitude": 19.45,
        "kp_yaw": 20.7,
        "kd_yaw": 12.16,
        "raibert_gain": 0.2771,
        "step_position_gain": 0.2661,
        "early_touchdown": 0.5234,
        "target_limit_margin": 0.03542,
        "lead_in_s": 1.897,
        "max_step_correction": 0.04405,
        "stance_ik": False,
        "min_stance_force": 15.36,
        "swing_world_height": True,
        "landing_depth": 0.03596,
        "landing_window": 0.2064,
    },
    # part B #38, kept for clip 403; meets the target on 10 of 20 sample clips, passes on 13
    "random38_press15": {
        "kp_height": 196.3,
        "kd_height": 31.1,
        "kp_planar": 30.99,
        "kd_planar": 6.787,
        "kp_attitude": 1170.0,
        "kd_attitude": 22.08,
        "kp_yaw": 15.13,
        "kd_yaw": 11.67,
        "raibert_gain": 0.2935,
        "step_position_gain": 0.5899,
        "early_touchdown": 0.3918,
        "target_limit_margin": 0.015,
        "lead_in_s": 1.509,
        "max_step_correction": 0.05951,
        "stance_ik": True,
        "min_stance_force": 15.06,
        "swing_world_height": False,
        "landing_depth": 0.003613,
        "landing_window": 0.4,
    },
    # part B #46, kept for clip 7; meets the target on 8 of 20 sample clips, passes on 12
    "random46_press23_world_swing_land": {
        "kp_height": 405.2,
        "kd_height": 36.73,
        "kp_planar": 35.01,
        "kd_planar": 6.646,
        "kp_attitude": 422.2,
        "kd_attitude": 22.17,
        "kp_yaw": 25.91,
        "kd_yaw": 15.82,
        "raibert_gain": 0.2771,
        "step_position_gain": 0.152,
        "early_touchdown": 0.554,
        "target_limit_margin": 0.0557,
        "lead_in_s": 0.7048,
        "max_step_correction": 0.07126,
        "stance_ik": False,
        "min_stance_force": 22.53,
        "swing_world_height": True,
        "landing_depth": 0.01195,
        "landing_window": 0.5287,
    },
    # part B #14, kept for clip 488; meets the target on 7 of 20 sample clips, passes on 15
    "limit_margin_world_swing_land": {
        "target_limit_margin": 0.02,
        "swing_world_height": True,
        "landing_depth": 0.02,
        "landing_window": 0.5,
    },
    # part B #40, kept for clip 0; meets the target on 7 of 20 sample clips, passes on 13
    "random40_press12_land": {
        "kp_height": 381.7,
        "kd_height": 23.31,
        "kp_planar": 40.19,
        "kd_planar": 11.36,
        "kp_attitude": 606.2,
        "kd_attitude": 29.88,
        "kp_yaw": 17.06,
        "kd_yaw": 8.923,
        "raibert_gain": 0.05917,
        "step_position_gain": 0.8081,
        "early_touchdown": 0.4933,
        "target_limit_margin": 0.0791,
        "lead_in_s": 0.7744,
        "max_step_correction": 0.1363,
        "stance_ik": False,
        "min_stance_force": 12.03,
        "swing_world_height": False,
        "landing_depth": 0.03014,
        "landing_window": 0.462,
    },
    # part B #7, kept for clip 77; meets the target on 7 of 20 sample clips, passes on 12
    "stiff_attitude_press15_world_swing_land": {
        "kp_attitude": 300.0,
        "kd_attitude": 30.0,
        "min_stance_force": 15.0,
        "swing_world_height": True,
        "landing_depth": 0.02,
        "landing_window": 0.5,
    },
    # part B #26, kept for clips 3, 620; meets the target on 7 of 20 sample clips, passes on 12
    "stiff_attitude_long_lead_world_swing_land": {
        "kp_attitude": 300.0,
        "kd_attitude": 30.0,
        "target_limit_margin": 0.02,
        "lead_in_s": 1.5,
        "swing_world_height": True,
        "landing_depth": 0.02,
        "landing_window": 0.5,
    },
    # part B #54 (random_variant of clip 2), kept for clip 2; meets the target on 7 of 20 sample clips, passes on 11
    "clip2_random": {
        "kp_height": 169.0,
        "kd_height": 58.7,
        "kp_planar": 28.8,
        "kd_planar": 8.232,
        "kp_attitude": 369.3,
        "kd_attitude": 33.69,
        "kp_yaw": 27.08,
        "kd_yaw": 4.964,
        "raibert_gain": 0.1202,
        "step_position_gain": 0.4182,
        "early_touchdown": 0.3133,
        "target_limit_margin": 0.06845,
        "lead_in_s": 0.7223,
        "max_step_correction": 0.09195,
        "stance_ik": True,
    },
    # part B #41, kept for clip 5; meets the target on 7 of 20 sample clips, passes on 8
    "random41_press20_world_swing_land": {
        "kp_height": 532.3,
        "kd_height": 16.42,
        "kp_planar": 47.73,
        "kd_planar": 10.19,
        "kp_attitude": 471.1,
        "kd_attitude": 39.67,
        "kp_yaw": 44.3,
        "kd_yaw": 7.841,
        "raibert_gain": 0.1268,
        "step_position_gain": 0.8775,
        "early_touchdown": 0.2521,
        "target_limit_margin": 0.05667,
        "lead_in_s": 1.684,
        "max_step_correction": 0.1199,
        "stance_ik": True,
        "min_stance_force": 19.92,
        "swing_world_height": True,
        "landing_depth": 0.01812,
        "landing_window": 0.367,
    },
    # part B #50 (random_variant of clip 163), kept for clip 163; meets the target on 6 of 20 sample clips, passes on 12
    "clip163_random": {
        "kp_height": 513.8,
        "kd_height": 35.47,
        "kp_planar": 36.01,
        "kd_planar": 11.27,
        "kp_attitude": 737.0,
        "kd_attitude": 37.48,
        "kp_yaw": 17.47,
        "kd_yaw": 9.244,
        "raibert_gain": 0.1734,
        "step_position_gain": 0.01609,
        "early_touchdown": 0.7614,
        "target_limit_margin": 0.02136,
        "lead_in_s": 1.699,
        "max_step_correction": 0.05973,
        "stance_ik": False,
    },
    # part B #53 (random_variant of clip 675), kept for clip 675; meets the target on 6 of 20 sample clips, passes on 12
    "clip675_random": {
        "kp_height": 253.4,
        "kd_height": 15.26,
        "kp_planar": 18.68,
        "kd_planar": 8.335,
        "kp_attitude": 757.5,
        "kd_attitude": 12.51,
        "kp_yaw": 21.01,
        "kd_yaw": 8.414,
        "raibert_gain": 0.1028,
        "step_position_gain": 0.4045,
        "early_touchdown": 0.2936,
        "target_limit_margin": 0.03056,
        "lead_in_s": 1.3,
        "max_step_correction": 0.08155,
        "stance_ik": True,
    },
    # part B #51 (random_variant of clip 8), kept for clip 8; meets the target on 5 of 20 sample clips, passes on 11
    "clip8_random": {
        "kp_height": 574.4,
        "kd_height": 41.75,
        "kp_planar": 32.43,
        "kd_planar": 6.999,
        "kp_attitude": 431.8,
        "kd_attitude": 21.63,
        "kp_yaw": 15.02,
        "kd_yaw": 10.59,
        "raibert_gain": 0.09564,
        "step_position_gain": 0.2204,
        "early_touchdown": 0.4013,
        "target_limit_margin": 0.02756,
        "lead_in_s": 1.147,
        "max_step_correction": 0.09305,
        "stance_ik": True,
    },
    # part B #49 (random_variant of clip 4), kept for clip 4; meets the target on 5 of 20 sample clips, passes on 10
    "clip4_random": {
        "kp_height": 201.9,
        "kd_height": 23.41,
        "kp_planar": 39.2,
        "kd_planar": 7.317,
        "kp_attitude": 404.3,
        "kd_attitude": 10.5,
        "kp_yaw": 37.22,
        "kd_yaw": 6.626,
        "raibert_gain": 0.2416,
        "step_position_gain": 0.7408,
        "early_touchdown": 0.7089,
        "target_limit_margin": 0.06381,
        "lead_in_s": 0.8148,
        "max_step_correction": 0.09571,
        "stance_ik": False,
    },
    # part B #29, kept for clip 1; meets the target on 5 of 20 sample clips, passes on 9
    "random29_press13_world_swing_land": {
        "kp_height": 269.5,
        "kd_height": 15.6,
        "kp_planar": 17.82,
        "kd_planar": 15.2,
        "kp_attitude": 735.8,
        "kd_attitude": 23.47,
        "kp_yaw": 25.53,
        "kd_yaw": 15.94,
        "raibert_gain": 0.2943,
        "step_position_gain": 0.6855,
        "early_touchdown": 0.5903,
        "target_limit_margin": 0.05508,
        "lead_in_s": 1.083,
        "max_step_correction": 0.05351,
        "stance_ik": False,
        "min_stance_force": 13.13,
        "swing_world_height": True,
        "landing_depth": 0.02429,
        "landing_window": 0.5558,
    },
    # part B #47, kept for clip 9; meets the target on 4 of 20 sample clips, passes on 6
    "random47_press2_world_swing_land": {
        "kp_height": 337.5,
        "kd_height": 29.04,
        "kp_planar": 21.39,
        "kd_planar": 6.636,
        "kp_attitude": 307.5,
        "kd_attitude": 22.34,
        "kp_yaw": 19.55,
        "kd_yaw": 15.47,
        "raibert_gain": 0.03224,
        "step_position_gain": 0.4521,
        "early_touchdown": 0.4368,
        "target_limit_margin": 0.01858,
        "lead_in_s": 1.623,
        "max_step_correction": 0.1044,
        "stance_ik": False,
        "min_stance_force": 2.07,
        "swing_world_height": True,
        "landing_depth": 0.02599,
        "landing_window": 0.3707,
    },
    # part B #45, kept for clip 226; meets the target on 2 of 20 sample clips, passes on 5
    "random45_press6": {
        "kp_height": 169.0,
        "kd_height": 39.37,
        "kp_planar": 23.64,
        "kd_planar": 7.652,
        "kp_attitude": 764.5,
        "kd_attitude": 16.54,
        "kp_yaw": 23.7,
        "kd_yaw": 14.8,
        "raibert_gain": 0.05979,
        "step_position_gain": 0.5122,
        "early_touchdown": 0.2144,
        "target_limit_margin": 0.01307,
        "lead_in_s": 1.825,
        "max_step_correction": 0.1189,
        "stance_ik": True,
        "min_stance_force": 5.561,
        "swing_world_height": False,
        "landing_depth": 0.0006073,
        "landing_window": 0.4852,
    },
}

#: the rules of ``track_dataset(select=...)``
SELECTIONS = ("first", "fidelity", "shortlist")

#: the per-clip offset search (issue 31, :func:`offset_search`): knots per gait cycle of ``target_offsets``,
#: candidates per round, the best candidates that move the mean, the first round's spread [rad]. With these, 20
#: rounds made the standing and the 0.48 m/s pronk at 2 Hz / phi 0.5 pass the tracking checks (no setting of the
#: search had: the trunk did not leave the ground for the 0.25 s flight), about 80 s per clip on one core.
OFFSET_KNOTS = 6
OFFSET_POPULATION = 24
OFFSET_ELITE = 4
OFFSET_SPREAD = 0.25


def _clip_seed(ref: ClipReference) -> int:
    """Seed of a clip's random settings from its condition, command and height (not its index in a file)."""
    key = np.concatenate([ref.gait_params, ref.command, [ref.base_height]]).astype(np.float32).tobytes()
    return int.from_bytes(hashlib.sha1(key).digest()[:8], "little")


def random_variant(rng: np.random.Generator, cfg: TrackingCfg, kind: str = "gains") -> dict:
    """One random controller setting (overrides of ``cfg``) from :data:`RANDOM_GAINS` / :data:`RANDOM_RANGES`, and
    for ``kind="contact-phase"`` (:data:`RANDOM_KINDS`) :data:`CONTACT_PHASE_RANGES` and ``swing_world_height`` too,
    drawn after the others (so one draw of either kind from the same state has the same gains; a search keeps the
    kinds on separate streams, :func:`search_settings`)."""
    if kind not in RANDOM_KINDS:
        raise ValueError(f"random_variant: kind must be one of {', '.join(map(repr, RANDOM_KINDS))}, got {kind!r}")
    out: dict = {k: float(getattr(cfg, k) * 2.0 ** rng.uniform(-1.0, 1.0)) for k in RANDOM_GAINS}
    out.update({k: float(rng.uniform(*bounds)) for k, bounds in RANDOM_RANGES.items()})
    out["stance_ik"] = bool(rng.random() < 0.7)
    if kind == "contact-phase":
        out.update({k: float(rng.uniform(*bounds)) for k, bounds in CONTACT_PHASE_RANGES.items()})
        out["swing_world_height"] = bool(rng.random() < 0.5)
    return out


def search_settings(
    ref: ClipReference, cfg: TrackingCfg, variants: tuple[dict, ...], random_tries: int, phase_tries: int = 0
) -> list[dict]:
    """The settings ``track_dataset`` tries on a clip, in order: ``variants`` (``({},)`` if empty), ``random_tries``
    of :func:`random_variant` seeded by the clip (:func:`_clip_seed`), then ``phase_tries`` of kind
    ``"contact-phase"`` from a second stream (seed + 1), so the ones before them do not depend on them."""
    rng = np.random.default_rng(_clip_seed(ref))
    phase_rng = np.random.default_rng(_clip_seed(ref) + 1)
    tries = list(variants or ({},)) + [random_variant(rng, cfg) for _ in range(random_tries)]
    return tries + [random_variant(phase_rng, cfg, "contact-phase") for _ in range(phase_tries)]


def offset_score(tracked: TrackedClip, ref: ClipReference, cfg: TrackingCfg) -> tuple[float, list[str], bool]:
    """(score, :func:`tracking_problems`, meets the pattern target) of a recording, the offset search's objective
    (higher is better): the contact-schedule match less each tracking check's excess (joint RMS x 5, trunk height
    x 10, roll / pitch x 5, trunk clearance x 2; speed and yaw-rate errors x 2, body contact x 1), and for a
    recording that passes the checks 1, plus 2 if it meets the pattern target, less 0.2 x its :func:`fidelity_cost`
    without the cost's miss penalty (touch-downs off one per cycle, offset and duty errors, jitter)."""
    m = tracking_metrics(tracked, ref)
    problems = tracking_problems(m, ref, cfg)
    score = (
        m["contact_match"]
        - 5.0 * max(0.0, m["joint_rms"] - cfg.max_joint_rms)
        - 10.0 * max(0.0, m["height_error"] - cfg.max_height_error)
        - 5.0 * max(0.0, m["attitude_error"] - cfg.max_attitude_error)
        - 2.0 * max(0.0, cfg.min_trunk_clearance - m["trunk_clearance"])
        - 2.0 * m["speed_error"]
        - 2.0 * m["yaw_rate_error"]
        - m["body_contact"]
    )
    met = False
    if not problems:
        met, cost = fidelity_score(tracked, ref)
        score += 1.0 + 2.0 * met - 0.2 * (cost - PATTERN_MISS_COST * (not met))
    return float(score), problems, met


@dataclass
class OffsetResult:
    """The outcome of :func:`offset_search`: the best setting found (``target_offsets`` set), its recording,
    score, problems and pattern verdict, and how many recordings the search tracked."""

    setting: TrackingCfg
    tracked: TrackedClip
    score: float
    problems: list[str]
    met: bool
    tried: int


def offset_search(
    sim: Go1Sim,
    ref: ClipReference,
    setting: TrackingCfg,
    rounds: int,
    cache: Path | None = None,
    population: int = OFFSET_POPULATION,
    knots: int = OFFSET_KNOTS,
) -> OffsetResult:
    """A short search per clip (issue 31): the cross-entropy method over periodic PD-target offsets in each leg's
    own gait phase (``TrackingCfg.target_offsets``, ``knots`` x :data:`~legged_gait.motion.tracking.OFFSET_COLUMNS`)
    on top of ``setting``, maximizing :func:`offset_score`. Each round tracks ``population`` candidates (the first
    is the current mean; seeded by the clip, so a run is reproducible and ``cache`` resumes it), moves the mean and
    spread towards the :data:`OFFSET_ELITE` best, and the search stops after the round that found a recording which
    passes the tracking checks and meets the pattern target, or after ``rounds`` (at once if ``setting`` itself
    does). The offsets are rounded to 0.1
    mrad, so a setting's ``repr`` (the cache key) is stable."""
    if rounds < 0 or population < OFFSET_ELITE or knots < 1:
        raise ValueError(
            f"offset_search: rounds must be >= 0, population >= {OFFSET_ELITE} and knots >= 1, got {rounds},"
            f" {population}, {knots}"
        )
    rng = np.random.default_rng(_clip_seed(ref) + 2)  # its own stream (random_variant's use seed and seed + 1)
    tracked = _tracked(sim, ref, setting, cache)
    best = OffsetResult(setting, tracked, *offset_score(tracked, ref, setting), tried=0)
    tried = 1
    cols = len(OFFSET_COLUMNS)
    mean, spread = np.zeros((knots, cols)), np.full((knots, cols), OFFSET_SPREAD)
    for _ in range(rounds if not (best.met and not best.problems) else 0):
        candidates = np.clip(
            mean + spread * rng.standard_normal((population, knots, cols)), -MAX_TARGET_OFFSET, MAX_TARGET_OFFSET
        )
        candidates[0] = mean
        scores = np.empty(population)
        for n, offsets in enumerate(candidates):
            trial = replace(setting, target_offsets=tuple(float(x) for x in np.round(offsets, 4).reshape(-1)))
            tracked = _tracked(sim, ref, trial, cache)
            score, problems, met = offset_score(tracked, ref, trial)
            scores[n] = score
            tried += 1
            if score > best.score:
                best = OffsetResult(trial, tracked, score, problems, met, tried=0)
        elite = candidates[np.argsort(scores)[-OFFSET_ELITE:]]
        mean = 0.6 * elite.mean(axis=0) + 0.4 * mean
        spread = 0.6 * elite.std(axis=0) + 0.4 * spread + 0.01
        if best.met and not best.problems:
            break
    best.tried = tried
    return best


@dataclass
class TrackingRow:
    """The outcome for one source clip: its index, the variant that was kept (or the last one tried), metrics,
    problems (empty: kept) and how many settings were tried."""

    clip: int
    name: str
    gait_params: np.ndarray
    command: np.ndarray
    base_height: float
    paper: bool
    variant: int  # index into the settings tried: TRACKING_VARIANTS, then the random ones
    setting: dict  # the overrides of that setting
    metrics: dict
    problems: list[str]
    tracked: TrackedClip | None = None
    tried: int = 0  # how many settings were tracked for the clip (track_dataset's search)
    mirrored: bool = False  # the left-right mirror image of clip ``clip``'s recording (compose_rows), not a recording


def setting_key(setting: TrackingCfg) -> str:
    """The text a setting adds to its tracking-cache key: its ``repr``, without ``target_offsets`` when it has none
    (so the recordings cached before the field existed stay valid), else with the version of how the controller
    applies them (:data:`OFFSETS_APPLIED`)."""
    text = repr(setting)
    return text.replace(", target_offsets=()", "") if not setting.target_offsets else f"{text} {OFFSETS_APPLIED}"


#: how ``TrackingController`` applies ``target_offsets`` (part of the cache key of a setting with offsets; a first
#: version added them before the band's limit, which left saturated joints where they were)
OFFSETS_APPLIED = "offsets on the band-limited target"


def _tracked(sim: Go1Sim, ref: ClipReference, setting: TrackingCfg, cache: Path | None) -> TrackedClip:
    """``track_clip`` of one (clip, setting), through the folder ``cache`` if given."""
    if cache is None:
        return track_clip(sim, ref, setting)
    key = hashlib.sha1(
        ref.qpos.tobytes() + ref.qvel.tobytes() + setting_key(setting).encode() + sim.fingerprint.encode()
    ).hexdigest()[:20]
    path = Path(cache) / f"{key}.pkl"
    if path.is_file():
        return pickle.loads(path.read_bytes())[0]
    tracked = track_clip(sim, ref, setting)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(pickle.dumps((tracked,)))
    return tracked


def track_dataset(
    data: dict[str, np.ndarray],
    cfg: TrackingCfg = DEFAULT_TRACKING,
    variants: tuple[dict, ...] | None = None,
    clips: np.ndarray | None = None,
    log=None,
    random_tries: int = 0,
    cache: Path | None = None,
    select: str = "first",
    require_pattern: bool = False,
    phase_tries: int = 0,
    offset_rounds: int = 0,
) -> list[TrackingRow]:
    """Track every clip of ``data`` (or the indices ``clips``) with the settings ``variants`` (overrides of
    ``cfg``; default: :data:`TRACKING_SHORTLIST` for ``select="shortlist"``, else :data:`TRACKING_VARIANTS`), then
    up to ``random_tries`` settings of :func:`random_variant` (seeded by the clip's condition, command and height,
    so a run is reproducible); one :class:`TrackingRow` per clip (``tracked`` set for kept clips). ``cache``: a
    folder keeping each (clip, setting) outcome, keyed by the clip's arrays, the setting and the robot model, so an
    interrupted or extended run resumes (delete it after changing the controller's code). ``select`` (one of
    :data:`SELECTIONS`): ``"first"`` keeps the first setting that passes :func:`tracking_problems` (the shipped
    dataset's rule); ``"fidelity"`` tries every setting and keeps, of those that pass, the one of least
    :func:`fidelity_cost` (the recording that best shows its gait); ``"shortlist"`` (the production search) tries
    the settings in order and stops at the first that passes and meets the pattern target
    (:func:`fidelity_score`), else keeps, of those that pass, the one of least cost. A clip that no setting passes
    is dropped with the last setting's problems. ``require_pattern`` (``"fidelity"`` and ``"shortlist"`` only): a
    clip is also dropped when none of the settings that pass shows the gait pattern (:func:`fidelity_score`), so
    that every kept clip meets the pattern target. ``phase_tries``: after those, up to this many random settings of
    kind ``"contact-phase"`` (:func:`random_variant`), from a second stream seeded by the clip, so the settings tried
    before them are the same with or without them. ``offset_rounds`` (``"fidelity"`` and ``"shortlist"`` only): a
    clip for which no setting made a recording that passes and meets the pattern gets :func:`offset_search` for up
    to that many rounds, on top of the passing setting of least cost (else ``cfg``); its best recording is kept if
    it passes and meets the pattern, or passes where no setting did (the row's ``variant`` is then the number of
    settings, i.e. one past the last, and its ``setting`` holds the ``target_offsets``)."""
    if phase_tries < 0 or random_tries < 0:
        raise ValueError(f"track_dataset: random_tries and phase_tries must be >= 0, got {random_tries}, {phase_tries}")
    if select not in SELECTIONS:
        raise ValueError(f"track_dataset: select must be one of {', '.join(map(repr, SELECTIONS))}, got {select!r}")
    if require_pattern and select == "first":
        raise ValueError("track_dataset: require_pattern needs select 'fidelity' or 'shortlist', got 'first'")
    if offset_rounds and select == "first":
        raise ValueError("track_dataset: offset_rounds needs select 'fidelity' or 'shortlist', got 'first'")
    if offset_rounds < 0:
        raise ValueError(f"track_dataset: offset_rounds must be >= 0, got {offset_rounds}")
    if variants is None:
        variants = tuple(TRACKING_SHORTLIST.values()) if select == "shortlist" else TRACKING_VARIANTS

    sim = Go1Sim(cfg.floor_friction)
    rows = []
    idx = np.arange(len(data["gait_names"])) if clips is None else np.asarray(clips)
    for n, c in enumerate(idx):
        ref = ClipReference.from_dataset(data, int(c))
        tries = search_settings(ref, cfg, variants, random_tries, phase_tries)
        best: tuple | None = None  # (cost, index, overrides, metrics, problems, tracked, met) of fidelity / shortlist
        passed = 0  # settings that pass the tracking checks
        for k, overrides in enumerate(tries):
            chosen = k
            setting = replace(cfg, **overrides)
            tracked = _tracked(sim, ref, setting, cache)
            metrics = tracking_metrics(tracked, ref)
            problems = tracking_problems(metrics, ref, setting)
            if select == "first":
                if not problems:
                    break
                continue
            met, cost = fidelity_score(tracked, ref) if not problems else (False, np.inf)
            passed += not problems
            if best is None or cost < best[0] or (best[0] == np.inf and k == len(tries) - 1):
                best = (cost, k, overrides, metrics, problems, tracked, met)
            if select == "shortlist" and met:
                break
        if offset_rounds and not (best is not None and best[6] and not best[4]):
            start = best[2] if best is not None and not best[4] else {}
            found = offset_search(sim, ref, replace(cfg, **start), offset_rounds, cache)
            k += found.tried
            if not found.problems and (found.met or best is None or best[4]):
                cost = fidelity_score(found.tracked, ref)[1]
                extra = {"target_offsets": found.setting.target_offsets}
                best = (
                    cost,
                    len(tries),
                    {**start, **extra},
                    tracking_metrics(found.tracked, ref),
                    [],
                    found.tracked,
                    found.met,
                )
        if select != "first" and best is not None:
            _, chosen, overrides, metrics, problems, tracked, met = best
            if require_pattern and not problems and not met:
                problems = [
                    f"no setting shows the gait pattern (one touch-down per cycle, offsets and duty within "
                    f"{PATTERN_TOLERANCE:g}): {passed} of {k + 1} pass the tracking checks"
                ]
        paper = bool(data["paper"][c]) if "paper" in data else False
        rows.append(
            TrackingRow(
                int(c),
                ref.name,
                ref.gait_params,
                ref.command,
                ref.base_height,
                paper,
                chosen,
                overrides,
                metrics,
                problems,
                None if problems else tracked,
                k + 1,
            )
        )
        if log is not None:
            log(
                f"clip {n + 1}/{len(idx)} ({c}, {ref.name}): "
                f"{'kept' if not problems else problems[0]} (variant {chosen}, {k + 1} tried)"
            )
    return rows


#: how the kept clips of a tracking run become the dataset (:func:`compose_rows`)
COMPOSITIONS = ("all", "pattern-first")
#: pattern-first: the clips per (gait, phi_stance, f) condition kept even when they miss the pattern
MIN_PER_CONDITION = 3
#: pattern-first: the clips kept in a condition of the paper's table (the agile test's and the style prior's
#: conditions: the paper clip and five at other speeds)
MIN_PER_PAPER_CONDITION = 6
#: pattern-first: the start of the problem of a passing clip that the composition drops
COMPOSED_DROP = "misses the gait pattern (composition pattern-first"
#: pattern-first: a clip turning or stepping sideways faster than this (rad/s, m/s) gets its mirror image
MIRROR_MIN_TWIST = 0.05


def mirror_tracked(tracked: TrackedClip, gait_params: np.ndarray) -> TrackedClip:
    """The left-right mirror image of a recording (`legged_gait.motion.dataset.mirror_clips`; contacts of the
    swapped feet, actions as the joints, :func:`mirror_metrics`)."""
    one = {
        "states": tracked.states[None],
        "base_pos": tracked.base_pos[None],
        "base_quat": tracked.base_quat[None],
        "grf": tracked.grf[None],
        "gait_params": np.asarray(gait_params)[None],
        "gait_names": np.array(["clip"]),
    }
    image = mirror_clips(one)
    return replace(
        tracked,
        states=image["states"][0],
        base_pos=image["base_pos"][0],
        base_quat=image["base_quat"][0],
        grf=image["grf"][0],
        contact=tracked.contact[:, list(MIRROR_FEET)],
        actions=tracked.actions[:, list(go1.MIRROR_JOINT_PERM)] * np.array(go1.MIRROR_JOINT_SIGN),
        metrics=mirror_metrics(tracked.metrics),
    )


def mirror_metrics(metrics: dict) -> dict:
    """:func:`tracking_metrics` of the mirror image: the mean lateral speed and yaw rate negated."""
    return {k: (-v if k in ("mean_vy", "mean_wz") else v) for k, v in metrics.items()}


def _recording(row: TrackingRow) -> TrackedClip:
    if row.tracked is None:
        raise ValueError(f"clip {row.clip} ({row.name}) has no recording")
    return row.tracked


def _row_arrays(rows: list[TrackingRow]) -> dict[str, np.ndarray]:
    return {
        "grf": np.stack([_recording(r).grf for r in rows]),
        "states": np.stack([_recording(r).states for r in rows]),
        "gait_params": np.stack([r.gait_params for r in rows]),
        "fps": np.array(FPS),
    }


def compose_rows(
    rows: list[TrackingRow], min_per_condition: int = MIN_PER_CONDITION, mirror: bool = True
) -> tuple[list[TrackingRow], list[TrackingRow]]:
    """The ``"pattern-first"`` composition of a tracking run's outcomes (issue 31): which kept clips make the dataset.

    Every kept clip that meets the pattern target (:func:`pattern_scores`) stays, and so does every paper clip;
    with ``mirror``, the kept pattern clips of the gaits that :func:`~legged_gait.motion.dataset.mirrors_onto_itself`
    (pronk, bound) that turn or step sideways (``|omega_z|`` or ``|v_y|`` > :data:`MIRROR_MIN_TWIST`) get their
    left-right mirror images (the tracker is mirror-symmetric: ``docs/motion/fidelity.md``) where the image meets
    the target too (its offsets are measured against the other front foot). A clip that misses the
    pattern stays only where the dataset would otherwise lose what the tracking kept: its (gait, phi_stance, f)
    condition holds fewer than ``min_per_condition`` clips (:data:`MIN_PER_PAPER_CONDITION` in a condition of the
    paper's table; those of least :func:`fidelity_cost` first), or it is
    the gait's most extreme clip in v_x, v_y, omega_z or trunk height in either direction, or its condition's
    fastest forward clip, and no clip that stays reaches that far. The others are dropped with the reason as their
    problem.

    Returns (the rows, updated, in their order; the mirror rows, ``mirrored`` set, in the order of their sources)."""
    rows = list(rows)
    kept = [i for i, r in enumerate(rows) if r.tracked is not None and not r.problems]
    if not kept:
        return rows, []
    met, cost = pattern_scores(_row_arrays([rows[i] for i in kept]))
    met_of = dict(zip(kept, met.tolist()))
    cost_of = dict(zip(kept, cost.tolist()))
    chosen = {i for i in kept if met_of[i] or rows[i].paper}
    mirrors: list[TrackingRow] = []
    if mirror:
        for i in sorted(chosen):
            r = rows[i]
            twist = max(abs(float(r.command[1])), abs(float(r.command[2])))
            if not met_of[i] or twist <= MIRROR_MIN_TWIST or not mirrors_onto_itself(r.gait_params)[0]:
                continue
            image = mirror_tracked(_recording(r), r.gait_params)
            mirrors.append(
                replace(
                    r,
                    command=np.asarray(r.command) * np.array([1.0, -1.0, -1.0]),
                    paper=False,
                    metrics=mirror_metrics(r.metrics),
                    tracked=image,
                    mirrored=True,
                )
            )

    if mirrors:  # the image measures its offsets against another foot: keep those that still show the pattern
        images_met, _ = pattern_scores(_row_arrays(mirrors))
        mirrors = [m for m, ok in zip(mirrors, images_met) if ok]

    def condition(r: TrackingRow) -> tuple:
        return r.name, round(float(r.gait_params[3]), 4), round(float(r.gait_params[4]), 4)

    counts: dict[tuple, int] = {}
    for r in [rows[i] for i in chosen] + mirrors:
        counts[condition(r)] = counts.get(condition(r), 0) + 1
    paper_conditions = {condition(rows[i]) for i in kept if rows[i].paper}
    for i in sorted((i for i in kept if i not in chosen), key=lambda i: cost_of[i]):
        key = condition(rows[i])
        least = max(min_per_condition, MIN_PER_PAPER_CONDITION) if key in paper_conditions else min_per_condition
        if counts.get(key, 0) < least:
            counts[key] = counts.get(key, 0) + 1
            chosen.add(i)
    features: tuple[Callable[[TrackingRow], float], ...] = (
        lambda r: float(r.command[0]),  # v_x
        lambda r: float(r.command[1]),  # v_y
        lambda r: float(r.command[2]),  # omega_z
        lambda r: float(r.base_height),
    )

    # (the clips that share a key, the features whose extremes they keep, the directions): each gait's command and
    # height range, and each condition's fastest forward clip (the speed range the agile test asks at a frequency)
    def gait(r: TrackingRow) -> tuple:
        return (r.name,)

    groups: list[tuple[Callable[[TrackingRow], tuple], tuple, tuple[Callable[[TrackingRow], float], ...], tuple]]
    groups = [(gait, gait(rows[i]), features, (1.0, -1.0)) for i in kept]
    groups += [(condition, condition(rows[i]), features[:1], (1.0,)) for i in kept]
    for key_of, key, values, signs in dict.fromkeys(groups):
        mine = [i for i in kept if key_of(rows[i]) == key]
        for value in values:
            for sign in signs:
                best = max(mine, key=lambda i: (sign * value(rows[i]), -cost_of[i]))
                reach = max(
                    [sign * value(rows[i]) for i in mine if i in chosen]
                    + [sign * value(m) for m in mirrors if key_of(m) == key],
                    default=-np.inf,
                )
                if sign * value(rows[best]) > reach + 1e-6:
                    chosen.add(best)
    for i in (i for i in kept if i not in chosen):
        n = counts.get(condition(rows[i]), 0)
        why = f"{COMPOSED_DROP}: its condition keeps {n} clips, none of the gait's extremes)"
        rows[i] = replace(rows[i], problems=[why], tracked=None)
    return rows, mirrors


#: mantissa bits kept per stored array (``legged_gait.motion.dataset.round_mantissa``): relative error 1.2e-4 of
#: the CAMP state, 7.6e-6 of the trunk position (0.04 mm at 5 m), 3e-5 of the quaternion, 2e-3 of the forces
STORED_MANTISSA_BITS = {"states": 12, "base_pos": 16, "base_quat": 14, "grf": 8}


def tracked_dataset(rows: list[TrackingRow], source: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The kept clips of ``rows`` (in order) as a dataset dict in the file format (``legged_gait.motion.dataset``):
    simulated states, trunk pose and foot forces (rounded, :data:`STORED_MANTISSA_BITS`), the source clip's gait
    parameters, name, command, trunk height and paper flag, ``source_clip`` and ``mirrored``."""
    from legged_gait.motion.dataset import round_mantissa

    kept = [r for r in rows if r.tracked is not None]
    if not kept:
        raise ValueError("tracked_dataset: no clip was kept")
    arrays = {k: np.stack([getattr(r.tracked, k) for r in kept]) for k in STORED_MANTISSA_BITS}
    arrays = {k: round_mantissa(v, STORED_MANTISSA_BITS[k]) for k, v in arrays.items()}
    quat = arrays["base_quat"].astype(np.float64)
    arrays["base_quat"] = round_mantissa(quat / np.linalg.norm(quat, axis=-1, keepdims=True), 14)
    return {
        **arrays,
        "gait_params": np.stack([r.gait_params for r in kept]).astype(np.float32),
        "gait_names": np.array([r.name for r in kept]),
        "speed": np.array([r.command[0] for r in kept], dtype=np.float32),
        "command": np.stack([r.command for r in kept]).astype(np.float32),
        "base_height": np.array([r.base_height for r in kept], dtype=np.float32),
        "paper": np.array([r.paper for r in kept], dtype=bool),
        "source_clip": np.array([r.clip for r in kept], dtype=np.int64),
        "mirrored": np.array([r.mirrored for r in kept], dtype=bool),
        "fps": np.array(FPS, dtype=np.int64),
        "joint_names": np.array(go1.JOINT_NAMES),
    }
