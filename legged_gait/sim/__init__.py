"""mujoco-warp batch simulator with zero-copy torch views."""

from legged_gait.sim.batch_sim import RANDOMIZABLE_FIELDS, BatchSim

__all__ = ["BatchSim", "RANDOMIZABLE_FIELDS"]
