"""Batched rotation helpers; quaternions are (w, x, y, z) as in MuJoCo."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import torch
from torch import Tensor


def quat_to_mat(q: Tensor) -> Tensor:
    """(..., 4) unit quaternions -> (..., 3, 3) rotation matrices (body -> world)."""
    w, x, y, z = q.unbind(-1)
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
    rows = (
        torch.stack([1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy)], -1),
        torch.stack([2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx)], -1),
        torch.stack([2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy)], -1),
    )
    return torch.stack(rows, -2)


def rotate_inverse(rot: Tensor, v: Tensor) -> Tensor:
    """World vectors ``v (..., 3)`` expressed in the body frame of ``rot (..., 3, 3)``: R^T v."""
    return torch.einsum("...ji,...j->...i", rot, v)


def rotate(rot: Tensor, v: Tensor) -> Tensor:
    """Body vectors ``v (..., 3)`` expressed in the world frame: R v."""
    return torch.einsum("...ij,...j->...i", rot, v)


def yaw_from_quat(q: Tensor) -> Tensor:
    """(..., 4) -> (...) yaw angle [rad] (rotation about world z)."""
    w, x, y, z = q.unbind(-1)
    return torch.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def quat_from_yaw(yaw: Tensor) -> Tensor:
    """(...) yaw [rad] -> (..., 4) quaternion (w, x, y, z)."""
    half = 0.5 * yaw
    zeros = torch.zeros_like(half)
    return torch.stack([torch.cos(half), zeros, zeros, torch.sin(half)], -1)


def uniform(shape, lo: float, hi: float, device, generator: torch.Generator | None = None) -> Tensor:
    """Uniform samples in [lo, hi)."""
    return lo + (hi - lo) * torch.rand(shape, device=device, generator=generator)


def vec3(values: Iterable[Any]) -> tuple[float, float, float]:
    """``(x, y, z)`` floats of a 3-vector (a command, an offset triple); ``ValueError`` for another length."""
    x, y, z = (float(v) for v in values)
    return x, y, z
