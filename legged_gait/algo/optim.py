"""Optimizer implementations (torch's for-loop, foreach and fused kernels) chosen per device, kept across loads.

The learning maths is torch's Adam/AdamW/SGD/RMSprop either way; the implementations differ in how many kernels a
step launches: the for-loop one ~9 per parameter tensor, foreach ~10 for all of them, fused 2 (Adam/AdamW). On a GPU
the update is launch-bound at this project's network sizes, so fused is the default there (``"auto"``); on the CPU
``"auto"`` keeps torch's default (the for-loop kernels: rsl-rl's PPO bit for bit, ``tests/algo/test_rsl_rl_parity.py``).

``Optimizer.load_state_dict`` replaces every hyperparameter of a group by the checkpoint's (``fused`` and
``foreach`` included) and keeps the saved ``step`` counters where the checkpoint's implementation had them, so
:func:`apply_impl` is called again after each load.
"""

from __future__ import annotations

from typing import get_args

import torch

from legged_gait.algo.config import OptimizerImpl

OPTIMIZER_IMPLS: tuple[str, ...] = get_args(OptimizerImpl)
FUSED_OPTIMIZERS = (torch.optim.Adam, torch.optim.AdamW)


def resolve_impl(impl: str, optimizer: torch.optim.Optimizer, device: str | torch.device) -> str:
    """``"fused"`` / ``"foreach"`` / ``"default"`` for ``impl`` on ``device`` (``"auto"``: fused for Adam/AdamW on
    CUDA, else torch's default; ``"fused"`` where the optimizer has no fused kernel: foreach)."""
    if impl not in OPTIMIZER_IMPLS:
        raise ValueError(f"optimizer_impl {impl!r} is not allowed; choose one of {list(OPTIMIZER_IMPLS)}")
    fusable = isinstance(optimizer, FUSED_OPTIMIZERS)
    if impl == "auto":
        return "fused" if fusable and torch.device(device).type == "cuda" else "default"
    if impl == "fused" and not fusable:
        return "foreach"
    return impl


def apply_impl(optimizer: torch.optim.Optimizer, impl: str) -> None:
    """Set every group of ``optimizer`` to the resolved ``impl`` (``"fused"``, ``"foreach"``, ``"default"``) and put
    existing ``step`` counters where that implementation keeps them (fused: float32 on the parameter's device; the
    others: on the CPU)."""
    for group in optimizer.param_groups:
        if "fused" in group:
            group["fused"] = True if impl == "fused" else None
        group["foreach"] = True if impl == "foreach" else None
        if impl == "fused":
            group["capturable"] = False
        for p in group["params"]:
            state = optimizer.state.get(p)
            if not state or not torch.is_tensor(state.get("step")):
                continue
            if impl == "fused":
                state["step"] = state["step"].to(device=p.device, dtype=torch.float32)
            elif not group.get("capturable", False):
                state["step"] = state["step"].to(device="cpu", dtype=torch.float32)


def lr_accepts_tensor(optimizer: torch.optim.Optimizer) -> bool:
    """Whether a step reads a tensor learning rate on the device (fused kernels) rather than as a host float."""
    return all(group.get("fused") or group.get("capturable") for group in optimizer.param_groups)


def float_lr_groups(state: dict) -> dict:
    """An optimizer state dict with tensor learning rates as floats (checkpoints look like rsl-rl's)."""
    for group in state.get("param_groups", []):
        if torch.is_tensor(group.get("lr")):
            group["lr"] = float(group["lr"])
    return state
