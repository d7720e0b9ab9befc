"""The paper's networks as rsl-rl models: ``GaitActor`` (five MLP parts) and ``GaitCritic``.

Both are :class:`rsl_rl.models.MLPModel` subclasses and are built the way rsl-rl 5.5.1 builds models::

    actor = GaitActor(obs, obs_groups, "actor", num_actions, **cfg["actor"])   # cfg["actor"]["class_name"]
    critic = GaitCritic(obs, obs_groups, "critic", 1, **cfg["critic"])

so ``"legged_gait.algo.models:GaitActor"`` / ``"legged_gait.algo.models:GaitCritic"`` work as ``class_name``.

Actor (paper Table I, ELU hidden layers), B = batch::

    proprio_history (B, 210) -> STMEnc [256, 128]            -> h_t   (B, 32)
    h_t                      -> state estimator [64, 32]      -> v_hat (B, 3)
    gait (B, 8)              -> gait encoder [64, 32]         -> z_bar (B, 16)   (group 0, common)
    command (B, 3), proprio (B, 42) -> gait generator [128, 64] -> z_bar (B, 16) (group 1, adaptive)
    z_t = z_bar / max(|z_bar|, eps)                                             (unit hypersphere)
    (c_t, h_t, v_hat, z_t) (B, 54) -> low-level [256, 128, 64] -> tanh -> mu (B, 12)
    a_t ~ N(mu, sigma), sigma state-independent and learned by PPO (rsl-rl GaussianDistribution)

The MLPModel machinery is reused as is: its ``mlp`` *is* the low-level network (with a tanh appended) and its
``get_latent()`` hook builds the low-level input, so ``forward``, the distribution, log-probabilities, entropy and KL
come from rsl-rl unchanged.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Any, Literal, NamedTuple, cast

import torch
import torch.nn as nn
import torch.nn.functional as F
from rsl_rl.models import MLPModel
from rsl_rl.modules import (
    MLP,
    EmpiricalNormalization,
    GaussianDistribution,
    HeteroscedasticGaussianDistribution,
    HiddenState,
)
from tensordict import TensorDict

GaitSource = Literal["group", "encoder", "generator"]
GAIT_SOURCES: tuple[str, ...] = ("group", "encoder", "generator")

DEFAULT_DISTRIBUTION_CFG = {"class_name": "rsl_rl.modules:GaussianDistribution", "init_std": 1.0, "std_type": "scalar"}


class GaitFeatures(NamedTuple):
    """Intermediate actor outputs of one forward pass."""

    history: torch.Tensor
    """h_t, (B, history_latent_dim)."""
    velocity: torch.Tensor
    """v_hat_t, (B, velocity_dim); not detached (the estimator loss trains through it)."""
    latent: torch.Tensor
    """z_t on the unit hypersphere, (B, latent_dim)."""


def unit_latent(z_bar: torch.Tensor, eps: float = 1e-6) -> torch.Tensor:
    """Project (B, D) onto the l2 unit sphere; rows with |z_bar| < eps are divided by eps (no NaN at 0)."""
    return F.normalize(z_bar, p=2.0, dim=-1, eps=eps)


def _normalizer(dim: int, enabled: bool) -> nn.Module:
    return EmpiricalNormalization(dim) if enabled else nn.Identity()


class GaitActor(MLPModel):
    """Actor of the paper: STMEnc, state estimator, gait encoder, gait generator and low-level network.

    Per env, z_t comes from the gait encoder (``obs[source_group] == 0``, common group) or from the gait generator
    (``== 1``, adaptive group): both branches run batched over all envs and ``torch.where`` picks one per row, so each
    branch only receives gradients from its own rows. :meth:`set_gait_source` forces one branch for every env
    (play-time adaptive gait: ``"generator"``).
    """

    is_recurrent: bool = False

    def __init__(
        self,
        obs: TensorDict,
        obs_groups: dict[str, list[str]],
        obs_set: str,
        output_dim: int,
        *,
        stm_hidden_dims: tuple[int, ...] | list[int] = (256, 128),
        history_latent_dim: int = 32,
        estimator_hidden_dims: tuple[int, ...] | list[int] = (64, 32),
        velocity_dim: int = 3,
        gait_encoder_hidden_dims: tuple[int, ...] | list[int] = (64, 32),
        gait_generator_hidden_dims: tuple[int, ...] | list[int] = (128, 64),
        latent_dim: int = 16,
        low_level_hidden_dims: tuple[int, ...] | list[int] = (256, 128, 64),
        activation: str = "elu",
        obs_normalization: bool = False,
        distribution_cfg: dict | None = None,
        detach_velocity_estimate: bool = True,
        latent_eps: float = 1e-6,
        history_group: str = "proprio_history",
        command_group: str = "command",
        gait_group: str = "gait",
        proprio_group: str = "proprio",
        source_group: str = "group",
    ) -> None:
        """Build the actor.

        Args:
            obs: Observations (TensorDict of (num_envs, dim) groups), used for the input dimensions.
            obs_groups: rsl-rl mapping of observation sets to groups; ``obs_groups[obs_set]`` must contain the five
                groups named by ``history_group`` ... ``source_group``.
            obs_set: Observation set of this model (``"actor"``).
            output_dim: Number of actions (12).
            detach_velocity_estimate: Feed v_hat to the low-level network detached, so the estimator is trained only
                by its supervised loss (Ji et al. 2022); h_t is never detached (STMEnc learns from PPO and the
                estimator loss).
            obs_normalization: Empirical normalization (rsl-rl's) per input group, fitted by
                :meth:`update_normalization`; the group flag is never normalized.
            distribution_cfg: rsl-rl distribution config; must be a state-independent ``GaussianDistribution``.
        """
        self.history_group, self.command_group = history_group, command_group
        self.gait_group, self.proprio_group, self.source_group = gait_group, proprio_group, source_group
        needed = [history_group, command_group, gait_group, proprio_group, source_group]
        missing = [g for g in needed if g not in obs_groups[obs_set]]
        if missing:
            raise ValueError(f"GaitActor: obs_groups[{obs_set!r}] = {obs_groups[obs_set]} lacks {missing}")
        self.history_dim = obs[history_group].shape[-1]
        self.command_dim = obs[command_group].shape[-1]
        self.gait_dim = obs[gait_group].shape[-1]
        self.proprio_dim = obs[proprio_group].shape[-1]
        self.history_latent_dim, self.velocity_dim, self.latent_dim = history_latent_dim, velocity_dim, latent_dim
        # read by _get_latent_dim() inside MLPModel.__init__, which builds the low-level MLP
        self._low_level_input_dim = self.command_dim + history_latent_dim + velocity_dim + latent_dim
        super().__init__(
            obs,
            obs_groups,
            obs_set,
            output_dim,
            hidden_dims=low_level_hidden_dims,
            activation=activation,
            obs_normalization=False,  # replaced by the per-group normalizers below
            distribution_cfg=distribution_cfg or dict(DEFAULT_DISTRIBUTION_CFG),
        )
        if not isinstance(self.distribution, GaussianDistribution) or isinstance(
            self.distribution, HeteroscedasticGaussianDistribution
        ):
            raise ValueError("GaitActor: distribution_cfg must be a state-independent GaussianDistribution")
        self.mlp.append(nn.Tanh())  # mu_t = tanh(.) (paper: low-level network with a tanh output layer)
        self._learn_std = all(p.requires_grad for p in self.distribution.parameters())

        self.stm_encoder = MLP(self.history_dim, history_latent_dim, stm_hidden_dims, activation)
        self.velocity_estimator = MLP(history_latent_dim, velocity_dim, estimator_hidden_dims, activation)
        self.gait_encoder = MLP(self.gait_dim, latent_dim, gait_encoder_hidden_dims, activation)
        self.gait_generator = MLP(
            self.command_dim + self.proprio_dim, latent_dim, gait_generator_hidden_dims, activation
        )

        self.obs_normalization = obs_normalization
        self.input_normalizers = nn.ModuleDict(
            {
                history_group: _normalizer(self.history_dim, obs_normalization),
                command_group: _normalizer(self.command_dim, obs_normalization),
                gait_group: _normalizer(self.gait_dim, obs_normalization),
                proprio_group: _normalizer(self.proprio_dim, obs_normalization),
            }
        )
        self.detach_velocity_estimate = detach_velocity_estimate
        self.latent_eps = latent_eps
        self.gait_source: GaitSource = "group"
        self.last_features: GaitFeatures | None = None

    def __getstate__(self) -> dict:
        """Drop the cached features (non-leaf tensors) so that deepcopy/pickle of the actor work."""
        state = self.__dict__.copy()
        state["last_features"] = None
        return state

    # ------------------------------------------------------------------ structure
    @property
    def low_level(self) -> MLP:
        """The low-level network (rsl-rl's ``self.mlp``), ending in tanh."""
        return self.mlp

    def _get_latent_dim(self) -> int:
        return self._low_level_input_dim

    def set_gait_source(self, source: GaitSource) -> None:
        """``"group"``: per env from ``obs[source_group]``; ``"encoder"`` / ``"generator"``: that branch for all."""
        if source not in GAIT_SOURCES:
            raise ValueError(f"gait source {source!r} is not allowed; choose one of {list(GAIT_SOURCES)}")
        self.gait_source = source

    def skill_modules(self) -> list[nn.Module]:
        """Parts trained in HRL phase 1 (frozen in phase 2): STMEnc, estimator, encoder, low-level, sigma."""
        return [
            self.stm_encoder,
            self.velocity_estimator,
            self.gait_encoder,
            self.mlp,
            cast(nn.Module, self.distribution),
        ]

    def set_trainable(self, *, skills: bool, generator: bool) -> None:
        """Toggle ``requires_grad`` of the skill parts and of the gait generator (sigma stays fixed if not learned)."""
        for module in self.skill_modules():
            learnable = self._learn_std if module is self.distribution else True
            for p in module.parameters():
                p.requires_grad_(skills and learnable)
        for p in self.gait_generator.parameters():
            p.requires_grad_(generator)

    # ------------------------------------------------------------------ computation
    def _normalized(self, obs: TensorDict, group: str) -> torch.Tensor:
        return self.input_normalizers[group](obs[group])

    def _encode(self, obs: TensorDict) -> torch.Tensor:
        return unit_latent(self.gait_encoder(self._normalized(obs, self.gait_group)), self.latent_eps)

    def _generate(self, obs: TensorDict, command_n: torch.Tensor) -> torch.Tensor:
        x = torch.cat([command_n, self._normalized(obs, self.proprio_group)], dim=-1)
        return unit_latent(self.gait_generator(x), self.latent_eps)

    def _latent(self, obs: TensorDict, command_n: torch.Tensor) -> torch.Tensor:
        if self.gait_source == "encoder":
            return self._encode(obs)
        if self.gait_source == "generator":
            return self._generate(obs, command_n)
        use_generator = obs[self.source_group] > 0.5  # (B, 1) bool, broadcast over the latent dim
        return torch.where(use_generator, self._generate(obs, command_n), self._encode(obs))

    def latent(self, obs: TensorDict) -> torch.Tensor:
        """z_t (B, latent_dim) for the current gait source (the critic's input; does not touch ``last_features``)."""
        return self._latent(obs, self._normalized(obs, self.command_group))

    def features(self, obs: TensorDict) -> GaitFeatures:
        """(h_t, v_hat_t, z_t) without caching; for analysis (latent space, estimator error)."""
        command_n = self._normalized(obs, self.command_group)
        h = self.stm_encoder(self._normalized(obs, self.history_group))
        return GaitFeatures(h, self.velocity_estimator(h), self._latent(obs, command_n))

    def get_latent(
        self, obs: TensorDict, masks: torch.Tensor | None = None, hidden_state: HiddenState = None
    ) -> torch.Tensor:
        """Low-level input (c_t, h_t, v_hat_t, z_t), (B, 54); caches :attr:`last_features` for the estimator loss."""
        command_n = self._normalized(obs, self.command_group)
        h = self.stm_encoder(self._normalized(obs, self.history_group))
        v_hat = self.velocity_estimator(h)
        z = self._latent(obs, command_n)
        self.last_features = GaitFeatures(h, v_hat, z)
        v_in = v_hat.detach() if self.detach_velocity_estimate else v_hat
        return torch.cat([command_n, h, v_in, z], dim=-1)

    def update_normalization(self, obs: TensorDict) -> None:
        """Fit the per-group normalizers on a (N, dim) batch of observations (no-op without normalization)."""
        if self.obs_normalization:
            for group, normalizer in self.input_normalizers.items():
                normalizer.update(obs[group])  # type: ignore[operator]

    # ------------------------------------------------------------------ export
    def as_jit(self) -> nn.Module:
        """Deployable TorchScript-able copy: (proprio_history, command, gait, mode) -> deterministic actions."""
        return DeployableGaitPolicy(self)

    def as_onnx(self, verbose: bool = False) -> nn.Module:
        """Same module as :meth:`as_jit` (it has ``get_dummy_inputs``, ``input_names``, ``output_names``)."""
        return DeployableGaitPolicy(self)


class DeployableGaitPolicy(nn.Module):
    """Deterministic deployable actor with its normalization, on explicit tensors instead of a TensorDict.

    Inputs: ``proprio_history`` (B, 210) oldest first (its last 42 columns are ``proprio``), ``command`` (B, 3),
    ``gait`` (B, 8), ``mode`` (B, 1) float: 0 = gait encoder (commanded gait), 1 = gait generator (adaptive gait).
    Output: actions (B, 12) = the Gaussian mean (tanh of the low-level network).
    """

    __jit_unused_properties__ = ["input_names", "output_names"]

    def __init__(self, actor: GaitActor) -> None:
        super().__init__()
        if actor.history_dim % actor.proprio_dim != 0:
            raise ValueError(
                f"proprio_history dim {actor.history_dim} is not a multiple of proprio dim {actor.proprio_dim}"
            )
        norms = actor.input_normalizers
        self.history_normalizer = copy.deepcopy(norms[actor.history_group])
        self.command_normalizer = copy.deepcopy(norms[actor.command_group])
        self.gait_normalizer = copy.deepcopy(norms[actor.gait_group])
        self.proprio_normalizer = copy.deepcopy(norms[actor.proprio_group])
        self.stm_encoder = copy.deepcopy(actor.stm_encoder)
        self.velocity_estimator = copy.deepcopy(actor.velocity_estimator)
        self.gait_encoder = copy.deepcopy(actor.gait_encoder)
        self.gait_generator = copy.deepcopy(actor.gait_generator)
        self.low_level = copy.deepcopy(actor.mlp)
        self.deterministic_output = cast(Any, actor.distribution).as_deterministic_output_module()
        self.proprio_dim: int = actor.proprio_dim
        self.history_dim: int = actor.history_dim
        self.command_dim: int = actor.command_dim
        self.gait_dim: int = actor.gait_dim
        self.latent_eps: float = actor.latent_eps
        self.eval()

    def forward(
        self, proprio_history: torch.Tensor, command: torch.Tensor, gait: torch.Tensor, mode: torch.Tensor
    ) -> torch.Tensor:
        """(B, 210), (B, 3), (B, 8), (B, 1) -> actions (B, 12)."""
        command_n = self.command_normalizer(command)
        proprio_n = self.proprio_normalizer(proprio_history[:, self.history_dim - self.proprio_dim :])
        h = self.stm_encoder(self.history_normalizer(proprio_history))
        v_hat = self.velocity_estimator(h)
        z_enc = F.normalize(self.gait_encoder(self.gait_normalizer(gait)), p=2.0, dim=-1, eps=self.latent_eps)
        z_gen = F.normalize(
            self.gait_generator(torch.cat([command_n, proprio_n], dim=-1)), p=2.0, dim=-1, eps=self.latent_eps
        )
        z = torch.where(mode > 0.5, z_gen, z_enc)
        return self.deterministic_output(self.low_level(torch.cat([command_n, h, v_hat, z], dim=-1)))

    @torch.jit.export
    def reset(self) -> None:
        """No recurrent state (kept for rsl-rl's exported-policy interface)."""
        pass

    @torch.jit.unused
    def get_dummy_inputs(self) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """One zero sample per input, for ONNX tracing."""
        return (
            torch.zeros(1, self.history_dim),
            torch.zeros(1, self.command_dim),
            torch.zeros(1, self.gait_dim),
            torch.zeros(1, 1),
        )

    @property
    def input_names(self) -> list[str]:
        return ["proprio_history", "command", "gait", "mode"]

    @property
    def output_names(self) -> list[str]:
        return ["actions"]


class GaitCritic(MLPModel):
    """Critic MLP on (command, proprio, privileged, height_scan) of ``obs_groups[obs_set]`` and the actor's z_t.

    The critic holds no actor parameters: :meth:`bind_latent` gives it the actor's latent *function* and z_t is
    computed under ``no_grad`` (detached), so value gradients never reach the actor and ``critic.state_dict()``
    holds only critic weights. Observation normalization (optional) is rsl-rl's, over the critic's groups; z_t is
    already bounded and not normalized.
    """

    is_recurrent: bool = False

    def __init__(
        self,
        obs: TensorDict,
        obs_groups: dict[str, list[str]],
        obs_set: str,
        output_dim: int,
        *,
        hidden_dims: tuple[int, ...] | list[int] = (512, 256, 128),
        activation: str = "elu",
        obs_normalization: bool = False,
        latent_dim: int = 16,
    ) -> None:
        """Build the value MLP with input dim = sum of the critic's groups + ``latent_dim``."""
        self.latent_dim = latent_dim  # read by _get_latent_dim() inside MLPModel.__init__
        super().__init__(
            obs, obs_groups, obs_set, output_dim, hidden_dims, activation, obs_normalization, distribution_cfg=None
        )
        self._latent_fn: Callable[[TensorDict], torch.Tensor] | None = None

    def bind_latent(self, latent_fn: Callable[[TensorDict], torch.Tensor]) -> None:
        """Set the function obs -> z_t (B, latent_dim), e.g. ``actor.latent``."""
        self._latent_fn = latent_fn

    def _get_latent_dim(self) -> int:
        return self.obs_dim + self.latent_dim

    def get_latent(
        self, obs: TensorDict, masks: torch.Tensor | None = None, hidden_state: HiddenState = None
    ) -> torch.Tensor:
        """Normalized critic groups concatenated with the detached z_t, (B, obs_dim + latent_dim)."""
        if self._latent_fn is None:
            raise RuntimeError("GaitCritic: call bind_latent(actor.latent) before the first forward pass")
        x = super().get_latent(obs, masks, hidden_state)
        with torch.no_grad():
            z = self._latent_fn(obs)
        return torch.cat([x, z.detach()], dim=-1)

    def as_jit(self) -> nn.Module:
        raise NotImplementedError("the critic is not deployed")

    def as_onnx(self, verbose: bool) -> nn.Module:
        raise NotImplementedError("the critic is not deployed")
