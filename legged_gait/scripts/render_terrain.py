"""Render a top-down picture of the generated terrain grid: heights as colour, kinds and levels labelled.

python -m legged_gait.scripts.render_terrain [--out docs/terrain.png] [--seed 0] [key=value ...]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from legged_gait.envs.terrain import TerrainCfg, generate_terrain  # noqa: E402
from legged_gait.robots.go1 import REPO_ROOT  # noqa: E402
from legged_gait.utils.config import apply_overrides  # noqa: E402

_PARAM_FMT = {
    "rough": ("+-{:.0f} cm", 100.0),
    "slope_up": ("{:.0f} deg", 180.0 / math.pi),
    "slope_down": ("{:.0f} deg", 180.0 / math.pi),
    "wave": ("A {:.0f} cm", 100.0),
    "stairs_up": ("{:.0f} cm", 100.0),
    "stairs_down": ("{:.0f} cm", 100.0),
    "discrete": ("{:.0f} cm", 100.0),
}


def render(cfg: TerrainCfg, out: Path) -> Path:
    """Draw ``generate_terrain(cfg)`` from above into the PNG ``out``; returns ``out``."""
    terrain = generate_terrain(cfg)
    L = cfg.tile_size
    hm, o, res = terrain.height_map, terrain.height_map_origin, terrain.height_map_resolution
    ext_x = o[0] + (hm.shape[0] - 1) * res
    ext_y = o[1] + (hm.shape[1] - 1) * res
    flat = terrain.flat_origins
    fig, ax = plt.subplots(figsize=(9, 11))
    im = ax.imshow(
        hm.T,
        origin="lower",
        extent=(o[0], ext_x, o[1], ext_y),
        cmap="terrain",
        interpolation="nearest",
        aspect="equal",
    )
    fig.colorbar(im, ax=ax, fraction=0.035, pad=0.02, label="height (m)")
    gx, gy = terrain.num_rows * L, terrain.num_cols * L
    ax.vlines(np.arange(terrain.num_rows + 1) * L, 0, gy, colors="k", lw=0.4, alpha=0.6)
    ax.hlines(np.arange(terrain.num_cols + 1) * L, 0, gx, colors="k", lw=0.4, alpha=0.6)
    for j, kind in enumerate(terrain.col_kinds):
        ax.text(ext_x + 0.5, (j + 0.5) * L, kind, ha="left", va="center", fontsize=8)
        fmt, scale = _PARAM_FMT.get(kind, ("{:.2f}", 1.0))  # a kind without a format: the raw value
        for i in range(terrain.num_rows):
            x, y, _ = terrain.tile_origins[i, j]
            label = fmt.format(terrain.tile_params[i, j] * scale)
            if kind.startswith("stairs"):
                label += f"\nw {terrain.tile_extras['stair_width'][i, j] * 100:.0f}"
            ax.text(x, y, label, ha="center", va="center", fontsize=5.5, color="k")
    for i in range(terrain.num_rows):
        ax.text((i + 0.5) * L, ext_y + 0.5, f"{i}", ha="center", va="bottom", fontsize=7)
    ax.text(terrain.num_rows * L / 2, ext_y + 3.5, "difficulty level (row)", ha="center", fontsize=8)
    ax.scatter(flat[:, 0], flat[:, 1], s=4, c="tab:blue", label="flat-area spawn slots (z = 0)")
    ax.scatter(
        terrain.tile_origins[..., 0].ravel(),
        terrain.tile_origins[..., 1].ravel(),
        s=3,
        c="red",
        marker="x",
        label="tile origins",
    )
    ax.set_xlim(min(o[0], flat[:, 0].min()) - 2, max(ext_x + 14, flat[:, 0].max() + 2))
    ax.set_ylim(flat[:, 1].min() - 3, ext_y + 6)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(
        f"terrain grid: {terrain.num_rows} levels x {terrain.num_cols} columns, "
        f"{terrain.num_geoms} geoms ({len(terrain.hfields)} hfield, {terrain.num_boxes} boxes)",
        fontsize=9,
    )
    ax.legend(loc="lower right", fontsize=7)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=150, bbox_inches="tight")
    plt.close(fig)
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=REPO_ROOT / "docs" / "terrain.png")
    parser.add_argument("--seed", type=int, default=None)
    parser.add_argument("overrides", nargs="*", help="TerrainCfg overrides, e.g. num_rows=5")
    args = parser.parse_args(argv)
    cfg = TerrainCfg()
    apply_overrides(cfg, [*args.overrides, *([f"seed={args.seed}"] if args.seed is not None else [])])  # checked once
    print(f"wrote {render(cfg, args.out)}")


if __name__ == "__main__":
    main()
