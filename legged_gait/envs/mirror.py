"""Left-right mirror of the gait MDP: simulator state, observations, actions, commands and gaits.

The mirror is the reflection about the trunk's sagittal (x-z) plane, ``M = diag(1, -1, 1)``, with the left and right
legs swapped (FL <-> FR, RL <-> RR). How each quantity transforms:

=========================================  ====================================================================
quantity                                   mirror
=========================================  ====================================================================
polar vector (velocity, force, gravity,    ``(x, y, z) -> (x, -y, z)``
position)
axial vector (angular velocity)            ``(x, y, z) -> (-x, y, -z)`` (``det(M) M w``)
joint angle / velocity / action            taken from the mirrored leg; hip abduction (axis x) changes sign,
                                           thigh and calf (axis y) keep it (the nominal pose is symmetric:
                                           hips +-0.1 rad)
command ``(v_x, v_y, omega_z)``            ``(v_x, -v_y, -omega_z)``
base orientation (w, x, y, z)              ``(w, -x, y, -z)`` (``M R M``)
gait (phi_1; varphi_2, varphi_3, varphi_4)  the legs swap phases: the new FL is the old FR, so
                                           ``phi_1' = phi_1 + varphi_2`` and the offsets become
                                           ``(-varphi_2, varphi_4 - varphi_2, varphi_3 - varphi_2) mod 1``; the
                                           five gaits of the paper map onto themselves (walk, trot and pace with
                                           phi_1 shifted by half a cycle)
height scan                                the point at (x, y) takes the value of (x, -y)
=========================================  ====================================================================

The observation maps are derived once per table from the column names of the observation table (the env's,
``env.observation_groups``: a task may bring its own; default `legged_gait.envs.mdp.observations.OBSERVATION_GROUPS`):
a column gets its source column and sign from its name (:func:`mirror_column`); a column whose name says nothing known
raises, so a new observation term must say how it mirrors. The phase columns of the gait groups are not a signed
permutation (they depend on varphi_2) and are mapped by :func:`mirror_phase_columns`. Every map is an involution
(tests/envs/test_mirror.py checks it, and that the MDP commutes with it: observations, rewards and physics).

:func:`augment_mirror` has the signature of rsl-rl's symmetry ``data_augmentation_func``; CAMPPPO's mirror loss
(``algorithm.symmetry``) uses :func:`mirror_observations` and :func:`mirror_actions`.

Light module: torch only (no simulator).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import cast

import torch
from tensordict import TensorDict
from torch import Tensor

from legged_gait.envs.mdp.observations import OBSERVATION_GROUPS, Group, HistoryGroup, ObsGroup
from legged_gait.envs.terrain.height import SCAN_X, SCAN_Y
from legged_gait.robots import go1

__all__ = [
    "GroupMirror",
    "augment_mirror",
    "group_mirror",
    "mirror_actions",
    "mirror_base_quat",
    "mirror_column",
    "mirror_command",
    "mirror_gait",
    "mirror_group",
    "mirror_joints",
    "mirror_leg_name",
    "mirror_observations",
    "mirror_qpos",
    "mirror_qvel",
]

MIRROR_LEG: dict[str, str] = {"FL": "FR", "FR": "FL", "RL": "RR", "RR": "RL"}
#: Sign of each axis under the mirror: polar vectors flip y, axial vectors (angular velocity) flip x and z.
POLAR_SIGN = {"x": 1.0, "y": -1.0, "z": 1.0}
AXIAL_SIGN = {"x": -1.0, "y": 1.0, "z": -1.0}
#: Vector observations by name stem (``<stem>_<axis>``): polar or axial. A new vector term must be added here.
POLAR_VECTORS = ("gravity_b", "lin_vel_b", "ext_force_b", "ext_point_b", "force_w")
AXIAL_VECTORS = ("ang_vel_b",)
#: Joint types whose angle changes sign under the mirror: hip abduction turns about x, an axis in the mirror plane
#: (its angle flips); thigh and calf turn about y, the plane's normal (their angles keep their sign).
SIGN_FLIP_JOINTS = ("hip",)
#: Scalar columns that the mirror leaves as they are, and the command's columns.
INVARIANT_COLUMNS = ("f", "phi_stance", "h_b_cmd", "adaptive")
COMMAND_SIGN = {"v_x_cmd": 1.0, "v_y_cmd": -1.0, "omega_z_cmd": -1.0}
#: Gait phase columns (mapped by `mirror_phase_columns`, not by a signed permutation).
PHASE_COLUMNS = ("sin(2 pi phi_1)", "cos(2 pi phi_1)", "phi_2", "phi_3", "phi_4")
HEIGHT_SCAN_TERM = "height_scan"


def mirror_leg_name(name: str) -> str:
    """``name`` with its leg prefix swapped left <-> right (``"FL_hip_joint" -> "FR_hip_joint"``); others as is."""
    leg = name[:2]
    if leg in MIRROR_LEG and (len(name) == 2 or name[2] == "_"):
        return MIRROR_LEG[leg] + name[2:]
    return name


def _scan_mirror_index(i: int) -> int:
    """Height-scan point mirrored about the base's x axis (points are x-major: ``p = ix * len(SCAN_Y) + iy``)."""
    ix, iy = divmod(i, len(SCAN_Y))
    y = SCAN_Y[iy]
    jy = min(range(len(SCAN_Y)), key=lambda k: abs(SCAN_Y[k] + y))
    if abs(SCAN_Y[jy] + y) > 1e-9:
        raise ValueError(f"the height scan's y points {SCAN_Y} are not symmetric about y = 0")
    assert 0 <= ix < len(SCAN_X)
    return ix * len(SCAN_Y) + jy


def mirror_column(name: str) -> tuple[str, float]:
    """(name of the source column, sign) of observation column ``name``: mirrored[name] = sign * x[source].

    Phase columns (``PHASE_COLUMNS``) return themselves with sign 1 (they are mapped by `mirror_phase_columns`).
    KeyError for a column whose name does not say how it mirrors.
    """
    if name in PHASE_COLUMNS or name in INVARIANT_COLUMNS:
        return name, 1.0
    if name in COMMAND_SIGN:
        return name, COMMAND_SIGN[name]
    if name.startswith(f"{HEIGHT_SCAN_TERM}[") and name.endswith("]"):
        return f"{HEIGHT_SCAN_TERM}[{_scan_mirror_index(int(name[len(HEIGHT_SCAN_TERM) + 1 : -1]))}]", 1.0
    source = mirror_leg_name(name)
    for joint in go1.JOINT_NAMES:  # joint quantities: <leg>_<type>_joint_<what>
        if name.startswith(joint):
            joint_type = joint.split("_")[1]
            return source, -1.0 if joint_type in SIGN_FLIP_JOINTS else 1.0
    stem, _, axis = name.rpartition("_")
    if axis in POLAR_SIGN:
        if any(stem == v or stem.endswith(f"_{v}") for v in POLAR_VECTORS):
            return source, POLAR_SIGN[axis]
        if any(stem == v or stem.endswith(f"_{v}") for v in AXIAL_VECTORS):
            return source, AXIAL_SIGN[axis]
    raise KeyError(
        f"observation column {name!r}: no mirror rule (add its stem to POLAR_VECTORS / AXIAL_VECTORS, or its name to "
        f"INVARIANT_COLUMNS in legged_gait/envs/mirror.py)"
    )


@dataclass(frozen=True)
class GroupMirror:
    """The mirror of one plain observation group: ``out[:, j] = sign[j] * x[:, perm[j]]``, then the phase columns.

    ``phase``: indices of (sin 2 pi phi_1, cos 2 pi phi_1, varphi_2, varphi_3, varphi_4) in the group, -1 where the
    group lacks one (``camp_cond`` has no phi_1); None without phase columns.
    """

    perm: tuple[int, ...]
    sign: tuple[float, ...]
    phase: tuple[int, int, int, int, int] | None = None


def _group_columns(name: str, groups: dict[str, Group]) -> list[str]:
    g = groups[name]
    if isinstance(g, HistoryGroup):
        raise KeyError(f"{name} is a history of {g.source}")
    assert isinstance(g, ObsGroup)
    return g.columns()


def group_mirror(name: str, groups: dict[str, Group] = OBSERVATION_GROUPS) -> GroupMirror:
    """The `GroupMirror` of plain observation group ``name``, from its column names."""
    cols = _group_columns(name, groups)
    index = {c: i for i, c in enumerate(cols)}
    perm, sign = [], []
    for c in cols:
        source, s = mirror_column(c)
        if source not in index:
            raise KeyError(f"observation group {name!r}: column {c!r} mirrors onto {source!r}, which it lacks")
        perm.append(index[source])
        sign.append(s)
    phase = None
    if any(c in index for c in PHASE_COLUMNS):
        if not all(c in index for c in PHASE_COLUMNS[2:]):
            raise KeyError(f"observation group {name!r}: phase columns need all of {PHASE_COLUMNS[2:]}")
        has_clock = [c in index for c in PHASE_COLUMNS[:2]]
        if any(has_clock) and not all(has_clock):
            raise KeyError(f"observation group {name!r}: needs both {PHASE_COLUMNS[:2]} or neither")
        i_sin, i_cos, i_2, i_3, i_4 = (index.get(c, -1) for c in PHASE_COLUMNS)
        phase = (i_sin, i_cos, i_2, i_3, i_4)
    return GroupMirror(tuple(perm), tuple(sign), phase)


#: (id of a table, group, device) -> (the table, perm, sign, phase): the maps of each table are derived once (the
#: table is kept, so its id is not reused while cached).
_MIRROR_CACHE: dict[tuple[int, str, str], tuple[dict, Tensor, Tensor, tuple[int, int, int, int, int] | None]] = {}


def _mirror_tensors(
    name: str, device: str, groups: dict[str, Group] = OBSERVATION_GROUPS
) -> tuple[Tensor, Tensor, tuple[int, int, int, int, int] | None]:
    key = (id(groups), name, device)
    hit = _MIRROR_CACHE.get(key)
    if hit is None or hit[0] is not groups:
        m = group_mirror(name, groups)
        dev = torch.device(device)
        perm = torch.tensor(m.perm, dtype=torch.long, device=dev)
        hit = _MIRROR_CACHE[key] = (groups, perm, torch.tensor(m.sign, device=dev), m.phase)
    return hit[1], hit[2], hit[3]


def mirror_phase_columns(x: Tensor, phase: tuple[int, int, int, int, int]) -> Tensor:
    """A copy of ``x (..., D)`` with its gait phase columns mirrored: varphi' and (sin, cos) of phi_1 + varphi_2.

    ``phase``: column indices of (sin, cos, varphi_2, varphi_3, varphi_4); sin/cos may be -1 (absent).
    """
    i_sin, i_cos, i2, i3, i4 = phase
    out = x.clone()
    o2, o3, o4 = x[..., i2], x[..., i3], x[..., i4]
    out[..., i2] = torch.remainder(-o2, 1.0)
    out[..., i3] = torch.remainder(o4 - o2, 1.0)
    out[..., i4] = torch.remainder(o3 - o2, 1.0)
    if i_sin >= 0:
        angle = 2.0 * math.pi * o2
        s, c = x[..., i_sin], x[..., i_cos]
        out[..., i_sin] = s * torch.cos(angle) + c * torch.sin(angle)  # sin(a + b)
        out[..., i_cos] = c * torch.cos(angle) - s * torch.sin(angle)  # cos(a + b)
    return out


def mirror_group(name: str, x: Tensor, groups: dict[str, Group] = OBSERVATION_GROUPS) -> Tensor:
    """The mirror of observation group ``name``'s values ``x (..., dim)`` (history groups frame by frame)."""
    g = groups[name]
    if isinstance(g, HistoryGroup):
        frames = x.reshape(*x.shape[:-1], g.length, -1)
        return mirror_group(g.source, frames, groups).reshape(x.shape)
    perm, sign, phase = _mirror_tensors(name, str(x.device), groups)
    out = x[..., perm] * sign.to(x.dtype)
    return out if phase is None else mirror_phase_columns(out, phase)


def mirror_observations(obs: TensorDict, groups: dict[str, Group] = OBSERVATION_GROUPS) -> TensorDict:
    """Every group of ``obs`` mirrored (a new TensorDict); KeyError for a group not in the observation table."""
    unknown = [k for k in obs.keys() if k not in groups]
    if unknown:
        raise KeyError(f"mirror_observations: groups {unknown} are not in the observation table {list(groups)}")
    return TensorDict(
        {k: mirror_group(k, cast(Tensor, v), groups) for k, v in obs.items()},
        batch_size=obs.batch_size,
        device=obs.device,
    )


# ---------------------------------------------------------------- joints, actions, commands, gaits, state


JOINT_PERM, JOINT_SIGN = list(go1.MIRROR_JOINT_PERM), list(go1.MIRROR_JOINT_SIGN)  # the robot's table


def mirror_joints(x: Tensor) -> Tensor:
    """Per-joint quantities ``x (..., 12)`` in model order (angles relative to a symmetric pose, velocities, torques,
    actions): from the mirrored leg, hip sign flipped."""
    perm = torch.tensor(JOINT_PERM, dtype=torch.long, device=x.device)
    return x[..., perm] * torch.tensor(JOINT_SIGN, dtype=x.dtype, device=x.device)


def mirror_actions(actions: Tensor) -> Tensor:
    """Actions (..., 12) (offsets from the symmetric nominal pose, symmetric scales): as `mirror_joints`."""
    return mirror_joints(actions)


def mirror_command(command: Tensor) -> Tensor:
    """(v_x, v_y, omega_z) (..., 3) -> (v_x, -v_y, -omega_z)."""
    return command * torch.tensor([1.0, -1.0, -1.0], dtype=command.dtype, device=command.device)


def mirror_gait(phi1: Tensor, offsets: Tensor) -> tuple[Tensor, Tensor]:
    """(phi_1 (...,), offsets (..., 3)) of the mirrored gait: phi_1 + varphi_2 and the offsets of the swapped legs."""
    o2, o3, o4 = offsets.unbind(-1)
    new = torch.stack([-o2, o4 - o2, o3 - o2], dim=-1)
    return torch.remainder(phi1 + o2, 1.0), torch.remainder(new, 1.0)


def mirror_base_quat(quat: Tensor) -> Tensor:
    """Base orientation (w, x, y, z) (..., 4) -> M R M: (w, -x, y, -z)."""
    return quat * torch.tensor([1.0, -1.0, 1.0, -1.0], dtype=quat.dtype, device=quat.device)


def mirror_qpos(qpos: Tensor) -> Tensor:
    """Go1 generalized positions (..., 19) = free joint (pos 3, quat 4) + 12 joints: mirrored about the world's x-z
    plane (y -> -y)."""
    pos = qpos[..., :3] * torch.tensor([1.0, -1.0, 1.0], dtype=qpos.dtype, device=qpos.device)
    return torch.cat([pos, mirror_base_quat(qpos[..., 3:7]), mirror_joints(qpos[..., 7:19])], dim=-1)


def mirror_qvel(qvel: Tensor) -> Tensor:
    """Go1 generalized velocities (..., 18) = free joint (linear, world frame; angular, body frame) + 12 joints."""
    lin = qvel[..., :3] * torch.tensor([1.0, -1.0, 1.0], dtype=qvel.dtype, device=qvel.device)
    ang = qvel[..., 3:6] * torch.tensor([-1.0, 1.0, -1.0], dtype=qvel.dtype, device=qvel.device)
    return torch.cat([lin, ang, mirror_joints(qvel[..., 6:18])], dim=-1)


def augment_mirror(
    env=None, obs: TensorDict | None = None, actions: Tensor | None = None
) -> tuple[TensorDict | None, Tensor | None]:
    """rsl-rl's symmetry ``data_augmentation_func``: ``[x; mirror(x)]`` along the batch for ``obs`` and ``actions``
    (None stays None). The observation maps are those of ``env``'s table (``env.observation_groups``: the run's);
    an env without one (or None): the default table."""
    groups = getattr(env, "observation_groups", None) or OBSERVATION_GROUPS
    obs_aug = None if obs is None else cast(TensorDict, torch.cat([obs, mirror_observations(obs, groups)], dim=0))
    act_aug = None if actions is None else torch.cat([actions, mirror_actions(actions)], dim=0)
    return obs_aug, act_aug
