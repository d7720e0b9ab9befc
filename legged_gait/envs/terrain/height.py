"""Batched terrain height queries on the device (torch), and the 187-point height scan of the paper.

The scan grid is legged_gym's: 17 x 11 points, x in [-0.8, 0.8], y in [-0.5, 0.5] at 0.1 m in the base
frame, rotated by the base yaw only. Point ``p = ix * 11 + iy`` is at ``(SCAN_X[ix], SCAN_Y[iy])``
(x-major order).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import torch

from legged_gait.envs.terrain.generator import Terrain

SCAN_X = tuple(round(-0.8 + 0.1 * i, 10) for i in range(17))  # m, base-frame x of the scan columns
SCAN_Y = tuple(round(-0.5 + 0.1 * i, 10) for i in range(11))  # m, base-frame y of the scan rows
NUM_SCAN_POINTS = len(SCAN_X) * len(SCAN_Y)  # 187


def scan_points(num_envs: int, device: str | torch.device = "cpu") -> torch.Tensor:
    """Base-frame xy of the scan points, ``(num_envs, 187, 2)`` float32 (m), x-major (see module doc)."""
    gx, gy = torch.meshgrid(
        torch.tensor(SCAN_X, dtype=torch.float32), torch.tensor(SCAN_Y, dtype=torch.float32), indexing="ij"
    )
    pts = torch.stack([gx.reshape(-1), gy.reshape(-1)], dim=-1).to(device)
    return pts.unsqueeze(0).expand(num_envs, -1, -1).contiguous()


class HeightMap:
    """Terrain height lookups on ``device`` from a dense node grid.

    ``heights[ix, iy]`` (m, shape (nx, ny)) is the terrain height at ``origin + (ix, iy) * resolution``;
    queries outside the grid are clamped to its edge (the generator keeps the edge at ground level).

    Args:
        heights: (nx, ny) heights, m.
        origin: (2,) world xy of node [0, 0], m.
        resolution: node spacing, m.
        device: torch device of the map and of all results.
        mode: ``"bilinear"`` (default) or ``"nearest"`` node.
    """

    def __init__(
        self,
        heights: np.ndarray | torch.Tensor,
        origin: np.ndarray | tuple[float, float],
        resolution: float,
        device: str | torch.device = "cpu",
        mode: Literal["bilinear", "nearest"] = "bilinear",
    ) -> None:
        if mode not in ("bilinear", "nearest"):
            raise ValueError(f"mode {mode!r}: choose 'bilinear' or 'nearest'")
        h = torch.as_tensor(np.asarray(heights, dtype=np.float32) if not torch.is_tensor(heights) else heights)
        if h.ndim != 2 or min(h.shape) < 2:
            raise ValueError(f"heights must be (nx, ny) with nx, ny >= 2, got {tuple(h.shape)}")
        self.device = torch.device(device)
        self.heights = h.to(device=self.device, dtype=torch.float32).contiguous()
        self.nx, self.ny = self.heights.shape
        self._flat = self.heights.reshape(-1)
        self.origin = torch.as_tensor(np.asarray(origin, dtype=np.float32), device=self.device)
        self.resolution = float(resolution)
        self.mode = mode
        self._scan_base = scan_points(1, self.device)[0]  # (187, 2)

    @classmethod
    def from_terrain(
        cls, terrain: Terrain, device: str | torch.device = "cpu", mode: Literal["bilinear", "nearest"] = "bilinear"
    ) -> HeightMap:
        """The height map of a generated :class:`Terrain`."""
        return cls(terrain.height_map, terrain.height_map_origin, terrain.height_map_resolution, device, mode)

    def query(self, points_xy: torch.Tensor) -> torch.Tensor:
        """Terrain height (m) under world points ``points_xy`` (..., 2) -> (...), clamped at the map's edge."""
        p = points_xy.to(device=self.device, dtype=torch.float32)
        u = ((p[..., 0] - self.origin[0]) / self.resolution).clamp(0.0, self.nx - 1)
        v = ((p[..., 1] - self.origin[1]) / self.resolution).clamp(0.0, self.ny - 1)
        if self.mode == "nearest":
            idx = torch.round(u).long() * self.ny + torch.round(v).long()
            return self._flat[idx]
        i0 = u.floor().long().clamp(max=self.nx - 2)
        j0 = v.floor().long().clamp(max=self.ny - 2)
        fu, fv = u - i0, v - j0
        base = i0 * self.ny + j0
        h00 = self._flat[base]
        h01 = self._flat[base + 1]
        h10 = self._flat[base + self.ny]
        h11 = self._flat[base + self.ny + 1]
        h0 = h00 + fu * (h10 - h00)
        h1 = h01 + fu * (h11 - h01)
        return h0 + fv * (h1 - h0)

    def scan_points_world(self, base_pos: torch.Tensor, base_yaw: torch.Tensor) -> torch.Tensor:
        """World xy of the scan points, (N, 187, 2) (m), for base positions (N, 3) and yaw angles (N,) (rad)."""
        pos = base_pos.to(device=self.device, dtype=torch.float32)
        yaw = base_yaw.to(device=self.device, dtype=torch.float32)
        c, s = torch.cos(yaw)[:, None], torch.sin(yaw)[:, None]
        px, py = self._scan_base[:, 0], self._scan_base[:, 1]
        x = c * px - s * py + pos[:, 0:1]
        y = s * px + c * py + pos[:, 1:2]
        return torch.stack([x, y], dim=-1)

    def scan(self, base_pos: torch.Tensor, base_yaw: torch.Tensor) -> torch.Tensor:
        """Terrain heights (m) under the 187 scan points, (N, 187), for base positions (N, 3), yaw (N,) (rad)."""
        return self.query(self.scan_points_world(base_pos, base_yaw))
