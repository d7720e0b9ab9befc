"""The task lookup and config resolution of `legged_gait.tasks` (re-exported there; see its docstring).

Apart from ``tasks/__init__.py`` so that `legged_gait.tasks.run` imports it without importing the package's
``__init__`` (no import circle: the package re-exports ``Run`` from ``tasks/run.py``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from legged_gait.tasks.registry import _REGISTRY, Task
from legged_gait.utils.config import ConfigError, apply_overrides, check_config, ensure_checked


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
    env: list[str] = []
    train: list[str] = []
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
    resolve_condition_grid(env_cfg, train_cfg)
    if validate:
        check_config(env_cfg)
        check_config(train_cfg)
    return env_cfg, train_cfg


def _dataset_grid(train_cfg: Any) -> tuple[str, dict[str, list[tuple[float, float]]]] | None:
    """(description, condition grid) of the CAMP dataset of ``train_cfg``; None where the file is missing or not
    readable (train preflight names that: ``check_camp_dataset_file``)."""
    from legged_gait.motion.dataset import read_condition_grid

    camp = train_cfg.algorithm.camp
    path = camp.resolved_dataset_path()
    if not Path(path).is_file():
        return None
    try:
        grid = read_condition_grid(path, camp.dataset_subset)
    except Exception:  # noqa: BLE001 - an unreadable file: preflight's dataset check reports it
        return None
    return f"{path} ({camp.dataset_subset} clips)", grid


def resolve_condition_grid(env_cfg: Any, train_cfg: Any) -> None:
    """Fill an unset (None) ``env_cfg.gait.condition_grid`` with the (phi_stance, f) conditions of the CAMP dataset
    ``train_cfg`` trains with (``algorithm.camp.dataset_path`` / ``dataset_subset``); the env then commands only
    conditions the discriminator has clips of. Left as it is with ``condition_sampling="uniform"``, an explicit
    grid, or a dataset that cannot be read (train preflight reports the file)."""
    gait = env_cfg.gait
    if gait.condition_sampling != "grid" or gait.condition_grid is not None:
        return
    found = _dataset_grid(train_cfg)
    if found is not None:
        gait.condition_grid = found[1]


def check_condition_grid_matches(env_cfg: Any, train_cfg: Any) -> None:
    """``ConfigError`` (one line) if the env commands a gait condition (phi_stance, f) that the CAMP dataset of
    ``train_cfg`` has no clip of (e.g. a resumed run's ``env.yaml`` grid with another dataset), or a gait the
    dataset lacks."""
    from legged_gait.envs.mdp.gait import resolved_condition_grid

    if env_cfg.gait.condition_sampling != "grid":
        return
    found = _dataset_grid(train_cfg)
    if found is None:
        return
    what, have = found
    for gait, pairs in resolved_condition_grid(env_cfg.gait).items():
        known = {(round(float(s), 4), round(float(f), 4)) for s, f in have.get(gait, [])}
        missing = [tuple(p) for p in pairs if (round(float(p[0]), 4), round(float(p[1]), 4)) not in known]
        if missing:
            raise ConfigError(
                f"env.gait.condition_grid.{gait}: (phi_stance, f) {missing[0]} is not a condition of the CAMP dataset "
                f"{what}, which has {sorted(known)}; leave env.gait.condition_grid unset (null) to take the dataset's"
            )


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
    if task.observation_groups is not None and "observation_groups" not in env_kwargs:
        env_kwargs["observation_groups"] = task.observation_groups()
    return task.env_cls(env_cfg, device=device, **env_kwargs)


_loaded = False


def _load_builtin() -> None:
    global _loaded
    if not _loaded:
        _loaded = True
        import legged_gait.tasks.go1  # noqa: F401  (registers the Go1 tasks)
