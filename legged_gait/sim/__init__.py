"""Batch simulator with zero-copy torch views: mujoco-warp (CUDA, CPU) or native MuJoCo (CPU thread pool).

``make_sim(mjm, num_envs, device, backend=...)`` builds one; both backends have the `SimBase` interface.
"""

from legged_gait.sim.base import BACKENDS, RANDOMIZABLE_FIELDS, SimBase, check_sim_args, resolve_backend
from legged_gait.sim.batch_sim import BatchSim
from legged_gait.sim.factory import make_sim
from legged_gait.sim.native import NativeBatchSim

__all__ = [
    "BACKENDS",
    "BatchSim",
    "NativeBatchSim",
    "RANDOMIZABLE_FIELDS",
    "SimBase",
    "check_sim_args",
    "make_sim",
    "resolve_backend",
]
