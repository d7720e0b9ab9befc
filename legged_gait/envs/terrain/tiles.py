"""Tile generators of the terrain kinds (pure numpy, metres, tile-local coordinates), and bilinear interpolation.

Heightfield tiles return node heights ``(n+1, n+1)`` at spacing ``res`` over the tile (local x/y in [0, size]);
box tiles return boxes ``(K, 2, 3)`` = (centre, half size) in tile-centred xy, standing on z = 0. A terrain kind
(`legged_gait.envs.terrain.kinds`) pairs one of these with its type and level parameter.
"""

from __future__ import annotations

import math

import numpy as np

_EPS = 1e-6


def bilinear(heights: np.ndarray, origin: np.ndarray, res: float, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Bilinear interpolation of a node grid ``heights`` (nx, ny) at points ``x, y`` (m), clamped at the edges."""
    nx, ny = heights.shape
    u = np.clip((np.asarray(x, dtype=np.float64) - origin[0]) / res, 0.0, nx - 1)
    v = np.clip((np.asarray(y, dtype=np.float64) - origin[1]) / res, 0.0, ny - 1)
    c = np.minimum(np.floor(u).astype(np.int64), max(nx - 2, 0))
    r = np.minimum(np.floor(v).astype(np.int64), max(ny - 2, 0))
    c1, r1 = np.minimum(c + 1, nx - 1), np.minimum(r + 1, ny - 1)
    fu, fv = u - c, v - r
    h0 = heights[c, r] * (1 - fu) + heights[c1, r] * fu
    h1 = heights[c, r1] * (1 - fu) + heights[c1, r1] * fu
    return h0 * (1 - fv) + h1 * fv


def _quantize(value: float, q: float) -> float:
    """Round ``value`` to a multiple of ``q``."""
    return round(value / q) * q


# ----------------------------------------------------------------------------------------------------------
# heightfield tiles: node heights (n+1, n+1) at spacing ``res`` over the tile, local x/y in [0, size]


def _tile_nodes(size: float, res: float) -> tuple[np.ndarray, np.ndarray]:
    n = int(round(size / res))
    t = np.arange(n + 1) * res
    return np.meshgrid(t, t, indexing="ij")


def rough_tile(rng: np.random.Generator, size: float, res: float, amplitude: float, cell: float) -> np.ndarray:
    """Uniform noise in [-amplitude, amplitude] drawn every ``cell`` m, bilinear in between, shifted by
    +amplitude so the heights lie in [0, 2 amplitude]. Returns (n+1, n+1) node heights (m), n = size/res."""
    m = int(math.ceil(size / cell - _EPS)) + 1
    coarse = rng.uniform(-amplitude, amplitude, size=(m, m))
    x, y = _tile_nodes(size, res)
    return bilinear(coarse, np.zeros(2), cell, x, y) + amplitude


def slope_tile(size: float, res: float, slope: float, platform: float, pit: bool) -> np.ndarray:
    """Pyramid with planar faces inclined by ``slope`` (rad) and a flat ``platform`` (m) square at the centre.
    ``pit=False``: the centre is the summit and the edges are at 0; ``pit=True``: the centre is at 0 and the
    edges at ``tan(slope) (size - platform) / 2``. Returns (n+1, n+1) node heights (m)."""
    x, y = _tile_nodes(size, res)
    d = np.maximum(np.abs(x - size / 2), np.abs(y - size / 2))  # Chebyshev distance from the centre
    d = np.clip(d, platform / 2, size / 2)
    t = math.tan(slope)
    return t * (d - platform / 2) if pit else t * (size / 2 - d)


def wave_tile(size: float, res: float, amplitude: float, wavelength: float) -> np.ndarray:
    """Waves ``A (1 + (sin(k x) + sin(k y)) / 2)``, k = 2 pi / wavelength, heights in [0, 2A] (m).
    Returns (n+1, n+1) node heights (m)."""
    x, y = _tile_nodes(size, res)
    k = 2.0 * math.pi / wavelength
    return amplitude * (1.0 + 0.5 * (np.sin(k * x) + np.sin(k * y)))


# ----------------------------------------------------------------------------------------------------------
# box tiles: boxes as (centre (K, 3), half size (K, 3)) in tile-centred xy, standing on z = 0


def _num_steps(size: float, platform: float, width: float) -> int:
    return int(math.floor((size - platform) / (2 * width) + _EPS))


def pyramid_stairs_boxes(size: float, step_width: float, step_height: float, platform: float) -> np.ndarray:
    """Stairs rising towards the tile centre (robot walking out goes down): the outer ring of width
    ``step_width`` is the ground, step k = 1..n is a nested box of half side ``size/2 - k step_width`` and
    top ``k step_height``; n = floor((size - platform) / (2 step_width)). Returns (n, 2, 3) [centre, half]."""
    n = _num_steps(size, platform, step_width)
    out = np.zeros((n, 2, 3))
    for k in range(1, n + 1):
        half = size / 2 - k * step_width
        out[k - 1] = [[0.0, 0.0, k * step_height / 2], [half, half, k * step_height / 2]]
    return out


def pit_stairs_boxes(size: float, step_width: float, step_height: float, platform: float) -> np.ndarray:
    """Stairs rising away from the tile centre (robot walking out goes up): the centre platform (half side
    q = size/2 - n step_width) is the ground, ring k = 1..n (Chebyshev distance in [q+(k-1)w, q+kw], the
    last one reaching the tile edge) has top ``k step_height`` and is made of 4 boxes. Returns (4n, 2, 3)."""
    n = _num_steps(size, platform, step_width)
    q = size / 2 - n * step_width
    boxes = []
    for k in range(1, n + 1):
        a, b = q + (k - 1) * step_width, q + k * step_width
        hz = k * step_height / 2
        mid, thick = (a + b) / 2, (b - a) / 2
        for s in (-1.0, 1.0):
            boxes.append([[s * mid, 0.0, hz], [thick, b, hz]])  # x sides, full length in y
            boxes.append([[0.0, s * mid, hz], [a, thick, hz]])  # y sides, between the x sides
    return np.array(boxes).reshape(-1, 2, 3)


def discrete_boxes(
    rng: np.random.Generator,
    size: float,
    height: float,
    num_blocks: int,
    block_size: tuple[float, float],
    platform: float,
    quantum: float,
) -> np.ndarray:
    """``num_blocks`` random rectangular blocks (sides in ``block_size``, heights uniform in [height/2, height])
    inside the tile, none overlapping the centre ``platform`` square; corners on a ``quantum`` grid (the
    height-map spacing, so the map is exact). Overlaps between blocks are allowed (the surface is the max).
    Returns (num_blocks, 2, 3); fewer if a block cannot be placed after 100 tries."""
    boxes = []
    half = size / 2
    cells = int(round(size / quantum))
    for _ in range(num_blocks):
        for _try in range(100):
            sx = max(_quantize(rng.uniform(*block_size), quantum), quantum)
            sy = max(_quantize(rng.uniform(*block_size), quantum), quantum)
            x0 = -half + quantum * rng.integers(0, cells - int(round(sx / quantum)) + 1)
            y0 = -half + quantum * rng.integers(0, cells - int(round(sy / quantum)) + 1)
            p = platform / 2
            if x0 < p - _EPS and x0 + sx > -p + _EPS and y0 < p - _EPS and y0 + sy > -p + _EPS:
                continue  # overlaps the spawn platform
            h = rng.uniform(0.5 * height, height)
            boxes.append([[x0 + sx / 2, y0 + sy / 2, h / 2], [sx / 2, sy / 2, h / 2]])
            break
    return np.array(boxes).reshape(-1, 2, 3)
