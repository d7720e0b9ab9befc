"""Tile generators of the terrain kinds (pure numpy, metres, tile-local coordinates), and bilinear interpolation.

Heightfield tiles return node heights ``(n+1, n+1)`` at spacing ``res`` over the tile (local x/y in [0, size]);
box tiles return boxes ``(K, 2, 3)`` = (centre, half size) in tile-centred xy whose top faces are the surface, every
box reaching down to z = ``bottom`` (the generator's ground plane). A terrain kind (`legged_gait.envs.terrain.kinds`)
pairs one of these with its type and level parameter.

Every tile is at z = 0 on its whole edge (legged_gym's rule), so neighbouring tiles meet without a wall whatever
their kinds and levels: summits rise above 0, pits sink below it, rough and wave tiles fade to 0 over a band along
their edges. Only discrete blocks may stand on a tile's edge (a step no higher than the tile's own blocks).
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


def edge_blend(size: float, res: float, band: float) -> np.ndarray:
    """Weights (n+1, n+1) in [0, 1] that fade a tile to 0 at its edge: ``s(x) s(y)``, ``s`` the smoothstep of the
    distance to the nearer edge over ``band`` (m, > 0): 0 on the edge, 1 from ``band`` inwards, C1 in between."""
    x, y = _tile_nodes(size, res)

    def s(t: np.ndarray) -> np.ndarray:
        u = np.clip(np.minimum(t, size - t) / band, 0.0, 1.0)
        return u * u * (3.0 - 2.0 * u)

    return s(x) * s(y)


def rough_tile(
    rng: np.random.Generator, size: float, res: float, amplitude: float, cell: float, blend: float
) -> np.ndarray:
    """Uniform noise in [-amplitude, amplitude] drawn every ``cell`` m, bilinear in between, faded to 0 over the
    ``blend`` m (> 0) along the tile's edge (`edge_blend`). Returns (n+1, n+1) node heights (m), n = size/res."""
    m = int(math.ceil(size / cell - _EPS)) + 1
    coarse = rng.uniform(-amplitude, amplitude, size=(m, m))
    x, y = _tile_nodes(size, res)
    return bilinear(coarse, np.zeros(2), cell, x, y) * edge_blend(size, res, blend)


def slope_tile(size: float, res: float, slope: float, platform: float, pit: bool) -> np.ndarray:
    """Pyramid with planar faces inclined by ``slope`` (rad) and a flat ``platform`` (m) square at the centre, the
    edges at 0: ``pit=False``: the centre is a summit at ``tan(slope) (size - platform) / 2``; ``pit=True``: the
    centre is a pit as deep (walking out of it climbs to the edge). Returns (n+1, n+1) node heights (m)."""
    x, y = _tile_nodes(size, res)
    d = np.maximum(np.abs(x - size / 2), np.abs(y - size / 2))  # Chebyshev distance from the centre
    d = np.clip(d, platform / 2, size / 2)
    t = math.tan(slope)
    return t * (d - size / 2) if pit else t * (size / 2 - d)


def wave_tile(size: float, res: float, amplitude: float, wavelength: float, blend: float) -> np.ndarray:
    """Waves ``A (sin(k x) + sin(k y)) / 2``, k = 2 pi / wavelength, heights in [-A, A] (m), faded to 0 over the
    ``blend`` m (> 0) along the tile's edge (`edge_blend`). Returns (n+1, n+1) node heights (m)."""
    x, y = _tile_nodes(size, res)
    k = 2.0 * math.pi / wavelength
    return amplitude * 0.5 * (np.sin(k * x) + np.sin(k * y)) * edge_blend(size, res, blend)


# ----------------------------------------------------------------------------------------------------------
# box tiles: boxes as (centre (K, 3), half size (K, 3)) in tile-centred xy, each reaching down to z = bottom


def _box(x: float, y: float, hx: float, hy: float, top: float, bottom: float) -> list[list[float]]:
    """One box [centre, half size] of centre ``x, y`` and half sides ``hx, hy`` (m) spanning z in [bottom, top]."""
    return [[x, y, (top + bottom) / 2], [hx, hy, (top - bottom) / 2]]


def _num_steps(size: float, platform: float, width: float) -> int:
    return int(math.floor((size - platform) / (2 * width) + _EPS))


def pyramid_stairs_boxes(
    size: float, step_width: float, step_height: float, platform: float, bottom: float
) -> np.ndarray:
    """Stairs rising towards the tile centre (robot walking out goes down): a floor box covering the tile at
    z = 0 (the outer ring of width ``step_width`` is its top), then step k = 1..n, a nested box of half side
    ``size/2 - k step_width`` and top ``k step_height``; n = floor((size - platform) / (2 step_width)). Every box
    reaches down to ``bottom`` (m, < 0). Returns (n + 1, 2, 3) [centre, half]."""
    n = _num_steps(size, platform, step_width)
    boxes = [_box(0.0, 0.0, size / 2, size / 2, 0.0, bottom)]
    for k in range(1, n + 1):
        half = size / 2 - k * step_width
        boxes.append(_box(0.0, 0.0, half, half, k * step_height, bottom))
    return np.array(boxes).reshape(-1, 2, 3)


def pit_stairs_boxes(size: float, step_width: float, step_height: float, platform: float, bottom: float) -> np.ndarray:
    """Stairs sinking towards the tile centre (robot walking out goes up): the centre platform (half side
    q = size/2 - n step_width) is the bottom of the pit at ``-n step_height``, ring k = 1..n (Chebyshev distance in
    [q+(k-1)w, q+kw], the last one reaching the tile edge) has top ``-(n - k) step_height`` (the outer ring is at
    z = 0) and is made of 4 boxes; n as in `pyramid_stairs_boxes`. Every box reaches down to ``bottom`` (m, below
    the pit). Returns (4n + 1, 2, 3) [centre, half]."""
    n = _num_steps(size, platform, step_width)
    q = size / 2 - n * step_width
    boxes = [_box(0.0, 0.0, q, q, -n * step_height, bottom)]
    for k in range(1, n + 1):
        a, b = q + (k - 1) * step_width, q + k * step_width
        top = -(n - k) * step_height
        mid, thick = (a + b) / 2, (b - a) / 2
        for s in (-1.0, 1.0):
            boxes.append(_box(s * mid, 0.0, thick, b, top, bottom))  # x sides, full length in y
            boxes.append(_box(0.0, s * mid, a, thick, top, bottom))  # y sides, between the x sides
    return np.array(boxes).reshape(-1, 2, 3)


def discrete_boxes(
    rng: np.random.Generator,
    size: float,
    height: float,
    num_blocks: int,
    block_size: tuple[float, float],
    platform: float,
    quantum: float,
    bottom: float,
) -> np.ndarray:
    """A floor box covering the tile at z = 0, then ``num_blocks`` random rectangular blocks (sides in
    ``block_size``, tops uniform in [height/2, height]) inside the tile, none overlapping the centre ``platform``
    square; corners on a ``quantum`` grid (the height-map spacing, so the map is exact). Overlaps between blocks
    are allowed (the surface is the max). Every box reaches down to ``bottom`` (m, < 0).
    Returns (1 + num_blocks, 2, 3); fewer blocks if one cannot be placed after 100 tries."""
    boxes = [_box(0.0, 0.0, size / 2, size / 2, 0.0, bottom)]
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
            boxes.append(_box(x0 + sx / 2, y0 + sy / 2, sx / 2, sy / 2, h, bottom))
            break
    return np.array(boxes).reshape(-1, 2, 3)
