"""The observation interface of the gait tasks (see docs/architecture.md): group name -> dimension.

Light module (no simulator imports) shared by the env, the algorithm's model loading and the tests.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict

PROPRIO_DIM = 42
HISTORY_LEN = 5

OBSERVATION_DIMS: dict[str, int] = {
    "proprio": PROPRIO_DIM,
    "proprio_history": HISTORY_LEN * PROPRIO_DIM,
    "command": 3,
    "gait": 8,
    "privileged": 21,
    "height_scan": 187,
    "group": 1,
    "camp_state": 30,
    "camp_cond": 5,
    "base_lin_vel": 3,
}
NUM_ACTIONS = 12


def zero_observations(batch: int = 1, device: str | torch.device = "cpu") -> TensorDict:
    """A TensorDict of zeros with every observation group: builds models without an env (export, play)."""
    return TensorDict(
        {k: torch.zeros(batch, d, device=device) for k, d in OBSERVATION_DIMS.items()},
        batch_size=[batch],
        device=device,
    )
