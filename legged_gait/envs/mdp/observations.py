"""Observation terms and groups (paper: o_t^p, its history, command, gait, privileged state, height scan, CAMP).

A group is an ordered table of terms; a term is a function ``term(env: MDPEnv) -> Tensor (N, dim)`` with its
width, column names, scale and the `NoiseCfg` field giving its uniform noise. ``OBSERVATION_GROUPS`` below is
the one definition of the observation layout: the env computes it, `legged_gait.envs.spec.OBSERVATION_DIMS`
derives the dims from it, the export JSON lists its columns and the deploy pipeline (`analysis/sim2sim.py`)
assembles o_t^p in its order. A history group repeats another group's *noisy* values of the last ``length``
steps, oldest first (``proprio_history`` = 5 x ``proprio``).

The ``camp_state`` group is built from `legged_gait.motion.dataset.CAMP_STATE_LAYOUT`, the table the CAMP dataset's
``states`` follow too. Light module: torch and numpy only (no simulator), so models and exports can read the layout
without building an env.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Annotated

import torch
from torch import Tensor

from legged_gait.envs.data import MDPEnv
from legged_gait.envs.terrain.height import NUM_SCAN_POINTS
from legged_gait.motion.dataset import CAMP_STATE_LAYOUT
from legged_gait.robots import go1
from legged_gait.utils.config import Ge
from legged_gait.utils.math import rotate_inverse

ObsFn = Callable[..., Tensor]
_JOINTS = tuple(go1.JOINT_NAMES)
_FEET = tuple(go1.FOOT_NAMES)


@dataclass
class NoiseCfg:
    """Additive uniform observation noise of the actor's inputs (legged_gym's Go1 noise scales): a term whose
    ``noise`` names a field here gets ``U(-1, 1) * value * level`` added when ``enabled``."""

    enabled: bool = True  # False: clean observations (play, evaluation)
    level: Annotated[float, Ge(0)] = 1.0  # multiplies every scale below
    projected_gravity: Annotated[float, Ge(0)] = 0.05  # unit vector components
    ang_vel: Annotated[float, Ge(0)] = 0.2  # rad/s
    dof_pos: Annotated[float, Ge(0)] = 0.01  # rad
    dof_vel: Annotated[float, Ge(0)] = 1.5  # rad/s
    # m; the height scan is the critic's alone (the actor is blind) and privileged: clean by default (legged_gym's
    # 0.1 m is twice a 5 cm riser, and it is the actor's there)
    height_scan: Annotated[float, Ge(0)] = 0.0


@dataclass(frozen=True)
class ObsTerm:
    """One observation term: ``func(env) -> (N, dim)``, multiplied by ``scale``, noise from ``NoiseCfg.<noise>``."""

    func: ObsFn
    dim: int
    columns: tuple[str, ...] = ()  # one name per column (default ``<term>[i]``)
    noise: str | None = None
    scale: float = 1.0


@dataclass(frozen=True)
class ObsGroup:
    """An observation group: its terms in order (concatenated along the last axis)."""

    terms: dict[str, ObsTerm]

    @property
    def dim(self) -> int:
        return sum(t.dim for t in self.terms.values())

    def columns(self) -> list[str]:
        """Names of the group's columns, in order."""
        out: list[str] = []
        for name, t in self.terms.items():
            out += list(t.columns) if t.columns else [f"{name}[{i}]" for i in range(t.dim)]
        return out


@dataclass(frozen=True)
class HistoryGroup:
    """The last ``length`` observations of group ``source`` (same noisy values), flattened, oldest first; the
    buffer restarts with ``length`` copies of the first observation of an episode."""

    source: str
    length: int


Group = ObsGroup | HistoryGroup


# ---------------------------------------------------------------- terms


def projected_gravity(env: MDPEnv) -> Tensor:
    return env.data.projected_gravity_b


def base_ang_vel(env: MDPEnv) -> Tensor:
    return env.data.base_ang_vel_b


def joint_pos_rel(env: MDPEnv) -> Tensor:
    """Joint positions minus the nominal pose [rad]."""
    return env.data.joint_pos - env.nominal_joint_pos


def joint_vel(env: MDPEnv) -> Tensor:
    return env.data.joint_vel


def last_action(env: MDPEnv) -> Tensor:
    """The action of this step, a_t (the policy sees it at t + 1 as the previous action)."""
    return env.data.action


def velocity_command(env: MDPEnv) -> Tensor:
    return env.commands


def gait_clock(env: MDPEnv) -> Tensor:
    """g_t = [sin 2 pi phi_1, cos 2 pi phi_1, varphi_2..4, f, phi_stance, h_b^cmd] (paper)."""
    return env.gait.gait_obs()


def base_lin_vel(env: MDPEnv) -> Tensor:
    return env.data.base_lin_vel_b


def foot_contact_forces(env: MDPEnv) -> Tensor:
    """(N, 12) contact force of each foot, world frame [N], FL, FR, RL, RR."""
    return env.data.foot_force_w.flatten(1)


def external_force(env: MDPEnv) -> Tensor:
    """The constant external force on the trunk in the base frame [N] (drawn in the world frame)."""
    return rotate_inverse(env.data.base_rot_w, env.randomizer.ext_force)


def external_force_point(env: MDPEnv) -> Tensor:
    """Its point of application, base frame [m]."""
    return env.randomizer.ext_point


def height_scan(env: MDPEnv) -> Tensor:
    return env.data.height_scan


def agent_group(env: MDPEnv) -> Tensor:
    """0 = common group (gait encoder), 1 = adaptive group (gait generator)."""
    return (~env.is_common).float().unsqueeze(-1)


def joint_pos(env: MDPEnv) -> Tensor:
    return env.data.joint_pos


def camp_condition(env: MDPEnv) -> Tensor:
    """g^p = (varphi_2, varphi_3, varphi_4, phi_stance, f), the CAMP discriminator's condition."""
    return env.gait.camp_cond()


_XYZ = ("x", "y", "z")


def _vec(name: str, dim: int = 3) -> tuple[str, ...]:
    return tuple(f"{name}_{a}" for a in _XYZ[:dim])


#: The terms of the CAMP state's quantities (names of `legged_gait.motion.dataset.CAMP_STATE_LAYOUT`).
CAMP_STATE_TERMS: dict[str, ObsTerm] = {
    "joint_pos": ObsTerm(joint_pos, len(_JOINTS), tuple(f"{j}_pos" for j in _JOINTS)),
    "joint_vel": ObsTerm(joint_vel, len(_JOINTS), tuple(f"{j}_vel" for j in _JOINTS)),
    "base_lin_vel": ObsTerm(base_lin_vel, 3, _vec("lin_vel_b")),
    "base_ang_vel": ObsTerm(base_ang_vel, 3, _vec("ang_vel_b")),
}


def camp_state_group() -> ObsGroup:
    """The ``camp_state`` group: s_t in the order and widths of the dataset's ``CAMP_STATE_LAYOUT`` (one table)."""
    terms = {name: CAMP_STATE_TERMS[name] for name, _ in CAMP_STATE_LAYOUT}
    widths = {name: t.dim for name, t in terms.items()}
    if widths != dict(CAMP_STATE_LAYOUT):
        raise ValueError(f"camp_state terms {widths} do not match CAMP_STATE_LAYOUT {dict(CAMP_STATE_LAYOUT)}")
    return ObsGroup(terms)


#: The observation layout of the gait tasks (see the module docstring). Column names are those of the export JSON.
OBSERVATION_GROUPS: dict[str, Group] = {
    "proprio": ObsGroup(
        {
            "projected_gravity": ObsTerm(projected_gravity, 3, _vec("gravity_b"), noise="projected_gravity"),
            "base_ang_vel": ObsTerm(base_ang_vel, 3, _vec("ang_vel_b"), noise="ang_vel"),
            "joint_pos_rel": ObsTerm(joint_pos_rel, 12, tuple(f"{j}_pos-nominal" for j in _JOINTS), noise="dof_pos"),
            "joint_vel": ObsTerm(joint_vel, 12, tuple(f"{j}_vel" for j in _JOINTS), noise="dof_vel"),
            "last_action": ObsTerm(last_action, 12, tuple(f"{j}_prev_action" for j in _JOINTS)),
        }
    ),
    "proprio_history": HistoryGroup("proprio", 5),
    "command": ObsGroup({"velocity_command": ObsTerm(velocity_command, 3, ("v_x_cmd", "v_y_cmd", "omega_z_cmd"))}),
    "gait": ObsGroup(
        {
            "gait_clock": ObsTerm(
                gait_clock,
                8,
                ("sin(2 pi phi_1)", "cos(2 pi phi_1)", "phi_2", "phi_3", "phi_4", "f", "phi_stance", "h_b_cmd"),
            )
        }
    ),
    "privileged": ObsGroup(
        {
            "base_lin_vel": ObsTerm(base_lin_vel, 3, _vec("lin_vel_b")),
            "foot_contact_forces": ObsTerm(
                foot_contact_forces, 12, tuple(f"{f}_force_w_{a}" for f in _FEET for a in _XYZ)
            ),
            "external_force": ObsTerm(external_force, 3, _vec("ext_force_b")),
            "external_force_point": ObsTerm(external_force_point, 3, _vec("ext_point_b")),
        }
    ),
    "height_scan": ObsGroup({"height_scan": ObsTerm(height_scan, NUM_SCAN_POINTS, noise="height_scan")}),
    "group": ObsGroup({"agent_group": ObsTerm(agent_group, 1, ("adaptive",))}),
    "camp_state": camp_state_group(),
    "camp_cond": ObsGroup(
        {"camp_condition": ObsTerm(camp_condition, 5, ("phi_2", "phi_3", "phi_4", "phi_stance", "f"))}
    ),
    "base_lin_vel": ObsGroup({"base_lin_vel": ObsTerm(base_lin_vel, 3, _vec("lin_vel_b"))}),
}


def group_dim(name: str, groups: dict[str, Group] = OBSERVATION_GROUPS) -> int:
    """Width of observation group ``name``."""
    g = groups[name]
    return g.length * group_dim(g.source, groups) if isinstance(g, HistoryGroup) else g.dim


def column_index(group: str, column: str, groups: dict[str, Group] = OBSERVATION_GROUPS) -> int:
    """Index of the column named ``column`` in observation group ``group`` (e.g. ``("camp_cond", "f") -> 4``)."""
    g = groups[group]
    if isinstance(g, HistoryGroup):
        raise KeyError(f"{group} is a history of {g.source}: look the column up there")
    cols = g.columns()
    if column not in cols:
        raise KeyError(f"observation group {group!r} has no column {column!r}; it has {cols}")
    return cols.index(column)


# ---------------------------------------------------------------- manager


@dataclass
class ObservationManager:
    """Computes ``OBSERVATION_GROUPS`` for an env, keeps the history buffers (updated in place), adds noise."""

    num_envs: int
    noise: NoiseCfg
    device: torch.device
    groups: dict[str, Group] = field(default_factory=lambda: dict(OBSERVATION_GROUPS))

    def __post_init__(self) -> None:
        self.history = {
            name: torch.zeros(self.num_envs, g.length, group_dim(g.source, self.groups), device=self.device)
            for name, g in self.groups.items()
            if isinstance(g, HistoryGroup)
        }

    def _term(self, env: MDPEnv, term: ObsTerm) -> Tensor:
        x = term.func(env)
        if term.scale != 1.0:
            x = x * term.scale
        nc = self.noise
        if nc.enabled and term.noise is not None:
            s = float(getattr(nc, term.noise)) * nc.level
            if s > 0.0:
                x = x + (2.0 * torch.rand_like(x) - 1.0) * s
        return x

    def group(self, env: MDPEnv, name: str) -> Tensor:
        """(N, dim) of the plain (not history) group ``name``, a new tensor (``torch.cat`` copies)."""
        g = self.groups[name]
        assert isinstance(g, ObsGroup), f"{name} is a history group"
        return torch.cat([self._term(env, t) for t in g.terms.values()], dim=-1)

    def compute(self, env: MDPEnv, reset_mask: Tensor) -> dict[str, Tensor]:
        """{group: (N, dim)} of the current state; history buffers of worlds in ``reset_mask (N,)`` restart.

        Every tensor is a fresh copy: rsl-rl keeps a reference to these observations until after the next step,
        which updates the history buffers in place (a view would hand PPO the next step's history)."""
        out = {name: self.group(env, name) for name, g in self.groups.items() if isinstance(g, ObsGroup)}
        for name, g in self.groups.items():
            if isinstance(g, HistoryGroup):
                buf, cur = self.history[name], out[g.source].unsqueeze(1)
                stacked = torch.cat([buf[:, 1:], cur], dim=1)
                buf.copy_(torch.where(reset_mask.view(-1, 1, 1), cur.expand_as(buf), stacked))
                out[name] = buf.flatten(1).clone()
        return out
