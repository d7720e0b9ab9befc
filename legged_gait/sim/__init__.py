"""Batch simulator with zero-copy torch views: mujoco-warp (CUDA, CPU) or native MuJoCo (CPU thread pool)."""

from legged_gait.sim.batch_sim import RANDOMIZABLE_FIELDS, BatchSim
from legged_gait.sim.native import BACKENDS, NativeBatchSim, resolve_backend

__all__ = ["BACKENDS", "BatchSim", "NativeBatchSim", "RANDOMIZABLE_FIELDS", "resolve_backend"]
