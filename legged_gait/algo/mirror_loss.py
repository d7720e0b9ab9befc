"""Left-right symmetry of the actor: rsl-rl's mirror loss (Mittal et al., ICRA 2024) on the PPO mini-batches.

``algorithm.symmetry`` (:class:`~legged_gait.algo.config.SymmetryCfg`) becomes rsl-rl's ``symmetry_cfg``
(``use_mirror_loss``, ``mirror_loss_coeff``, ``data_augmentation_func``) plus ``mirror_loss_fraction``: the share of
each (shuffled) mini-batch the loss is taken on, a CPU saving. The mirror maps are ``legged_gait.envs.mirror``'s.
rsl-rl's symmetry data augmentation is not supported.
"""

from __future__ import annotations

import math
from typing import Any

import torch
from rsl_rl.utils import resolve_callable
from tensordict import TensorDict

from legged_gait.algo.batch_stats import weighted_mean

DEFAULT_MIRROR = "legged_gait.envs.mirror:augment_mirror"


class MirrorLoss:
    """(weighted) mean over the rows of ||mu(M_o o) - M_a mu(o)||^2 / 12, the target detached: the actor's
    deterministic pass on the mirrored observations, on its own observation groups only."""

    def __init__(self, symmetry_cfg: dict | None) -> None:
        cfg = dict(symmetry_cfg or {})
        if cfg.get("use_data_augmentation"):
            raise NotImplementedError("CAMPPPO supports the symmetry mirror loss, not data augmentation")
        self.coef = float(cfg.get("mirror_loss_coeff", 0.0)) if cfg.get("use_mirror_loss") else 0.0
        """Weight in the PPO loss; 0: off (no extra forward pass)."""
        self.fraction = float(cfg.get("mirror_loss_fraction", 1.0))
        self.env = cfg.get("env")
        self.func = resolve_callable(cfg.get("data_augmentation_func") or DEFAULT_MIRROR) if self.coef > 0.0 else None

    @property
    def on(self) -> bool:
        return self.coef > 0.0

    def __call__(
        self, actor: Any, obs: TensorDict, mean_actions: torch.Tensor, weights: torch.Tensor | None
    ) -> torch.Tensor:
        """The loss on the first ``fraction`` of the rows of ``obs`` (``mean_actions``: the actor's means on them)."""
        assert self.func is not None, "the mirror loss is off (mirror_loss_coeff 0)"
        b = obs.batch_size[0]
        k = b if self.fraction >= 1.0 else max(1, math.ceil(self.fraction * b))
        sub = obs[:k].select(*actor.obs_groups)
        obs_aug, _ = self.func(env=self.env, obs=sub, actions=None)
        _, act_aug = self.func(env=self.env, obs=None, actions=mean_actions[:k].detach())
        err = (actor(obs_aug[k:]) - act_aug[k:]).square().mean(dim=-1)
        return weighted_mean(err, None if weights is None else weights[:k])
