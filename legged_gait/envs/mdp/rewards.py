"""Reward terms (paper, Table "Reward terms used for learning multiple gaits") and their manager.

One function per term, ``<name>(env, **params) -> Tensor (N,)``, *unweighted*; penalties return a
non-negative cost and get a negative weight (legged_gym convention). A term's config (`RewardTermCfg`, one entry of
``RewardCfg.terms``) holds its function (``func``, as an observation term's `ObsTerm.func` and a termination term's
`TerminationTerm.func`), its weight and its parameters: ``rewards.terms.tracking_lin_vel.sigma=0.25``.
``RewardManager`` calls each ``func`` with the term's parameters, multiplies it by ``weight * dt`` and combines the
terms (``RewardCfg.total``). A task adds a term in its own file: a `RewardTerms` subclass with one more field
(``RewardTermCfg(func=my_term, weight=...)``). The style reward r^s (weight 0.5) is added by the algorithm
(``algo/camp_ppo.py``).

Norms: the paper's, ``||x||_2`` (not squared), for the tracking kernels, the joint position change, the
base height and the contact terms. Two terms keep the squared norm on purpose: the torque (1e-4) and joint
acceleration (2.5e-7) weights are legged_gym's / walk-these-ways' weights of *squared* norms; with the
plain norm they would weigh ~1e-3 of the other terms and do nothing (docs/training.md has the numbers).

The terms read the env through `legged_gait.envs.data.MDPEnv` (``env.data``: `RobotData`, frame-suffixed names;
``env.commands``, ``env.gait``, ``env.is_common``, ``env.dt``).
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Annotated, Any, ClassVar, Literal

import torch
from torch import Tensor

from legged_gait.envs.data import MDPEnv
from legged_gait.utils.config import ConfigError, Ge, Gt, Legacy, Moved, Ordered

RewardFn = Callable[..., Tensor]


# ---------------------------------------------------------------- r^g: task


def lin_vel_error(env: MDPEnv) -> Tensor:
    """||v_xy^cmd - v_xy||_2 [m/s], base frame, (N,): the error r^g_lin scores and the curricula judge."""
    return torch.linalg.norm(env.commands[:, :2] - env.data.base_lin_vel_b[:, :2], dim=1)


def ang_vel_error(env: MDPEnv) -> Tensor:
    """|omega_z^cmd - omega_z| [rad/s], (N,): the error r^g_ang scores and the curricula judge."""
    return torch.abs(env.commands[:, 2] - env.data.base_ang_vel_b[:, 2])


def tracking_kernel(err: Tensor, sigma: float, squared: bool) -> Tensor:
    """The tracking kernel of r^g: exp(-err / sigma) (paper) or exp(-err^2 / sigma) (``squared``, legged_gym)."""
    return torch.exp(-(err.square() if squared else err) / sigma)


def kernel_blend(step: Tensor, anneal_steps: tuple[int, int]) -> Tensor:
    """Weight of the final kernel, 0-dim in [0, 1]: 0 before ``anneal_steps[0]`` policy steps, 1 from
    ``anneal_steps[1]`` on, linear in between (``step``: the env's 0-dim step counter; no host sync)."""
    start, end = anneal_steps
    return ((step.float() - float(start)) / float(max(end - start, 1))).clamp(0.0, 1.0)


def annealed_kernel(
    err: Tensor, sigma: float, squared: bool, start_sigma: float, anneal_steps: tuple[int, int], env: MDPEnv
) -> Tensor:
    """The tracking kernel reached by a curriculum: (1 - w) exp(-err^2 / start_sigma) + w kernel(err, sigma, squared)
    with w = :func:`kernel_blend` of the env's ``common_step_counter`` (``start_sigma`` 0: the final kernel alone)."""
    final = tracking_kernel(err, sigma, squared)
    if start_sigma <= 0.0:
        return final
    w = kernel_blend(env.common_step_counter, anneal_steps)
    return final * w + tracking_kernel(err, start_sigma, True) * (1.0 - w)


def tracking_lin_vel(
    env: MDPEnv,
    sigma: float = 0.15,
    squared: bool = False,
    start_sigma: float = 0.0,
    anneal_steps: tuple[int, int] = (0, 0),
) -> Tensor:
    """exp(-||v_xy^cmd - v_xy||_2 / sigma), in (0, 1]; base frame, sigma [m/s]. Weight 1.0.
    ``squared``: legged_gym's exp(-||.||^2 / sigma) (sigma then in m^2/s^2), a wider kernel. ``start_sigma`` > 0:
    start from exp(-||.||^2 / start_sigma) and blend into the kernel above over ``anneal_steps`` (`annealed_kernel`)."""
    return annealed_kernel(lin_vel_error(env), sigma, squared, start_sigma, anneal_steps, env)


def tracking_ang_vel(
    env: MDPEnv,
    sigma: float = 0.15,
    squared: bool = False,
    start_sigma: float = 0.0,
    anneal_steps: tuple[int, int] = (0, 0),
) -> Tensor:
    """exp(-|omega_z^cmd - omega_z| / sigma), in (0, 1]; sigma [rad/s]. Weight 0.5. Kernel options as above."""
    return annealed_kernel(ang_vel_error(env), sigma, squared, start_sigma, anneal_steps, env)


# ---------------------------------------------------------------- r^l: regularisation (costs >= 0)


def torques(env: MDPEnv) -> Tensor:
    """sum_j tau_j^2 [N^2 m^2] (squared: the weight is walk-these-ways' for the square). Weight -1e-4."""
    return torch.sum(torch.square(env.data.joint_torque), dim=1)


def dof_acc(env: MDPEnv) -> Tensor:
    """sum_j qdd_j^2 with qdd = (qd_t - qd_{t-1}) / dt [rad^2/s^4] (squared: legged_gym's weight). Weight -2.5e-7."""
    return torch.sum(torch.square((env.data.joint_vel - env.data.last_joint_vel) / env.dt), dim=1)


def dof_pos_change(env: MDPEnv) -> Tensor:
    """||q_{t-1} - q_t||_2 [rad], the joint position change over one policy step (paper). Weight -0.1."""
    return torch.linalg.norm(env.data.last_joint_pos - env.data.joint_pos, dim=1)


def action_rate(env: MDPEnv) -> Tensor:
    """sum_j (a_{t-1,j} - a_{t,j})^2 (legged_gym's action rate; not in the paper, weight 0 by default)."""
    return torch.sum(torch.square(env.data.last_action - env.data.action), dim=1)


def base_height(env: MDPEnv) -> Tensor:
    """|h_b^cmd - h_b| [m], h_b^cmd from the gait clock (0.3 m for the adaptive group). Weight -1.0."""
    return torch.abs(env.gait.height_cmd - env.data.base_height)


def collision(env: MDPEnv, threshold: float = 0.1) -> Tensor:
    """Number of penalised bodies (trunk, thighs, calves) with contact force norm > ``threshold`` [N]. Weight -0.1."""
    return torch.sum((torch.norm(env.data.contact_force_w, dim=-1) > threshold).float(), dim=1)


# ---------------------------------------------------------------- r^c: gait contact (common group only)


def contact_force_cost(foot_forces: Tensor, contact_des: Tensor, sigma: float) -> Tensor:
    """sum_i (1 - C_i^des)(1 - exp(-||f_i||_2 / sigma)): force on feet that should swing. (N, 4, 3), (N, 4) -> (N,)."""
    f = torch.linalg.norm(foot_forces, dim=-1)
    return torch.sum((1.0 - contact_des) * (1.0 - torch.exp(-f / sigma)), dim=1)


def foot_slip_cost(foot_vel: Tensor, contact_des: Tensor, sigma: float) -> Tensor:
    """sum_i C_i^des (1 - exp(-||v_foot,i^xy||_2 / sigma)): motion of feet that should stand. -> (N,)."""
    v = torch.linalg.norm(foot_vel[..., :2], dim=-1)
    return torch.sum(contact_des * (1.0 - torch.exp(-v / sigma)), dim=1)


def gait_contact(env: MDPEnv, force_sigma: float = 50.0, vel_sigma: float = 1.25) -> Tensor:
    """The paper's r^c in [-4, 0] (walk-these-ways' shaped contact terms, summed over legs, not averaged).

    r^c = -sum_i (1 - C_i^des)(1 - exp(-||f_i|| / 50)) - sum_i C_i^des (1 - exp(-||v_foot,i^xy|| / 1.25)),
    f_i [N] world frame, v [m/s] world frame. Weight +1.0; zeroed for the adaptive group by the manager.
    """
    c_des = env.gait.contact_des()
    return -(
        contact_force_cost(env.data.foot_force_w, c_des, force_sigma)
        + foot_slip_cost(env.data.foot_vel_w, c_des, vel_sigma)
    )


# ---------------------------------------------------------------- config: weight and parameters per term


@dataclass
class RewardTermCfg:
    """One reward term: its function, its weight (sign included; 0 disables it) and, in subclasses, the function's
    parameters (every field but ``func``, ``weight``, ``common_only`` and ``values`` is passed to ``func`` by name)."""

    # the term's function, func(env, **params) -> (N,) unweighted (env.yaml: its import path "module:name");
    # a term with a nonzero weight needs one
    func: RewardFn | None = None
    weight: float = 0.0  # multiplies the term's value (sign included; 0 disables the term); x dt per step
    common_only: bool = False  # True: zeroed for the adaptive group (the gait terms)
    # the sign of the function's values: "nonnegative" (a reward, or a cost with a negative weight, the legged_gym
    # convention) or "nonpositive" (a cost written as a reward, e.g. r^c); the term goes to the penalties r_- when
    # weight x that sign < 0 (`is_penalty`), to r_+ otherwise
    values: Literal["nonnegative", "nonpositive"] = "nonnegative"

    def is_penalty(self) -> bool:
        """True if the weighted term is <= 0 (it goes to the penalties of ``RewardCfg.total``)."""
        return self.weight * (1.0 if self.values == "nonnegative" else -1.0) < 0.0


@dataclass
class TrackingTermCfg(RewardTermCfg):
    """exp(-||e|| / sigma) (paper); ``squared``: legged_gym's exp(-||e||^2 / sigma) (sigma then in m^2/s^2), whose
    reward still grows far from the command (e = 0.75 m/s: 0.105 vs 0.007 at the paper's 0.15), see
    docs/results/cpu_trot, but also pays for stalling (standing under a 0.4 m/s command keeps 53 % of it).

    Kernel curriculum: with ``start_sigma`` > 0 the term starts as exp(-||e||^2 / start_sigma) and is blended
    linearly into the kernel above between policy steps ``anneal_steps[0]`` and ``anneal_steps[1]`` (the env's step
    counter, saved with the checkpoint; 24 steps per PPO iteration)."""

    sigma: Annotated[float, Gt(0)] = 0.15  # lin [m/s], yaw [rad/s]
    squared: bool = False  # True: legged_gym's exp(-||e||^2 / sigma) (see the class docstring)
    start_sigma: Annotated[float, Ge(0)] = 0.0  # squared kernel's sigma at the start [m^2/s^2]; 0: no curriculum
    anneal_steps: Annotated[tuple[int, int], Ordered(), Ge(0)] = (0, 0)  # policy steps: blend from .. to


@dataclass
class CollisionTermCfg(RewardTermCfg):
    threshold: Annotated[float, Ge(0)] = 0.1  # [N]


@dataclass
class GaitContactTermCfg(RewardTermCfg):
    force_sigma: Annotated[float, Gt(0)] = 50.0  # [N]
    vel_sigma: Annotated[float, Gt(0)] = 1.25  # [m/s]
    common_only: bool = True
    values: Literal["nonnegative", "nonpositive"] = "nonpositive"  # r^c in [-4, 0], weight +1: a penalty


def reward_term(func: RewardFn, weight: float, cls: type[RewardTermCfg] = RewardTermCfg, **params: Any) -> Any:
    """A `RewardTerms` field: the term ``func`` with its ``weight`` and parameters (``cls``: its config class)."""
    return field(default_factory=lambda: cls(func=func, weight=weight, **params))


@dataclass
class RewardTerms:
    """The paper's reward table, one entry per term (its name: the logged ``Episode_Reward/<name>``): function,
    weight and parameters together. A task adds a term by subclassing it with one more field
    (``my_term: RewardTermCfg = reward_term(my_term, 0.1)``). r^s (0.5) lives in the algorithm
    (``algorithm.camp.style_reward_weight``)."""

    tracking_lin_vel: TrackingTermCfg = reward_term(tracking_lin_vel, 1.0, TrackingTermCfg)
    tracking_ang_vel: TrackingTermCfg = reward_term(tracking_ang_vel, 0.5, TrackingTermCfg)
    torques: RewardTermCfg = reward_term(torques, -1e-4)
    dof_acc: RewardTermCfg = reward_term(dof_acc, -2.5e-7)
    dof_pos_change: RewardTermCfg = reward_term(dof_pos_change, -0.1)
    action_rate: RewardTermCfg = reward_term(action_rate, 0.0)  # not in the paper
    base_height: RewardTermCfg = reward_term(base_height, -1.0)
    collision: CollisionTermCfg = reward_term(collision, -0.1, CollisionTermCfg)
    gait_contact: GaitContactTermCfg = reward_term(gait_contact, 1.0, GaitContactTermCfg)


RewardTotal = Literal["positive_exp", "sum", "clip_positive"]
REWARD_TOTALS: tuple[str, ...] = ("positive_exp", "sum", "clip_positive")


@dataclass
class RewardCfg:
    """The reward terms (``terms.<name>.weight`` / ``terms.<name>.<param>``) and how they combine.

    ``total``: how the weighted terms combine into r_t (the paper's sum r^g + r^l + r^c is negative per step at
    initialisation, so without a change ending an episode early would pay; docs/training.md has the numbers):

    * ``"positive_exp"`` (default; walk-these-ways' Go1 setting, Ji et al. 2022): r = r_+ exp(r_- / sigma_neg),
      r_+ the sum of the positive terms (tracking), r_- <= 0 of the penalties (regularisation, r^c), both already
      x dt. Always >= 0, so staying alive is never worse than falling, and every penalty still scales the reward.
    * ``"sum"``: the paper's plain sum, plus ``termination_penalty`` on terminations that are not time-outs.
    * ``"clip_positive"``: legged_gym's ``only_positive_rewards``: max(sum, 0).
    The style reward r^s (>= 0) is added after this by the algorithm.
    """

    terms: RewardTerms = field(default_factory=RewardTerms)
    total: RewardTotal = "positive_exp"  # how the weighted terms combine into r_t (see the class docstring)
    # positive_exp: per-step penalty sum (x dt) that scales the reward by 1/e
    sigma_neg: Annotated[float, Gt(0)] = 0.02
    termination_penalty: Annotated[float, Ge(0)] = 0.0  # "sum" only: subtracted once on a non-time-out termination

    #: The flat layout before per-term configs (runs of 2026-12-15 and earlier), read into ``terms.<term>.<field>``.
    LEGACY_KEYS: ClassVar[dict[str, Legacy]] = {
        "scales": Moved(("terms.{}.weight",), each="item"),
        "common_only": Moved(("terms.{}.common_only",), each="listed"),
        "tracking_sigma": Moved(("terms.tracking_lin_vel.sigma", "terms.tracking_ang_vel.sigma")),
        "tracking_squared": Moved(("terms.tracking_lin_vel.squared", "terms.tracking_ang_vel.squared")),
        "gait_force_sigma": Moved(("terms.gait_contact.force_sigma",)),
        "gait_vel_sigma": Moved(("terms.gait_contact.vel_sigma",)),
        "collision_threshold": Moved(("terms.collision.threshold",)),
    }

    def validate(self) -> None:
        """Every term with a weight has a function."""
        for name, term in self.term_dict().items():
            if term.weight != 0.0 and term.func is None:
                raise ConfigError(f"terms.{name}.func: a term with a nonzero weight needs a function")

    def term_dict(self) -> dict[str, RewardTermCfg]:
        """{term name: its config}, in table order."""
        return {f.name: getattr(self.terms, f.name) for f in dataclasses.fields(self.terms)}

    def weights(self) -> dict[str, float]:
        """{term name: weight} of every term."""
        return {name: t.weight for name, t in self.term_dict().items()}


def term_params(term: RewardTermCfg) -> dict[str, Any]:
    """The keyword arguments a term's config passes to its function (all fields but the function, weight, group and
    sign)."""
    manager_fields = ("func", "weight", "common_only", "values")
    return {f.name: getattr(term, f.name) for f in dataclasses.fields(term) if f.name not in manager_fields}


# ---------------------------------------------------------------- manager


class RewardManager:
    """Weighted sum of the reward terms with nonzero weight, scaled by dt (legged_gym convention).

    ``compute(env)`` returns r_t (N,) combined per ``total`` from weight_k * dt * term_k(env), where
    ``common_only`` terms are multiplied by ``env.is_common``. Per-term episode sums (weighted, (N,)) are kept
    in ``episode_sums``; the unweighted values of the last step in ``raw``.

    Args:
        terms: {term name: `RewardTermCfg`} (e.g. ``RewardCfg.term_dict()``); zero weights are skipped; a term
            without a function, or with parameters its function does not take, raises ConfigError.
        dt: policy step [s].
        num_envs, device: allocate the episode sums now; otherwise at the first ``compute``.
    """

    def __init__(
        self,
        terms: dict[str, RewardTermCfg],
        dt: float,
        num_envs: int | None = None,
        device: torch.device | str | None = None,
        total: str = "sum",
        sigma_neg: float = 0.02,
    ):
        if total not in REWARD_TOTALS:
            raise ConfigError(f"rewards.total: {total!r} is not one of {list(REWARD_TOTALS)}")
        self.total_mode, self.sigma_neg = total, float(sigma_neg)
        if dt <= 0.0:
            raise ConfigError(f"dt: must be > 0, got {dt}")
        self.dt = float(dt)
        active = {name: t for name, t in terms.items() if t.weight != 0.0}
        self.scales = {name: float(t.weight) for name, t in active.items()}
        self.common_only = {name for name, t in active.items() if t.common_only}
        self.penalties = {name for name, t in active.items() if t.is_penalty()}  # from each term's config
        self.functions = {name: self._bind(name, t) for name, t in active.items()}
        self.episode_sums: dict[str, Tensor] = {}
        self.raw: dict[str, Tensor] = {}
        if num_envs is not None:
            self._allocate(num_envs, torch.device(device or "cpu"))

    @classmethod
    def from_cfg(cls, cfg: RewardCfg, dt: float, num_envs: int | None = None, device=None) -> RewardManager:
        """Manager for a ``RewardCfg``."""
        return cls(cfg.term_dict(), dt, num_envs=num_envs, device=device, total=cfg.total, sigma_neg=cfg.sigma_neg)

    @staticmethod
    def _bind(name: str, term: RewardTermCfg) -> Callable[[Any], Tensor]:
        """The function of term ``name`` with its keyword arguments bound; ConfigError without a function or on
        unknown arguments."""
        fn, kwargs = term.func, term_params(term)
        if fn is None:
            raise ConfigError(f"rewards.terms.{name}.func: the term has a weight but no function")
        accepted = set(inspect.signature(fn).parameters) - {"env"}
        unknown = set(kwargs) - accepted
        if unknown:
            raise ConfigError(
                f"rewards.terms.{name}: the function takes no parameter(s) {sorted(unknown)}; "
                f"it takes {sorted(accepted)}"
            )
        return lambda env: fn(env, **kwargs)

    def _allocate(self, num_envs: int, device: torch.device) -> None:
        self.episode_sums = {name: torch.zeros(num_envs, device=device) for name in self.scales}

    @property
    def term_names(self) -> list[str]:
        """Active terms (nonzero scale), in the order of ``scales``."""
        return list(self.scales)

    def compute(self, env: MDPEnv) -> Tensor:
        """Total reward (N,) of this step (combined per ``total``); updates ``raw`` and ``episode_sums``.

        ``episode_sums`` keep each weighted term as it entered (before the ``positive_exp`` combination)."""
        pos = torch.zeros(env.num_envs, device=_env_device(env))
        neg = torch.zeros_like(pos)
        for name, fn in self.functions.items():
            raw = fn(env)
            rew = raw * (self.scales[name] * self.dt)
            if name in self.common_only:
                rew = rew * env.is_common.to(rew.dtype)
            if not self.episode_sums:
                self._allocate(raw.shape[0], raw.device)
            self.episode_sums[name] += rew
            self.raw[name] = raw
            if name not in self.penalties:
                pos = pos + rew
            else:
                neg = neg + rew
        return combine_rewards(pos, neg, self.total_mode, self.sigma_neg)

    def reset_where(self, mask: Tensor) -> dict[str, Tensor]:
        """{"Episode_Reward/<term>": mean episode sum over the envs in ``mask (N,)``} as 0-dim tensors (0 when the
        mask is empty), and zero their sums (episode end). No host sync."""
        log = {}
        w = mask.float()
        count = w.sum().clamp(min=1.0)
        for name, sums in self.episode_sums.items():
            log[f"Episode_Reward/{name}"] = (sums * w).sum() / count
            sums.masked_fill_(mask, 0.0)
        return log


def combine_rewards(pos: Tensor, neg: Tensor, mode: str, sigma_neg: float = 0.02) -> Tensor:
    """r_t from the per-step sums of the positive (``pos`` >= 0) and penalty (``neg`` <= 0) terms, (N,) each.

    ``"positive_exp"``: pos exp(neg / sigma_neg); ``"sum"``: pos + neg; ``"clip_positive"``: max(pos + neg, 0).
    """
    if mode == "positive_exp":
        return pos * torch.exp(neg / sigma_neg)
    if mode == "sum":
        return pos + neg
    if mode == "clip_positive":
        return (pos + neg).clamp(min=0.0)
    raise ConfigError(f"rewards.total: {mode!r} is not one of {list(REWARD_TOTALS)}")


def _env_device(env: MDPEnv) -> torch.device:
    return env.commands.device
