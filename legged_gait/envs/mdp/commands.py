"""Velocity commands c_t = (v_x, v_y, omega_z) and the grid-adaptive curriculum of Margolis et al.

Grid-adaptive curriculum ("Rapid Locomotion via Reinforcement Learning", RSS 2022, as implemented in
walk-these-ways): the (v_x, omega_z) plane is cut into cells of ``vx_bin x wz_bin``; each curriculum id has
its own weight per cell. A command is drawn by picking a cell with probability proportional to its weight
(inverse-CDF sampling, `sample_cells`) and a point uniformly inside it; v_y is uniform in its range. Weights
start at 1 on the cells around zero command (centres inside ``init_vx x init_wz``) and 0 elsewhere. When the
episode-mean *unweighted* tracking rewards of an env exceed ``lin_threshold`` and ``ang_threshold`` (of
their maximum 1), the weights of the cell it used and of its neighbours (+-``neighbor_cells`` cells in
each direction) grow by ``weight_step`` (clipped to 1): a zero-weight neighbour becomes enabled.

Curriculum ids (``curriculum_ids()`` builds them per env):

=====  ============  =========================================================================
id     name          commands
=====  ============  =========================================================================
0..4   walk..bound   common group, one grid per gait (paper: ranges grow "using the specific gait")
5      standing      common group with the standing gait: always the zero command (frozen)
6      agile         adaptive group once out of the roughest flats (paper: grid-adaptive curriculum)
7      fixed         adaptive group on the terrain curriculum: uniform in ``adaptive_vx/vy/wz`` (frozen)
=====  ============  =========================================================================

Maximum ranges (our choice; the paper reports sprinting at ~4 m/s and fast spinning): v_x in
[-2, 4.5] m/s, omega_z in [-3, 3] rad/s (~ +-pi, on 0.5 rad/s cells so that the fixed +-1 range lies on
cell edges), v_y uniform in [-0.6, 0.6] m/s. Commands with ||v_xy|| < ``small_command_threshold`` get
v_xy = 0 (legged_gym), so standing still is part of every grid.

No host syncs in ``sample``/``update``/``accumulate``/``finish_segment`` (cell updates are scatters).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Annotated

import torch
from torch import Tensor

from legged_gait.envs.mdp.gait import GAIT_NAMES, NUM_GAITS
from legged_gait.utils.config import ConfigError, Ge, Gt, Le, Ordered, ensure_checked
from legged_gait.utils.state import TensorState

CURRICULUM_NAMES: tuple[str, ...] = (*GAIT_NAMES, "standing", "agile", "fixed")
STANDING_CID = NUM_GAITS  # 5
AGILE_CID = NUM_GAITS + 1  # 6
FIXED_CID = NUM_GAITS + 2  # 7
NUM_CURRICULA = len(CURRICULUM_NAMES)
LEARNING_CIDS: tuple[int, ...] = (*range(NUM_GAITS), AGILE_CID)  # grids that grow


def _num_bins(name: str, limits: Sequence[float], width: float) -> int:
    """Number of cells of ``width`` covering ``limits``; ConfigError unless it is a whole number."""
    n = (limits[1] - limits[0]) / width
    if limits[1] <= limits[0] or abs(n - round(n)) > 1e-6:
        raise ConfigError(f"{name}: {limits} must be an increasing range spanning a whole number of {width} bins")
    return int(round(n))


def _check_on_edges(name: str, rng: Sequence[float], limits: Sequence[float], width: float) -> None:
    """ConfigError unless ``rng`` lies inside ``limits`` with both ends on cell edges."""
    if rng[0] >= rng[1] or rng[0] < limits[0] - 1e-6 or rng[1] > limits[1] + 1e-6:
        raise ConfigError(f"{name}: {rng} must be an increasing range inside {limits}")
    for end in rng:
        k = (end - limits[0]) / width
        if abs(k - round(k)) > 1e-6:
            raise ConfigError(f"{name}: {rng} must start and end on cell edges ({limits[0]} + k * {width})")


@dataclass
class CommandCfg:
    """Command ranges [m/s, rad/s], resampling, and the grid-adaptive curriculum (see module docstring)."""

    resample_time_s: Annotated[float, Gt(0)] = 10.0  # a new command every 10 s (and at reset)
    vx_limits: tuple[float, float] = (-2.0, 4.5)  # grid extent, v_x [m/s]
    wz_limits: tuple[float, float] = (-3.0, 3.0)  # grid extent, omega_z [rad/s]
    vx_bin: Annotated[float, Gt(0)] = 0.5
    wz_bin: Annotated[float, Gt(0)] = 0.5
    vy_range: Annotated[tuple[float, float], Ordered()] = (-0.6, 0.6)  # v_y of the grid curricula (uniform)
    init_vx: tuple[float, float] = (-1.0, 1.0)  # cells enabled at the start
    init_wz: tuple[float, float] = (-1.0, 1.0)
    adaptive_vx: tuple[float, float] = (-1.0, 1.0)  # fixed range of the adaptive group on terrains
    adaptive_vy: Annotated[tuple[float, float], Ordered()] = (-0.6, 0.6)
    adaptive_wz: tuple[float, float] = (-1.0, 1.0)
    curriculum: bool = True  # False: grids stay at their initial cells
    # segment-mean tracking reward needed, of its max 1. The paper's kernel exp(-|e| / 0.15) is steeper than
    # walk-these-ways' exp(-e^2 / 0.25), for which their 0.8 / 0.7 meant |e| ~ 0.24 m/s / 0.3 rad/s; 0.35 and
    # 0.25 ask for a mean error of about 0.16 m/s and 0.21 rad/s under the paper's kernel.
    lin_threshold: Annotated[float, Ge(0), Le(1)] = 0.35
    ang_threshold: Annotated[float, Ge(0), Le(1)] = 0.25
    neighbor_cells: Annotated[int, Ge(0)] = 1  # cells enabled around a successful one, per direction
    weight_step: Annotated[float, Gt(0), Le(1)] = 0.2  # weight added per success (walk-these-ways), clipped to 1
    small_command_threshold: Annotated[float, Ge(0)] = 0.2  # ||v_xy^cmd|| below this -> v_xy^cmd = 0 [m/s]

    def validate(self) -> None:
        """Cross-field checks: the grid and the ranges on its cell edges."""
        _num_bins("vx_limits", self.vx_limits, self.vx_bin)
        _num_bins("wz_limits", self.wz_limits, self.wz_bin)
        _check_on_edges("init_vx", self.init_vx, self.vx_limits, self.vx_bin)
        _check_on_edges("init_wz", self.init_wz, self.wz_limits, self.wz_bin)
        _check_on_edges("adaptive_vx", self.adaptive_vx, self.vx_limits, self.vx_bin)
        _check_on_edges("adaptive_wz", self.adaptive_wz, self.wz_limits, self.wz_bin)


def curriculum_ids(gait_id: Tensor, is_common: Tensor, agile: Tensor) -> Tensor:
    """(N,) long curriculum id per env: gait_id (0..5) for the common group, 6 agile / 7 fixed otherwise."""
    adaptive = torch.where(agile, torch.full_like(gait_id, AGILE_CID), torch.full_like(gait_id, FIXED_CID))
    return torch.where(is_common, gait_id.clamp(0, STANDING_CID), adaptive)


def sample_cells(weights: Tensor) -> Tensor:
    """One cell index per row of ``weights (M, C)`` (>= 0, each row with a positive sum), drawn with probability
    proportional to the weight: inverse-CDF sampling (cumsum + searchsorted). Unlike ``torch.multinomial`` it
    makes no host-side checks, so it never synchronises with the device (and can be CUDA-graph captured)."""
    cdf = torch.cumsum(weights, dim=-1)
    u = torch.rand(weights.shape[0], 1, device=weights.device, dtype=cdf.dtype) * cdf[:, -1:]
    idx = torch.searchsorted(cdf, u, right=True).squeeze(-1)
    return idx.clamp(max=weights.shape[-1] - 1)


class CommandSampler(TensorState):
    """Per-curriculum command grids and per-env bookkeeping of the cell each env is tracking.

    Attributes: ``weights (NUM_CURRICULA, C)`` sampling weight per cell, C = n_vx * n_wz, cell
    ``c = i_vx * n_wz + i_wz``; ``cell_vx (C,)``, ``cell_wz (C,)`` cell centres; per env ``cells (N,)`` and
    ``curriculum_ids (N,)`` of the last sample, ``lin_sum``, ``ang_sum``, ``steps (N,)`` tracking
    accumulators of the current command segment.
    """

    _STATE = ("weights", "cells", "curriculum_ids", "lin_sum", "ang_sum", "steps")

    def __init__(self, num_envs: int, cfg: CommandCfg | None = None, dt: float = 0.02, device="cpu"):
        self.cfg = cfg = ensure_checked(cfg or CommandCfg(), "commands")
        self.num_envs, self.dt, self.device = num_envs, float(dt), torch.device(device)
        self.n_vx = _num_bins("vx_limits", cfg.vx_limits, cfg.vx_bin)
        self.n_wz = _num_bins("wz_limits", cfg.wz_limits, cfg.wz_bin)
        self.num_cells = self.n_vx * self.n_wz
        vx = cfg.vx_limits[0] + cfg.vx_bin * (torch.arange(self.n_vx, device=self.device) + 0.5)
        wz = cfg.wz_limits[0] + cfg.wz_bin * (torch.arange(self.n_wz, device=self.device) + 0.5)
        grid_vx, grid_wz = torch.meshgrid(vx, wz, indexing="ij")
        self.cell_vx, self.cell_wz = grid_vx.reshape(-1), grid_wz.reshape(-1)
        self.weights = self._initial_weights()
        self.learning = torch.zeros(NUM_CURRICULA, dtype=torch.bool, device=self.device)
        self.learning[list(LEARNING_CIDS)] = cfg.curriculum
        vy = [cfg.adaptive_vy if cid == FIXED_CID else cfg.vy_range for cid in range(NUM_CURRICULA)]
        self.vy_range = torch.tensor(vy, dtype=torch.float32, device=self.device)  # (NUM_CURRICULA, 2)
        self.cells = torch.zeros(num_envs, dtype=torch.long, device=self.device)
        self.curriculum_ids = torch.full((num_envs,), FIXED_CID, dtype=torch.long, device=self.device)
        self.lin_sum = torch.zeros(num_envs, device=self.device)
        self.ang_sum = torch.zeros(num_envs, device=self.device)
        self.steps = torch.zeros(num_envs, device=self.device)
        self.segment_steps = max(1, int(round(cfg.resample_time_s / self.dt)))

    def _cells_in(self, vx_rng: Sequence[float], wz_rng: Sequence[float]) -> Tensor:
        """(C,) bool: cell centres inside the box vx_rng x wz_rng."""
        in_vx = (self.cell_vx > vx_rng[0]) & (self.cell_vx < vx_rng[1])
        in_wz = (self.cell_wz > wz_rng[0]) & (self.cell_wz < wz_rng[1])
        return in_vx & in_wz

    def _initial_weights(self) -> Tensor:
        """(NUM_CURRICULA, C): init cells for all grids, the adaptive box for the fixed one."""
        cfg = self.cfg
        w = self._cells_in(cfg.init_vx, cfg.init_wz).float().expand(NUM_CURRICULA, -1).clone()
        w[FIXED_CID] = self._cells_in(cfg.adaptive_vx, cfg.adaptive_wz).float()
        return w

    # ------------------------------------------------------------ sampling
    def sample_where(self, mask: Tensor, curriculum_ids: Tensor) -> Tensor:
        """New commands (N, 3) = (v_x, v_y, omega_z) drawn for every env from its grid ``curriculum_ids (N,)``;
        the cells, grid ids and tracking accumulators of the envs in ``mask (N,)`` are updated, the others kept.
        The caller keeps its old commands outside ``mask``. No index lists, no host sync."""
        cids = curriculum_ids.to(self.device, torch.long)
        cells = sample_cells(self.weights[cids])
        u = torch.rand(self.num_envs, 3, device=self.device)
        vx = self.cell_vx[cells] + (u[:, 0] - 0.5) * self.cfg.vx_bin
        wz = self.cell_wz[cells] + (u[:, 2] - 0.5) * self.cfg.wz_bin
        vy_lo, vy_hi = self.vy_range[cids].unbind(-1)
        vy = vy_lo + (vy_hi - vy_lo) * u[:, 1]
        cmd = torch.stack([vx, vy, wz], dim=-1)
        small = torch.linalg.norm(cmd[:, :2], dim=-1, keepdim=True) < self.cfg.small_command_threshold
        cmd[:, :2] = torch.where(small, torch.zeros_like(cmd[:, :2]), cmd[:, :2])
        cmd = torch.where((cids == STANDING_CID).unsqueeze(-1), torch.zeros_like(cmd), cmd)
        self.cells.copy_(torch.where(mask, cells, self.cells))
        self.curriculum_ids.copy_(torch.where(mask, cids, self.curriculum_ids))
        for acc in (self.lin_sum, self.ang_sum, self.steps):
            acc.masked_fill_(mask, 0.0)
        return cmd

    # ------------------------------------------------------------ curriculum
    def update(self, curriculum_ids: Tensor, cmd_cells: Tensor, lin_track: Tensor, ang_track: Tensor) -> Tensor:
        """Grow the grids from finished command segments; returns the success mask (M,) bool.

        ``lin_track``, ``ang_track`` (M,): mean unweighted tracking rewards (in [0, 1]) over the command tracked,
        ``cmd_cells``/``curriculum_ids`` (M,) the cell and grid it came from (M envs, any selection: a segment
        with tracking 0 never grows a grid). Frozen grids never change.
        """
        cids = curriculum_ids.to(self.device, torch.long)
        cells = cmd_cells.to(self.device, torch.long)
        ok = (lin_track > self.cfg.lin_threshold) & (ang_track > self.cfg.ang_threshold) & self.learning[cids]
        k = self.cfg.neighbor_cells
        d = torch.arange(-k, k + 1, device=self.device)
        dvx, dwz = (g.reshape(1, -1) for g in torch.meshgrid(d, d, indexing="ij"))  # (1, (2k+1)^2)
        ivx = (cells // self.n_wz).unsqueeze(-1) + dvx
        iwz = (cells % self.n_wz).unsqueeze(-1) + dwz
        inside = (ivx >= 0) & (ivx < self.n_vx) & (iwz >= 0) & (iwz < self.n_wz) & ok.unsqueeze(-1)
        flat = (
            cids.unsqueeze(-1) * self.num_cells + ivx.clamp(0, self.n_vx - 1) * self.n_wz + iwz.clamp(0, self.n_wz - 1)
        )
        hits = torch.zeros(NUM_CURRICULA * self.num_cells, device=self.device)
        hits.scatter_add_(0, flat.reshape(-1), inside.reshape(-1).float())
        grow = (hits > 0).float().view(NUM_CURRICULA, self.num_cells) * self.cfg.weight_step
        self.weights.copy_((self.weights + grow).clamp(max=1.0))
        return ok

    def accumulate(self, lin_track: Tensor, ang_track: Tensor) -> None:
        """Add this step's unweighted tracking rewards (N,) (e.g. ``RewardManager.raw``) to the segment sums."""
        self.lin_sum.add_(lin_track)
        self.ang_sum.add_(ang_track)
        self.steps.add_(1.0)

    def finish_segment_where(self, mask: Tensor) -> Tensor:
        """End the command segments of the envs in ``mask (N,)`` (at resample or reset) and grow the grids from
        them; returns the success mask (N,) (False outside ``mask``). No host sync.

        The means divide by max(steps, ``resample_time_s / dt``), so a segment cut short by a fall counts its
        missing steps as zero tracking."""
        denom = self.steps.clamp(min=float(self.segment_steps))
        lin, ang = self.lin_sum / denom, self.ang_sum / denom
        # envs outside the mask get tracking 0: below any threshold, so they cannot grow a grid
        zero = torch.zeros_like(lin)
        ok = self.update(self.curriculum_ids, self.cells, torch.where(mask, lin, zero), torch.where(mask, ang, zero))
        for acc in (self.lin_sum, self.ang_sum, self.steps):
            acc.masked_fill_(mask, 0.0)
        return ok & mask

    # ------------------------------------------------------------ logging / checkpointing
    def range_stats(self) -> dict[str, Tensor]:
        """0-dim tensors per learning grid: ``Curriculum/<name>/max_vx``, ``min_vx`` [m/s] (outer edges of the
        enabled cells), ``max_abs_wz`` [rad/s] and ``enabled_cells`` (fraction)."""
        enabled = self.weights > 0
        hx, hw = 0.5 * self.cfg.vx_bin, 0.5 * self.cfg.wz_bin
        inf = float("inf")  # masked_fill, not torch.where(..., scalar): a scalar there is a CPU tensor copied to
        # the device, which a CUDA graph capture refuses
        max_vx = (self.cell_vx + hx).expand_as(enabled).masked_fill(~enabled, -inf).amax(dim=1)
        min_vx = (self.cell_vx - hx).expand_as(enabled).masked_fill(~enabled, inf).amin(dim=1)
        max_wz = torch.where(enabled, self.cell_wz.abs() + hw, torch.zeros_like(self.cell_wz)).amax(dim=1)
        frac = enabled.float().mean(dim=1)
        out = {}
        for cid in LEARNING_CIDS:
            name = CURRICULUM_NAMES[cid]
            out[f"Curriculum/{name}/max_vx"] = max_vx[cid]
            out[f"Curriculum/{name}/min_vx"] = min_vx[cid]
            out[f"Curriculum/{name}/max_abs_wz"] = max_wz[cid]
            out[f"Curriculum/{name}/enabled_cells"] = frac[cid]
        return out
