"""CAMPPPO: rsl-rl PPO + conditional adversarial motion priors + the supervised velocity estimator.

Per env step (batched, no host sync): the common group's transitions (s_t, s_{t+1} | g^p) are scored by the
discriminator, r^s * style_reward_weight * dt is added to their reward (stepping gaits, f > 0), and the stepping
transitions are pushed into the replay buffer (standing has no expert clip).
s_t / g^p are the observations the action was taken from, s_{t+1} is the new ``camp_state`` except for envs done this
step, which use ``extras["camp_terminal_state"]`` (the state before the reset).

Expert batches (``algorithm.camp.expert_weighting``): by default with the condition frequencies the env's gait
sampling gives the replay (``gait_cfg``, from ``env.cfg.gait`` in :meth:`construct_algorithm`), so every condition
has the same style-reward ceiling (`legged_gait.algo.style_prior`); ``"clips"``: uniform over the dataset.

Per update: the parent's PPO mini-batch loop (clipped surrogate, clipped value loss, entropy, adaptive KL learning
rate, gradient clipping) with two additions in the same backward pass through the PPO optimizer: the estimator loss
MSE(v_hat, base_lin_vel) and optional per-sample weights (HRL masking); after each PPO mini-batch, one discriminator
step on an expert and a replay mini-batch with the discriminator's own optimizer.

Switched off, the additions leave rsl-rl's PPO: with ``framework="concurrent"`` (no HRL weights),
``estimator_loss_coef=0`` (no estimator term, so the estimator gets no gradient) and ``camp_cfg["style_reward_weight"]
= 0`` (no style reward), rollouts, returns and :meth:`update` give the parameters, optimizer state and learning rate
of :class:`rsl_rl.algorithms.PPO` from the same weights and seeds; the discriminator still trains, on its own
optimizer, and its random draws come after the mini-batch permutation (``tests/algo/test_rsl_rl_parity.py``).

Training frameworks (``framework``):

* ``"concurrent"`` (paper): all envs train everything, the common group through the gait encoder and the adaptive
  group through the gait generator (routing in :class:`~legged_gait.algo.models.GaitActor`).
* ``"hrl"`` (paper's ablation): for the first ``hrl_phase1_iterations`` updates only the common group's samples
  enter the losses (weights 1/0 per sample) and the gait generator is frozen; afterwards STMEnc, estimator, gait
  encoder, low-level network, sigma and the actor's normalizers are frozen and only the adaptive group's samples
  train the generator and the critic.

Multi-GPU (``multi_gpu_cfg`` from rsl-rl's runner, one process per GPU, ``torch.distributed`` initialized): as
rsl-rl's PPO, the PPO gradients of actor (estimator included) and critic are averaged over the ranks after every
backward pass (before gradient clipping) and the adaptive-KL learning rate uses the rank-averaged KL (rank 0 decides,
then broadcasts the rate); the discriminator's gradients are averaged the same way before each of its Adam steps (a
step pre-hook on its optimizer, so :meth:`DiscriminatorTrainer.step` is unchanged); :meth:`broadcast_parameters`
also sends rank 0's discriminator (weights and state normalizer) to all ranks. The normalizers (actor/critic input
normalizers and the discriminator's state normalizer, all rsl-rl ``EmpiricalNormalization``) stay identical on all
ranks because their ``update`` all-reduces the batch count, mean and variance whenever ``torch.distributed`` is
initialized: every rank adds the pooled statistics of all ranks' batches. Each rank's losses are means over its own
mini-batch, so the averaged gradient is that of the mean of the ranks' losses (equal shares of envs per rank).

Left-right symmetry (``algorithm.symmetry``, off by default): rsl-rl's mirror loss on every PPO mini-batch
(`legged_gait.algo.mirror_loss`); rsl-rl's symmetry data augmentation is not supported.

Not supported (raised at construction): recurrent models, RND, symmetry data augmentation.
"""

from __future__ import annotations

import sys
from typing import Any, cast

import torch
import torch.nn as nn
from rsl_rl.algorithms import PPO
from rsl_rl.storage import RolloutStorage
from rsl_rl.utils import reduce_gradients_in_buckets
from tensordict import TensorDict

from legged_gait.algo.batch_stats import weighted_mean, weighted_standardize
from legged_gait.algo.camp import (
    ConditionalDiscriminator,
    DiscriminatorLoss,
    DiscriminatorTrainer,
    MotionDataset,
    ReplayBuffer,
    Transitions,
    style_reward,
)
from legged_gait.algo.config import CAMPCfg
from legged_gait.algo.lr_schedule import AdaptiveKLRate
from legged_gait.algo.mirror_loss import MirrorLoss
from legged_gait.algo.models import GaitActor
from legged_gait.algo.optim import apply_impl, float_lr_groups, resolve_impl
from legged_gait.algo.style_prior import expert_dataset
from legged_gait.envs.mdp.gait import GaitCfg
from legged_gait.envs.spec import column_index
from legged_gait.utils.config import from_dict

OBS_CAMP_STATE = "camp_state"
OBS_CAMP_COND = "camp_cond"
OBS_GROUP = "group"
OBS_BASE_LIN_VEL = "base_lin_vel"
EXTRA_TERMINAL_STATE = "camp_terminal_state"
FRAMEWORKS = ("concurrent", "hrl")


def step_freq_index(groups: dict[str, Any] | None = None) -> int:
    """Column of the gait frequency f (0 = standing) in g^p (``camp_cond``) of the observation table ``groups``
    (the env's; None: the default table)."""
    from legged_gait.envs.mdp.observations import OBSERVATION_GROUPS

    return column_index(OBS_CAMP_COND, "f", OBSERVATION_GROUPS if groups is None else groups)


PPO_STATS = ("value", "surrogate", "entropy", "estimator", "mirror")  # "mirror": 0 unless the mirror loss is on
DISC_STATS = {  # DiscriminatorLoss field -> loss-dict key
    "total": "disc",
    "lsgan": "disc_lsgan",
    "grad_penalty": "disc_grad_penalty",
    "expert_score": "disc_expert",
    "policy_score": "disc_policy",
    "accuracy": "disc_accuracy",
    "expert_accuracy": "disc_accuracy_expert",
    "policy_accuracy": "disc_accuracy_policy",
}


class CAMPPPO(PPO):
    """PPO with CAMP style rewards, a discriminator update, the estimator loss and the HRL ablation."""

    actor: GaitActor

    def __init__(
        self,
        actor: GaitActor,
        critic: nn.Module,
        storage: RolloutStorage,
        *,
        camp_cfg: dict | None = None,
        estimator_loss_coef: float = 1.0,
        framework: str = "concurrent",
        hrl_phase1_iterations: int = 0,
        optimizer_impl: str = "auto",
        lr_schedule_on_device: bool = True,
        update_threads: int = 0,
        gait_cfg: GaitCfg | None = None,
        observation_groups: dict[str, Any] | None = None,
        **ppo_kwargs,
    ) -> None:
        """Build PPO (``ppo_kwargs`` go to :class:`rsl_rl.algorithms.PPO`) and the CAMP parts.

        Args:
            camp_cfg: Mapping of :class:`~legged_gait.algo.config.CAMPCfg` fields (strictly checked).
            estimator_loss_coef: Weight of MSE(v_hat, base_lin_vel) in the PPO loss; 0 leaves the term out (the
                loss is still logged as ``estimator``).
            framework: ``"concurrent"`` or ``"hrl"``.
            hrl_phase1_iterations: Updates in HRL phase 1 (ignored for ``"concurrent"``).
            optimizer_impl: Kernels of the PPO and discriminator optimizer steps (`legged_gait.algo.optim`):
                ``"auto"`` (fused Adam on CUDA; torch's default on the CPU, which is rsl-rl's), ``"fused"``,
                ``"foreach"``, ``"default"``. The maths is the same.
            lr_schedule_on_device: The adaptive-KL learning rate is computed on the device (float64, the same
                operations as rsl-rl's host code, so the same rates) and read by a fused optimizer from there: no
                host sync per mini-batch; ``learning_rate`` is refreshed once per update. False: rsl-rl's host
                comparison per mini-batch.
            update_threads: torch intra-op threads during :meth:`update` on a CPU device (0: torch's setting).
            gait_cfg: The env's gait sampling (:meth:`construct_algorithm` passes ``env.cfg.gait``): with
                ``camp_cfg["expert_weighting"] == "policy"`` the expert batches get its condition frequencies
                (`legged_gait.algo.style_prior`); None: the default config with the dataset's grid.
            observation_groups: The env's observation table (:meth:`construct_algorithm` passes
                ``env.observation_groups``, the run's): where g^p's frequency column is; None: the default table.
        """
        if not isinstance(actor, GaitActor):
            raise TypeError(f"CAMPPPO needs a GaitActor, got {type(actor).__name__}")
        if framework not in FRAMEWORKS:
            raise ValueError(f"framework {framework!r} is not allowed; choose one of {list(FRAMEWORKS)}")
        if ppo_kwargs.get("rnd_cfg"):
            raise NotImplementedError("CAMPPPO does not support rnd_cfg")
        symmetry_cfg = ppo_kwargs.pop("symmetry_cfg", None)  # the mirror loss only (MirrorLoss)
        if actor.is_recurrent or getattr(critic, "is_recurrent", False):
            raise NotImplementedError("CAMPPPO supports feed-forward models only")
        super().__init__(actor, cast(Any, critic), storage, **ppo_kwargs)
        self.optimizer_impl = resolve_impl(optimizer_impl, self.optimizer, self.device)
        apply_impl(self.optimizer, self.optimizer_impl)
        self.lr_schedule_on_device = lr_schedule_on_device
        self.update_threads = update_threads if torch.device(self.device).type == "cpu" else 0
        self._kl_rate = AdaptiveKLRate(self.optimizer, self.learning_rate, self.device)  # rsl-rl's rule, see there
        self._kl_rate.bind(self._lr_on_device)
        self.mirror = MirrorLoss(symmetry_cfg)
        # the gait frequency f in g^p (0 = standing), in the env's observation table
        self.step_freq_index = step_freq_index(observation_groups)
        if hasattr(critic, "bind_latent"):
            cast(Any, critic).bind_latent(actor.latent)  # the critic gets z_t as a function, not the actor's parameters

        self.framework = framework
        self.hrl_phase1_iterations = hrl_phase1_iterations
        self.estimator_loss_coef = estimator_loss_coef
        self.camp_cfg: CAMPCfg = from_dict(CAMPCfg, dict(camp_cfg or {}), prefix="algorithm.camp")
        cfg = self.camp_cfg
        self.motion_data: MotionDataset = expert_dataset(cfg, gait_cfg, self.device)
        """Expert transitions; with ``expert_weighting == "policy"`` drawn with the env's condition frequencies."""
        self.discriminator = ConditionalDiscriminator(
            state_dim=self.motion_data.state_dim,
            cond_dim=self.motion_data.cond_dim,
            hidden_dims=cfg.hidden_dims,
            activation=cfg.activation,
            state_normalization=cfg.state_normalization,
        ).to(self.device)
        self.disc_trainer = DiscriminatorTrainer(
            self.discriminator,
            learning_rate=cfg.learning_rate,
            weight_decay=cfg.weight_decay,
            logit_weight_decay=cfg.logit_weight_decay,
            grad_penalty_coef=cfg.grad_penalty_coef,
            optimizer_impl=optimizer_impl,
            grad_penalty_condition=cfg.grad_penalty_condition,
        )
        if self.is_multi_gpu:
            # average the discriminator's gradients over the ranks right before each of its optimizer steps
            self.disc_trainer.optimizer.register_step_pre_hook(lambda *_: self._reduce_discriminator_gradients())
        self.replay = ReplayBuffer(
            cfg.replay_buffer_size, self.motion_data.state_dim, self.motion_data.cond_dim, self.device
        )
        self.disc_batch_size = cfg.resolved_batch_size(
            storage.num_envs, storage.num_transitions_per_env, self.num_mini_batches
        )
        """Expert and policy samples per discriminator step (:meth:`CAMPCfg.resolved_batch_size`)."""
        if self.disc_batch_size != cfg.batch_size:
            print(
                f"[CAMPPPO] discriminator batch {self.disc_batch_size} (algorithm.camp.batch_size {cfg.batch_size} "
                f"scaled to one PPO mini-batch: {storage.num_envs} envs x {storage.num_transitions_per_env} steps / "
                f"{self.num_mini_batches} mini-batches; algorithm.camp.batch_scaling=fixed keeps {cfg.batch_size})",
                file=sys.stderr,
                flush=True,
            )
        self.style_reward_scale = cfg.style_reward_weight * cfg.dt
        self.learning_iteration = 0
        """Completed updates (drives the HRL phase; saved with the checkpoint)."""

        self._common_ids: torch.Tensor | None = None
        self._prev_state: torch.Tensor | None = None
        self._prev_cond: torch.Tensor | None = None
        self._style_reward_sum = torch.zeros((), device=self.device)
        self._style_reward_count = torch.zeros((), device=self.device)  # stepping transitions scored
        self._disc_has_data = False  # decided once per update (a host read of the replay's fill level)

    @staticmethod
    def construct_algorithm(obs: TensorDict, env: Any, cfg: dict, device: str) -> PPO:
        """rsl-rl's construction (the runner calls it), with the env's gait config (``env.cfg.gait``, a `GaitCfg`)
        passed as ``gait_cfg`` for the expert condition weighting and its observation table
        (``env.observation_groups``) as ``observation_groups``; an env without them gets None."""
        extra: dict[str, Any] = {}
        gait_cfg = getattr(getattr(env, "cfg", None), "gait", None)
        if isinstance(gait_cfg, GaitCfg):
            extra["gait_cfg"] = gait_cfg
        groups = getattr(env, "observation_groups", None)
        if isinstance(groups, dict):
            extra["observation_groups"] = groups
        algorithm = cfg["algorithm"]
        algorithm.update(extra)  # for this call only: not part of the saved train config
        try:
            return PPO.construct_algorithm(obs, env, cfg, device)
        finally:
            for key in extra:
                algorithm.pop(key, None)

    # ------------------------------------------------------------------ groups and phases
    @property
    def common_env_ids(self) -> torch.Tensor | None:
        """(n_common,) indices of the common-group envs (read once from the first observation)."""
        return self._common_ids

    @property
    def hrl_phase(self) -> int | None:
        """1 or 2 for ``framework == "hrl"`` (from the number of completed updates), else None."""
        if self.framework != "hrl":
            return None
        return 1 if self.learning_iteration < self.hrl_phase1_iterations else 2

    def _init_groups(self, obs: TensorDict) -> None:
        state_dim = obs[OBS_CAMP_STATE].shape[-1]
        if state_dim != self.motion_data.state_dim or obs[OBS_CAMP_COND].shape[-1] != self.motion_data.cond_dim:
            raise ValueError(
                f"env CAMP state/cond dims ({state_dim}, {obs[OBS_CAMP_COND].shape[-1]}) differ from the dataset's "
                f"({self.motion_data.state_dim}, {self.motion_data.cond_dim})"
            )
        self._common_ids = torch.nonzero(obs[OBS_GROUP].reshape(-1) < 0.5).squeeze(-1).to(self.device)

    @staticmethod
    def sample_weights(group: torch.Tensor, phase: int | None) -> torch.Tensor | None:
        """Loss weights from the (..., 1) group flags: None (all), phase 1 -> common rows, phase 2 -> adaptive."""
        if phase is None:
            return None
        flag = group.squeeze(-1)
        return (flag < 0.5).float() if phase == 1 else (flag > 0.5).float()

    def _apply_phase(self, phase: int | None) -> None:
        self.actor.set_trainable(skills=phase != 2, generator=phase != 1)

    # ------------------------------------------------------------------ rollout
    def act(self, obs: TensorDict) -> torch.Tensor:
        """PPO's act; also keeps s_t and g^p of the common envs for the style reward."""
        if self._common_ids is None:
            self._init_groups(obs)
        ids = self._common_ids
        self._prev_state = obs[OBS_CAMP_STATE][ids]  # index_select copies: safe if the env reuses buffers
        self._prev_cond = obs[OBS_CAMP_COND][ids]
        return super().act(obs)

    def process_env_step(
        self, obs: TensorDict, rewards: torch.Tensor, dones: torch.Tensor, extras: dict[str, torch.Tensor]
    ) -> None:
        """Add the style reward of the common envs, store their transitions, then PPO's bookkeeping."""
        ids = self._common_ids
        if ids is not None and ids.numel() > 0:
            done = dones.reshape(-1)[ids].bool().unsqueeze(-1)
            if EXTRA_TERMINAL_STATE not in extras:
                raise KeyError(f"env extras lack {EXTRA_TERMINAL_STATE!r} (the CAMP state before resets)")
            terminal = extras[EXTRA_TERMINAL_STATE].to(self.device)[ids]
            next_state = torch.where(done, terminal, obs[OBS_CAMP_STATE][ids])
            batch = Transitions(self._prev_state, next_state, self._prev_cond)  # type: ignore[arg-type]
            # standing (f = 0, our addition to the paper's gaits) has no clip in the CAMP dataset: no style prior,
            # and its transitions stay out of the replay (D would learn "standing = policy")
            stepping = self._prev_cond[:, self.step_freq_index] > 0  # type: ignore[index]
            r_style = style_reward(self.discriminator(*batch)) * stepping.to(rewards.dtype)
            bonus = torch.zeros_like(rewards.reshape(-1)).index_add_(0, ids, r_style * self.style_reward_scale)
            rewards = rewards + bonus.view_as(rewards)
            self.replay.insert(batch, valid=stepping)  # masked ring insert: no host sync
            self._style_reward_sum += r_style.sum()
            self._style_reward_count += stepping.sum()
        super().process_env_step(obs, rewards, dones, extras)

    # ------------------------------------------------------------------ update
    def update(self) -> dict[str, float]:
        """PPO epochs (+ estimator loss, HRL weights) with a discriminator step after every
        ``camp.disc_step_interval``-th mini-batch; on ``update_threads`` torch threads where set (CPU)."""
        if not self.update_threads:
            return self._update()
        previous = torch.get_num_threads()
        torch.set_num_threads(self.update_threads)
        try:
            return self._update()
        finally:
            torch.set_num_threads(previous)

    def _update(self) -> dict[str, float]:
        phase = self.hrl_phase
        self._apply_phase(phase)
        st = self.storage
        if phase is not None and not self.normalize_advantage_per_mini_batch:
            # compute_returns standardized over all samples; restandardize over the ones that train
            weights = self.sample_weights(st.observations[OBS_GROUP], phase)
            assert weights is not None  # a phase gives weights
            st.advantages = weighted_standardize(st.advantages, weights.unsqueeze(-1))

        self._disc_has_data = self._replay_has_data()  # once per update, not per mini-batch
        # loss statistics stay on the device: one transfer per update
        ppo_sum = torch.zeros(len(PPO_STATS), device=self.device)
        disc_sum = torch.zeros(len(DISC_STATS), device=self.device)
        num_disc_steps = 0
        interval = self.camp_cfg.disc_step_interval
        for i, batch in enumerate(st.mini_batch_generator(self.num_mini_batches, self.num_learning_epochs)):
            weights = self.sample_weights(cast(TensorDict, batch.observations)[OBS_GROUP], phase)
            ppo_sum += self._ppo_step(batch, weights)
            disc = self._discriminator_step() if (i + 1) % interval == 0 else None
            if disc is not None:
                num_disc_steps += 1
                disc_sum += torch.stack(list(disc))

        obs = st.observations.flatten(0, 1)
        if phase != 2:  # phase 2 keeps the frozen skills' input statistics
            actor_w = self.sample_weights(obs[OBS_GROUP], phase)
            self.actor.update_normalization(obs if actor_w is None else obs[actor_w > 0])
        self.critic.update_normalization(obs)

        num_updates = self.num_learning_epochs * self.num_mini_batches
        style = self._style_reward_sum / self._style_reward_count.clamp(min=1.0)
        host = torch.cat(
            [ppo_sum / num_updates, disc_sum / max(num_disc_steps, 1), style.reshape(1), self._style_reward_count[None]]
        )
        values = host.tolist()  # the one host sync of the update
        loss_dict = dict(zip(PPO_STATS, values[: len(PPO_STATS)]))
        if not self.mirror.on:
            del loss_dict["mirror"]
        if num_disc_steps:
            loss_dict.update(zip(DISC_STATS.values(), values[len(PPO_STATS) : len(PPO_STATS) + len(DISC_STATS)]))
        if values[-1] > 0:  # the mean style reward of the stepping transitions of this rollout
            loss_dict["style_reward"] = values[-2]
        self._style_reward_sum.zero_()
        self._style_reward_count.zero_()
        if phase is not None:
            loss_dict["hrl_phase"] = float(phase)

        st.clear()
        self.learning_iteration += 1
        return loss_dict

    def _ppo_step(self, mini_batch: RolloutStorage.Batch, weights: torch.Tensor | None) -> torch.Tensor:
        """One PPO gradient step on a mini-batch (parent's losses, optionally weighted) + the estimator loss;
        returns the detached losses in ``PPO_STATS`` order."""
        batch: Any = mini_batch  # rsl-rl's Batch declares every field optional; a PPO mini-batch has them all
        obs = batch.observations
        advantages = batch.advantages.squeeze(-1)
        if self.normalize_advantage_per_mini_batch:
            with torch.no_grad():
                advantages = weighted_standardize(advantages, weights)
        with torch.amp.autocast(
            device_type=torch.device(self.device).type, enabled=self.use_mixed_precision, dtype=torch.bfloat16
        ):
            self.actor(obs, stochastic_output=True)
            log_prob = self.actor.get_output_log_prob(batch.actions)
            values = self.critic(obs)
            entropy = self.actor.output_entropy
            velocity = self.actor.last_features.velocity  # type: ignore[union-attr]
            self._adapt_learning_rate(batch.old_distribution_params, self.actor.output_distribution_params, weights)

            ratio = torch.exp(log_prob - batch.old_actions_log_prob.squeeze(-1))
            surrogate = torch.max(
                -advantages * ratio, -advantages * torch.clamp(ratio, 1.0 - self.clip_param, 1.0 + self.clip_param)
            )
            value_err = (values - batch.returns).square()
            if self.use_clipped_value_loss:
                value_clipped = batch.values + (values - batch.values).clamp(-self.clip_param, self.clip_param)
                value_err = torch.max(value_err, (value_clipped - batch.returns).square())
            estimator_err = (velocity - obs[OBS_BASE_LIN_VEL]).square().mean(dim=-1)

            surrogate_loss = weighted_mean(surrogate, weights)
            value_loss = weighted_mean(value_err.squeeze(-1), weights)
            entropy_mean = weighted_mean(entropy, weights)
            estimator_loss = weighted_mean(estimator_err, weights)
            loss = surrogate_loss + self.value_loss_coef * value_loss - self.entropy_coef * entropy_mean
            if self.estimator_loss_coef != 0.0:
                # a coefficient of 0 turns the loss off: no term, so the estimator gets no gradient (None, as in
                # rsl-rl's PPO) rather than a zero one, which Adam would still count and AdamW would decay
                loss = loss + self.estimator_loss_coef * estimator_loss
            if self.mirror.on:  # left-right symmetry (after everything read from the actor's pass)
                mirror_loss = self.mirror(self.actor, obs, self.actor.output_mean, weights)
                loss = loss + self.mirror.coef * mirror_loss

        self.optimizer.zero_grad()
        loss.backward()
        if self.is_multi_gpu:
            self.reduce_parameters()  # average over the ranks, then clip (as rsl-rl's PPO)
        nn.utils.clip_grad_norm_(self.actor.parameters(), self.max_grad_norm)
        nn.utils.clip_grad_norm_(self.critic.parameters(), self.max_grad_norm)
        self.optimizer.step()
        mirror = mirror_loss if self.mirror.on else torch.zeros_like(value_loss)
        return torch.stack([value_loss, surrogate_loss, entropy_mean, estimator_loss, mirror]).detach()  # PPO_STATS

    @property
    def learning_rate(self) -> float:
        """The PPO learning rate (rsl-rl's attribute). With the device schedule it lives in a float64 device tensor
        and reading it is a host sync (the runner reads it once per iteration to log it); setting it sets both."""
        rate = self.__dict__.get("_kl_rate")
        return self.__dict__["_learning_rate"] if rate is None else rate.read(self._lr_on_device)

    @learning_rate.setter
    def learning_rate(self, value: float) -> None:
        self.__dict__["_learning_rate"] = float(value)
        rate = self.__dict__.get("_kl_rate")
        if rate is not None:
            rate.set(value, self._lr_on_device)

    @property
    def _lr_on_device(self) -> bool:
        return self.lr_schedule_on_device and self.desired_kl is not None and self.schedule == "adaptive"

    def _adapt_learning_rate(
        self, old_params: tuple[torch.Tensor, ...], new_params: tuple[torch.Tensor, ...], weights: torch.Tensor | None
    ) -> None:
        """rsl-rl's adaptive KL schedule (`legged_gait.algo.lr_schedule`), with the KL averaged over the weighted
        samples (and over the ranks)."""
        if self.desired_kl is None or self.schedule != "adaptive":
            return
        with torch.inference_mode():
            kl_mean = weighted_mean(self.actor.get_kl_divergence(old_params, new_params), weights)
            if self.is_multi_gpu:
                torch.distributed.all_reduce(kl_mean, op=torch.distributed.ReduceOp.SUM)
                kl_mean /= self.gpu_world_size
            world = self.gpu_world_size if self.is_multi_gpu else 1
            self._kl_rate.step(kl_mean, self.desired_kl, self._lr_on_device, self.gpu_global_rank, world)

    def _replay_has_data(self) -> bool:
        """Whether the replay holds a transition (on every rank: the discriminator step is collective)."""
        has_data = len(self.replay) > 0
        if self.is_multi_gpu:  # all ranks step or none does
            flag = torch.tensor(int(has_data), device=self.device)
            torch.distributed.all_reduce(flag, op=torch.distributed.ReduceOp.MIN)
            has_data = bool(flag.item())
        return has_data

    def _discriminator_step(self) -> DiscriminatorLoss | None:
        if not self._disc_has_data:
            return None
        batch_size = self.disc_batch_size
        policy = self.replay.sample(batch_size, check=False)  # non-empty: checked once per update
        return self.disc_trainer.step(self.motion_data.sample(batch_size), policy)

    # ------------------------------------------------------------------ multi-GPU
    def broadcast_parameters(self) -> None:
        """rsl-rl's broadcast of rank 0's actor and critic (weights and normalizers) + the discriminator's."""
        super().broadcast_parameters()
        for tensor in self.discriminator.state_dict().values():
            torch.distributed.broadcast(tensor, src=0)

    def _reduce_gradients(self, params: list[nn.Parameter]) -> None:
        """Average the gradients of ``params`` over the ranks (rsl-rl's bucketed all-reduce).

        A trainable parameter without a gradient on this rank takes part with a zero gradient, so that every rank
        reduces the same list of tensors (rsl-rl's helper skips ``grad is None``, which would pair up different
        tensors if the ranks disagreed); frozen parameters (``requires_grad`` False, e.g. in HRL phases) are skipped
        on all ranks alike.
        """
        params = [p for p in params if p.requires_grad]
        for p in params:
            if p.grad is None:
                p.grad = torch.zeros_like(p)
        reduce_gradients_in_buckets(params, self.gpu_world_size, self.grad_reduce_bucket_mb)

    def reduce_parameters(self) -> None:
        """Average the actor's (estimator included) and critic's gradients over the ranks."""
        self._reduce_gradients([*self.actor.parameters(), *self.critic.parameters()])

    def _reduce_discriminator_gradients(self) -> None:
        self._reduce_gradients(list(self.discriminator.parameters()))

    # ------------------------------------------------------------------ modes and checkpoints
    def train_mode(self) -> None:
        super().train_mode()
        self.discriminator.train()

    def eval_mode(self) -> None:
        super().eval_mode()
        self.discriminator.eval()

    def save(self) -> dict:
        """PPO's dict + discriminator (with its state normalizer), its optimizer and the update counter."""
        saved = super().save()
        float_lr_groups(saved["optimizer_state_dict"])  # a device learning rate is saved as the float rsl-rl saves
        saved["camp_state_dict"] = self.disc_trainer.state_dict()
        float_lr_groups(saved["camp_state_dict"]["optimizer"])
        saved["camp_ppo_iteration"] = self.learning_iteration
        return saved

    def load(self, loaded_dict: dict, load_cfg: dict | None, strict: bool) -> bool:
        """PPO's load + the CAMP state (``load_cfg["discriminator"]``; all of it when ``load_cfg`` is None)."""
        load_iteration = super().load(loaded_dict, load_cfg, strict)
        if load_cfg is None or load_cfg.get("optimizer"):  # the checkpoint's groups replaced ours
            apply_impl(self.optimizer, self.optimizer_impl)
            # as rsl-rl: the adaptive schedule goes on from `learning_rate`, not from the checkpoint's group rate
            self._kl_rate.bind(self._lr_on_device)
        if load_cfg is None or load_cfg.get("discriminator"):
            if "camp_state_dict" in loaded_dict:
                self.disc_trainer.load_state_dict(loaded_dict["camp_state_dict"], strict=strict)
            elif strict:
                raise KeyError("checkpoint has no 'camp_state_dict' (discriminator); pass strict=False to skip it")
        if load_iteration and "camp_ppo_iteration" in loaded_dict:
            self.learning_iteration = int(loaded_dict["camp_ppo_iteration"])
        return load_iteration
