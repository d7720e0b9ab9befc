"""`make_sim`: the batch simulator of a backend (the only place that chooses one)."""

from __future__ import annotations

from typing import Any

import mujoco
import torch

from legged_gait.sim.base import SimArgs, SimBase, resolve_backend


def make_sim(
    mjm: mujoco.MjModel, num_envs: int, device: str | torch.device = "cuda:0", *, backend: str = "auto", **options: Any
) -> SimBase:
    """``num_envs`` copies of ``mjm`` on ``device``: `NativeBatchSim` (``backend="mujoco"``, CPU only) or the
    mujoco-warp `BatchSim` (``"warp"``); ``"auto"``: mujoco on the CPU, warp elsewhere. ``options``: the fields of
    `SimArgs` (``decimation``, ``nconmax``, ``njmax``, ``randomized_fields``, ``use_graph``, ``nthread``,
    ``model_pool_bytes``; ``TypeError`` for another name), built once and passed to the backend, which reads the
    ones it uses and checks them with the one `check_sim_args` (``ValueError`` naming the argument)."""
    args = SimArgs(**options)
    if resolve_backend(backend, device) == "mujoco":
        from legged_gait.sim.native import NativeBatchSim

        return NativeBatchSim(mjm, num_envs, str(device), args)
    from legged_gait.sim.batch_sim import BatchSim

    return BatchSim(mjm, num_envs, str(device), args)
