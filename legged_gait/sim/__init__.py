"""Batch simulator with zero-copy torch views: mujoco-warp (CUDA, CPU) or native MuJoCo (CPU thread pool).

``make_sim(mjm, num_envs, device, backend=...)`` builds one; both backends have the `SimBase` interface.
Importing this package imports neither backend: `BatchSim` (warp, mujoco-warp) and `NativeBatchSim` load on first
use (`make_sim` imports the one it builds; the names here resolve lazily, ``__getattr__``).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from legged_gait.sim.base import BACKENDS, RANDOMIZABLE_FIELDS, SimArgs, SimBase, check_sim_args, resolve_backend
from legged_gait.sim.factory import make_sim

if TYPE_CHECKING:
    from legged_gait.sim.batch_sim import BatchSim
    from legged_gait.sim.native import NativeBatchSim

#: the backend classes, imported on first access
_LAZY = {"BatchSim": "legged_gait.sim.batch_sim", "NativeBatchSim": "legged_gait.sim.native"}

__all__ = [
    "BACKENDS",
    "BatchSim",
    "NativeBatchSim",
    "RANDOMIZABLE_FIELDS",
    "SimArgs",
    "SimBase",
    "check_sim_args",
    "make_sim",
    "resolve_backend",
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
