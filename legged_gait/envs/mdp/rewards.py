"""Reward terms (paper, Table "Reward terms used for learning multiple gaits") and their manager.

One function per term, ``<name>(env, **params) -> Tensor (N,)``, *unweighted*; penalties return a
non-negative cost and get a negative scale (legged_gym convention). ``RewardManager`` finds the
functions by name, multiplies them by ``scale * dt`` and sums them. The style reward r^s (weight 0.5)
is added by the algorithm (``algo/camp_ppo.py``), not here.

Norms: the paper writes ``||x||_2 / sigma`` and ``-||tau||_2``; its sigmas and weights (0.15, 50, 1.25,
1e-4, 2.5e-7, 0.1) are those of legged_gym / walk-these-ways, where every such norm is *squared*
(e.g. ``exp(-sum((v_cmd - v)^2) / 0.15)``, ``sum(tau^2)``). We follow those sources: all norms below
are squared; no config flag switches this.

Env attributes read by the terms (all torch, on the env's device, N = num_envs; the env provides them):

==========================  ===========  ==============================================================
attribute                   shape        meaning
==========================  ===========  ==============================================================
``num_envs``                int          N
``dt``                      float        policy step [s] (0.02)
``commands``                (N, 3)       v_x^cmd, v_y^cmd [m/s], omega_z^cmd [rad/s], base frame
``base_lin_vel``            (N, 3)       base linear velocity [m/s], base frame
``base_ang_vel``            (N, 3)       base angular velocity [rad/s], base frame
``base_height``             (N,)         trunk height above the terrain under it [m]
``torques``                 (N, 12)      joint torques applied this policy step [N m]
``dof_vel``                 (N, 12)      joint velocities [rad/s]
``last_dof_vel``            (N, 12)      joint velocities of the previous policy step [rad/s]
``actions``                 (N, 12)      current action a_t
``last_actions``            (N, 12)      previous action a_{t-1}
``foot_forces``             (N, 4, 3)    world-frame contact force on each foot [N], FL, FR, RL, RR
``foot_vel``                (N, 4, 3)    world-frame foot velocity [m/s], FL, FR, RL, RR
``penalized_contact_forces``(N, K, 3)    contact forces on trunk, thighs and calves [N]
``gait``                    GaitClock    ``gait.contact_des() (N, 4)``, ``gait.height_cmd (N,)``
``is_common``               (N,) bool    True: common group (gait encoder), False: adaptive group
==========================  ===========  ==============================================================
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import torch
from torch import Tensor

from legged_gait.utils.config import ConfigError

RewardFn = Callable[..., Tensor]
REWARD_TERMS: dict[str, RewardFn] = {}


def reward_term(fn: RewardFn) -> RewardFn:
    """Register ``fn`` under its name so the manager can find it (also usable by other modules)."""
    REWARD_TERMS[fn.__name__] = fn
    return fn


def get_reward_fn(name: str) -> RewardFn:
    """The registered reward function called ``name``; ConfigError naming the term if there is none."""
    if name not in REWARD_TERMS:
        raise ConfigError(f"rewards.scales.{name}: no reward function of that name; known: {sorted(REWARD_TERMS)}")
    return REWARD_TERMS[name]


# ---------------------------------------------------------------- r^g: task


@reward_term
def tracking_lin_vel(env: Any, sigma: float = 0.15) -> Tensor:
    """exp(-||v_xy^cmd - v_xy||^2 / sigma), in (0, 1]; base frame, sigma [m^2/s^2]. Weight 1.0."""
    err = torch.sum(torch.square(env.commands[:, :2] - env.base_lin_vel[:, :2]), dim=1)
    return torch.exp(-err / sigma)


@reward_term
def tracking_ang_vel(env: Any, sigma: float = 0.15) -> Tensor:
    """exp(-(omega_z^cmd - omega_z)^2 / sigma), in (0, 1]; sigma [rad^2/s^2]. Weight 0.5."""
    err = torch.square(env.commands[:, 2] - env.base_ang_vel[:, 2])
    return torch.exp(-err / sigma)


# ---------------------------------------------------------------- r^l: regularisation (costs >= 0)


@reward_term
def torques(env: Any) -> Tensor:
    """sum_j tau_j^2 [N^2 m^2]. Weight -1e-4."""
    return torch.sum(torch.square(env.torques), dim=1)


@reward_term
def dof_acc(env: Any) -> Tensor:
    """sum_j qdd_j^2 with qdd = (qd_t - qd_{t-1}) / dt [rad^2/s^4]. Weight -2.5e-7."""
    return torch.sum(torch.square((env.dof_vel - env.last_dof_vel) / env.dt), dim=1)


@reward_term
def action_rate(env: Any) -> Tensor:
    """sum_j (a_{t-1,j} - a_{t,j})^2. Weight -0.1."""
    return torch.sum(torch.square(env.last_actions - env.actions), dim=1)


@reward_term
def base_height(env: Any) -> Tensor:
    """(h_b^cmd - h_b)^2 [m^2], h_b^cmd from the gait clock (0.3 m for the adaptive group). Weight -1.0."""
    return torch.square(env.gait.height_cmd - env.base_height)


@reward_term
def collision(env: Any, threshold: float = 0.1) -> Tensor:
    """Number of penalised bodies (trunk, thighs, calves) with contact force norm > ``threshold`` [N]. Weight -0.1."""
    return torch.sum((torch.norm(env.penalized_contact_forces, dim=-1) > threshold).float(), dim=1)


# ---------------------------------------------------------------- r^c: gait contact (common group only)


def contact_force_cost(foot_forces: Tensor, contact_des: Tensor, sigma: float) -> Tensor:
    """sum_i (1 - C_i^des)(1 - exp(-||f_i||^2 / sigma)): force on feet that should swing. (N, 4, 3), (N, 4) -> (N,)."""
    f2 = torch.sum(torch.square(foot_forces), dim=-1)
    return torch.sum((1.0 - contact_des) * (1.0 - torch.exp(-f2 / sigma)), dim=1)


def foot_slip_cost(foot_vel: Tensor, contact_des: Tensor, sigma: float) -> Tensor:
    """sum_i C_i^des (1 - exp(-||v_foot,i^xy||^2 / sigma)): motion of feet that should stand. -> (N,)."""
    v2 = torch.sum(torch.square(foot_vel[..., :2]), dim=-1)
    return torch.sum(contact_des * (1.0 - torch.exp(-v2 / sigma)), dim=1)


@reward_term
def gait_contact(env: Any, force_sigma: float = 50.0, vel_sigma: float = 1.25) -> Tensor:
    """The paper's r^c in [-4, 0] (walk-these-ways' shaped contact terms, summed over legs, not averaged).

    r^c = -sum_i (1 - C_i^des)(1 - exp(-||f_i||^2 / 50)) - sum_i C_i^des (1 - exp(-||v_foot,i^xy||^2 / 1.25)),
    f_i [N] world frame, v [m/s] world frame. Weight +1.0; zeroed for the adaptive group by the manager.
    """
    c_des = env.gait.contact_des()
    return -(contact_force_cost(env.foot_forces, c_des, force_sigma) + foot_slip_cost(env.foot_vel, c_des, vel_sigma))


# ---------------------------------------------------------------- config


@dataclass
class RewardScales:
    """Weights of the paper's table (sign included); 0 disables a term. r^s (0.5) lives in the algorithm."""

    tracking_lin_vel: float = 1.0
    tracking_ang_vel: float = 0.5
    torques: float = -1e-4
    dof_acc: float = -2.5e-7
    action_rate: float = -0.1
    base_height: float = -1.0
    collision: float = -0.1
    gait_contact: float = 1.0


@dataclass
class RewardCfg:
    """Reward weights and the parameters of the terms (paper values; squared norms, see module docstring)."""

    scales: RewardScales = field(default_factory=RewardScales)
    tracking_sigma: float = 0.15  # lin [m^2/s^2] and yaw [rad^2/s^2]
    gait_force_sigma: float = 50.0  # [N^2]
    gait_vel_sigma: float = 1.25  # [m^2/s^2]
    collision_threshold: float = 0.1  # [N]
    common_only: list[str] = field(default_factory=lambda: ["gait_contact"])  # zeroed for the adaptive group

    def validate(self) -> None:
        for name in ("tracking_sigma", "gait_force_sigma", "gait_vel_sigma"):
            if getattr(self, name) <= 0.0:
                raise ConfigError(f"{name}: must be > 0, got {getattr(self, name)}")
        if self.collision_threshold < 0.0:
            raise ConfigError(f"collision_threshold: must be >= 0, got {self.collision_threshold}")
        scale_names = {f.name for f in dataclasses.fields(RewardScales)}
        for name in self.common_only:
            if name not in scale_names:
                raise ConfigError(f"common_only: {name!r} is not a reward term; known: {sorted(scale_names)}")

    def scale_dict(self) -> dict[str, float]:
        """{term: weight} for all terms."""
        return dataclasses.asdict(self.scales)

    def term_params(self) -> dict[str, dict[str, float]]:
        """Keyword arguments for the reward functions, per term."""
        return {
            "tracking_lin_vel": {"sigma": self.tracking_sigma},
            "tracking_ang_vel": {"sigma": self.tracking_sigma},
            "collision": {"threshold": self.collision_threshold},
            "gait_contact": {"force_sigma": self.gait_force_sigma, "vel_sigma": self.gait_vel_sigma},
        }


# ---------------------------------------------------------------- manager


class RewardManager:
    """Weighted sum of the reward terms with nonzero scale, scaled by dt (legged_gym convention).

    ``compute(env)`` returns r_t (N,) = sum_k scale_k * dt * term_k(env), where terms in ``common_only``
    are multiplied by ``env.is_common``. Per-term episode sums (weighted, (N,)) are kept in
    ``episode_sums``; the unweighted values of the last step in ``raw``.

    Args:
        scales: {term name: weight}; zero weights are skipped, unknown names raise ConfigError.
        dt: policy step [s].
        common_only: names of terms given to the common group only.
        params: {term name: keyword arguments of its function} (e.g. ``RewardCfg.term_params()``).
        num_envs, device: allocate the episode sums now; otherwise at the first ``compute``.
    """

    def __init__(
        self,
        scales: dict[str, float],
        dt: float,
        common_only: Iterable[str] = (),
        params: dict[str, dict[str, float]] | None = None,
        num_envs: int | None = None,
        device: torch.device | str | None = None,
    ):
        if dt <= 0.0:
            raise ConfigError(f"dt: must be > 0, got {dt}")
        self.dt = float(dt)
        self.common_only = set(common_only)
        for name in self.common_only:
            get_reward_fn(name)
        params = params or {}
        self.scales = {name: float(s) for name, s in scales.items() if s != 0.0}
        self.functions = {name: self._bind(name, params.get(name, {})) for name in self.scales}
        self.episode_sums: dict[str, Tensor] = {}
        self.raw: dict[str, Tensor] = {}
        if num_envs is not None:
            self._allocate(num_envs, torch.device(device or "cpu"))

    @classmethod
    def from_cfg(cls, cfg: RewardCfg, dt: float, num_envs: int | None = None, device=None) -> RewardManager:
        """Manager for a ``RewardCfg``."""
        return cls(cfg.scale_dict(), dt, cfg.common_only, cfg.term_params(), num_envs=num_envs, device=device)

    @staticmethod
    def _bind(name: str, kwargs: dict[str, float]) -> Callable[[Any], Tensor]:
        """The function of term ``name`` with its keyword arguments bound; ConfigError on unknown arguments."""
        fn = get_reward_fn(name)
        accepted = set(inspect.signature(fn).parameters) - {"env"}
        unknown = set(kwargs) - accepted
        if unknown:
            raise ConfigError(f"rewards: term {name!r} takes no parameter(s) {sorted(unknown)}; it takes {accepted}")
        return lambda env: fn(env, **kwargs)

    def _allocate(self, num_envs: int, device: torch.device) -> None:
        self.episode_sums = {name: torch.zeros(num_envs, device=device) for name in self.scales}

    @property
    def term_names(self) -> list[str]:
        """Active terms (nonzero scale), in the order of ``scales``."""
        return list(self.scales)

    def compute(self, env: Any) -> Tensor:
        """Total reward (N,) of this step; updates ``raw`` and ``episode_sums``."""
        total = None
        for name, fn in self.functions.items():
            raw = fn(env)
            rew = raw * (self.scales[name] * self.dt)
            if name in self.common_only:
                rew = rew * env.is_common.to(rew.dtype)
            if not self.episode_sums:
                self._allocate(raw.shape[0], raw.device)
            self.episode_sums[name] += rew
            self.raw[name] = raw
            total = rew if total is None else total + rew
        if total is None:
            total = torch.zeros(env.num_envs, device=_env_device(env))
        return total

    def reset(self, env_ids: Tensor) -> dict[str, Tensor]:
        """Zero the sums of ``env_ids`` and return {"Episode_Reward/<term>": mean episode sum over them}.

        The means are 0-dim tensors (no host sync); an empty ``env_ids`` gives an empty dict.
        """
        if env_ids.numel() == 0 or not self.episode_sums:
            return {}
        log = {}
        for name, sums in self.episode_sums.items():
            log[f"Episode_Reward/{name}"] = sums[env_ids].mean()
            sums[env_ids] = 0.0
        return log

    def reset_where(self, mask: Tensor) -> dict[str, Tensor]:
        """Masked `reset`: {"Episode_Reward/<term>": mean episode sum over the envs in ``mask (N,)``} as 0-dim
        tensors (0 when the mask is empty), and zero their sums. No host sync."""
        log = {}
        w = mask.float()
        count = w.sum().clamp(min=1.0)
        for name, sums in self.episode_sums.items():
            log[f"Episode_Reward/{name}"] = (sums * w).sum() / count
            sums.masked_fill_(mask, 0.0)
        return log

    def episode_mean_raw(self, name: str, env_ids: Tensor, num_steps: Tensor | float) -> Tensor:
        """(M,) unweighted per-step mean of term ``name`` over the episode so far: sum / (scale dt steps).

        ``num_steps``: steps taken in the episode, (M,) or a number (clamped to >= 1). For curricula.
        """
        steps = torch.as_tensor(num_steps, device=self.episode_sums[name].device).clamp(min=1)
        return self.episode_sums[name][env_ids] / (self.scales[name] * self.dt * steps)


def _env_device(env: Any) -> torch.device:
    return env.commands.device
