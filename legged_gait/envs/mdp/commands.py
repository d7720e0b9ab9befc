"""Velocity commands c_t = (v_x, v_y, omega_z) and the grid-adaptive curriculum of Margolis et al.

Grid-adaptive curriculum ("Rapid Locomotion via Reinforcement Learning", RSS 2022, as implemented in
walk-these-ways): the (v_x, omega_z) plane is cut into cells of ``vx_bin x wz_bin``; each curriculum id has
its own weight per cell. A command is drawn by picking a cell with probability proportional to its weight
(inverse-CDF sampling, `sample_cells`) and a point uniformly inside it; v_y is uniform in its range. Weights
start at 1 on the cells around zero command (centres inside ``init_vx x init_wz``) and 0 elsewhere. When an env
tracked a whole command segment with a mean velocity error below ``lin_error_threshold`` [m/s] (||v_xy^cmd - v_xy||)
and ``ang_error_threshold`` [rad/s] (|omega_z^cmd - omega_z|), the weights of the cell it used and of its neighbours
(+-``neighbor_cells`` cells in each direction) grow by ``weight_step`` (clipped to 1): a zero-weight neighbour becomes
enabled. The thresholds are velocity errors, not reward values, so they do not depend on the reward kernel; a
segment cut short by a fall never passes.

Gait-adherence gate (the paper grows a gait's ranges when its command is tracked *with that gait*; walk-these-ways
also requires its contact terms to pass): on the common gaits' grids (walk .. bound) a segment passes only if,
beside the velocity errors, its mean C_des agreement (the fraction of (step, leg) samples whose contact
||f_i|| > ``contact_force_threshold`` equals C_i^des > 0.5, `gait_agreement`) is at least
``gait_agreement_threshold`` (0 disables the gate). The agile grid (adaptive group, no commanded gait) has no gate.
Per grid, ``segment_counts`` keeps the segments judged and passed, their error and agreement sums and the pass
counts of each threshold alone (``SEGMENT_COUNTS``) for logging and calibration (`legged_gait.analysis.calibration`).

Heading commands (legged_gym) for the adaptive group on the terrain curriculum (``adaptive_heading``): instead of a
yaw rate, a target heading is drawn uniformly in [-pi, pi) and omega_z^cmd = clip(``heading_stiffness`` x
wrap(heading - yaw), ``adaptive_wz``) every step, so the robots cross their tiles instead of circling (with
omega_z^cmd uniform in +-1 rad/s a robot at 0.4 m/s walks circles of 0.4 m radius and its episode says nothing about
the terrain).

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

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Annotated, ClassVar

import torch
from torch import Tensor

from legged_gait.gaits import GAIT_NAMES, NUM_GAITS
from legged_gait.utils.config import ConfigError, Dropped, Ge, Gt, Le, Legacy, Ordered, ensure_checked
from legged_gait.utils.state import TensorState

CURRICULUM_NAMES: tuple[str, ...] = (*GAIT_NAMES, "standing", "agile", "fixed")
STANDING_CID = NUM_GAITS  # 5
AGILE_CID = NUM_GAITS + 1  # 6
FIXED_CID = NUM_GAITS + 2  # 7
NUM_CURRICULA = len(CURRICULUM_NAMES)
LEARNING_CIDS: tuple[int, ...] = (*range(NUM_GAITS), AGILE_CID)  # grids that grow
#: Decay per `CommandSampler.finish_segment_where` call of the logged pass rates (two calls per env step: a time
#: constant of ~500 steps, ~20 PPO iterations).
RECENT_DECAY = 0.999
#: Columns of `CommandSampler.segment_counts`: segments judged, passed, sums of their mean lin [m/s] and yaw [rad/s]
#: errors, how many were below the lin / the yaw threshold alone, how many met both velocity thresholds over a whole
#: segment (what passed without the gait gate), how many met the gait gate alone, and the sum of their mean C_des
#: agreements.
SEGMENT_COUNTS = (
    "judged",
    "passed",
    "lin_error_sum",
    "ang_error_sum",
    "lin_ok",
    "ang_ok",
    "speed_passed",
    "gait_ok",
    "agreement_sum",
)
#: Grids with a commanded gait (the gait-adherence gate applies to them).
GATED_CIDS: tuple[int, ...] = tuple(range(NUM_GAITS))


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
    # segment-mean velocity errors below which a cell grows: walk-these-ways' 0.8 / 0.7 of the squared kernel
    # exp(-e^2 / 0.25) are mean errors of about 0.24 m/s and 0.30 rad/s (calibration: docs/training.md)
    lin_error_threshold: Annotated[float, Gt(0)] = 0.24  # m/s
    ang_error_threshold: Annotated[float, Gt(0)] = 0.30  # rad/s
    adaptive_heading: bool = True  # terrain-curriculum robots follow heading commands (see module docstring)
    heading_stiffness: Annotated[float, Gt(0)] = 0.5  # omega_z^cmd per rad of heading error [1/s] (legged_gym)
    neighbor_cells: Annotated[int, Ge(0)] = 1  # cells enabled around a successful one, per direction
    weight_step: Annotated[float, Gt(0), Le(1)] = 0.2  # weight added per success (walk-these-ways), clipped to 1
    small_command_threshold: Annotated[float, Ge(0)] = 0.2  # ||v_xy^cmd|| below this -> v_xy^cmd = 0 [m/s]
    # gait-adherence gate of the common gaits' grids (module docstring): segment-mean C_des agreement needed to pass
    # (0: no gate). Measured in training conditions (calibrate.py, docs/training.md "Gait-adherence gate"): the
    # shipped CPU trot's segments have a median agreement of 0.75 and keep 21 of their 24 % passes at 0.70; the GPU
    # policy's pace and bound (not the commanded gaits) 0.54-0.56, none at or above 0.65
    gait_agreement_threshold: Annotated[float, Ge(0), Le(1)] = 0.70
    contact_force_threshold: Annotated[float, Gt(0)] = 1.0  # ||f_i|| [N] above which a foot counts as in contact

    #: Runs before 2026-12-17 thresholded the segment-mean tracking *reward* (values of a kernel): dropped, the
    #: velocity-error thresholds take over.
    LEGACY_KEYS: ClassVar[dict[str, Legacy]] = {
        k: Dropped(
            "reward-valued thresholds are no longer used; the curriculum judges velocity errors (lin_error_threshold "
            "/ ang_error_threshold, defaults 0.24 m/s / 0.30 rad/s)"
        )
        for k in ("lin_threshold", "ang_threshold")
    }

    def validate(self) -> None:
        """Cross-field checks: the grid and the ranges on its cell edges."""
        _num_bins("vx_limits", self.vx_limits, self.vx_bin)
        _num_bins("wz_limits", self.wz_limits, self.wz_bin)
        _check_on_edges("init_vx", self.init_vx, self.vx_limits, self.vx_bin)
        _check_on_edges("init_wz", self.init_wz, self.wz_limits, self.wz_bin)
        _check_on_edges("adaptive_vx", self.adaptive_vx, self.vx_limits, self.vx_bin)
        _check_on_edges("adaptive_wz", self.adaptive_wz, self.wz_limits, self.wz_bin)


def gait_agreement(foot_force: Tensor, contact_des: Tensor, force_threshold: float = 1.0) -> Tensor:
    """(N,) fraction of the four legs whose contact (``||foot_force (N, 4, 3)|| > force_threshold`` [N]) equals the
    desired contact ``contact_des (N, 4) > 0.5`` (`GaitClock.contact_des`): the per-step C_des agreement (the
    evaluation's measure, `analysis.metrics.gait_fidelity`)."""
    contact = torch.linalg.norm(foot_force, dim=-1) > force_threshold
    return (contact == (contact_des > 0.5)).float().mean(dim=-1)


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
    ``curriculum_ids (N,)`` of the last sample, ``lin_sum`` [m/s], ``ang_sum`` [rad/s], ``steps (N,)`` velocity-error
    accumulators of the current command segment, ``gait_sum (N,)`` the sum of the per-step C_des agreement,
    ``heading (N,)`` target heading [rad] and ``heading_mode (N,)``
    bool (heading commands, see the module docstring); ``segment_counts (NUM_CURRICULA, 6)`` since construction,
    columns ``SEGMENT_COUNTS`` (not checkpointed).
    """

    _STATE = (
        "weights",
        "cells",
        "curriculum_ids",
        "lin_sum",
        "ang_sum",
        "gait_sum",
        "steps",
        "heading",
        "heading_mode",
    )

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
        self.weights = self.initial_weights()
        self.learning = torch.zeros(NUM_CURRICULA, dtype=torch.bool, device=self.device)
        self.learning[list(LEARNING_CIDS)] = cfg.curriculum
        vy = [cfg.adaptive_vy if cid == FIXED_CID else cfg.vy_range for cid in range(NUM_CURRICULA)]
        self.vy_range = torch.tensor(vy, dtype=torch.float32, device=self.device)  # (NUM_CURRICULA, 2)
        self.cells = torch.zeros(num_envs, dtype=torch.long, device=self.device)
        self.curriculum_ids = torch.full((num_envs,), FIXED_CID, dtype=torch.long, device=self.device)
        self.lin_sum = torch.zeros(num_envs, device=self.device)
        self.ang_sum = torch.zeros(num_envs, device=self.device)
        self.gait_sum = torch.zeros(num_envs, device=self.device)
        self.steps = torch.zeros(num_envs, device=self.device)
        self.gated = torch.zeros(NUM_CURRICULA, dtype=torch.bool, device=self.device)  # grids with the gait gate
        self.gated[list(GATED_CIDS)] = cfg.gait_agreement_threshold > 0.0
        self.heading = torch.zeros(num_envs, device=self.device)
        self.heading_mode = torch.zeros(num_envs, dtype=torch.bool, device=self.device)
        self.segment_counts = torch.zeros(NUM_CURRICULA, len(SEGMENT_COUNTS), device=self.device)
        self.recent_counts = torch.zeros_like(self.segment_counts)  # decaying, for logging
        # tools (calibration) set a list: every finish_segment_where appends (N, 5) [grid, lin, ang, judged, agreement]
        self.segment_log: list[Tensor] | None = None
        self._fell = torch.zeros(num_envs, dtype=torch.bool, device=self.device)
        self.segment_steps = max(1, int(round(cfg.resample_time_s / self.dt)))

    def _cells_in(self, vx_rng: Sequence[float], wz_rng: Sequence[float]) -> Tensor:
        """(C,) bool: cell centres inside the box vx_rng x wz_rng."""
        in_vx = (self.cell_vx > vx_rng[0]) & (self.cell_vx < vx_rng[1])
        in_wz = (self.cell_wz > wz_rng[0]) & (self.cell_wz < wz_rng[1])
        return in_vx & in_wz

    def initial_weights(self) -> Tensor:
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
        heading = (torch.rand(self.num_envs, device=self.device) * 2.0 - 1.0) * math.pi
        self.heading.copy_(torch.where(mask, heading, self.heading))
        mode = (cids == FIXED_CID) & self.cfg.adaptive_heading
        self.heading_mode.copy_(torch.where(mask, mode, self.heading_mode))
        for acc in (self.lin_sum, self.ang_sum, self.gait_sum, self.steps):
            acc.masked_fill_(mask, 0.0)
        return cmd

    def heading_yaw_rate(self, yaw: Tensor, wz: Tensor) -> Tensor:
        """(N,) omega_z^cmd: for envs in heading mode clip(``heading_stiffness`` x wrap(heading - yaw),
        ``adaptive_wz``) from the base yaw ``yaw (N,)`` [rad], else the given ``wz (N,)``."""
        err = torch.remainder(self.heading - yaw + math.pi, 2.0 * math.pi) - math.pi
        lo, hi = self.cfg.adaptive_wz
        heading_wz = (self.cfg.heading_stiffness * err).clamp(lo, hi)
        return torch.where(self.heading_mode, heading_wz, wz)

    # ------------------------------------------------------------ curriculum
    def update(self, curriculum_ids: Tensor, cmd_cells: Tensor, passed: Tensor) -> Tensor:
        """Grow the grids from finished command segments; returns the success mask (M,) bool.

        ``passed`` (M,) bool: the segment was tracked within the error thresholds; ``cmd_cells`` /
        ``curriculum_ids`` (M,) the cell and grid it came from (M envs, any selection). Frozen grids never change.
        """
        cids = curriculum_ids.to(self.device, torch.long)
        cells = cmd_cells.to(self.device, torch.long)
        ok = passed.to(self.device, torch.bool) & self.learning[cids]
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

    def accumulate(self, lin_error: Tensor, ang_error: Tensor, agreement: Tensor | None = None) -> None:
        """Add this step's velocity errors (N,) [m/s], [rad/s] (`rewards.lin_vel_error` / `ang_vel_error`) and C_des
        agreement (N,) in [0, 1] (`gait_agreement`; None: 1, a perfect match) to the segment sums."""
        self.lin_sum.add_(lin_error)
        self.ang_sum.add_(ang_error)
        if agreement is None:
            self.gait_sum.add_(1.0)
        else:
            self.gait_sum.add_(agreement)
        self.steps.add_(1.0)

    def segment_errors(self) -> tuple[Tensor, Tensor]:
        """(N,) mean lin [m/s] and yaw [rad/s] errors of the current segments so far (0 before the first step)."""
        steps = self.steps.clamp(min=1.0)
        return self.lin_sum / steps, self.ang_sum / steps

    def segment_agreement(self) -> Tensor:
        """(N,) mean C_des agreement of the current segments so far (1 before the first step)."""
        return torch.where(self.steps > 0, self.gait_sum / self.steps.clamp(min=1.0), torch.ones_like(self.steps))

    def finish_segment_where(self, mask: Tensor) -> Tensor:
        """End the command segments of the envs in ``mask (N,)`` (at resample or reset) and grow the grids from
        them; returns the success mask (N,) (False outside ``mask``). No host sync.

        A segment is judged when it ran its whole ``resample_time_s``; it passes when its mean errors are below
        ``lin_error_threshold`` and ``ang_error_threshold`` and, on a gait's grid, its mean C_des agreement is at least
        ``gait_agreement_threshold`` (the gait gate). A segment cut short by a fall is judged and fails
        (its robot did not track the command for the segment); one cut short otherwise (an episode that started
        at a random length, a resume) is not judged. ``segment_counts`` gets the judged ones."""
        cfg = self.cfg
        lin, ang = self.segment_errors()
        agreement = self.segment_agreement()
        complete = self.steps >= float(self.segment_steps) - 0.5
        judged = mask & (complete | self._fell)
        speed_passed = judged & complete & (lin < cfg.lin_error_threshold) & (ang < cfg.ang_error_threshold)
        gait_ok = judged & ((agreement >= cfg.gait_agreement_threshold) | ~self.gated[self.curriculum_ids])
        passed = speed_passed & gait_ok
        ok = self.update(self.curriculum_ids, self.cells, passed)
        lin_ok, ang_ok = judged & (lin < cfg.lin_error_threshold), judged & (ang < cfg.ang_error_threshold)
        stats = torch.stack(
            [
                judged.float(),
                passed.float(),
                lin * judged,
                ang * judged,
                lin_ok.float(),
                ang_ok.float(),
                speed_passed.float(),
                gait_ok.float(),
                agreement * judged,
            ],
            dim=-1,
        )
        self.segment_counts.index_add_(0, self.curriculum_ids, stats)
        self.recent_counts.mul_(RECENT_DECAY).index_add_(0, self.curriculum_ids, stats)
        if self.segment_log is not None:
            self.segment_log.append(
                torch.stack([self.curriculum_ids.float(), lin, ang, judged.float(), agreement], dim=-1)
            )
        for acc in (self.lin_sum, self.ang_sum, self.gait_sum, self.steps):
            acc.masked_fill_(mask, 0.0)
        return ok & mask

    def set_fell(self, fell: Tensor) -> None:
        """(N,) bool: the envs whose episode ends this step by a fall (not a time-out); read by the next
        ``finish_segment_where`` (a segment a fall cut short fails)."""
        self._fell.copy_(fell)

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
        judged = self.recent_counts[:, 0].clamp(min=1e-6)
        pass_rate = self.recent_counts[:, 1] / judged
        agreement = self.recent_counts[:, SEGMENT_COUNTS.index("agreement_sum")] / judged
        out = {}
        for cid in LEARNING_CIDS:
            name = CURRICULUM_NAMES[cid]
            out[f"Curriculum/{name}/max_vx"] = max_vx[cid]
            out[f"Curriculum/{name}/min_vx"] = min_vx[cid]
            out[f"Curriculum/{name}/max_abs_wz"] = max_wz[cid]
            out[f"Curriculum/{name}/enabled_cells"] = frac[cid]
            out[f"Curriculum/{name}/segment_pass_rate"] = pass_rate[cid]  # of the recently judged segments
            if cid in GATED_CIDS:
                out[f"Curriculum/{name}/segment_agreement"] = agreement[cid]  # their mean C_des agreement
        return out

    def segment_report(self) -> dict[str, dict[str, float]]:
        """Per grid with judged segments: {name: {segments, passed, pass_rate, mean_lin_error, mean_ang_error,
        lin_ok_rate, ang_ok_rate, speed_pass_rate (both velocity thresholds: the pass rate without the gait gate),
        gait_ok_rate, mean_agreement}} from ``segment_counts`` (host values: for reports, not for the training
        step)."""
        counts = self.segment_counts.detach().cpu()
        out = {}
        for cid, name in enumerate(CURRICULUM_NAMES):
            n, p, lin, ang, lin_ok, ang_ok, speed, gait_ok, agree = (float(x) for x in counts[cid])
            if n > 0:
                out[name] = {
                    "segments": int(n),
                    "passed": int(p),
                    "pass_rate": p / n,
                    "mean_lin_error": lin / n,
                    "mean_ang_error": ang / n,
                    "lin_ok_rate": lin_ok / n,
                    "ang_ok_rate": ang_ok / n,
                    "speed_pass_rate": speed / n,
                    "gait_ok_rate": gait_ok / n,
                    "mean_agreement": agree / n,
                }
        return out
