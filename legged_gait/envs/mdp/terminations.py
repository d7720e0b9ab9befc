"""Termination terms: why an episode ends (trunk contact, fall, lost physics, time-out).

One function per cause, ``term(env: MDPEnv, **params) -> Tensor (N,) bool``; `termination_terms` binds the
parameters from `TerminationCfg` (one table: its order is the order of the per-cause diagnostics, which read the
names from the env's `TerminationManager.names`). A time-out term truncates (PPO bootstraps it); the others
terminate.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Annotated, Any

import torch
from torch import Tensor

from legged_gait.envs.data import MDPEnv
from legged_gait.utils.config import Ge, Gt


@dataclass
class TerminationCfg:
    """Episode end: 20 s, trunk contact with the ground, base too low, lost physics (overflow / non-finite)."""

    episode_length_s: Annotated[float, Gt(0)] = 20.0  # s, then a time-out (truncation)
    trunk_contact_force: Annotated[float, Ge(0)] = 1.0  # N
    min_base_height: float = 0.05  # m above the terrain: fell through / collapsed


@dataclass(frozen=True)
class TerminationTerm:
    func: Callable[..., Tensor]
    params: dict[str, Any] = field(default_factory=dict)
    time_out: bool = False  # True: the episode is cut (truncated), not ended by the robot


def trunk_contact(env: MDPEnv, threshold: float) -> Tensor:
    """The trunk touches something with more than ``threshold`` [N]."""
    return torch.linalg.norm(env.data.body_contact_force_w("trunk"), dim=-1) > threshold


def fell(env: MDPEnv, min_height: float) -> Tensor:
    """The trunk is less than ``min_height`` [m] above the terrain under it (fell through or collapsed)."""
    return env.data.base_height < min_height


def lost_physics(env: MDPEnv) -> Tensor:
    """The world overflowed its contact/constraint buffers or its state is not finite: its physics is wrong."""
    sim = env.sim
    nonfinite = ~torch.isfinite(sim.qpos).all(dim=1) | ~torch.isfinite(sim.qvel).all(dim=1)
    return sim.overflowed() | nonfinite


def time_out(env: MDPEnv) -> Tensor:
    """The episode reached ``max_episode_length`` steps."""
    return env.episode_length_buf >= env.max_episode_length


def termination_terms(cfg: TerminationCfg) -> dict[str, TerminationTerm]:
    """The task's termination terms with their parameters, in diagnostic order."""
    return {
        "trunk_contact": TerminationTerm(trunk_contact, {"threshold": cfg.trunk_contact_force}),
        "fell": TerminationTerm(fell, {"min_height": cfg.min_base_height}),
        "physics": TerminationTerm(lost_physics),
        "time_out": TerminationTerm(time_out, time_out=True),
    }


class TerminationManager:
    """Evaluates the termination terms; ``causes (N, K)`` bool holds the last step's verdict per term (in place), in
    the order of ``names`` (why an episode ended, logged per gait)."""

    def __init__(self, cfg: TerminationCfg, num_envs: int, device: torch.device):
        self.terms = termination_terms(cfg)
        self.names = tuple(self.terms)
        self.causes = torch.zeros(num_envs, len(self.terms), dtype=torch.bool, device=device)
        self._timeout_cols = torch.tensor([t.time_out for t in self.terms.values()], device=device)

    def compute(self, env: MDPEnv) -> tuple[Tensor, Tensor]:
        """(terminated, time_outs) (N,) bool of this step; a time-out only counts where nothing terminated."""
        values = torch.stack([t.func(env, **t.params) for t in self.terms.values()], dim=-1)
        terminated = (values & ~self._timeout_cols).any(dim=-1)
        time_outs = (values & self._timeout_cols).any(dim=-1) & ~terminated
        values = torch.where(self._timeout_cols, time_outs.unsqueeze(-1), values)
        self.causes.copy_(values)
        return terminated, time_outs

    def cause(self, name: str) -> Tensor:
        """(N,) bool: the last step's verdict of term ``name``."""
        return self.causes[:, self.names.index(name)]
