"""Terrain curriculum of the adaptive group (paper, Sec. "Training Curriculum"; legged_gym's game-inspired one).

The terrain is a grid of ``num_rows`` difficulty levels x ``num_cols`` columns; column j has the type
``column_types[j]`` (``TERRAIN_TYPES`` of `envs/terrain/kinds.py`, the one vocabulary; default: the paper's five
types repeated, ``TERRAIN_TYPES[j % 5]``). At the start the
active envs (the adaptive group) are spread equally over the columns, all at level 0 (or uniformly up to
``max_init_level``). After an episode an env moves up a level if it walked far enough, down if it walked too little
for its command, and stays otherwise (``judge``: legged_gym's rule on distances, no tracking gate). An env that
passes the hardest level goes to a random level (legged_gym), except on rough flats: there it stays on the roughest
row and its ``agile`` flag is set, which switches its command sampling to the grid-adaptive curriculum
(``commands.AGILE_CID``). The flag is sticky and agile envs keep their level (our choice; the paper does not say
what happens next).

Per-env tensors (N = all envs): ``levels (N,)`` long row, ``types (N,)`` long column, ``agile (N,)`` bool,
``active (N,)`` bool. The env maps (levels, types) to its terrain origins. ``counts (types, rows, 4)``: episodes
judged by `record` per terrain type and level: (episodes, promoted, demoted, unjudged), for logging and calibration.
No host syncs in ``judge``/``update``/``record``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Annotated, ClassVar

import torch
from torch import Tensor

from legged_gait.envs.terrain.kinds import TERRAIN_TYPES
from legged_gait.utils.config import ConfigError, Dropped, Ge, Gt, Legacy, ensure_checked
from legged_gait.utils.state import TensorState

#: Decay per `TerrainCurriculum.record` call (one per env step) of the logged promotion rates (~1000 steps).
RECENT_DECAY = 0.999


@dataclass
class TerrainCurriculumCfg:
    """When an adaptive env moves up or down a level (paper: up after tracking commands well, "otherwise reset
    to easier terrains"; legged_gym's distance rule).

    ``judge``: distance = how far the robot got from the episode's spawn point; the commanded displacement = the
    length of sum_t R(yaw_t) v_xy^cmd dt (where the commands would have taken it with its own heading), extrapolated
    to the whole episode for an episode that ended early (x episode length / steps run), so a robot that falls in
    its first seconds is judged on what it was asked to walk in 20 s. An episode whose (whole-episode) commanded
    displacement is below ``min_command_distance`` says nothing about the terrain and keeps the level. Otherwise up
    when the distance walked >= ``up_distance_frac`` x that displacement or >= ``promote_distance`` (None:
    half a tile, legged_gym's "walked past the tile's half-length"); down when it walked less than
    ``down_distance_frac`` x the whole-episode commanded displacement (time-outs and falls alike); else stay.
    """

    enabled: bool = True
    max_init_level: Annotated[int, Ge(0)] = 0  # paper: all start at the lowest difficulty
    up_distance_frac: Annotated[float, Ge(0)] = 0.8
    promote_distance: Annotated[float, Gt(0)] | None = None  # m; None: tile_size / 2
    down_distance_frac: Annotated[float, Ge(0)] = 0.5
    # m of whole-episode commanded displacement below which an episode is not judged (legged_gym judges all)
    min_command_distance: Annotated[float, Ge(0)] = 2.0
    agile_switch: bool = True  # rough-flat envs past the roughest level switch to agile commands

    #: Runs before 2026-12-17 also gated promotion on a tracking reward: dropped (the rule is on distances alone).
    LEGACY_KEYS: ClassVar[dict[str, Legacy]] = {
        k: Dropped(
            "the terrain curriculum no longer gates on a tracking reward (promotion and demotion are judged on "
            "distances)"
        )
        for k in ("up_lin_track", "down_lin_track")
    }

    def validate(self) -> None:
        """Cross-field check: the down threshold lies below the up one."""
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
        tile_size: side of a tile [m] (``promote_distance`` None: half of it).
    """

    _STATE = ("levels", "types", "agile", "active")
    COUNT_NAMES = ("episodes", "promoted", "demoted", "unjudged")

    def __init__(
        self,
        num_rows: int,
        num_cols: int,
        num_envs: int,
        cfg: TerrainCurriculumCfg | None = None,
        active: Tensor | None = None,
        column_types: Sequence[str] | None = None,
        device="cpu",
        tile_size: float = 8.0,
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
        cfg = self.cfg
        self.promote_distance = 0.5 * tile_size if cfg.promote_distance is None else cfg.promote_distance
        self._type_index = torch.tensor([TERRAIN_TYPES.index(t) for t in self.column_types], device=self.device)
        self.counts = torch.zeros(len(TERRAIN_TYPES), num_rows, len(self.COUNT_NAMES), device=self.device)
        self.recent = torch.zeros(len(self.COUNT_NAMES), device=self.device)  # decaying sums, for logging

    def judge(self, distance: Tensor, cmd_displacement: Tensor, run_fraction: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        """(move_up, move_down, judged) (M,) bool from the distance walked from the spawn point (M,) [m], the
        length of the commanded displacement so far (M,) [m] and the fraction of the episode length that ran (M,)
        in (0, 1] (the displacement is extrapolated by 1 / run_fraction to the whole episode)."""
        cfg = self.cfg
        whole = cmd_displacement / run_fraction.clamp(min=1e-3)
        judged = whole >= cfg.min_command_distance
        up = judged & ((distance >= cfg.up_distance_frac * whole) | (distance >= self.promote_distance))
        down = judged & (distance < cfg.down_distance_frac * whole) & ~up
        return up, down, judged

    def record(self, mask: Tensor, up: Tensor, down: Tensor, judged: Tensor) -> None:
        """Count the episodes of the active envs in ``mask (N,)`` (ending now) into ``counts`` at their current type
        and level (before ``update`` moves them). No host sync."""
        sel = (mask & self.active & ~self.agile).float()
        stats = torch.stack([sel, sel * up.float(), sel * down.float(), sel * (~judged).float()], dim=-1)
        self.counts.index_put_((self._type_index[self.types], self.levels), stats, accumulate=True)
        self.recent.mul_(RECENT_DECAY).add_(stats.sum(dim=0))

    def report(self) -> dict[str, list[dict[str, float]]]:
        """Per terrain type, per level with episodes: {episodes, promoted, demoted, unjudged} rates (host values,
        for reports)."""
        counts = self.counts.detach().cpu()
        out: dict[str, list[dict[str, float]]] = {}
        for ti, name in enumerate(TERRAIN_TYPES):
            rows = []
            for level in range(self.num_rows):
                n, up, down, unjudged = (float(x) for x in counts[ti, level])
                if n > 0:
                    rows.append(
                        {
                            "level": level,
                            "episodes": int(n),
                            "promoted": up / n,
                            "demoted": down / n,
                            "unjudged": unjudged / n,
                        }
                    )
            if rows:
                out[name] = rows
        return out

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
        episodes = self.recent[0].clamp(min=1e-6)
        for i, name in enumerate(self.COUNT_NAMES[1:], start=1):  # of the recently ended episodes
            out[f"Curriculum/terrain_{name}"] = self.recent[i] / episodes
        return out
