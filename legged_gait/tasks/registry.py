"""The task registry's store: a task is an (env class, env config, train config) triple (`legged_gait.tasks`).

Kept apart from ``tasks/__init__.py`` so that a task package (``tasks/go1``) registers itself without importing the
module that loads it (no import circle).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Task:
    name: str
    env_cls: Callable[..., Any]
    env_cfg: Callable[[], Any]  # factories: each call gives a fresh config
    train_cfg: Callable[[], Any]
    description: str = ""
    # the task's observation table (`envs.mdp.observations.Group` per name); None: the env's default
    # (``OBSERVATION_GROUPS``). A factory, like the configs.
    observation_groups: Callable[[], dict[str, Any]] | None = None


#: The task of a tool given neither ``--task`` nor a checkpoint that recorded one.
DEFAULT_TASK = "go1_gaits"

_REGISTRY: dict[str, Task] = {}


def register(
    name: str,
    env_cls: Callable[..., Any],
    env_cfg: Callable[[], Any],
    train_cfg: Callable[[], Any],
    description: str = "",
    observation_groups: Callable[[], dict[str, Any]] | None = None,
) -> None:
    """Register a task (an env class, config factories, optionally its own observation table)."""
    if name in _REGISTRY:
        raise ValueError(f"task {name!r} is already registered")
    _REGISTRY[name] = Task(name, env_cls, env_cfg, train_cfg, description, observation_groups)


def unregister(name: str) -> None:
    """Remove a task registered with :func:`register` (a notebook's or a test's own task)."""
    if _REGISTRY.pop(name, None) is None:
        raise ValueError(f"task {name!r} is not registered; registered: {sorted(_REGISTRY)}")
