"""The gaits of the task: one table, and every name, label and layout derived from it.

A gait is four periodic leg phases phi_i in [0, 1) for the legs FL, FR, RL, RR: phi_1 advances with the stepping
frequency f [Hz], the other legs follow with constant offsets (varphi_2, varphi_3, varphi_4) (paper, Sec. "Latent
Space"); a leg is in stance while phi_i <= phi_stance. A row of :data:`GAIT_TABLE` holds

* ``name``: the gait's name in configs, worlds, command curricula, logs and on the command line (``"trot"``);
* ``offsets``: (varphi_2, varphi_3, varphi_4);
* ``camp_stance``: the stance ratio phi_stance of the paper's CAMP table (the default stance of a commanded gait);
* ``label``: its name in tables and plots (``"Trotting"``);
* ``dataset_name``: its name in the CAMP dataset's ``gait_names`` (``"trotting"``).

Adding a gait is one row here plus a regenerated CAMP dataset with clips of it: the conditions (phi_stance, f) the
common group is commanded come from the dataset the run trains with (``legged_gait.tasks.resolve_condition_grid``),
so a gait without clips is refused where the configs are resolved.

Gait ids: ``0 .. NUM_GAITS - 1`` in table order, then ``STANDING_ID`` (f = 0, all feet in contact) and
``CUSTOM_ID`` = -1 (explicit offsets). This module is the ground floor: it imports nothing of the package, and
not torch (the table tools, `analysis/tables.py`, stay light): the layouts take torch tensors where torch is loaded.

The layouts used by the env, the analysis rollout and the deploy side alike (numpy arrays or torch tensors):
:func:`leg_phases`, :func:`gait_vector` (g_t) and :func:`camp_condition` (g^p).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, overload

import numpy as np

if TYPE_CHECKING:
    from torch import Tensor


@dataclass(frozen=True)
class Gait:
    """One gait of the task (see the module docstring)."""

    name: str
    offsets: tuple[float, float, float]
    camp_stance: float
    label: str
    dataset_name: str


#: The gaits, in gait-id order (paper, Sec. "Latent Space" and Table "Motion dataset of CAMP").
GAIT_TABLE: tuple[Gait, ...] = (
    Gait("walk", (0.5, 0.25, 0.75), 0.75, "Walking", "walking"),
    Gait("trot", (0.5, 0.5, 0.0), 0.5, "Trotting", "trotting"),
    Gait("pace", (0.5, 0.0, 0.5), 0.5, "Pacing", "pacing"),
    Gait("pronk", (0.0, 0.0, 0.0), 0.5, "Pronking", "pronking"),
    Gait("bound", (0.0, 0.5, 0.5), 0.5, "Bounding", "bounding"),
)

GAIT_NAMES: tuple[str, ...] = tuple(g.name for g in GAIT_TABLE)
NUM_GAITS = len(GAIT_TABLE)
#: name -> (varphi_2, varphi_3, varphi_4)
GAITS: dict[str, tuple[float, float, float]] = {g.name: g.offsets for g in GAIT_TABLE}
#: name -> phi_stance of the CAMP table
CAMP_STANCE: dict[str, float] = {g.name: g.camp_stance for g in GAIT_TABLE}
#: name -> label of tables and plots
GAIT_LABELS: dict[str, str] = {g.name: g.label for g in GAIT_TABLE}
#: CAMP dataset name -> name
ENV_GAIT_NAMES: dict[str, str] = {g.dataset_name: g.name for g in GAIT_TABLE}
#: CAMP dataset name -> (varphi_2, varphi_3, varphi_4, phi_stance), the paper's table of the dataset
CAMP_GAITS: dict[str, tuple[float, float, float, float]] = {
    g.dataset_name: (*g.offsets, g.camp_stance) for g in GAIT_TABLE
}

STANDING = "standing"  # the standing gait: f = 0, offsets 0, every foot in contact
STANDING_ID = NUM_GAITS  # gait_id of the standing gait
CUSTOM_ID = -1  # gait_id after ``GaitClock.set`` with explicit offsets
STANDING_STANCE = 0.5  # phi_stance shown in the observation of a standing env (not used by C_des)
#: gaits a world, a play segment or the deploy side can name: the table's and standing
WORLD_GAITS: tuple[str, ...] = (*GAIT_NAMES, STANDING)

if TYPE_CHECKING:  # the type checker sees names; the config checker sees the table's choices
    GaitName = str
    WorldGait = str
else:
    GaitName = Literal[GAIT_NAMES]
    WorldGait = Literal[WORLD_GAITS]


def gait(name: str) -> Gait:
    """The table row of ``name``; ``ValueError`` naming the allowed names otherwise."""
    for g in GAIT_TABLE:
        if g.name == name:
            return g
    raise ValueError(f"unknown gait {name!r}; choose one of {list(GAIT_NAMES)}")


# ---------------------------------------------------------------- layouts (numpy or torch)


def _is_tensor(x: Any) -> bool:
    """A torch tensor (torch is not imported here: a tensor exists only where the caller loaded torch)."""
    torch = sys.modules.get("torch")
    return torch is not None and isinstance(x, torch.Tensor)


@overload
def leg_phases(phi1: Tensor, offsets: Tensor) -> Tensor: ...
@overload
def leg_phases(phi1: np.ndarray, offsets: np.ndarray) -> np.ndarray: ...
def leg_phases(phi1: Any, offsets: Any) -> Any:
    """phi_i = (phi_1 + varphi_i) mod 1 (paper eq. "leg phase compute"): ``phi1 (...)``, ``offsets (..., 3)`` ->
    ``(..., 4)`` phases of FL, FR, RL, RR. Torch tensors or numpy arrays (``phi1`` need not lie in [0, 1))."""
    if _is_tensor(phi1):
        import torch

        full = torch.cat([torch.zeros_like(phi1).unsqueeze(-1), offsets], dim=-1)
        return torch.remainder(phi1.unsqueeze(-1) + full, 1.0)
    phi1_np = np.asarray(phi1, dtype=np.float64)
    offsets_np = np.asarray(offsets, dtype=np.float64)
    full_np = np.concatenate([np.zeros((*offsets_np.shape[:-1], 1)), offsets_np], axis=-1)
    return np.mod(phi1_np[..., None] + full_np, 1.0)


@overload
def gait_vector(phi1: Tensor, offsets: Any, freq: Any, stance: Any, height: Any) -> Tensor: ...
@overload
def gait_vector(phi1: float | np.ndarray, offsets: Any, freq: Any, stance: Any, height: Any) -> np.ndarray: ...
def gait_vector(phi1: Any, offsets: Any, freq: Any, stance: Any, height: Any) -> Any:
    """g_t = [sin 2 pi phi_1, cos 2 pi phi_1, varphi_2, varphi_3, varphi_4, f, phi_stance, h_b^cmd] (paper eq. "gait
    parameters"; the ``gait`` observation group).

    Torch: ``phi1 (B,)``, ``offsets (B, 3)`` or ``(3,)``, ``freq``, ``stance``, ``height`` ``(B,)`` or scalars ->
    ``(B, 8)`` in ``phi1``'s dtype and device. Numpy / floats: one world, ``phi1`` a scalar -> ``(8,)`` float32
    (computed in float64).
    """
    if _is_tensor(phi1):
        import torch

        b = phi1.shape[0]
        angle = 2.0 * math.pi * phi1

        def col(x: Any) -> Tensor:
            return torch.as_tensor(x, dtype=phi1.dtype, device=phi1.device).expand(b)

        offs = torch.as_tensor(offsets, dtype=phi1.dtype, device=phi1.device).expand(b, 3)
        return torch.stack(
            [torch.sin(angle), torch.cos(angle), *offs.unbind(-1), col(freq), col(stance), col(height)], dim=-1
        )
    a = 2.0 * math.pi * float(phi1)
    offs_np = np.asarray(offsets, dtype=np.float64).reshape(3)
    return np.array([math.sin(a), math.cos(a), *offs_np, float(freq), float(stance), float(height)], dtype=np.float32)


@overload
def camp_condition(offsets: Tensor, stance: Tensor, freq: Tensor) -> Tensor: ...
@overload
def camp_condition(offsets: Any, stance: Any, freq: Any) -> np.ndarray: ...
def camp_condition(offsets: Any, stance: Any, freq: Any) -> Any:
    """g^p = (varphi_2, varphi_3, varphi_4, phi_stance, f): the CAMP discriminator's condition and the dataset's
    ``gait_params`` layout. Torch: ``offsets (N, 3)``, ``stance``, ``freq`` ``(N,)`` -> ``(N, 5)``; numpy: one
    condition -> ``(5,)`` float64."""
    if _is_tensor(offsets):
        import torch

        return torch.cat([offsets, stance.unsqueeze(-1), freq.unsqueeze(-1)], dim=-1)
    return np.array([*np.asarray(offsets, dtype=np.float64).reshape(3), float(stance), float(freq)], dtype=np.float64)


# ---------------------------------------------------------------- conditions of a dataset


def condition_grid(gait_names: Any, gait_params: Any) -> dict[str, list[tuple[float, float]]]:
    """Sorted distinct (phi_stance, f [Hz]) conditions per gait name (dataset names mapped by
    :data:`ENV_GAIT_NAMES`, others kept) of clips with ``gait_names (C,)`` and ``gait_params (C, 5)``
    (:func:`camp_condition` layout), rounded to 1e-4: the ``GaitCfg.condition_grid`` that matches those clips."""
    grid: dict[str, set[tuple[float, float]]] = {}
    for name, params in zip(gait_names, gait_params, strict=True):
        key = ENV_GAIT_NAMES.get(str(name), str(name))
        grid.setdefault(key, set()).add((round(float(params[3]), 4), round(float(params[4]), 4)))
    return {k: sorted(v) for k, v in grid.items()}
