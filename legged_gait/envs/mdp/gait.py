"""Gait clock: leg phases (paper eq. "leg phase compute") and desired contact schedule (eq. "contact schedule").

A gait is four periodic phases phi_i in [0, 1), i = 1..4 for the legs FL, FR, RL, RR (leg 0 <-> phi_1).
phi_1 advances with the stepping frequency f [Hz]; the other legs follow with constant offsets
(varphi_2, varphi_3, varphi_4). A leg is in stance while phi_i <= phi_stance and swings after.

Everything is batched over environments, lives on the clock's device, and the per-step methods
(``step``, ``phases``, ``contact_des``, ``gait_obs``, ``camp_cond``) never synchronise with the host.

Shapes: N = number of environments. ``phi1 (N,)``, ``offsets (N, 3)``, ``freq (N,)`` [Hz],
``stance (N,)``, ``height_cmd (N,)`` [m], ``gait_id (N,)`` long: the row of the gait table (`legged_gait.gaits`,
``GAIT_NAMES``), ``STANDING_ID`` = standing, ``CUSTOM_ID`` = -1 = custom offsets given to ``set``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Annotated, Literal

import torch
from torch import Tensor

from legged_gait.gaits import (
    CAMP_STANCE,
    CUSTOM_ID,
    GAIT_NAMES,
    GAITS,
    STANDING_ID,
    STANDING_STANCE,
    GaitName,
    camp_condition,
    gait_vector,
    leg_phases,
)
from legged_gait.motion.dataset import read_condition_grid
from legged_gait.robots.go1 import CAMP_DATASET
from legged_gait.utils.config import ConfigError, Ge, Gt, Le, Lt, NonEmpty, Ordered, ensure_checked
from legged_gait.utils.state import TensorState

ConditionSampling = Literal["grid", "uniform"]
CONDITION_SAMPLING: tuple[str, ...] = ("grid", "uniform")


@dataclass
class GaitCfg:
    """Gait sampling for the two groups (paper, Sec. "Training Curriculum"); defaults = paper values.

    Common group: one of the five gaits, a random phi_1, h_b^cmd [m] uniform in ``height_range`` and
    (f [Hz], phi_stance): with ``condition_sampling = "grid"`` (default) one of the gait's pairs of
    ``condition_grid`` (the CAMP dataset's conditions, see docs/training.md "CAMP conditions"), with
    ``"uniform"`` (the paper) independently and uniformly from ``freq_range``, ``stance_range``; at the start of
    every episode (and every ``resample_time_s`` seconds if set; phi_1 then stays continuous).
    With probability ``standing_prob`` a common env gets the standing gait instead (f = 0, offsets 0,
    phi_stance 0.5 in the observation, C_des = 1 on all legs, h_b^cmd still sampled). The paper is silent
    on standing; 0.1 is our choice so the policy learns to stand still (zero velocity command, see
    ``commands.py``).

    Adaptive group: its latent z comes from the gait generator, so g_t is not read by the actor there; we
    still give it valid values, ``adaptive_gait`` at ``adaptive_freq`` Hz with ``adaptive_stance``, and the
    paper's fixed h_b^cmd = ``adaptive_height`` = 0.3 m (which the base-height reward tracks).
    """

    freq_range: Annotated[tuple[float, float], Ordered(), Gt(0)] = (1.0, 4.0)  # f [Hz] (f = 0 is the standing gait)
    stance_range: Annotated[tuple[float, float], Ordered(), Gt(0), Lt(1)] = (0.25, 0.75)  # phi_stance
    height_range: Annotated[tuple[float, float], Ordered(), Ge(0)] = (0.1, 0.4)  # h_b^cmd [m]
    sigma: Annotated[float, Gt(0)] = 0.05  # std of the Gaussian CDF in C_des
    dt: Annotated[float, Gt(0)] = 0.02  # policy step [s]
    standing_prob: Annotated[float, Ge(0), Le(1)] = 0.1  # not in the paper (see class docstring)
    resample_time_s: Annotated[float, Gt(0)] | None = None  # None: resample per episode only
    adaptive_height: Annotated[float, Gt(0)] = 0.3  # h_b^cmd of the adaptive group [m]
    adaptive_gait: GaitName = "trot"  # g_t shown to the adaptive group (the gait generator does not read it)
    adaptive_freq: Annotated[float, Gt(0)] = 2.0  # [Hz]
    adaptive_stance: Annotated[float, Gt(0), Lt(1)] = 0.5  # phi_stance of the adaptive group's g_t
    # the common group's gaits (paper: all five)
    common_gaits: Annotated[list[GaitName], NonEmpty()] = field(default_factory=lambda: list(GAITS))
    # common group's (phi_stance, f): "grid" draws a gait uniformly, then one of its (phi_stance, f) pairs of
    # ``condition_grid`` uniformly (the CAMP dataset's conditions, so the discriminator has seen every condition
    # the policy is asked for); "uniform" draws f and phi_stance independently from freq_range / stance_range
    condition_sampling: ConditionSampling = "grid"
    # the (phi_stance, f) pairs per gait; None: those of the CAMP dataset the run trains with (filled in by
    # ``legged_gait.tasks.task_configs`` from ``algorithm.camp.dataset_path``; a config built without the task layer
    # takes the committed dataset's, `default_condition_grid`)
    condition_grid: dict[str, list[tuple[float, float]]] | None = None

    def validate(self) -> None:
        """Cross-field checks: with grid sampling, ``condition_grid`` needs every gait and valid pairs."""
        if self.condition_sampling == "grid" and self.condition_grid is not None:
            check_condition_grid(self.condition_grid)


def check_condition_grid(grid: dict[str, list[tuple[float, float]]], path: str = "condition_grid") -> None:
    """Raise ``ConfigError`` naming ``path`` unless ``grid`` has exactly the gaits of the table, each with at least one
    (phi_stance in (0, 1), f > 0 Hz) pair."""
    if sorted(grid) != sorted(GAIT_NAMES):
        raise ConfigError(f"{path}: needs exactly the gaits {list(GAIT_NAMES)} as keys, got {list(grid)}")
    for gait, pairs in grid.items():
        if len(pairs) == 0:
            raise ConfigError(f"{path}.{gait}: needs at least one (phi_stance, f) pair")
        for pair in pairs:
            if not (0.0 < pair[0] < 1.0 and pair[1] > 0.0):
                raise ConfigError(f"{path}.{gait}: {pair!r} must be (phi_stance in (0, 1), f > 0 Hz)")


def default_condition_grid() -> dict[str, list[tuple[float, float]]]:
    """The (phi_stance, f) conditions per gait of the committed CAMP dataset (``resources/robots/go1/
    camp_dataset.npz``, every clip): the grid of a ``GaitCfg`` whose ``condition_grid`` is None."""
    return read_condition_grid(CAMP_DATASET)


def resolved_condition_grid(cfg: GaitCfg) -> dict[str, list[tuple[float, float]]]:
    """``cfg.condition_grid``, or the committed dataset's (:func:`default_condition_grid`) where it is None;
    checked (:func:`check_condition_grid`)."""
    grid = default_condition_grid() if cfg.condition_grid is None else cfg.condition_grid
    check_condition_grid(grid, "gait.condition_grid" + ("" if cfg.condition_grid is not None else f" ({CAMP_DATASET})"))
    return grid


def condition_probabilities(cfg: GaitCfg) -> dict[str, dict[tuple[float, float], float]]:
    """P_A(gait, (phi_stance, f)): how often a *stepping* common env gets each condition, exactly as
    :meth:`GaitClock._sample` draws it with ``condition_sampling="grid"``: a gait uniformly from the entries of
    ``cfg.common_gaits`` (a gait listed twice is drawn twice as often), then one of that gait's pairs of
    :func:`resolved_condition_grid` uniformly (a pair listed twice counts twice). Standing (``standing_prob``)
    replaces the draw independently of it and has no style reward, so the probabilities are conditioned on stepping
    and sum to 1; the adaptive group (fixed gait, not scored by the discriminator) is not included. Pairs are rounded
    to 1e-4 (the grid's convention, `legged_gait.gaits.condition_grid`). ``ValueError`` with
    ``condition_sampling="uniform"`` (continuous conditions: no table)."""
    if cfg.condition_sampling != "grid":
        raise ValueError(f"condition probabilities need condition_sampling='grid', got {cfg.condition_sampling!r}")
    grid = resolved_condition_grid(cfg)
    out: dict[str, dict[tuple[float, float], float]] = {}
    gait_p = 1.0 / len(cfg.common_gaits)
    for gait in cfg.common_gaits:
        pairs = grid[gait]
        probs = out.setdefault(gait, {})
        for stance, freq in pairs:
            key = (round(float(stance), 4), round(float(freq), 4))
            probs[key] = probs.get(key, 0.0) + gait_p / len(pairs)
    return out


# ---------------------------------------------------------------- equations of the paper


def advance_phase(phi1: Tensor, freq: Tensor, dt: float) -> Tensor:
    """phi_1^{t+1} = (phi_1^t + f dt) mod 1. ``phi1``, ``freq`` [Hz]: (N,); returns (N,) in [0, 1)."""
    return torch.remainder(phi1 + freq * dt, 1.0)


def normal_cdf(x: Tensor, sigma: float) -> Tensor:
    """Phi(x, sigma): CDF of N(0, sigma^2) at x."""
    return 0.5 * (1.0 + torch.erf(x / (sigma * math.sqrt(2.0))))


def warped_phase(phases: Tensor, stance: Tensor) -> Tensor:
    """bar phi_i: stance phase [0, phi_stance] -> [0, 0.5], swing (phi_stance, 1) -> (0.5, 1).

    ``phases (N, 4)``, ``stance (N,)`` -> (N, 4).
    """
    s = stance.unsqueeze(-1)
    in_stance = 0.5 * phases / s
    in_swing = 0.5 + 0.5 * (phases - s) / (1.0 - s)
    return torch.where(phases <= s, in_stance, in_swing)


def contact_schedule(phases: Tensor, stance: Tensor, sigma: float) -> Tensor:
    """Desired contact probability C_i^des (paper eq. "contact schedule", from walk-these-ways).

    C = Phi(bar phi) [1 - Phi(bar phi - 0.5)] + Phi(bar phi - 1) [1 - Phi(bar phi - 1.5)], Phi with std
    ``sigma``. ~1 mid-stance, ~0 mid-swing, 0.5 at touch-down (phi = 0) and at lift-off (phi = phi_stance).
    ``phases (N, 4)`` in [0, 1), ``stance (N,)`` in (0, 1) -> (N, 4) in [0, 1].
    """
    pb = warped_phase(phases, stance)
    first = normal_cdf(pb, sigma) * (1.0 - normal_cdf(pb - 0.5, sigma))
    second = normal_cdf(pb - 1.0, sigma) * (1.0 - normal_cdf(pb - 1.5, sigma))
    return first + second


def gait_table(device: torch.device | str = "cpu") -> tuple[Tensor, Tensor]:
    """Per gait id 0..NUM_GAITS (the table's gaits, then standing): offsets (G + 1, 3) and CAMP stance ratios
    (G + 1,)."""
    offsets = torch.tensor([*GAITS.values(), (0.0, 0.0, 0.0)], dtype=torch.float32, device=device)
    stance = torch.tensor([*(CAMP_STANCE[g] for g in GAITS), STANDING_STANCE], dtype=torch.float32, device=device)
    return offsets, stance


def condition_table(cfg: GaitCfg, device: torch.device | str = "cpu") -> tuple[Tensor, Tensor, Tensor]:
    """The condition grid (:func:`resolved_condition_grid`) as padded tensors: stance (G, K), f (G, K) [Hz] (G =
    ``NUM_GAITS`` rows in ``GAIT_NAMES`` order, padded by repeating the last pair) and the number of pairs per gait
    (G,) long. Uniform sampling: one row of
    f = ``freq_range`` low, stance 0.5 (unused)."""
    if cfg.condition_sampling != "grid":
        pairs = [[(0.5, cfg.freq_range[0])] for _ in GAIT_NAMES]
    else:
        grid = resolved_condition_grid(cfg)
        pairs = [[(p[0], p[1]) for p in grid[g]] for g in GAIT_NAMES]
    width = max(len(p) for p in pairs)
    padded = [p + [p[-1]] * (width - len(p)) for p in pairs]
    table = torch.tensor(padded, dtype=torch.float32, device=device)  # (5, K, 2)
    count = torch.tensor([len(p) for p in pairs], dtype=torch.long, device=device)
    return table[..., 0].contiguous(), table[..., 1].contiguous(), count


# ---------------------------------------------------------------- the clock


def _uniform(n: int, rng: Sequence[float], device: torch.device) -> Tensor:
    """(n,) samples uniform in [rng[0], rng[1])."""
    return rng[0] + (rng[1] - rng[0]) * torch.rand(n, device=device)


class GaitClock(TensorState):
    """Per-env gait parameters and phase clock.

    Attributes (all on ``device``): ``phi1 (N,)``, ``offsets (N, 3)``, ``freq (N,)`` [Hz], ``stance (N,)``,
    ``height_cmd (N,)`` [m], ``gait_id (N,)`` long, ``is_common (N,)`` bool (group given at the last
    resample), ``time_since_resample (N,)`` [s].
    """

    _STATE = ("phi1", "offsets", "freq", "stance", "height_cmd", "gait_id", "is_common", "time_since_resample")

    def __init__(self, num_envs: int, cfg: GaitCfg | None = None, device: torch.device | str = "cpu"):
        self.cfg = ensure_checked(cfg or GaitCfg(), "gait")
        self.num_envs = num_envs
        self.device = torch.device(device)
        self._table_offsets, self._table_stance = gait_table(self.device)
        self._common_ids = torch.tensor([GAIT_NAMES.index(g) for g in self.cfg.common_gaits], device=self.device)
        self._grid_stance, self._grid_freq, self._grid_count = condition_table(self.cfg, self.device)
        n, dev = num_envs, self.device
        self.phi1 = torch.zeros(n, device=dev)
        self.gait_id = torch.full((n,), GAIT_NAMES.index(self.cfg.adaptive_gait), dtype=torch.long, device=dev)
        self.offsets = self._table_offsets[self.gait_id].clone()
        self.freq = torch.full((n,), self.cfg.adaptive_freq, device=dev)
        self.stance = torch.full((n,), self.cfg.adaptive_stance, device=dev)
        self.height_cmd = torch.full((n,), self.cfg.adaptive_height, device=dev)
        self.is_common = torch.zeros(n, dtype=torch.bool, device=dev)
        self.time_since_resample = torch.zeros(n, device=dev)

    # ------------------------------------------------------------ per step
    def step(self) -> None:
        """Advance phi_1 by f dt (paper eq. "leg phase compute"); with ``resample_time_s``, re-draw the
        gait parameters (not phi_1) of common envs whose timer ran out, without a host sync."""
        self.phi1.copy_(advance_phase(self.phi1, self.freq, self.cfg.dt))
        self.time_since_resample.add_(self.cfg.dt)
        if self.cfg.resample_time_s is not None:
            self._periodic_resample()

    def phases(self) -> Tensor:
        """(N, 4) leg phases phi_1..phi_4 (FL, FR, RL, RR) in [0, 1)."""
        return leg_phases(self.phi1, self.offsets)

    def contact_des(self) -> Tensor:
        """(N, 4) desired contact C_i^des in [0, 1]; all ones for standing envs (f = 0)."""
        c = contact_schedule(self.phases(), self.stance, self.cfg.sigma)
        return torch.where(self.is_standing().unsqueeze(-1), torch.ones_like(c), c)

    def is_standing(self) -> Tensor:
        """(N,) bool: f == 0 (standing gait)."""
        return self.freq == 0.0

    def gait_obs(self) -> Tensor:
        """(N, 8) g_t = [sin 2 pi phi_1, cos 2 pi phi_1, varphi_2, varphi_3, varphi_4, f, phi_stance, h_b^cmd]
        (`legged_gait.gaits.gait_vector`)."""
        return gait_vector(self.phi1, self.offsets, self.freq, self.stance, self.height_cmd)

    def camp_cond(self) -> Tensor:
        """(N, 5) g^p = (varphi_2, varphi_3, varphi_4, phi_stance, f), the CAMP discriminator's condition."""
        return camp_condition(self.offsets, self.stance, self.freq)

    # ------------------------------------------------------------ sampling
    def _sample(self, is_common: Tensor) -> dict[str, Tensor]:
        """New parameters for ``len(is_common)`` envs: common group per the paper, adaptive group fixed."""
        cfg, dev, m = self.cfg, self.device, is_common.shape[0]
        common_id = self._common_ids[torch.randint(len(self._common_ids), (m,), device=dev)]
        if cfg.condition_sampling == "grid":  # one of the gait's dataset conditions, uniformly
            pick = (torch.rand(m, device=dev) * self._grid_count[common_id]).long()
            pick = torch.minimum(pick, self._grid_count[common_id] - 1)
            common_freq, common_stance = self._grid_freq[common_id, pick], self._grid_stance[common_id, pick]
        else:
            common_freq, common_stance = _uniform(m, cfg.freq_range, dev), _uniform(m, cfg.stance_range, dev)
        standing = is_common & (torch.rand(m, device=dev) < cfg.standing_prob)
        common_id = torch.where(standing, torch.full_like(common_id, STANDING_ID), common_id)
        adaptive_id = torch.full_like(common_id, GAIT_NAMES.index(cfg.adaptive_gait))
        gait_id = torch.where(is_common, common_id, adaptive_id)

        freq = torch.where(is_common, common_freq, torch.full((m,), cfg.adaptive_freq, device=dev))
        stance = torch.where(is_common, common_stance, torch.full((m,), cfg.adaptive_stance, device=dev))
        height = torch.where(
            is_common, _uniform(m, cfg.height_range, dev), torch.full((m,), cfg.adaptive_height, device=dev)
        )
        freq = torch.where(standing, torch.zeros_like(freq), freq)
        stance = torch.where(standing, torch.full_like(stance, STANDING_STANCE), stance)
        phi1 = torch.where(standing, torch.zeros(m, device=dev), torch.rand(m, device=dev))
        return {
            "phi1": phi1,
            "offsets": self._table_offsets[gait_id],
            "freq": freq,
            "stance": stance,
            "height_cmd": height,
            "gait_id": gait_id,
        }

    def resample_where(self, mask: Tensor, is_common: Tensor) -> None:
        """Draw new gaits for the envs in ``mask (N,)`` (episode start; group ``is_common (N,)``), leave the others
        untouched. No index lists, no host sync."""
        new = self._sample(is_common)
        for name, value in new.items():
            old = getattr(self, name)
            old.copy_(torch.where(mask.view(-1, *([1] * (old.dim() - 1))), value, old))
        self.is_common.copy_(torch.where(mask, is_common, self.is_common))
        self.time_since_resample.masked_fill_(mask, 0.0)

    def _periodic_resample(self) -> None:
        """Re-draw f, phi_stance, h_b^cmd and the gait of common envs past ``resample_time_s`` (phi_1 kept)."""
        assert self.cfg.resample_time_s is not None  # called only when it is set
        due = self.is_common & (self.time_since_resample >= self.cfg.resample_time_s - 1e-6)
        new = self._sample(self.is_common)
        for name in ("offsets", "freq", "stance", "height_cmd", "gait_id"):
            old = getattr(self, name)
            mask = due.view(-1, *([1] * (old.dim() - 1)))
            old.copy_(torch.where(mask, new[name], old))
        # phi_1 is kept: a standing env that starts stepping resumes from its frozen phase
        self.time_since_resample.masked_fill_(due, 0.0)

    def set(
        self,
        env_ids: Tensor | None,
        gait: str | Sequence[float],
        freq: float | None = None,
        stance: float | None = None,
        height: float | None = None,
        phi1: float | None = None,
    ) -> None:
        """Fix the gait of ``env_ids`` (None = all) for play/evaluation.

        ``gait``: a name of ``GAITS``, ``"standing"``, or explicit offsets (varphi_2, varphi_3, varphi_4)
        (gait_id = ``CUSTOM_ID``). Defaults: f = 2 Hz (0 for standing), phi_stance = the CAMP ratio of the
        gait (0.5 for custom offsets), h_b^cmd = ``cfg.adaptive_height``, phi_1 unchanged.
        """
        gait_id, offsets, default_stance = self._resolve_gait(gait)
        standing = gait_id == STANDING_ID
        if standing and freq not in (None, 0.0):
            raise ValueError(f"the standing gait has f = 0, got freq={freq}")
        if not standing and freq is not None and freq <= 0.0:
            raise ValueError(f"freq must be > 0 Hz for a stepping gait, got {freq}")
        idx = slice(None) if env_ids is None else env_ids
        self.gait_id[idx] = gait_id
        self.offsets[idx] = torch.tensor(offsets, dtype=torch.float32, device=self.device)
        self.freq[idx] = 0.0 if standing else (2.0 if freq is None else float(freq))
        self.stance[idx] = default_stance if stance is None else float(stance)
        self.height_cmd[idx] = self.cfg.adaptive_height if height is None else float(height)
        if phi1 is not None:
            self.phi1[idx] = float(phi1) % 1.0
        self.time_since_resample[idx] = 0.0

    @staticmethod
    def _resolve_gait(gait: str | Sequence[float]) -> tuple[int, tuple[float, float, float], float]:
        """(gait_id, offsets, default stance) of a gait name, ``"standing"`` or explicit offsets."""
        if isinstance(gait, str):
            if gait == "standing":
                return STANDING_ID, (0.0, 0.0, 0.0), STANDING_STANCE
            if gait not in GAITS:
                raise ValueError(f"unknown gait {gait!r}; choose one of {[*GAITS, 'standing']}")
            return GAIT_NAMES.index(gait), GAITS[gait], CAMP_STANCE[gait]
        offsets = tuple(float(o) % 1.0 for o in gait)
        if len(offsets) != 3:
            raise ValueError(f"explicit gait offsets need 3 values (varphi_2, varphi_3, varphi_4), got {gait!r}")
        return CUSTOM_ID, offsets, 0.5
