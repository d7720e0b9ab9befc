"""Dynamics randomization and perturbations, written in place into the simulator's per-world fields.

All functions take a boolean ``mask (N,)`` of the worlds to change (no host sync, no index lists) and
write with ``torch.where`` into the zero-copy views of the simulator (`SimBase`: its ``model_fields`` and
``xfrc_applied``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

import torch
from torch import Tensor

from legged_gait.utils.config import Ge, Gt, Le, Ordered
from legged_gait.utils.math import rotate, uniform

Range = Annotated[tuple[float, float], Ordered()]  # (low, high), low <= high


@dataclass
class DomainRandCfg:
    """Dynamics randomization and perturbations (walk-these-ways' Go1 ranges; the paper cites [wjzamp])."""

    enabled: bool = True  # False: the model's dynamics, no pushes, no external forces (play, evaluation)
    friction_range: Annotated[Range, Ge(0)] = (0.4, 1.25)  # foot friction coefficient
    added_mass_range: Range = (-1.0, 2.0)  # kg on the trunk
    com_offset_range: Range = (-0.03, 0.03)  # m, trunk COM shift per axis
    motor_strength_range: Annotated[Range, Gt(0)] = (0.9, 1.1)  # scale of Kp and Kd
    push_interval_s: Annotated[float, Gt(0)] = 8.0  # s, velocity kicks (legged_gym)
    max_push_vel: Annotated[float, Ge(0)] = 0.5  # m/s, xy (0: no pushes)
    ext_force_prob: Annotated[float, Ge(0), Le(1)] = 0.3  # fraction of episodes with a constant external force
    max_ext_force: Annotated[float, Ge(0)] = 20.0  # N, per axis (x, y), z up to half of it
    ext_force_point_range: Range = (-0.1, 0.1)  # m, point of application in the base frame
    # sliding friction of the feet while randomization is off (evaluation); None: the model's 0.8. The foot geoms
    # have priority 1 in go1.xml, so MuJoCo uses the foot's friction for every foot contact, whatever the terrain's
    fixed_foot_friction: Annotated[float, Gt(0)] | None = None


RANDOMIZED_FIELDS = ("geom_friction", "body_mass", "body_ipos", "actuator_gainprm", "actuator_biasprm")


class DynamicsRandomizer:
    """Per-world friction, trunk mass and COM, motor strength; external force on the trunk.

    Args:
        sim: the batch simulator (`legged_gait.sim.make_sim`, created with ``randomized_fields = RANDOMIZED_FIELDS``).
        cfg: `DomainRandCfg` (above).
        foot_geoms: geom ids of the feet (friction is randomized on them; their geom priority makes MuJoCo use the
            foot's friction in every foot contact, not the terrain's).
        trunk_body: body id of the trunk.
    """

    def __init__(self, sim, cfg: DomainRandCfg, foot_geoms: list[int], trunk_body: int):
        self.sim, self.cfg = sim, cfg
        self.device = sim.torch_device
        self.feet = torch.as_tensor(foot_geoms, device=self.device, dtype=torch.long)
        self.trunk = trunk_body
        n = sim.num_envs
        self.friction = torch.ones(n, device=self.device)
        self.added_mass = torch.zeros(n, device=self.device)
        self.com_offset = torch.zeros(n, 3, device=self.device)
        self.motor_strength = torch.ones(n, device=self.device)
        self.ext_force = torch.zeros(n, 3, device=self.device)  # N, world frame (the critic sees it in the base frame)
        self.ext_point = torch.zeros(n, 3, device=self.device)  # m, base frame, relative to the trunk origin
        if not cfg.enabled and cfg.fixed_foot_friction is not None:
            self.friction.fill_(cfg.fixed_foot_friction)
            self._write()

    def randomize(self, mask: Tensor) -> None:
        """Draw new dynamics for the worlds in ``mask (N,)`` and write them into the model fields."""
        cfg, n, dev = self.cfg, self.sim.num_envs, self.device
        if not cfg.enabled:
            return
        m1 = mask.unsqueeze(-1)
        # in place: the env's captured step graph reads these buffers again at the next step
        self.friction.copy_(torch.where(mask, uniform(n, *cfg.friction_range, dev), self.friction))
        self.added_mass.copy_(torch.where(mask, uniform(n, *cfg.added_mass_range, dev), self.added_mass))
        self.com_offset.copy_(torch.where(m1, uniform((n, 3), *cfg.com_offset_range, dev), self.com_offset))
        self.motor_strength.copy_(torch.where(mask, uniform(n, *cfg.motor_strength_range, dev), self.motor_strength))
        has_force = torch.rand(n, device=dev) < cfg.ext_force_prob
        f = uniform((n, 3), -cfg.max_ext_force, cfg.max_ext_force, dev)
        f[:, 2] *= 0.5
        f = torch.where(has_force.unsqueeze(-1), f, torch.zeros_like(f))
        self.ext_force.copy_(torch.where(m1, f, self.ext_force))
        self.ext_point.copy_(torch.where(m1, uniform((n, 3), *cfg.ext_force_point_range, dev), self.ext_point))
        self._write()

    def _write(self) -> None:
        """Write the current per-world draws into the model fields (only the randomized entries)."""
        f, d = self.sim.model_fields, self.sim.default_fields
        f["geom_friction"][:, self.feet, 0] = self.friction.unsqueeze(-1)
        f["body_mass"][:, self.trunk] = d["body_mass"][:, self.trunk] + self.added_mass
        f["body_ipos"][:, self.trunk] = d["body_ipos"][:, self.trunk] + self.com_offset
        s = self.motor_strength.unsqueeze(-1)
        f["actuator_gainprm"][:, :, 0] = d["actuator_gainprm"][:, :, 0] * s  # kp
        f["actuator_biasprm"][:, :, 1] = d["actuator_biasprm"][:, :, 1] * s  # -kp
        f["actuator_biasprm"][:, :, 2] = d["actuator_biasprm"][:, :, 2] * s  # -kv

    def apply_external_force(self, base_pos: Tensor, base_rot: Tensor) -> None:
        """Write the constant external force and its torque about the trunk COM into ``xfrc_applied``.

        The force acts at ``ext_point`` (base frame); MuJoCo applies ``xfrc_applied`` at the body COM, so the
        torque ``(p - com) x F`` is added. ``base_pos (N, 3)``, ``base_rot (N, 3, 3)``.
        """
        if not self.cfg.enabled:
            return
        ipos = self.sim.default_fields["body_ipos"][:, self.trunk] + self.com_offset  # (N, 3) base frame
        lever = rotate(base_rot, self.ext_point - ipos)
        torque = torch.cross(lever, self.ext_force, dim=-1)
        self.sim.xfrc_applied[:, self.trunk, :3] = self.ext_force
        self.sim.xfrc_applied[:, self.trunk, 3:] = torque

    def push(self, qvel: Tensor, mask: Tensor) -> None:
        """Velocity kick of the base (legged_gym's push): add a random xy velocity to the worlds in ``mask``."""
        if not self.cfg.enabled or self.cfg.max_push_vel <= 0:
            return
        kick = uniform((qvel.shape[0], 2), -self.cfg.max_push_vel, self.cfg.max_push_vel, self.device)
        qvel[:, :2] += torch.where(mask.unsqueeze(-1), kick, torch.zeros_like(kick))

    def state_dict(self) -> dict[str, Tensor]:
        names = ("friction", "added_mass", "com_offset", "motor_strength", "ext_force", "ext_point")
        return {k: getattr(self, k).clone() for k in names}

    def load_state_dict(self, state: dict[str, Tensor]) -> None:
        for k, v in state.items():
            getattr(self, k).copy_(v.to(self.device))
        self._write()
