"""Training configuration (``TrainCfg``): defaults are the paper's values, the rest are legged_gym/rsl-rl defaults.

``TrainCfg().to_rsl_rl_dict()`` is the ``train_cfg`` dict that :class:`rsl_rl.runners.OnPolicyRunner` (and
:class:`legged_gait.algo.runner.GaitRunner`) expect::

    cfg = from_dict(TrainCfg, yaml.safe_load(text))          # strict keys, Literal checks, validate()
    apply_overrides(cfg, ["algorithm.framework=hrl", "algorithm.camp.learning_rate=5e-4"])
    runner = GaitRunner(env, cfg.to_rsl_rl_dict(), log_dir, device)

Every dataclass has ``validate()``, raising :class:`~legged_gait.utils.config.ConfigError` that names the field and
what is allowed; ``legged_gait.utils.config.update`` calls it after every change.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, get_args

from legged_gait.robots.go1 import CAMP_DATASET, POLICY_DT, REPO_ROOT, resource_path
from legged_gait.utils.config import ConfigError, to_dict

ACTOR_OBS_GROUPS = ["proprio_history", "command", "gait", "proprio", "group"]
"""Observation groups the actor reads (see docs/architecture.md)."""

CRITIC_OBS_GROUPS = ["command", "proprio", "privileged", "height_scan"]
"""Observation groups the critic reads; it also receives z_t from the actor."""

DEFAULT_CAMP_DATASET = CAMP_DATASET.relative_to(REPO_ROOT).as_posix()
"""``resources/robots/go1/camp_dataset.npz``; relative paths are resolved against the repository root."""

Activation = Literal["elu", "selu", "relu", "crelu", "lrelu", "tanh", "sigmoid", "softplus", "gelu", "swish", "mish"]
ACTIVATIONS = get_args(Activation)


def _require(ok: bool, path: str, value: Any, allowed: str) -> None:
    if not ok:
        raise ConfigError(f"{path}: {value!r} is not allowed; {allowed}")


def _check_dims(path: str, dims: list[int]) -> None:
    _require(
        len(dims) > 0 and all(isinstance(d, int) and d > 0 for d in dims),
        path,
        dims,
        "expected a non-empty list of positive integers",
    )


def _check_literal(path: str, value: Any, allowed: tuple[Any, ...]) -> None:
    _require(value in allowed, path, value, f"choose one of {list(allowed)}")


@dataclass
class RunnerCfg:
    """Keys of the rsl-rl runner dict (plus ``save_on_interrupt`` read by GaitRunner)."""

    num_steps_per_env: int = 24
    max_iterations: int = 50000  # the paper gives 32 h wall-clock only; this is a budget, not a paper value
    save_interval: int = 500
    experiment_name: str = "go1_gaits"
    run_name: str = ""
    logger: Literal["tensorboard"] = "tensorboard"  # W&B/Neptune need extra keys; not wired up
    check_for_nan: bool = True
    save_on_interrupt: bool = True
    obs_groups: dict[str, list[str]] = field(
        default_factory=lambda: {"actor": list(ACTOR_OBS_GROUPS), "critic": list(CRITIC_OBS_GROUPS)}
    )

    def validate(self, prefix: str = "runner") -> None:
        _require(self.num_steps_per_env >= 1, f"{prefix}.num_steps_per_env", self.num_steps_per_env, "must be >= 1")
        _require(self.max_iterations >= 1, f"{prefix}.max_iterations", self.max_iterations, "must be >= 1")
        _require(self.save_interval >= 1, f"{prefix}.save_interval", self.save_interval, "must be >= 1")
        _check_literal(f"{prefix}.logger", self.logger, ("tensorboard",))
        for key in ("actor", "critic"):
            groups = self.obs_groups.get(key)
            _require(
                isinstance(groups, list) and len(groups) > 0,
                f"{prefix}.obs_groups.{key}",
                groups,
                "expected a non-empty list of observation group names",
            )
        missing = [g for g in ACTOR_OBS_GROUPS if g not in self.obs_groups["actor"]]
        _require(
            not missing, f"{prefix}.obs_groups.actor", self.obs_groups["actor"], f"must contain {ACTOR_OBS_GROUPS}"
        )


@dataclass
class CAMPCfg:
    """Conditional discriminator, its data and the style reward (paper Sec. II-D)."""

    dataset_path: str = DEFAULT_CAMP_DATASET
    # clips of the dataset the discriminator trains on: "all", or "paper" = the paper's ten table clips (ablation)
    dataset_subset: Literal["all", "paper"] = "all"
    hidden_dims: list[int] = field(default_factory=lambda: [1024, 512])  # paper table (D_theta)
    activation: Activation = "relu"  # paper silent for D; ReLU as in AMP (Peng et al. 2021, Escontrela et al. 2022)
    learning_rate: float = 1e-4
    weight_decay: float = 1e-3  # L2 on the hidden layers (AMP_for_hardware)
    logit_weight_decay: float = 1e-1  # L2 on the output layer (AMP_for_hardware)
    grad_penalty_coef: float = 10.0  # alpha^gp (paper)
    style_reward_weight: float = 0.5  # paper reward table; 0: no style reward (the discriminator still trains)
    dt: float = POLICY_DT  # rewards are scaled by the env dt; the dataset fps must be 1/dt
    replay_buffer_size: int = 1_000_000
    batch_size: int = 4096  # expert and policy samples per discriminator step (one step per PPO mini-batch)
    state_normalization: bool = True

    def validate(self, prefix: str = "algorithm.camp") -> None:
        _require(len(self.dataset_path) > 0, f"{prefix}.dataset_path", self.dataset_path, "expected a path to an npz")
        _check_literal(f"{prefix}.dataset_subset", self.dataset_subset, ("all", "paper"))
        _check_dims(f"{prefix}.hidden_dims", self.hidden_dims)
        _check_literal(f"{prefix}.activation", self.activation, ACTIVATIONS)
        _require(self.learning_rate > 0, f"{prefix}.learning_rate", self.learning_rate, "must be > 0")
        _require(self.weight_decay >= 0, f"{prefix}.weight_decay", self.weight_decay, "must be >= 0")
        _require(self.logit_weight_decay >= 0, f"{prefix}.logit_weight_decay", self.logit_weight_decay, "must be >= 0")
        _require(self.grad_penalty_coef >= 0, f"{prefix}.grad_penalty_coef", self.grad_penalty_coef, "must be >= 0")
        _require(
            self.style_reward_weight >= 0, f"{prefix}.style_reward_weight", self.style_reward_weight, "must be >= 0"
        )
        _require(self.dt > 0, f"{prefix}.dt", self.dt, "must be > 0 (seconds per policy step)")
        _require(self.batch_size >= 1, f"{prefix}.batch_size", self.batch_size, "must be >= 1")
        _require(
            self.replay_buffer_size >= self.batch_size,
            f"{prefix}.replay_buffer_size",
            self.replay_buffer_size,
            f"must be >= batch_size ({self.batch_size})",
        )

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
class AlgorithmCfg:
    """PPO (legged_gym/rsl-rl defaults), CAMP, estimator loss and the training framework."""

    class_name: str = "legged_gait.algo.camp_ppo:CAMPPPO"
    num_learning_epochs: int = 5
    num_mini_batches: int = 4
    clip_param: float = 0.2
    gamma: float = 0.99
    lam: float = 0.95
    value_loss_coef: float = 1.0
    entropy_coef: float = 0.01
    learning_rate: float = 1e-3
    max_grad_norm: float = 1.0
    use_clipped_value_loss: bool = True
    schedule: Literal["adaptive", "fixed"] = "adaptive"
    desired_kl: float = 0.01
    normalize_advantage_per_mini_batch: bool = False
    optimizer: Literal["adam", "adamw", "sgd", "rmsprop"] = "adam"
    estimator_loss_coef: float = 1.0  # 0: no estimator loss (no gradient to the estimator, logged only)
    framework: Literal["concurrent", "hrl"] = "concurrent"
    hrl_phase1_iterations: int = 25000
    camp: CAMPCfg = field(default_factory=CAMPCfg)

    def validate(self, prefix: str = "algorithm") -> None:
        _require(
            self.num_learning_epochs >= 1, f"{prefix}.num_learning_epochs", self.num_learning_epochs, "must be >= 1"
        )
        _require(self.num_mini_batches >= 1, f"{prefix}.num_mini_batches", self.num_mini_batches, "must be >= 1")
        _require(self.clip_param > 0, f"{prefix}.clip_param", self.clip_param, "must be > 0")
        _require(0 < self.gamma <= 1, f"{prefix}.gamma", self.gamma, "must be in (0, 1]")
        _require(0 <= self.lam <= 1, f"{prefix}.lam", self.lam, "must be in [0, 1]")
        _require(self.value_loss_coef >= 0, f"{prefix}.value_loss_coef", self.value_loss_coef, "must be >= 0")
        _require(self.entropy_coef >= 0, f"{prefix}.entropy_coef", self.entropy_coef, "must be >= 0")
        _require(self.learning_rate > 0, f"{prefix}.learning_rate", self.learning_rate, "must be > 0")
        _require(self.max_grad_norm > 0, f"{prefix}.max_grad_norm", self.max_grad_norm, "must be > 0")
        _check_literal(f"{prefix}.schedule", self.schedule, ("adaptive", "fixed"))
        _require(self.desired_kl > 0, f"{prefix}.desired_kl", self.desired_kl, "must be > 0")
        _check_literal(f"{prefix}.optimizer", self.optimizer, ("adam", "adamw", "sgd", "rmsprop"))
        _require(
            self.estimator_loss_coef >= 0, f"{prefix}.estimator_loss_coef", self.estimator_loss_coef, "must be >= 0"
        )
        _check_literal(f"{prefix}.framework", self.framework, ("concurrent", "hrl"))
        _require(
            self.hrl_phase1_iterations >= 0,
            f"{prefix}.hrl_phase1_iterations",
            self.hrl_phase1_iterations,
            "must be >= 0",
        )
        self.camp.validate(f"{prefix}.camp")

    def to_rsl_rl_dict(self) -> dict[str, Any]:
        d = to_dict(self)
        d["camp_cfg"] = d.pop("camp")
        return d


@dataclass
class ActorCfg:
    """GaitActor: the five MLP parts of the paper's network table (hidden sizes = the table)."""

    class_name: str = "legged_gait.algo.models:GaitActor"
    stm_hidden_dims: list[int] = field(default_factory=lambda: [256, 128])
    history_latent_dim: int = 32  # h_t
    estimator_hidden_dims: list[int] = field(default_factory=lambda: [64, 32])
    velocity_dim: int = 3  # v_hat_t
    gait_encoder_hidden_dims: list[int] = field(default_factory=lambda: [64, 32])
    gait_generator_hidden_dims: list[int] = field(default_factory=lambda: [128, 64])
    latent_dim: int = 16  # z_t
    low_level_hidden_dims: list[int] = field(default_factory=lambda: [256, 128, 64])
    activation: Activation = "elu"
    obs_normalization: bool = True
    detach_velocity_estimate: bool = True  # v_hat trained only by the supervised loss (Ji et al. 2022)
    # in action units; x action scale (0.6 / 1.2 / 1.4 rad) = 0.12 / 0.24 / 0.28 rad of PD-target noise, close to
    # legged_gym's 1.0 x 0.25 rad (1.0 here would be as wide as the whole reachable range)
    init_noise_std: float = 0.2
    std_type: Literal["scalar", "log"] = "scalar"

    def validate(self, prefix: str = "actor") -> None:
        for name in (
            "stm_hidden_dims",
            "estimator_hidden_dims",
            "gait_encoder_hidden_dims",
            "gait_generator_hidden_dims",
            "low_level_hidden_dims",
        ):
            _check_dims(f"{prefix}.{name}", getattr(self, name))
        for name in ("history_latent_dim", "velocity_dim", "latent_dim"):
            _require(getattr(self, name) >= 1, f"{prefix}.{name}", getattr(self, name), "must be >= 1")
        _check_literal(f"{prefix}.activation", self.activation, ACTIVATIONS)
        _require(self.init_noise_std > 0, f"{prefix}.init_noise_std", self.init_noise_std, "must be > 0")
        _check_literal(f"{prefix}.std_type", self.std_type, ("scalar", "log"))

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

    class_name: str = "legged_gait.algo.models:GaitCritic"
    hidden_dims: list[int] = field(default_factory=lambda: [512, 256, 128])
    activation: Activation = "elu"
    obs_normalization: bool = True

    def validate(self, prefix: str = "critic") -> None:
        _check_dims(f"{prefix}.hidden_dims", self.hidden_dims)
        _check_literal(f"{prefix}.activation", self.activation, ACTIVATIONS)


@dataclass
class TrainCfg:
    """Everything the runner needs; ``to_rsl_rl_dict()`` gives the rsl-rl train_cfg dict."""

    seed: int = 1
    runner: RunnerCfg = field(default_factory=RunnerCfg)
    algorithm: AlgorithmCfg = field(default_factory=AlgorithmCfg)
    actor: ActorCfg = field(default_factory=ActorCfg)
    critic: CriticCfg = field(default_factory=CriticCfg)

    def validate(self) -> None:
        self.runner.validate("runner")
        self.algorithm.validate("algorithm")
        self.actor.validate("actor")
        self.critic.validate("critic")
        if self.algorithm.framework == "hrl":
            _require(
                0 < self.algorithm.hrl_phase1_iterations < self.runner.max_iterations,
                "algorithm.hrl_phase1_iterations",
                self.algorithm.hrl_phase1_iterations,
                f"with framework 'hrl' it must be in [1, runner.max_iterations - 1 = {self.runner.max_iterations - 1}]",
            )

    def to_rsl_rl_dict(self) -> dict[str, Any]:
        """The dict OnPolicyRunner expects (runner keys at top level, then algorithm/actor/critic)."""
        self.validate()
        d: dict[str, Any] = {"seed": self.seed, **to_dict(self.runner)}
        d["algorithm"] = self.algorithm.to_rsl_rl_dict()
        d["actor"] = self.actor.to_rsl_rl_dict()
        critic = to_dict(self.critic)
        critic["latent_dim"] = self.actor.latent_dim  # z_t comes from the actor
        d["critic"] = critic
        return d
