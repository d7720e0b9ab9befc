"""The play / evaluation API of `GaitEnv` (a mixin): fix gaits, groups and commands between steps, reset worlds.

Used by play, evaluation, calibration replays and the deploy checks, never by training. Each call updates the
current observation at once (``_set_obs``), so the next action already sees the change.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch
from tensordict import TensorDict
from torch import Tensor

if TYPE_CHECKING:
    from legged_gait.envs.mdp.gait import GaitClock
    from legged_gait.sim.base import SimBase


class PlayAPI:
    """`GaitEnv`'s play / evaluation methods (the attributes below are the env's)."""

    num_envs: int
    num_common: int
    device: torch.device
    gait: GaitClock
    is_common: Tensor
    commands: Tensor
    episode_length_buf: Tensor
    forced_gait: bool
    obs: TensorDict
    sim: SimBase
    _post_graphs: tuple | None

    def _reset_where(self, mask: Tensor, log: bool) -> None: ...  # the env's

    def _refresh_state(self, reset_mask: Tensor | None = None) -> None: ...

    def _compute_observations(self, reset_mask: Tensor) -> None: ...

    def set_gait(
        self,
        gait: str,
        freq: float | None = None,
        stance: float | None = None,
        height: float | None = None,
        env_ids: Tensor | None = None,
    ) -> None:
        """Fix the gait of ``env_ids`` (all if None) for play/evaluation; resets no longer resample it."""
        self.forced_gait = True
        self.gait.set(env_ids, gait, freq=freq, stance=stance, height=height)
        self._set_obs("gait", self.gait.gait_obs())  # the current observation shows the new gait at once
        self._set_obs("camp_cond", self.gait.camp_cond())

    def set_groups(self, is_common: Tensor) -> None:
        """Reassign worlds to the common (gait encoder) or adaptive (gait generator) group (play/evaluation).

        ``is_common (N,)`` bool: True = common group (``obs["group"] == 0``, z_t from the gait encoder under the
        actor's ``"group"`` source), False = adaptive group (``obs["group"] == 1``, gait generator). Updates the
        current observation at once. Spawn origins and command sampling of later resets follow the new groups;
        the terrain curriculum's set of active worlds (training only) is left as built.
        """
        mask = torch.as_tensor(is_common, dtype=torch.bool, device=self.device).reshape(self.num_envs)
        self.is_common.copy_(mask)
        self.gait.is_common.copy_(mask)
        self.num_common = int(mask.sum())  # a count from here on: common worlds need not be ids [0, num_common)
        self._set_obs("group", (~self.is_common).float().unsqueeze(-1))

    def reset(self, mask: Tensor | None = None) -> TensorDict:
        """Reset the worlds in ``mask (N,)`` (None: all) now, as at construction: new origins (at the terrain
        curriculum's current levels), states, gaits, commands and dynamics; the curricula do not judge the episodes cut
        short and nothing is logged. Returns the observations. For tools (calibration replays) that set curriculum
        state first; training never calls it."""
        mask = torch.ones(self.num_envs, dtype=torch.bool, device=self.device) if mask is None else mask
        self.episode_length_buf.masked_fill_(mask, 0)  # cut episodes are not judged
        self._reset_where(mask, log=False)
        self.sim.forward(mask)
        self._refresh_state(reset_mask=mask)
        self._compute_observations(reset_mask=mask)
        return self.obs

    def set_commands(self, commands: Tensor) -> None:
        """Overwrite the velocity commands (N, 3) (play/evaluation; resampling still happens every segment
        unless ``cfg.commands.resample_time_s`` is raised)."""
        self.commands.copy_(commands.to(self.device).expand_as(self.commands))
        self._set_obs("command", self.commands.clone())

    def _set_obs(self, key: str, value: Tensor) -> None:
        """Overwrite one observation group now: in place once the step is graph-captured (the graph keeps writing
        the captured buffer), else by rebinding (observations made under ``torch.inference_mode`` cannot be
        written in place outside it)."""
        if self._post_graphs is not None:
            self.obs[key].copy_(value)
        else:
            self.obs[key] = value
