"""The observation interface of the gait tasks: group name -> dimension, read from the one term table.

Light module (no simulator imports) shared by the env, the algorithm's model loading, the export and the tests.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict

from legged_gait.envs.mdp.observations import OBSERVATION_GROUPS, column_index, group_dim

__all__ = ["HISTORY_LEN", "NUM_ACTIONS", "OBSERVATION_DIMS", "PROPRIO_DIM", "column_index", "zero_observations"]

#: group name -> width, derived from the observation term table (`legged_gait.envs.mdp.observations`).
OBSERVATION_DIMS: dict[str, int] = {name: group_dim(name) for name in OBSERVATION_GROUPS}
PROPRIO_DIM = OBSERVATION_DIMS["proprio"]
HISTORY_LEN = OBSERVATION_GROUPS["proprio_history"].length  # type: ignore[union-attr]
NUM_ACTIONS = 12


def zero_observations(batch: int = 1, device: str | torch.device = "cpu") -> TensorDict:
    """A TensorDict of zeros with every observation group: builds models without an env (export, play)."""
    return TensorDict(
        {k: torch.zeros(batch, d, device=device) for k, d in OBSERVATION_DIMS.items()},
        batch_size=[batch],
        device=device,
    )
