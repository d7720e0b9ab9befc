"""Terrain curriculum of the adaptive group (paper, Sec. "Training Curriculum"; legged_gym's game-inspired one).

The terrain is a grid of ``num_rows`` difficulty levels x ``num_cols`` columns; column j has the type
``column_types[j]`` (default: the paper's five types repeated, ``TERRAIN_TYPES[j % 5]``). At the start the
active envs (the adaptive group) are spread equally over the columns, all at level 0 (or uniformly up to
``max_init_level``). After an episode an env moves up a level if it tracked its command well, down if it
tracked it badly, and stays otherwise (``judge``). An env that passes the hardest level goes to a random
level (legged_gym), except on rough flats: there it stays on the roughest row and its ``agile`` flag is
set, which switches its command sampling to the grid-adaptive curriculum (``commands.AGILE_CID``). The flag
is sticky and agile envs keep their level (our choice; the paper does not say what happens next).

Per-env tensors (N = all envs): ``levels (N,)`` long row, ``types (N,)`` long column, ``agile (N,)`` bool,
``active (N,)`` bool. The env maps (levels, types) to its terrain origins. No host syncs in ``update``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Annotated

import torch
from torch import Tensor

from legged_gait.utils.config import ConfigError, Ge, Le, ensure_checked
from legged_gait.utils.state import TensorState

TERRAIN_TYPES: tuple[str, ...] = ("rough_flat", "slope", "wave", "stairs", "steps")


@dataclass
class TerrainCurriculumCfg:
    """When an adaptive env moves up or down a level (paper: up after tracking commands well, "otherwise reset
    to easier terrains").

    ``judge`` (distance = how far the robot got from the episode's spawn point; commanded distance = the length of
    the commanded displacement sum_t R(yaw_t) v_xy^cmd dt, i.e. where the commands would have taken it with its own
    heading, not the commanded path length: a robot that follows turning commands well ends up much closer to its
    spawn than the path length): an episode whose commanded distance is below ``min_command_distance`` says
    nothing about the terrain and keeps the level. Otherwise up when the episode-mean unweighted lin tracking
    reward >= ``up_lin_track`` and the distance walked >= ``up_distance_frac`` x the commanded distance; down when
    it walked less than
    ``down_distance_frac`` x the commanded distance or tracked below ``down_lin_track`` (time-outs included:
    a robot that stood still for 20 s on a terrain it should cross is demoted); else stay.
    """

    enabled: bool = True
    max_init_level: Annotated[int, Ge(0)] = 0  # paper: all start at the lowest difficulty
    up_lin_track: Annotated[float, Ge(0), Le(1)] = 0.35  # mean |e| ~ 0.16 m/s under exp(-|e| / 0.15) (CommandCfg)
    up_distance_frac: Annotated[float, Ge(0)] = 0.8
    down_lin_track: Annotated[float, Ge(0), Le(1)] = 0.1  # mean |e| ~ 0.35 m/s
    down_distance_frac: Annotated[float, Ge(0)] = 0.5
    # m; legged_gym promotes after half its 8 m tile, we need 2 m commanded
    min_command_distance: Annotated[float, Ge(0)] = 2.0
    agile_switch: bool = True  # rough-flat envs past the roughest level switch to agile commands

    def validate(self) -> None:
        """Cross-field checks: the down thresholds lie below the up ones."""
        if self.down_lin_track > self.up_lin_track:
            raise ConfigError(f"down_lin_track: {self.down_lin_track} must be <= up_lin_track {self.up_lin_track}")
        if self.down_distance_frac > self.up_distance_frac:
            raise ConfigError(
                f"down_distance_frac: {self.down_distance_frac} must be <= up_distance_frac {self.up_distance_frac}"
            )


def commanded_displacement(yaw: Tensor, command_xy_b: Tensor, dt: float) -> Tensor:
    """(N, 2) world-frame displacement over one step of ``dt`` [s] that the base-frame command ``command_xy_b (N, 2)``
    [m/s] asks of a robot heading ``yaw (N,)`` [rad]; summed over an episode it is the commanded displacement
    `TerrainCurriculum.judge` compares the walked distance with."""
    c, s = torch.cos(yaw), torch.sin(yaw)
    vx, vy = command_xy_b.unbind(-1)
    return torch.stack([c * vx - s * vy, s * vx + c * vy], dim=-1) * dt


def _spread(active: Tensor, num_cols: int) -> Tensor:
    """(N,) long column per env: the active envs in order get columns 0..num_cols-1 in equal blocks."""
    rank = torch.cumsum(active.long(), dim=0) - 1
    n_active = active.long().sum().clamp(min=1)
    cols = torch.div(rank.clamp(min=0) * num_cols, n_active, rounding_mode="floor")
    return torch.where(active, cols, torch.zeros_like(cols))


class TerrainCurriculum(TensorState):
    """Per-env terrain level/column with legged_gym's up/down rule and the agile switch on rough flats.

    Args:
        num_rows: difficulty levels (rows of the terrain grid).
        num_cols: columns of the terrain grid.
        num_envs: N.
        cfg: thresholds (``TerrainCurriculumCfg``).
        active: (N,) bool, envs that use the curriculum (the adaptive group); None = all.
        column_types: type name per column (``TERRAIN_TYPES`` entries); default ``TERRAIN_TYPES[j % 5]``.
    """

    _STATE = ("levels", "types", "agile", "active")

    def __init__(
        self,
        num_rows: int,
        num_cols: int,
        num_envs: int,
        cfg: TerrainCurriculumCfg | None = None,
        active: Tensor | None = None,
        column_types: Sequence[str] | None = None,
        device="cpu",
    ):
        if num_rows < 1 or num_cols < 1:
            raise ConfigError(f"terrain: num_rows and num_cols must be >= 1, got {num_rows}, {num_cols}")
        self.cfg = ensure_checked(cfg or TerrainCurriculumCfg(), "terrain_curriculum")
        self.num_rows, self.num_cols, self.num_envs = num_rows, num_cols, num_envs
        self.device = torch.device(device)
        self.column_types = tuple(column_types or (TERRAIN_TYPES[j % len(TERRAIN_TYPES)] for j in range(num_cols)))
        if len(self.column_types) != num_cols or any(t not in TERRAIN_TYPES for t in self.column_types):
            raise ConfigError(f"column_types: need {num_cols} names from {TERRAIN_TYPES}, got {self.column_types}")
        self.type_cols = {
            name: torch.tensor([t == name for t in self.column_types], device=self.device) for name in TERRAIN_TYPES
        }  # (num_cols,) bool per type name
        self.rough_flat_cols = self.type_cols["rough_flat"]
        if active is None:
            active = torch.ones(num_envs, dtype=torch.bool)
        self.active = active.to(self.device, torch.bool).clone()
        self.types = _spread(self.active, num_cols)
        init_max = min(self.cfg.max_init_level, num_rows - 1)
        levels = torch.randint(0, init_max + 1, (num_envs,), device=self.device)
        self.levels = torch.where(self.active, levels, torch.zeros_like(levels))
        self.agile = torch.zeros(num_envs, dtype=torch.bool, device=self.device)

    def judge(self, lin_track: Tensor, distance: Tensor, cmd_distance: Tensor) -> tuple[Tensor, Tensor]:
        """(move_up, move_down) (M,) bool from episode-mean unweighted lin tracking (M,), the distance
        walked from the spawn point (M,) [m] and the length of the commanded displacement (M,) [m]."""
        cfg = self.cfg
        informative = cmd_distance >= cfg.min_command_distance
        up = informative & (lin_track >= cfg.up_lin_track) & (distance >= cfg.up_distance_frac * cmd_distance)
        down = informative & ((lin_track < cfg.down_lin_track) | (distance < cfg.down_distance_frac * cmd_distance))
        return up, down & ~up

    def update(self, promote: Tensor, demote: Tensor) -> None:
        """Move the envs in ``promote (N,)`` one level up and those in ``demote (N,)`` one down (promotion wins);
        the others stay. Inactive and agile envs keep their level; see the module docstring for the top.
        In place, no host sync."""
        if not self.cfg.enabled:
            return
        up = promote.to(self.device, torch.bool)
        down = demote.to(self.device, torch.bool) & ~up
        old = self.levels
        new = old + up.long() - down.long()
        passed = new >= self.num_rows
        to_agile = passed & self.rough_flat_cols[self.types] & self.cfg.agile_switch
        random_level = torch.randint_like(new, 0, self.num_rows)
        new = torch.where(passed & ~to_agile, random_level, new).clamp(0, self.num_rows - 1)
        movable = self.active & ~self.agile
        self.levels.copy_(torch.where(movable, new, old))
        self.agile.copy_(self.agile | (to_agile & movable))

    def stats(self) -> dict[str, Tensor]:
        """0-dim tensors: mean level of the active envs, per column type, and the agile fraction."""
        act = self.active.float()
        n = act.sum().clamp(min=1.0)
        out = {"Curriculum/terrain_level_mean": (self.levels.float() * act).sum() / n}
        for name, cols in self.type_cols.items():
            mask = act * cols[self.types].float()
            out[f"Curriculum/terrain_level_{name}"] = (self.levels.float() * mask).sum() / mask.sum().clamp(min=1.0)
        out["Curriculum/agile_fraction"] = (self.agile.float() * act).sum() / n
        return out
