"""`make_sim`: the batch simulator of a backend (the only place that chooses one)."""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import torch

from legged_gait.sim.base import SimBase, resolve_backend


def make_sim(
    mjm: mujoco.MjModel,
    num_envs: int,
    device: str | torch.device = "cuda:0",
    *,
    backend: str = "auto",
    decimation: int = 4,
    nconmax: int = 32,
    njmax: int = 160,
    randomized_fields: Sequence[str] = (),
    use_graph: bool = True,
    nthread: int | None = None,
    model_pool_bytes: int = 512 << 20,
) -> SimBase:
    """``num_envs`` copies of ``mjm`` on ``device``: `NativeBatchSim` (``backend="mujoco"``, CPU only) or the
    mujoco-warp `BatchSim` (``"warp"``); ``"auto"``: mujoco on the CPU, warp elsewhere. Each backend checks its
    arguments with the one `check_sim_args` (``ValueError`` naming the argument). ``nconmax``, ``njmax``,
    ``use_graph``: the Warp backend's (accepted and ignored by the native one); ``nthread``, ``model_pool_bytes``:
    the native backend's."""
    kind = resolve_backend(backend, device)
    if kind == "mujoco":
        from legged_gait.sim.native import NativeBatchSim

        return NativeBatchSim(
            mjm,
            num_envs,
            str(device),
            decimation=decimation,
            nconmax=nconmax,
            njmax=njmax,
            randomized_fields=randomized_fields,
            use_graph=use_graph,
            nthread=nthread,
            model_pool_bytes=model_pool_bytes,
        )
    from legged_gait.sim.batch_sim import BatchSim

    return BatchSim(
        mjm,
        num_envs,
        str(device),
        decimation=decimation,
        nconmax=nconmax,
        njmax=njmax,
        randomized_fields=randomized_fields,
        use_graph=use_graph,
    )
