"""The terrain curriculum's episodes: spawn origins, spawn points, commanded displacement, judging ended episodes.

`TerrainEpisodes` wraps the `TerrainCurriculum` (`envs/mdp/curriculum.py`, the rule on distances) with the episode
state it judges: where each episode started (``spawn_xy (N, 2)``, world xy [m]) and the commanded displacement so far
(``cmd_disp_w (N, 2)``: sum_t R(yaw_t) v_xy^cmd dt, the robot's own heading). `GaitEnv` calls `step` every policy
step, `end_episodes` on the worlds that reset (before their new origin is chosen), `origins` for the new spawn
origins and `start_episodes` with the new spawn points. The adaptive group spawns on its tile (level, column), the
common group on the flat area; without terrain (a plane) every origin is 0 and nothing is judged.

It owns its checkpoint state: ``state_dict()`` is the curriculum's (levels, columns, agile flags) plus the two episode
tensors (``GaitEnv.state_dict()["terrain_curriculum"]``). All updates are masked tensor code, in place, no host sync.
"""

from __future__ import annotations

import torch
from torch import Tensor

from legged_gait.envs.mdp.curriculum import TerrainCurriculum, TerrainCurriculumCfg, commanded_displacement
from legged_gait.envs.terrain import TERRAIN_TYPES, Terrain


class TerrainEpisodes:
    """The terrain curriculum of ``terrain`` (active: the worlds not in ``is_common (N,)``) and its episode state.

    Args:
        terrain: the env's terrain (tile and flat-area origins, column types).
        cfg: the curriculum's thresholds.
        is_common: (N,) bool, the common group (flat area; not judged).
        has_terrain: False for a plane: origins 0, nothing judged.
        tile_size: side of a tile [m] (the curriculum's default promotion distance).
    """

    #: Per-env episode tensors checkpointed with the curriculum's state.
    EPISODE_STATE = ("spawn_xy", "cmd_disp_w")

    def __init__(
        self,
        terrain: Terrain,
        cfg: TerrainCurriculumCfg,
        is_common: Tensor,
        has_terrain: bool,
        tile_size: float,
        device: torch.device,
    ):
        n = is_common.shape[0]
        self.num_envs, self.device, self.has_terrain = n, device, has_terrain
        self.curriculum = TerrainCurriculum(
            terrain.num_rows,
            terrain.num_cols,
            n,
            cfg,
            active=~is_common.cpu(),
            column_types=[TERRAIN_TYPES[int(t)] for t in terrain.col_types],  # one vocabulary (terrain/kinds.py)
            device=device,
            tile_size=tile_size,
        )
        self.tile_origins = torch.as_tensor(terrain.tile_origins, dtype=torch.float32, device=device)
        self.flat_origins = torch.as_tensor(terrain.flat_origins, dtype=torch.float32, device=device)
        self._flat_slot = torch.arange(n, device=device) % self.flat_origins.shape[0]
        self.spawn_xy = torch.zeros(n, 2, device=device)
        self.cmd_disp_w = torch.zeros(n, 2, device=device)

    def step(self, yaw: Tensor, command_xy_b: Tensor, dt: float) -> None:
        """Add this step's commanded displacement (``yaw (N,)`` [rad], base-frame ``command_xy_b (N, 2)`` [m/s])."""
        self.cmd_disp_w += commanded_displacement(yaw, command_xy_b, dt)

    def end_episodes(self, ended: Tensor, base_xy: Tensor, run_fraction: Tensor, whole: Tensor) -> None:
        """Judge the episodes in ``ended (N,)`` on the distance from their spawn point to ``base_xy (N, 2)`` and
        move their levels; ``run_fraction (N,)`` of the episode length they ran, ``whole (N,)`` bool: the episode
        started at step 0 (a fresh run's first, cut episodes are counted unjudged)."""
        if not self.has_terrain:
            return
        tc = self.curriculum
        dist = torch.linalg.norm(base_xy - self.spawn_xy, dim=-1)
        cmd_dist = torch.linalg.norm(self.cmd_disp_w, dim=-1)
        up, down, judged = tc.judge(dist, cmd_dist, run_fraction)
        up, down, judged = up & whole, down & whole, judged & whole
        tc.record(ended, up, down, judged)
        tc.update(up & ended, down & ended)

    def origins(self, is_common: Tensor) -> Tensor:
        """(N, 3) spawn origin of every world at the current levels: its tile (adaptive) or a flat-area slot."""
        if not self.has_terrain:
            return torch.zeros(self.num_envs, 3, device=self.device)
        tile = self.tile_origins[self.curriculum.levels, self.curriculum.types]
        return torch.where(is_common.unsqueeze(-1), self.flat_origins[self._flat_slot], tile)

    def start_episodes(self, mask: Tensor, spawn_xy: Tensor) -> None:
        """The worlds in ``mask (N,)`` start an episode at ``spawn_xy (N, 2)``."""
        self.spawn_xy.copy_(torch.where(mask.unsqueeze(-1), spawn_xy, self.spawn_xy))
        self.cmd_disp_w.masked_fill_(mask.unsqueeze(-1), 0.0)

    def state_dict(self) -> dict[str, Tensor]:
        """The curriculum's state and the episode tensors (``EPISODE_STATE``)."""
        return {**self.curriculum.state_dict(), **{k: getattr(self, k).clone() for k in self.EPISODE_STATE}}

    def load_state_dict(self, state: dict[str, Tensor]) -> None:
        """Restore; a state of another env count re-initialises the per-env tensors (``TensorState``), and its
        episodes start afresh. A state without the episode tensors (older checkpoints) keeps them as they are."""
        self.curriculum.load_state_dict(state, per_env="reinit")
        for name in self.EPISODE_STATE:
            cur = getattr(self, name)
            if name in state and state[name].shape == cur.shape:
                cur.copy_(state[name].to(self.device))
