"""Task registry (legged_gym style; mjlab's place for it: above the env and the learner). A task is an (env class,
env config, train config) triple; ``go1/`` registers the Go1 gait tasks.

    env = make_env("go1_gaits", num_envs=64, device="cpu", overrides=["terrain.num_rows=4"])
    env_cfg, train_cfg = task_configs("go1_gaits", overrides=["env.seed=3", "algorithm.camp.batch_size=512"])

Overrides are ``key=value`` strings; keys start with ``env.`` or name a train-config field (``runner.``,
``algorithm.``, ``actor.``, ``critic.``, ``seed``). Unknown tasks and keys raise ``ConfigError``. Both are config
boundaries: the resolved configs are checked once (``legged_gait.utils.config.check_config``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from legged_gait.utils.config import ConfigError, apply_overrides, check_config, ensure_checked


@dataclass(frozen=True)
class Task:
    name: str
    env_cls: Callable[..., Any]
    env_cfg: Callable[[], Any]  # factories: each call gives a fresh config
    train_cfg: Callable[[], Any]
    description: str = ""


_REGISTRY: dict[str, Task] = {}


def register(name: str, env_cls, env_cfg, train_cfg, description: str = "") -> None:
    if name in _REGISTRY:
        raise ValueError(f"task {name!r} is already registered")
    _REGISTRY[name] = Task(name, env_cls, env_cfg, train_cfg, description)


def list_tasks() -> list[str]:
    _load_builtin()
    return sorted(_REGISTRY)


def get_task(name: str) -> Task:
    _load_builtin()
    if name not in _REGISTRY:
        raise ConfigError(f"task: {name!r} is not registered; choose one of {sorted(_REGISTRY)}")
    return _REGISTRY[name]


def split_overrides(overrides: list[str] | None) -> tuple[list[str], list[str]]:
    """(env overrides without the ``env.`` prefix, train overrides)."""
    env, train = [], []
    for o in overrides or []:
        (env if o.startswith("env.") else train).append(o[4:] if o.startswith("env.") else o)
    return env, train


def task_configs(name: str, overrides: list[str] | None = None, num_envs: int | None = None, *, validate: bool = True):
    """Resolved (env_cfg, train_cfg) of a task: defaults, then ``num_envs``, then overrides; checked once
    (``validate=False``: only the overridden values; the caller changes them further and checks them once)."""
    task = get_task(name)
    env_cfg, train_cfg = task.env_cfg(), task.train_cfg()
    if num_envs is not None:
        env_cfg.num_envs = num_envs
    env_o, train_o = split_overrides(overrides)
    apply_overrides(env_cfg, env_o, validate=False)
    apply_overrides(train_cfg, train_o, validate=False)
    if validate:
        check_config(env_cfg)
        check_config(train_cfg)
    return env_cfg, train_cfg


def make_env(
    name: str,
    num_envs: int | None = None,
    device: str = "cuda:0",
    overrides: list[str] | None = None,
    env_cfg=None,
    **env_kwargs,
):
    """Build the env of task ``name`` (or of an explicit ``env_cfg``); ``overrides`` are env keys
    (with or without the ``env.`` prefix); ``env_kwargs`` go to the env class (e.g. ``terrain=``). The config is
    checked once here (an explicit ``env_cfg`` only if it was not checked with its current values)."""
    task = get_task(name)
    if env_cfg is None:
        env_cfg = task.env_cfg()
        if num_envs is not None:
            env_cfg.num_envs = num_envs
        env_o = [o[4:] if o.startswith("env.") else o for o in overrides or []]
        apply_overrides(env_cfg, env_o, validate=False)
        check_config(env_cfg)
    else:
        ensure_checked(env_cfg)
    return task.env_cls(env_cfg, device=device, **env_kwargs)


_loaded = False


def _load_builtin() -> None:
    global _loaded
    if not _loaded:
        _loaded = True
        import legged_gait.tasks.go1  # noqa: F401  (registers the Go1 tasks)
