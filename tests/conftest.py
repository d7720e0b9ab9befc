"""Shared test setup: everything runs on the CPU (Warp's CPU device), few worlds, short horizons."""

import os

os.environ.setdefault("MUJOCO_GL", "osmesa")
