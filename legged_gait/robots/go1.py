"""Unitree Go1 constants, in the model's (= the paper's) leg order FL, FR, RL, RR.

Everything that must agree with ``resources/robots/go1/go1.xml`` is defined here once.
Figures from ``shared/reference/unitree_go1.md``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

REPO_ROOT = Path(__file__).resolve().parents[2]


def resource_path(*parts: str) -> Path:
    """A shipped resource (model, CAMP dataset, policies) under ``resources/``.

    A plain ``pip install .`` ships the repository's ``resources/`` folder as the package data
    ``legged_gait/resources/`` (see ``setup.py``); a checkout or an editable install reads ``<repo>/resources/``.
    """
    package = Path(__file__).resolve().parents[1]  # .../legged_gait
    installed = package / "resources"
    root = installed if installed.is_dir() else package.parent / "resources"
    return root.joinpath(*parts)


RESOURCES = resource_path()
GO1_XML = resource_path("robots", "go1", "go1.xml")
CAMP_DATASET = resource_path("robots", "go1", "camp_dataset.npz")
POLICIES_DIR = resource_path("policies")

LEG_NAMES = ("FL", "FR", "RL", "RR")  # paper order; leg i <-> phase phi_{i+1}
JOINT_TYPES = ("hip", "thigh", "calf")
JOINT_NAMES = tuple(f"{leg}_{j}_joint" for leg in LEG_NAMES for j in JOINT_TYPES)
FOOT_NAMES = tuple(f"{leg}_foot" for leg in LEG_NAMES)
#: The left-right mirror (reflection about the trunk's x-z plane; `legged_gait.envs.mirror`): leg i's image
#: (FL <-> FR, RL <-> RR); per joint in model order, the joint it takes its value from and the sign of its angle
#: (hip abduction turns about x, an axis in the mirror plane, so its angle flips; thigh and calf keep theirs)
MIRROR_LEGS = (1, 0, 3, 2)
MIRROR_JOINT_PERM = tuple(3 * MIRROR_LEGS[i // 3] + i % 3 for i in range(3 * len(LEG_NAMES)))
MIRROR_JOINT_SIGN = tuple(-1.0 if JOINT_TYPES[i % 3] == "hip" else 1.0 for i in range(3 * len(LEG_NAMES)))
# +1 for left legs, -1 for right legs; +1 front, -1 rear
LEG_SIDE = np.array([1.0, -1.0, 1.0, -1.0])
LEG_FRONT = np.array([1.0, 1.0, -1.0, -1.0])

# kinematics (m)
HIP_OFFSET_X = 0.1881
HIP_OFFSET_Y = 0.04675
THIGH_OFFSET_Y = 0.08  # hip-abduction axis to thigh frame, along y (the "abduction" link)
THIGH_LENGTH = 0.213
CALF_LENGTH = 0.213
FOOT_RADIUS = 0.023

# Nominal joint positions (model order); the action is an offset from these. This is the Go1 pose of
# legged_gym / walk-these-ways: with the paper's soft PD (kp 20) the reference's (0, 0.9, -1.8) sags
# until the rear knees touch the ground, this one settles at a trunk height of ~0.27 m.
NOMINAL_JOINT_POS = np.array([0.1, 0.8, -1.5, -0.1, 0.8, -1.5, 0.1, 1.0, -1.5, -0.1, 1.0, -1.5], dtype=np.float64)
HOME_BASE_HEIGHT = 0.33  # m, trunk origin at the home keyframe (legs at the nominal pose, feet touching)
STANDING_BASE_HEIGHT = 0.27  # m, where the trunk settles under the PD targets of the nominal pose
SPAWN_BASE_HEIGHT = 0.34

# joint limits (rad), torque limits (N m), velocity limits (rad/s)
JOINT_RANGE = {"hip": (-0.863, 0.863), "thigh": (-0.686, 4.501), "calf": (-2.818, -0.888)}
TORQUE_LIMIT = {"hip": 23.7, "thigh": 23.7, "calf": 35.55}
VELOCITY_LIMIT = {"hip": 30.1, "thigh": 30.1, "calf": 20.06}
JOINT_LOWER = np.array([JOINT_RANGE[j][0] for _ in LEG_NAMES for j in JOINT_TYPES])
JOINT_UPPER = np.array([JOINT_RANGE[j][1] for _ in LEG_NAMES for j in JOINT_TYPES])
TORQUE_LIMITS = np.array([TORQUE_LIMIT[j] for _ in LEG_NAMES for j in JOINT_TYPES])

# controller of the paper
KP = 20.0
KD = 0.5  # the actuators' kv; the joints carry no extra damping (go1.xml), so the effective Kd is the paper's 0.5
# PD target q* = q_nominal + ACTION_SCALE * a with a = tanh(.) + noise, per joint type (hip, thigh, calf) [rad].
# Chosen so that |a| < 1 reaches every joint target the task needs (measured with MuJoCo, see docs/training.md):
# the static stance at h_b^cmd = 0.1 m needs (-0.19, +0.61, -0.97) from nominal (front legs, PD sag included) and
# at 0.4 m (-0.14, -0.53, +0.54) (rear thigh, calf at its limit); the CAMP clips (777, sideways, turning and
# 0.15 m clips included) up to (0.53, 1.12, 1.29) rad. The calf's band covers its whole joint range.
ACTION_SCALE_HIP_THIGH_CALF = (0.6, 1.2, 1.4)
ACTION_SCALE = np.array([s for _ in LEG_NAMES for s in ACTION_SCALE_HIP_THIGH_CALF])
POLICY_DT = 0.02  # 50 Hz
PHYSICS_DT = 0.005  # 200 Hz, decimation 4

TOTAL_MASS_APPROX = 12.8  # kg (sum of link masses)


def hip_positions() -> np.ndarray:
    """(4, 3) positions of the hip-abduction joints in the trunk frame, leg order FL, FR, RL, RR."""
    return np.stack([LEG_FRONT * HIP_OFFSET_X, LEG_SIDE * HIP_OFFSET_Y, np.zeros(4)], axis=1)
