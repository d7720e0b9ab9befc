"""Training configuration (``TrainCfg``): defaults are the paper's values, the rest are legged_gym/rsl-rl defaults.

``TrainCfg().to_rsl_rl_dict()`` is the ``train_cfg`` dict that :class:`rsl_rl.runners.OnPolicyRunner` (and
:class:`legged_gait.algo.runner.GaitRunner`) expect::

    cfg = from_dict(TrainCfg, yaml.safe_load(text))          # strict keys, Literal choices, bounds, validate()
    apply_overrides(cfg, ["algorithm.framework=hrl", "algorithm.camp.learning_rate=5e-4"])
    runner = GaitRunner(env, cfg.to_rsl_rl_dict(), log_dir, device)

Field bounds are declared on the fields (``Annotated[int, Ge(1)]``, see :mod:`legged_gait.utils.config`); the few
cross-field checks are ``validate()`` methods. ``check_config`` runs both, raising
:class:`~legged_gait.utils.config.ConfigError` that names the field and what is allowed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal, get_args

from legged_gait.robots.go1 import CAMP_DATASET, POLICY_DT, REPO_ROOT, resource_path
from legged_gait.utils.config import ConfigError, Ge, Gt, Le, NonEmpty, ensure_checked, to_dict

ACTOR_OBS_GROUPS = ["proprio_history", "command", "gait", "proprio", "group"]
"""Observation groups the actor reads (see docs/architecture.md)."""

CRITIC_OBS_GROUPS = ["command", "proprio", "privileged", "height_scan"]
"""Observation groups the critic reads; it also receives z_t from the actor."""

DEFAULT_CAMP_DATASET = CAMP_DATASET.relative_to(REPO_ROOT).as_posix()
"""``resources/robots/go1/camp_dataset.npz``; relative paths are resolved against the repository root."""

Activation = Literal["elu", "selu", "relu", "crelu", "lrelu", "tanh", "sigmoid", "softplus", "gelu", "swish", "mish"]
ACTIVATIONS = get_args(Activation)

OptimizerImpl = Literal["auto", "fused", "foreach", "default"]
"""Kernels of an optimizer step (``legged_gait.algo.optim``): ``auto`` = fused on CUDA, torch's default on CPUs."""

HiddenDims = Annotated[list[int], NonEmpty(), Gt(0)]
"""Hidden layer sizes of an MLP: a non-empty list of positive integers."""

ExpertWeighting = Literal["policy", "clips"]
"""How expert CAMP samples are drawn (``legged_gait.algo.style_prior``): with the policy's condition frequencies or
uniformly over the dataset's transitions."""


@dataclass
class RunnerCfg:
    """Keys of the rsl-rl runner dict (plus ``save_on_interrupt`` and ``log_format`` read by GaitRunner)."""

    num_steps_per_env: Annotated[int, Ge(1)] = 24  # env steps per env and PPO iteration (rollout length)
    max_iterations: Annotated[int, Ge(1)] = 50000  # the paper gives 32 h wall-clock only; a budget, not a paper value
    save_interval: Annotated[int, Ge(1)] = 500  # iterations between checkpoints model_<it>.pt (and the last)
    experiment_name: str = "go1_gaits"  # rsl-rl's name of the experiment (train.py names runs by task)
    run_name: str = ""  # suffix of the run directory <date_time>_<run_name> (train.py --run_name)
    logger: Literal["tensorboard"] = "tensorboard"  # W&B/Neptune need extra keys; not wired up
    check_for_nan: bool = True  # stop on NaN observations or rewards (rsl-rl's check)
    save_on_interrupt: bool = True  # Ctrl-C / SIGTERM / an error save interrupted_model_<it>.pt
    # console log per iteration: "compact" (one line) or "full" (rsl-rl's block); legged_gait.algo.train_log
    log_format: Literal["compact", "full"] = "compact"
    # observation groups each network reads (rsl-rl's obs_groups; the actor needs its five)
    obs_groups: dict[str, Annotated[list[str], NonEmpty()]] = field(
        default_factory=lambda: {"actor": list(ACTOR_OBS_GROUPS), "critic": list(CRITIC_OBS_GROUPS)}
    )

    def validate(self) -> None:
        """Cross-field checks: ``obs_groups`` has the actor's and the critic's groups."""
        for key in ("actor", "critic"):
            if key not in self.obs_groups:
                raise ConfigError(f"obs_groups.{key}: missing; expected a non-empty list of observation group names")
        if any(g not in self.obs_groups["actor"] for g in ACTOR_OBS_GROUPS):
            raise ConfigError(
                f"obs_groups.actor: {self.obs_groups['actor']!r} is not allowed; must contain {ACTOR_OBS_GROUPS}"
            )


@dataclass
class CAMPCfg:
    """Conditional discriminator, its data and the style reward (paper Sec. II-D)."""

    dataset_path: Annotated[str, NonEmpty()] = DEFAULT_CAMP_DATASET  # an npz
    # clips of the dataset the discriminator trains on: "all", or "paper" = the paper's ten table clips (ablation)
    dataset_subset: Literal["all", "paper"] = "all"
    hidden_dims: HiddenDims = field(default_factory=lambda: [1024, 512])  # paper table (D_theta)
    activation: Activation = "relu"  # paper silent for D; ReLU as in AMP (Peng et al. 2021, Escontrela et al. 2022)
    learning_rate: Annotated[float, Gt(0)] = 1e-4  # the discriminator's Adam
    weight_decay: Annotated[float, Ge(0)] = 1e-3  # L2 on the hidden layers (AMP_for_hardware)
    logit_weight_decay: Annotated[float, Ge(0)] = 1e-1  # L2 on the output layer (AMP_for_hardware)
    grad_penalty_coef: Annotated[float, Ge(0)] = 10.0  # alpha^gp (paper)
    # the penalty's gradient includes d D / d g^p (issue 29, item 2); off by default: with it D goes flat in g^p and
    # scores another gait's expert motion under this gait's condition almost as the expert (docs/training.md
    # "Fair style prior"); false: the normalized states only
    grad_penalty_condition: bool = False
    # expert batches' condition shares P_E(c): "policy" = the common group's P_A(c) of the env's gait sampling, so the
    # best style reward is the same (0.75) under every condition (issue 29, docs/training.md "Fair style prior");
    # "clips" = uniform over the dataset's transitions (the clip counts; the behaviour before)
    expert_weighting: ExpertWeighting = "policy"
    style_reward_weight: Annotated[float, Ge(0)] = 0.5  # paper reward table; 0: no style reward (D still trains)
    dt: Annotated[float, Gt(0)] = POLICY_DT  # s; rewards are scaled by the env dt; the dataset fps must be 1/dt
    replay_buffer_size: Annotated[int, Ge(1)] = 1_000_000  # policy transitions kept for the discriminator
    # expert and policy samples per discriminator step (one step per PPO mini-batch): the paper's 4096 at most; with
    # batch_scaling "mini_batch" no more than a PPO mini-batch holds (num_envs x num_steps_per_env / num_mini_batches:
    # 24576 at the paper's 4096 envs, so 4096 stays; 96 at 16 CPU envs, where 4096 made D take 8 of 8.3 s per
    # iteration); "fixed": always batch_size (see resolved_batch_size)
    batch_size: Annotated[int, Ge(1)] = 4096
    batch_scaling: Literal["mini_batch", "fixed"] = "mini_batch"  # see batch_size
    state_normalization: bool = True  # running mean / std normalization of D's input states
    # a discriminator step after every k-th PPO mini-batch (1: after each, the paper's AMP-style schedule; 2 halves
    # D's share of the learning phase, for the CPU)
    disc_step_interval: Annotated[int, Ge(1)] = 1

    def validate(self) -> None:
        """Cross-field check: the replay buffer holds a batch."""
        if self.replay_buffer_size < self.batch_size:
            raise ConfigError(
                f"replay_buffer_size: {self.replay_buffer_size!r} is not allowed; must be >= batch_size "
                f"({self.batch_size})"
            )

    def resolved_batch_size(self, num_envs: int, num_steps_per_env: int, num_mini_batches: int) -> int:
        """Samples per discriminator step: ``batch_size``, but with ``batch_scaling == "mini_batch"`` at most the
        transitions of one PPO mini-batch, ``num_envs * num_steps_per_env // num_mini_batches`` (per process), at
        least 1. The paper's 4096 is kept wherever a mini-batch holds that many (the paper's 4096 envs x 24 steps / 4
        mini-batches = 24576)."""
        if self.batch_scaling == "fixed":
            return self.batch_size
        return max(1, min(self.batch_size, (num_envs * num_steps_per_env) // max(num_mini_batches, 1)))

    def resolved_dataset_path(self) -> str:
        """Absolute dataset path. A relative path is taken from the repository root; the shipped default
        (``resources/...``) resolves through `go1.resource_path`, so it is found in a plain install too."""
        p = Path(self.dataset_path)
        if p.is_absolute():
            return str(p)
        if p.parts and p.parts[0] == "resources":
            shipped = resource_path(*p.parts[1:])
            if shipped.exists():
                return str(shipped)
        return str(REPO_ROOT / p)


@dataclass
class SymmetryCfg:
    """Left-right symmetry of the actor (issue 21, item 11; docs/training.md "Left-right symmetry"): off by default.

    The MDP is mirror symmetric (tests/envs/test_mirror.py), but PPO need not find a symmetric gait: both shipped
    policies keep the rear-right foot down longest. ``mirror_loss_coef > 0`` adds Mittal et al.'s (ICRA 2024) mirror
    loss ``coef * MSE(mu(M_o o), M_a mu(o))`` to the PPO loss (mu the actor's mean action, the target detached) on
    every mini-batch; ``data_augmentation_func`` gives ``M_o``, ``M_a`` with rsl-rl's symmetry signature.
    """

    mirror_loss_coef: Annotated[float, Ge(0)] = 0.0  # 0: off (no extra forward pass)
    # share of each PPO mini-batch the mirror loss is taken on (its first rows: mini-batches are shuffled, so a
    # random subset); 1: all of it. The extra actor pass is ~1/3 of a CPU learning phase; 0.25 cuts it to ~1/12
    mirror_loss_fraction: Annotated[float, Gt(0), Le(1)] = 1.0
    # "module:function" giving the mirror maps M_o, M_a (rsl-rl's symmetry signature)
    data_augmentation_func: Annotated[str, NonEmpty()] = "legged_gait.envs.mirror:augment_mirror"

    def to_rsl_rl_dict(self) -> dict[str, Any] | None:
        """rsl-rl's ``symmetry_cfg`` (mirror loss only), or None when off."""
        if self.mirror_loss_coef == 0.0:
            return None
        return {
            "data_augmentation_func": self.data_augmentation_func,
            "use_data_augmentation": False,
            "use_mirror_loss": True,
            "mirror_loss_coeff": self.mirror_loss_coef,
            "mirror_loss_fraction": self.mirror_loss_fraction,
        }


@dataclass
class AlgorithmCfg:
    """PPO (legged_gym/rsl-rl defaults), CAMP, estimator loss and the training framework."""

    class_name: str = "legged_gait.algo.camp_ppo:CAMPPPO"  # the algorithm class, "module:Class"
    num_learning_epochs: Annotated[int, Ge(1)] = 5  # passes over the rollout per iteration
    num_mini_batches: Annotated[int, Ge(1)] = 4  # mini-batches per pass
    clip_param: Annotated[float, Gt(0)] = 0.2  # PPO ratio clip epsilon
    gamma: Annotated[float, Gt(0), Le(1)] = 0.99  # discount
    lam: Annotated[float, Ge(0), Le(1)] = 0.95  # GAE lambda
    value_loss_coef: Annotated[float, Ge(0)] = 1.0  # weight of the value loss
    entropy_coef: Annotated[float, Ge(0)] = 0.01  # weight of the entropy bonus
    learning_rate: Annotated[float, Gt(0)] = 1e-3  # Adam, start value of the adaptive schedule
    max_grad_norm: Annotated[float, Gt(0)] = 1.0  # gradient-norm clip
    use_clipped_value_loss: bool = True  # PPO's clipped value loss
    schedule: Literal["adaptive", "fixed"] = "adaptive"  # "adaptive": the learning rate follows desired_kl
    desired_kl: Annotated[float, Gt(0)] = 0.01  # KL target of the adaptive schedule
    normalize_advantage_per_mini_batch: bool = False  # False: over the whole rollout
    optimizer: Literal["adam", "adamw", "sgd", "rmsprop"] = "adam"  # PPO's optimizer
    estimator_loss_coef: Annotated[float, Ge(0)] = 1.0  # 0: no estimator loss (no gradient, logged only)
    framework: Literal["concurrent", "hrl"] = "concurrent"  # the paper's concurrent training, or the HRL ablation
    hrl_phase1_iterations: Annotated[int, Ge(0)] = 25000  # HRL: iterations of phase 1 (the common gaits alone)
    # speed only (the maths is the same): kernels of the PPO and discriminator optimizer steps, and the adaptive-KL
    # learning rate kept on the device (no host sync per mini-batch; the same rates as rsl-rl's host code)
    optimizer_impl: OptimizerImpl = "auto"
    lr_schedule_on_device: bool = True  # see optimizer_impl
    # torch intra-op threads while update() runs on a CPU device (0: leave torch's setting). The learning phase is
    # large matrix products, which scale over cores; the rollout's small ops do not (tools/cpu_*.sh run it on one
    # thread with OMP_NUM_THREADS=1 and the update on 2). Ignored on CUDA.
    update_threads: Annotated[int, Ge(0)] = 0
    camp: CAMPCfg = field(default_factory=CAMPCfg)
    symmetry: SymmetryCfg = field(default_factory=SymmetryCfg)

    def to_rsl_rl_dict(self) -> dict[str, Any]:
        d = to_dict(self)
        d["camp_cfg"] = d.pop("camp")
        d.pop("symmetry")
        d["symmetry_cfg"] = self.symmetry.to_rsl_rl_dict()
        return d


@dataclass
class ActorCfg:
    """GaitActor: the five MLP parts of the paper's network table (hidden sizes = the table)."""

    class_name: str = "legged_gait.algo.models:GaitActor"  # the actor class, "module:Class"
    stm_hidden_dims: HiddenDims = field(default_factory=lambda: [256, 128])  # short-term memory encoder (STMEnc)
    history_latent_dim: Annotated[int, Ge(1)] = 32  # h_t
    estimator_hidden_dims: HiddenDims = field(default_factory=lambda: [64, 32])  # base-velocity estimator
    velocity_dim: Annotated[int, Ge(1)] = 3  # v_hat_t
    gait_encoder_hidden_dims: HiddenDims = field(default_factory=lambda: [64, 32])  # g_t -> z_t
    gait_generator_hidden_dims: HiddenDims = field(default_factory=lambda: [128, 64])  # state -> z_t (adaptive)
    latent_dim: Annotated[int, Ge(1)] = 16  # z_t
    low_level_hidden_dims: HiddenDims = field(default_factory=lambda: [256, 128, 64])  # (h_t, v_hat, z_t, ...) -> a
    activation: Activation = "elu"  # of every MLP of the actor
    obs_normalization: bool = True  # running mean / std normalization of the inputs
    detach_velocity_estimate: bool = True  # v_hat trained only by the supervised loss (Ji et al. 2022)
    # in action units; x action scale (0.6 / 1.2 / 1.4 rad) = 0.12 / 0.24 / 0.28 rad of PD-target noise, close to
    # legged_gym's 1.0 x 0.25 rad (1.0 here would be as wide as the whole reachable range)
    init_noise_std: Annotated[float, Gt(0)] = 0.2
    std_type: Literal["scalar", "log"] = "scalar"  # the action std parameter: as is, or its log

    def to_rsl_rl_dict(self) -> dict[str, Any]:
        d = to_dict(self)
        init_std, std_type = d.pop("init_noise_std"), d.pop("std_type")
        d["distribution_cfg"] = {
            "class_name": "rsl_rl.modules:GaussianDistribution",
            "init_std": init_std,
            "std_type": std_type,
        }
        return d


@dataclass
class CriticCfg:
    """GaitCritic: MLP [512, 256, 128] on command, proprio, privileged, height scan and the actor's z_t."""

    class_name: str = "legged_gait.algo.models:GaitCritic"  # the critic class, "module:Class"
    hidden_dims: HiddenDims = field(default_factory=lambda: [512, 256, 128])  # paper table
    activation: Activation = "elu"  # of every layer
    obs_normalization: bool = True  # running mean / std normalization of the inputs


@dataclass
class TrainCfg:
    """Everything the runner needs; ``to_rsl_rl_dict()`` gives the rsl-rl train_cfg dict."""

    seed: Annotated[int, Ge(0), Le(2**32 - 1)] = 1  # torch, numpy and random (numpy's range)
    runner: RunnerCfg = field(default_factory=RunnerCfg)
    algorithm: AlgorithmCfg = field(default_factory=AlgorithmCfg)
    actor: ActorCfg = field(default_factory=ActorCfg)
    critic: CriticCfg = field(default_factory=CriticCfg)

    def validate(self) -> None:
        """Cross-field check: HRL's phase 1 ends before the last iteration."""
        phase1, last = self.algorithm.hrl_phase1_iterations, self.runner.max_iterations - 1
        if self.algorithm.framework == "hrl" and not 0 < phase1 <= last:
            raise ConfigError(
                f"algorithm.hrl_phase1_iterations: {phase1!r} is not allowed; with framework 'hrl' it must be in "
                f"[1, runner.max_iterations - 1 = {last}]"
            )

    def to_rsl_rl_dict(self) -> dict[str, Any]:
        """The dict OnPolicyRunner expects (runner keys at top level, then algorithm/actor/critic)."""
        ensure_checked(self)
        d: dict[str, Any] = {"seed": self.seed, **to_dict(self.runner)}
        d["algorithm"] = self.algorithm.to_rsl_rl_dict()
        d["actor"] = self.actor.to_rsl_rl_dict()
        critic = to_dict(self.critic)
        critic["latent_dim"] = self.actor.latent_dim  # z_t comes from the actor
        d["critic"] = critic
        return d
