"""What the two simulator backends share: the backend names, the one argument check and the name lookups.

`legged_gait.sim.make_sim` picks the backend (``"auto"``: native MuJoCo on the CPU, mujoco-warp on CUDA) and builds
`BatchSim` (mujoco-warp, `sim/batch_sim.py`) or `NativeBatchSim` (native MuJoCo, `sim/native.py`); both subclass
:class:`SimBase`, which holds the interface they share (views, names -> indices) and imports neither backend.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
import torch

#: the ``backend`` argument of `make_sim` (``EnvCfg.sim.backend``)
BACKENDS = ("auto", "mujoco", "warp")
#: Model fields that domain randomization may set per world (leading batch dim = num_envs).
RANDOMIZABLE_FIELDS = ("geom_friction", "body_mass", "body_ipos", "actuator_gainprm", "actuator_biasprm")


def resolve_backend(backend: str, device: str | torch.device) -> str:
    """``"mujoco"`` or ``"warp"`` for a requested ``backend`` on ``device`` (``"auto"``: mujoco on the CPU)."""
    if backend not in BACKENDS:
        raise ValueError(f"backend: {backend!r} is not allowed; choose from {list(BACKENDS)}")
    try:
        is_cpu = torch.device(device).type == "cpu"
    except RuntimeError:
        is_cpu = False  # an unknown device: the Warp backend names it in its error
    if backend == "auto":
        return "mujoco" if is_cpu else "warp"
    if backend == "mujoco" and not is_cpu:
        raise ValueError(
            f"backend: 'mujoco' (native MuJoCo) runs on the CPU only, got device {str(device)!r}; "
            f"use backend 'warp' or 'auto' there (allowed: {list(BACKENDS)})"
        )
    return backend


def check_sim_args(
    num_envs: int, decimation: int, randomized_fields: Sequence[str], nthread: int | None = None
) -> None:
    """The argument check of both backends: ``ValueError`` naming the argument."""
    if num_envs < 1:
        raise ValueError(f"num_envs: must be >= 1, got {num_envs}")
    if decimation < 1:
        raise ValueError(f"decimation: must be >= 1, got {decimation}")
    unknown = sorted(set(randomized_fields) - set(RANDOMIZABLE_FIELDS))
    if unknown:
        raise ValueError(f"randomized_fields: {unknown} not allowed; choose from {list(RANDOMIZABLE_FIELDS)}")
    if nthread is not None and nthread < 1:
        raise ValueError(f"nthread: must be >= 1, got {nthread}")


@dataclass(frozen=True)
class SimArgs:
    """The options of a batch simulator, one set for both backends (`make_sim` builds it once and hands it to the
    backend it picks; each backend reads the fields it uses).

    Args:
        decimation: physics substeps per `step()` call.
        nconmax: contacts allocated per world (Warp; all worlds share one pool of ``nconmax * num_envs``).
        njmax: constraint rows allocated per world (Warp).
        randomized_fields: model fields given a per-world copy (see `RANDOMIZABLE_FIELDS`).
        use_graph: capture `step()` and `reset()` as CUDA graphs (Warp; ignored on the CPU).
        nthread: threads of the native rollout pool (default: one per usable core).
        model_pool_bytes: memory for the native backend's per-world model copies when ``randomized_fields`` is not
            empty.
    """

    decimation: int = 4
    nconmax: int = 32
    njmax: int = 160
    randomized_fields: Sequence[str] = ()
    use_graph: bool = True
    nthread: int | None = None
    model_pool_bytes: int = 512 << 20

    def __post_init__(self) -> None:
        object.__setattr__(self, "randomized_fields", tuple(self.randomized_fields))

    def check(self, num_envs: int) -> None:
        """The one argument check (`check_sim_args`): ``ValueError`` naming the argument."""
        check_sim_args(num_envs, self.decimation, self.randomized_fields, self.nthread)


class SimBase:
    """`num_envs` copies of one MuJoCo model stepped together: the interface of both backends.

    Torch views (all shaped ``(num_envs, ...)``, float32 unless said): ``qpos (N, nq)``, ``qvel (N, nv)``,
    ``qacc (N, nv)``, ``ctrl (N, nu)``, ``actuator_force (N, nu)``, ``xpos (N, nbody, 3)``,
    ``xquat (N, nbody, 4)`` (w, x, y, z), ``site_xpos (N, nsite, 3)``, ``sensordata (N, nsensordata)``,
    ``xfrc_applied (N, nbody, 6)`` (force, torque in world frame, applied at the body's COM),
    ``overflow (N,)`` int32 bitmask of `mujoco_warp.OverflowType` since the world's last reset
    (`overflowed()` tells which worlds lost contacts or constraints and must be reset); ``model_fields`` /
    ``default_fields``: the per-world model fields (``randomized_fields``) and their defaults.
    """

    backend: str
    mjm: mujoco.MjModel
    num_envs: int
    decimation: int
    torch_device: torch.device
    is_cuda: bool
    use_graph: bool
    qpos: torch.Tensor
    qvel: torch.Tensor
    qacc: torch.Tensor
    ctrl: torch.Tensor
    actuator_force: torch.Tensor
    sensordata: torch.Tensor
    xfrc_applied: torch.Tensor
    overflow: torch.Tensor
    model_fields: dict[str, torch.Tensor]
    default_fields: dict[str, torch.Tensor]

    # ------------------------------------------------------------------ names -> indices
    def body_id(self, name: str) -> int:
        return self._id(mujoco.mjtObj.mjOBJ_BODY, name)

    def geom_id(self, name: str) -> int:
        return self._id(mujoco.mjtObj.mjOBJ_GEOM, name)

    def _id(self, obj: mujoco.mjtObj, name: str) -> int:
        i = mujoco.mj_name2id(self.mjm, obj, name)
        if i < 0:
            raise KeyError(f"{obj.name[6:].lower()} {name!r} is not in the model")
        return i

    def sensor(self, name: str) -> torch.Tensor:
        """Torch view ``(N, dim)`` of one named sensor's slice of ``sensordata`` (no copy)."""
        i = self._id(mujoco.mjtObj.mjOBJ_SENSOR, name)
        adr, dim = int(self.mjm.sensor_adr[i]), int(self.mjm.sensor_dim[i])
        return self.sensordata[:, adr : adr + dim]

    def sensor_slices(self, names: Sequence[str]) -> torch.Tensor:
        """Index tensor into ``sensordata`` columns for several same-sized sensors: ``(len(names), dim)``."""
        cols = []
        for n in names:
            i = self._id(mujoco.mjtObj.mjOBJ_SENSOR, n)
            adr, dim = int(self.mjm.sensor_adr[i]), int(self.mjm.sensor_dim[i])
            cols.append(np.arange(adr, adr + dim))
        return torch.as_tensor(np.stack(cols), device=self.torch_device, dtype=torch.long)

    # ------------------------------------------------------------------ the backends' methods
    def step(self) -> None:
        """``decimation`` physics substeps of every world."""
        raise NotImplementedError

    def forward(self, mask: torch.Tensor | None = None) -> None:
        """Positions, sensors and derived quantities of the worlds in ``mask`` (all if None) from their state."""
        raise NotImplementedError

    def reset_where(
        self,
        mask: torch.Tensor,
        qpos: torch.Tensor,
        qvel: torch.Tensor,
        ctrl: torch.Tensor | None = None,
    ) -> None:
        """Set the state of the worlds in ``mask (N,)`` bool (rows of ``qpos``/``qvel``/``ctrl`` outside it are
        ignored) and clear their overflow."""
        raise NotImplementedError

    def overflowed(self) -> torch.Tensor:
        """``(N,)`` bool: worlds that lost contacts/constraints since their last reset."""
        raise NotImplementedError
