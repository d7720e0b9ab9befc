"""The env's episode logger: per-episode diagnostics into ``extras["log"]`` (TensorBoard scalars), no host sync.

`GaitEnv` owns one `EpisodeLogger`; it accumulates the per-step quantities of the running episodes
(`accumulate`), logs the episodes that end (`log_ended`, before the reset) and restarts their sums (`restart`).
The runner averages ``extras["log"]`` over the steps of an iteration, most of which end no episode; episode
quantities are therefore logged as a running mean (EMA over finished episodes, updated only on steps where some env
of the selection finished), curriculum quantities as they are.

Per gait (``walk`` .. ``bound``, ``standing``) and for the adaptive group: episode length [s], mean lin velocity
error ||v_xy^cmd - v_xy|| [m/s], contact-schedule match (mean unweighted r^c, 0 = perfect, common gaits only) and
the fraction of episodes that ended by each cause (the env's `TerminationManager.names`).

State read again by the next (CUDA-graph captured) step is updated in place.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch
from torch import Tensor

from legged_gait.envs.mdp.rewards import kernel_blend
from legged_gait.gaits import GAIT_NAMES, STANDING_ID

if TYPE_CHECKING:
    from legged_gait.envs.legged_env import GaitEnv

#: Running-mean rate of the logged episode quantities (per step on which some episode of the selection ended).
EMA_RATE = 0.05


class EpisodeLogger:
    """Episode sums of the running episodes and the running means of the logged episode quantities.

    ``lin_err_sum (N,)``: episode sum of ||v_xy^cmd - v_xy|| [m/s]; ``contact_sum (N,)``: of the unweighted r^c;
    ``ema_state``: {log key: 0-dim running mean} (NaN until the first episode of its selection ended).
    """

    #: Checkpointed (``GaitEnv.state_dict()["episode_log"]``): the sums of the episodes in flight.
    STATE = ("lin_err_sum", "contact_sum")

    def __init__(self, num_envs: int, device: torch.device):
        self.device = device
        self.lin_err_sum = torch.zeros(num_envs, device=device)
        self.contact_sum = torch.zeros(num_envs, device=device)
        self.ema_state: dict[str, Tensor] = {}

    def accumulate(self, lin_err: Tensor, raw_rewards: dict[str, Tensor]) -> None:
        """Add this step's lin velocity error (N,) and, if the term is active, the unweighted r^c."""
        self.lin_err_sum += lin_err
        if "gait_contact" in raw_rewards:
            self.contact_sum += raw_rewards["gait_contact"]

    def restart(self, mask: Tensor) -> None:
        """Zero the sums of the worlds in ``mask (N,)`` (their episode starts)."""
        for acc in (self.lin_err_sum, self.contact_sum):
            acc.masked_fill_(mask, 0.0)

    def log_ended(self, env: GaitEnv, mask: Tensor, log: dict[str, Tensor]) -> None:
        """The statistics of the episodes ending in ``mask (N,)`` (and the curricula's) into ``log`` as 0-dim
        tensors; also restarts the reward manager's episode sums of those worlds."""
        ema = self.ema
        count = mask.float().sum()
        for key, value in env.reward_manager.reset_where(mask).items():
            log[key] = ema(key, value, count)
        steps = env.episode_length_buf.clamp(min=1).float()
        lin = self.lin_err_sum / steps
        contact = self.contact_sum / steps
        groups = {name: env.is_common & (env.gait.gait_id == gid) for gid, name in enumerate(GAIT_NAMES)}
        groups["standing"] = env.is_common & (env.gait.gait_id == STANDING_ID)
        groups["adaptive"] = ~env.is_common
        causes = env.termination_manager.causes.float()
        names = env.termination_manager.names
        for name, sel in groups.items():
            w = (mask & sel).float()
            c = w.sum()
            cc = c.clamp(min=1.0)
            log[f"Gait_LinVelError/{name}"] = ema(f"Gait_LinVelError/{name}", (lin * w).sum() / cc, c)
            log[f"Gait_Length_s/{name}"] = ema(f"Gait_Length_s/{name}", (steps * w).sum() / cc * env.dt, c)
            if name not in ("adaptive", "standing"):
                log[f"Gait_Contact/{name}"] = ema(f"Gait_Contact/{name}", (contact * w).sum() / cc, c)
            ends = (causes * w.unsqueeze(-1)).sum(0) / cc
            for i, cause in enumerate(names):
                log[f"Termination_{cause}/{name}"] = ema(f"Termination_{cause}/{name}", ends[i], c)
        log["Episode/length_s"] = ema("Episode/length_s", (steps * mask).sum() / count.clamp(min=1.0) * env.dt, count)
        ends = (causes * mask.float().unsqueeze(-1)).sum(0) / count.clamp(min=1.0)
        for i, cause in enumerate(names):
            log[f"Episode/termination_{cause}"] = ema(f"Episode/termination_{cause}", ends[i], count)
        if env.cfg.terrain.mesh_type != "plane":  # the flat task has no terrain levels to report
            log.update(env.terrain_curriculum.stats())
        lin_term = env.cfg.rewards.terms.tracking_lin_vel
        if lin_term.start_sigma > 0.0:
            log["Curriculum/tracking_kernel_blend"] = kernel_blend(env.common_step_counter, lin_term.anneal_steps)
        log.update(env.command_sampler.range_stats())
        log["Episode/overflowed_worlds"] = env.overflowed.float().sum()

    def ema(self, key: str, value: Tensor, count: Tensor, rate: float = EMA_RATE) -> Tensor:
        """Running mean of ``value`` over steps with ``count > 0`` (first sample taken as is). The state is
        updated in place (it is read again by the next captured step)."""
        prev = self.ema_state.get(key)
        if prev is None:  # a normal tensor even when first made under inference mode: later steps update it in place
            with torch.inference_mode(False):
                prev = self.ema_state[key] = torch.full((), float("nan"), device=self.device)
        new = torch.where(torch.isnan(prev), value, prev + rate * (value - prev))
        prev.copy_(torch.where(count > 0, new, prev))
        return torch.nan_to_num(prev, nan=0.0)

    def state_dict(self) -> dict[str, Tensor]:
        return {name: getattr(self, name).clone() for name in self.STATE}

    def load_state_dict(self, state: dict[str, Tensor]) -> None:
        """Restore the sums of a state of the same env count (others, and missing sums, are left as they are)."""
        for name in self.STATE:
            cur = getattr(self, name)
            if name in state and state[name].shape == cur.shape:
                cur.copy_(state[name].to(self.device))
