"""Per-world settings given to the env at construction: the worlds of evaluation and play (``EnvCfg.worlds``).

A :class:`WorldCfg` says how one world of a batched `GaitEnv` is driven: its group (``"common"``: z_t from the gait
encoder, ``"adaptive"``: from the gait generator), its gait (a name of the gait table `legged_gait.gaits` or
``"standing"``, with f [Hz], phi_stance and h_b^cmd [m]) and its velocity command (v_x [m/s], v_y [m/s], omega_z
[rad/s], base frame), held or resampled. A field left at None is as in training:

* ``group`` None: ``"common"`` for a world that names a gait, else the training split (ids below
  ``round(num_envs * common_fraction)`` are common);
* ``gait`` None: a common world keeps the gait drawn by the env (resampled at every reset, as in training); a world
  with ``group: adaptive`` gets the config's adaptive gait (``gait.adaptive_*``, as in training);
* ``freq``, ``stance``, ``height`` None: 2 Hz (0 for standing), the CAMP stance ratio of the gait, ``gait.adaptive_
  height`` (they need a ``gait``);
* ``command`` None: sampled as in training; ``hold_command``: the command (given or drawn) is never resampled, neither
  every ``commands.resample_time_s`` nor at resets.

Gaits are fixed for the run (resets do not redraw them) as soon as one world sets a gait (names one, or is explicitly
adaptive); every common world must then name its gait. ``EnvCfg.worlds`` holds no world (training), one (given to
every world) or ``num_envs``. The env applies them at the end of its construction (:func:`apply_worlds`), so its
first observation already shows the worlds' groups, gaits and commands; play applies new worlds between segments
the same way.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Literal, get_args

import torch

from legged_gait.envs.mdp.gait import GaitCfg
from legged_gait.gaits import CAMP_STANCE, STANDING_STANCE, WORLD_GAITS, WorldGait
from legged_gait.utils.config import ConfigError

WorldGroup = Literal["common", "adaptive"]
WORLD_GROUPS: tuple[str, ...] = get_args(WorldGroup)
#: f [Hz] of a named stepping gait without ``freq`` (= `GaitClock.set`'s default).
DEFAULT_FREQ = 2.0


@dataclass
class WorldCfg:
    """One world of an evaluation / play env; None = as in training (see the module docstring)."""

    group: WorldGroup | None = None
    gait: WorldGait | None = None
    freq: float | None = None  # f [Hz]; 0 or None for standing
    stance: float | None = None  # phi_stance
    height: float | None = None  # h_b^cmd [m]
    command: tuple[float, float, float] | None = None  # (v_x [m/s], v_y [m/s], omega_z [rad/s]), base frame
    hold_command: bool = False  # never resample the command (segments, resets)


def num_common(num_envs: int, common_fraction: float) -> int:
    """Common worlds of the training split (ids ``[0, num_common)``; the env's own count)."""
    return int(round(num_envs * common_fraction))


def _sets_gait(w: WorldCfg) -> bool:
    return w.gait is not None or w.group == "adaptive"


def resolve_worlds(worlds: Sequence[WorldCfg], num_envs: int, common_fraction: float) -> list[WorldCfg]:
    """``worlds`` broadcast to ``num_envs`` (one world: copies) with every ``group`` resolved; [] for no worlds."""
    if not worlds:
        return []
    if len(worlds) == 1:
        worlds = list(worlds) * num_envs
    k = num_common(num_envs, common_fraction)
    out = []
    for i, w in enumerate(worlds):
        group = w.group or ("common" if w.gait is not None or i < k else "adaptive")
        out.append(replace(w, group=group))
    return out


def check_worlds(worlds, num_envs: int, common_fraction: float, path: str = "worlds") -> None:
    """Raise :class:`ConfigError` naming the field (``worlds[i].gait`` ...) and what is allowed."""
    if not isinstance(worlds, list | tuple):
        raise ConfigError(f"{path}: expected a list of WorldCfg, got {worlds!r}")
    if len(worlds) not in (0, 1, num_envs):
        raise ConfigError(
            f"{path}: {len(worlds)} worlds for num_envs = {num_envs}; give 0 (training), 1 (every world) or num_envs"
        )
    for i, w in enumerate(worlds):
        p = f"{path}[{i}]"
        if not isinstance(w, WorldCfg):
            raise ConfigError(f"{p}: expected a WorldCfg, got {w!r}")
        if w.group is not None and w.group not in WORLD_GROUPS:
            raise ConfigError(f"{p}.group: {w.group!r} is not allowed; choose one of {list(WORLD_GROUPS)} or null")
        if w.gait is not None and w.gait not in WORLD_GAITS:
            raise ConfigError(f"{p}.gait: {w.gait!r} is not allowed; choose one of {list(WORLD_GAITS)} or null")
        for name in ("freq", "stance", "height"):
            if getattr(w, name) is not None and w.gait is None:
                raise ConfigError(f"{p}.{name}: needs {p}.gait (one of {list(WORLD_GAITS)})")
        if w.freq is not None:
            if w.gait == "standing" and w.freq != 0.0:
                raise ConfigError(f"{p}.freq: the standing gait has f = 0, got {w.freq}")
            if w.gait != "standing" and not w.freq > 0.0:
                raise ConfigError(f"{p}.freq: must be > 0 Hz for a stepping gait, got {w.freq}")
        if w.stance is not None and not 0.0 < w.stance < 1.0:
            raise ConfigError(f"{p}.stance: must lie in (0, 1), got {w.stance}")
        if w.height is not None and not w.height > 0.0:
            raise ConfigError(f"{p}.height: must be > 0 m, got {w.height}")
        if w.command is not None and (
            len(w.command) != 3 or not all(isinstance(c, int | float) and math.isfinite(c) for c in w.command)
        ):
            raise ConfigError(f"{p}.command: expected (v_x, v_y, omega_z), three finite numbers, got {w.command!r}")
        if not isinstance(w.hold_command, bool):
            raise ConfigError(f"{p}.hold_command: expected true/false, got {w.hold_command!r}")
    resolved = resolve_worlds(worlds, num_envs, common_fraction)
    if any(_sets_gait(w) for w in worlds):
        for i, w in enumerate(resolved):
            if w.group == "common" and w.gait is None:
                j = 0 if len(worlds) == 1 else i
                raise ConfigError(
                    f"{path}[{j}].gait: a common world needs a gait when other worlds set one (gaits are then fixed "
                    f"for every world); choose one of {list(WORLD_GAITS)} or set {path}[{j}].group: adaptive"
                )


def world_gait(w: WorldCfg, cfg: GaitCfg) -> tuple[str, float, float, float] | None:
    """(gait name, f [Hz], phi_stance, h_b^cmd [m]) that ``w`` sets, None when it keeps the drawn gait.

    Named gaits: the defaults of `GaitClock.set` for fields left at None; adaptive worlds without a gait: the
    config's adaptive gait.
    """
    if w.gait is None:
        if w.group != "adaptive":
            return None
        return cfg.adaptive_gait, cfg.adaptive_freq, cfg.adaptive_stance, cfg.adaptive_height
    height = cfg.adaptive_height if w.height is None else w.height
    if w.gait == "standing":
        return "standing", 0.0, STANDING_STANCE if w.stance is None else w.stance, height
    freq = DEFAULT_FREQ if w.freq is None else w.freq
    return w.gait, freq, CAMP_STANCE[w.gait] if w.stance is None else w.stance, height


def apply_worlds(env, worlds: Sequence[WorldCfg] | None = None) -> None:
    """Give ``env``'s worlds the groups, gaits and commands of ``worlds`` (default ``env.cfg.worlds``; no worlds:
    nothing changes). The current observation shows them at once; held commands and fixed gaits survive resets."""
    cfg = env.cfg
    worlds = cfg.worlds if worlds is None else list(worlds)
    check_worlds(worlds, env.num_envs, cfg.common_fraction)
    resolved = resolve_worlds(worlds, env.num_envs, cfg.common_fraction)
    if not resolved:
        return
    dev = env.device
    env.set_groups(torch.tensor([w.group == "common" for w in resolved], dtype=torch.bool, device=dev))
    by_gait: dict[tuple, list[int]] = {}
    for i, w in enumerate(resolved):
        params = world_gait(w, cfg.gait)
        if params is not None:
            by_gait.setdefault(params, []).append(i)
    for (gait, freq, stance, height), ids in by_gait.items():
        idx = torch.tensor(ids, dtype=torch.long, device=dev)
        env.set_gait(gait, freq=None if gait == "standing" else freq, stance=stance, height=height, env_ids=idx)
    given = [i for i, w in enumerate(resolved) if w.command is not None]
    if given:
        commands = env.commands.clone()
        commands[given] = torch.tensor([resolved[i].command for i in given], dtype=torch.float32, device=dev)
        env.set_commands(commands)
    env.command_held.copy_(torch.tensor([w.hold_command for w in resolved], dtype=torch.bool, device=dev))
