"""The typed contract between the env and its MDP terms (observations, rewards, terminations).

`RobotData` holds the robots' state after the last policy step, batched over worlds, with frame-suffixed names
(mjlab's entity-data convention): ``_w`` world frame, ``_b`` base (trunk) frame; joint quantities are in model
joint order (FL, FR, RL, RR x hip, thigh, calf), feet in leg order FL, FR, RL, RR. The env owns one instance and
updates it in place every step (its tensors keep their addresses: the captured step graph reads them).

`MDPEnv` is what a term function may read: ``term(env: MDPEnv, **params) -> Tensor``. Terms look quantities up
by name (``env.data.body_contact_force_w("trunk")``), never by position in a sensor list.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Protocol

import torch
from torch import Tensor

from legged_gait.robots import go1

if TYPE_CHECKING:
    from legged_gait.envs.mdp.gait import GaitClock
    from legged_gait.envs.mdp.randomization import DynamicsRandomizer
    from legged_gait.sim.base import SimBase

#: Bodies whose contact with anything is sensed (a ``<body>_contact`` force sensor in the model), in the order of
#: ``RobotData.contact_force_w``'s second axis: the thighs and calves, then the trunk.
CONTACT_BODIES: tuple[str, ...] = tuple(f"{leg}_{part}" for leg in go1.LEG_NAMES for part in ("thigh", "calf")) + (
    "trunk",
)


@dataclass
class RobotData:
    """State of every world after the last policy step; all tensors ``(N, ...)`` float32 on the env's device.

    ==========================  ===========  ============================================================
    field                       shape        meaning
    ==========================  ===========  ============================================================
    ``base_pos_w``              (N, 3)       trunk origin [m]
    ``base_quat_w``             (N, 4)       trunk orientation (w, x, y, z), unit
    ``base_rot_w``              (N, 3, 3)    its rotation matrix (base -> world)
    ``base_lin_vel_b``          (N, 3)       trunk linear velocity [m/s]
    ``base_ang_vel_b``          (N, 3)       trunk angular velocity [rad/s]
    ``projected_gravity_b``     (N, 3)       unit gravity direction
    ``base_height``             (N,)         trunk height above the terrain under it [m]
    ``height_scan``             (N, 187)     trunk height minus terrain height at the scan points [m]
    ``joint_pos``               (N, 12)      joint positions [rad] (absolute)
    ``joint_vel``               (N, 12)      joint velocities [rad/s]
    ``joint_torque``            (N, 12)      actuator torques of the last substep [N m]
    ``last_joint_pos``          (N, 12)      joint positions one policy step earlier [rad]
    ``last_joint_vel``          (N, 12)      joint velocities one policy step earlier [rad/s]
    ``foot_force_w``            (N, 4, 3)    contact force of each foot on the ground [N]
    ``foot_vel_w``              (N, 4, 3)    foot velocity [m/s]
    ``contact_force_w``         (N, K, 3)    contact force on each of ``CONTACT_BODIES`` [N]
    ``action``                  (N, 12)      current action a_t (clipped)
    ``last_action``             (N, 12)      previous action a_{t-1}
    ==========================  ===========  ============================================================
    """

    base_pos_w: Tensor
    base_quat_w: Tensor
    base_rot_w: Tensor
    base_lin_vel_b: Tensor
    base_ang_vel_b: Tensor
    projected_gravity_b: Tensor
    base_height: Tensor
    height_scan: Tensor
    joint_pos: Tensor
    joint_vel: Tensor
    joint_torque: Tensor
    last_joint_pos: Tensor
    last_joint_vel: Tensor
    foot_force_w: Tensor
    foot_vel_w: Tensor
    contact_force_w: Tensor
    action: Tensor
    last_action: Tensor

    @classmethod
    def zeros(cls, num_envs: int, num_scan: int, device: torch.device | str = "cpu") -> RobotData:
        """All-zero state (identity orientation) for ``num_envs`` worlds."""
        n, dev = num_envs, torch.device(device)
        shapes = {
            "base_pos_w": (3,),
            "base_quat_w": (4,),
            "base_rot_w": (3, 3),
            "base_lin_vel_b": (3,),
            "base_ang_vel_b": (3,),
            "projected_gravity_b": (3,),
            "base_height": (),
            "height_scan": (num_scan,),
            "foot_force_w": (len(go1.FOOT_NAMES), 3),
            "foot_vel_w": (len(go1.FOOT_NAMES), 3),
            "contact_force_w": (len(CONTACT_BODIES), 3),
        }
        nj = len(go1.JOINT_NAMES)
        values = {f.name: torch.zeros(n, *shapes.get(f.name, (nj,)), device=dev) for f in fields(cls)}
        values["base_quat_w"][:, 0] = 1.0
        values["base_rot_w"][:] = torch.eye(3, device=dev)
        values["projected_gravity_b"][:, 2] = -1.0
        return cls(**values)

    def body_contact_force_w(self, body: str) -> Tensor:
        """(N, 3) contact force on the body named ``body`` (one of ``CONTACT_BODIES``) [N]."""
        return self.contact_force_w[:, contact_body_index(body)]


def contact_body_index(body: str) -> int:
    """Index of ``body`` in ``CONTACT_BODIES`` (KeyError naming the known bodies otherwise)."""
    try:
        return CONTACT_BODIES.index(body)
    except ValueError:
        raise KeyError(f"no contact sensor on body {body!r}; sensed bodies: {list(CONTACT_BODIES)}") from None


class MDPEnv(Protocol):
    """What MDP terms read from the env (`legged_gait.envs.legged_env.GaitEnv` provides it; tests may pass any
    object with these attributes)."""

    num_envs: int
    dt: float  # policy step [s]
    device: torch.device
    data: RobotData
    commands: Tensor  # (N, 3) v_x^cmd, v_y^cmd [m/s], omega_z^cmd [rad/s], base frame
    gait: GaitClock  # phase clock: contact_des() (N, 4), height_cmd (N,), gait_obs() (N, 8), camp_cond() (N, 5)
    is_common: Tensor  # (N,) bool: True = common group (gait encoder), False = adaptive group (gait generator)
    randomizer: DynamicsRandomizer  # ext_force (N, 3) world frame [N], ext_point (N, 3) base frame [m]
    nominal_joint_pos: Tensor  # (12,) joint positions of the nominal pose [rad]
    episode_length_buf: Tensor  # (N,) long, policy steps since the episode started
    common_step_counter: Tensor  # 0-dim long, policy steps since training started (reward-kernel curriculum)
    max_episode_length: int
    sim: SimBase  # the batch simulator (`legged_gait.sim.make_sim`): qpos, qvel, overflowed()
