"""How much CPU memory a run of ``num_envs`` envs needs, checked by every tool before anything is built.

A run of 10 M envs used to end in a ``MemoryError`` traceback after 18 s (train.py), a play or calibration replay of
1e8 worlds in numpy's ``_ArrayMemoryError``. :func:`check_memory` refuses such a size with one line naming
``--num_envs`` and the largest size that fits, before the simulator or any output exists.

Per env: the rollout storage of training (exact, from the configs: every observation group, actions, mean, std,
rewards, values, returns, advantages, log-probs and dones of ``num_steps_per_env`` steps; float32) plus the env and
simulator state, measured: the resident memory of a built go1_gaits_flat env (native MuJoCo backend) grows by 199 kB
per env from 64 to 1024 envs, of which 44 kB is its per-world model copy (counted apart, as the pool is capped).
Fixed: the CAMP replay buffer of training (``(replay_buffer_size + 1) x (2 x state + cond)`` float32) and the pool of
model copies (44 kB a copy on a plane, ~1.4 MB with the terrain's height field, at most 512 MiB;
`legged_gait.sim.native`). Tools that do not train (play, calibrate, evaluate) pass no train config: no rollout
storage, no replay buffer.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from legged_gait.utils.cli import CLIError

ENV_STATE_BYTES_PER_ENV = 155_000
MODEL_COPY_BYTES = {"plane": 44_000, "terrain": 1_400_000}
MODEL_POOL_BYTES = 512 << 20


def memory_estimate(env_cfg: Any, train_cfg: Any | None = None, num_envs: int | None = None) -> dict[str, float]:
    """Bytes a CPU run of ``num_envs`` (default ``env_cfg.num_envs``) envs needs (see the module docstring):
    ``storage`` (rollout storage per env, 0 without ``train_cfg``), ``env_state``, ``per_env``, ``fixed`` and
    ``total``."""
    from legged_gait.envs.spec import NUM_ACTIONS, OBSERVATION_DIMS

    n = int(env_cfg.num_envs if num_envs is None else num_envs)
    storage, replay = 0, 0
    if train_cfg is not None:
        steps = train_cfg.runner.num_steps_per_env
        per_step = 4 * (sum(OBSERVATION_DIMS.values()) + 3 * NUM_ACTIONS + 5) + 1
        storage = steps * per_step
        camp = OBSERVATION_DIMS["camp_state"] * 2 + OBSERVATION_DIMS["camp_cond"]
        replay = 4 * (train_cfg.algorithm.camp.replay_buffer_size + 1) * camp
    copy = MODEL_COPY_BYTES["plane" if env_cfg.terrain.mesh_type == "plane" else "terrain"]
    pool = min(n * copy, MODEL_POOL_BYTES)
    per_env = storage + ENV_STATE_BYTES_PER_ENV
    fixed = replay + pool
    return {
        "storage": storage,
        "env_state": ENV_STATE_BYTES_PER_ENV,
        "per_env": per_env,
        "fixed": fixed,
        "total": n * per_env + fixed,
    }


def available_memory() -> int | None:
    """Bytes this process may still allocate: ``MemAvailable`` of /proc/meminfo, lowered by a cgroup limit."""
    avail = None
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                avail = int(line.split()[1]) * 1024
    except (OSError, ValueError):
        pass
    if avail is None:
        try:
            avail = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (ValueError, OSError, AttributeError):
            return None
    try:  # cgroup v2: the container's limit minus what it uses
        limit = Path("/sys/fs/cgroup/memory.max").read_text().strip()
        if limit.isdigit():
            used = int(Path("/sys/fs/cgroup/memory.current").read_text().strip())
            avail = min(avail, int(limit) - used)
    except (OSError, ValueError):
        pass
    return avail


def _gib(n: float) -> str:
    return f"{n / 2**40:.1f} TiB" if n >= 2**40 else f"{n / 2**30:.1f} GiB"


def check_memory(
    env_cfg: Any,
    train_cfg: Any | None,
    device: str,
    available: int | None = None,
    flag: str = "--num_envs",
    num_envs: int | None = None,
) -> dict[str, float]:
    """Refuse (:class:`CLIError`, one line naming ``flag``) a CPU run whose :func:`memory_estimate` exceeds the
    available memory; returns the estimate. A CUDA device is not checked here (the env lives in GPU memory)."""
    n = int(env_cfg.num_envs if num_envs is None else num_envs)
    est = memory_estimate(env_cfg, train_cfg, n)
    available = available_memory() if available is None else available
    if str(device) != "cpu" or available is None or est["total"] <= available:
        return est
    fits = max(int((available - est["fixed"]) // est["per_env"]), 0)
    storage = f"rollout storage {est['storage'] / 1e3:.0f} kB, " if train_cfg is not None else ""
    fixed = "the CAMP replay and model copies" if train_cfg is not None else "model copies"
    raise CLIError(
        f"{flag} {n}: needs about {_gib(est['total'])} of memory on the CPU "
        f"({est['per_env'] / 1e3:.0f} kB per env: {storage}env and simulator "
        f"~{est['env_state'] / 1e3:.0f} kB; plus {_gib(est['fixed'])} for {fixed}), "
        f"{_gib(available)} available; use {flag} {fits} or fewer"
    )
