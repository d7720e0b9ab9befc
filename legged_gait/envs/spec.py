"""The observation interface of the gait tasks: group name -> dimension, read from a term table (a run's own:
``tasks.Run.observation_groups`` / ``env.observation_groups``; the constants here are of the default table).

Light module (no simulator imports) shared by the env, the algorithm's model loading, the export and the tests.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict

from legged_gait.envs.mdp.observations import OBSERVATION_GROUPS, Group, column_index, group_dim

__all__ = [
    "HISTORY_LEN",
    "NUM_ACTIONS",
    "OBSERVATION_DIMS",
    "PROPRIO_DIM",
    "column_index",
    "observation_dims",
    "zero_observations",
]

#: group name -> width, derived from the observation term table (`legged_gait.envs.mdp.observations`).
OBSERVATION_DIMS: dict[str, int] = {name: group_dim(name) for name in OBSERVATION_GROUPS}
PROPRIO_DIM = OBSERVATION_DIMS["proprio"]
HISTORY_LEN = OBSERVATION_GROUPS["proprio_history"].length  # type: ignore[union-attr]
NUM_ACTIONS = 12


def observation_dims(groups: dict[str, Group] | None = None) -> dict[str, int]:
    """group name -> width of the observation table ``groups`` (None: the default table)."""
    if groups is None:
        return dict(OBSERVATION_DIMS)
    return {name: group_dim(name, groups) for name in groups}


def zero_observations(
    batch: int = 1, device: str | torch.device = "cpu", groups: dict[str, Group] | None = None
) -> TensorDict:
    """A TensorDict of zeros with every group of the observation table ``groups`` (None: the default table): builds
    models without an env (export, play)."""
    return TensorDict(
        {k: torch.zeros(batch, d, device=device) for k, d in observation_dims(groups).items()},
        batch_size=[batch],
        device=device,
    )
