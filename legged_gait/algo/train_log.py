"""The training log: what each iteration prints (compact by default, rsl-rl's full block on request) and the
TensorBoard tags of the algorithm's statistics.

CAMP-PPO's update returns one dict of statistics (`legged_gait.algo.camp_ppo.CAMPPPO.update`); rsl-rl files all of
them under ``Loss/`` and prints them as "Mean <key> loss". Only some are losses: :func:`split_statistics` keeps
``Loss/<key>`` for the PPO, estimator, mirror and discriminator losses and files the discriminator's scores and
accuracies and the style reward under ``CAMP/<key>`` (the HRL phase under ``Train/hrl_phase``). Runs logged before
this split have the old ``Loss/`` tags: :data:`LEGACY_TAGS` maps them (``export_scalars.py`` reads both).

Console formats (``runner.log_format``, ``train.py --log_format``):

* ``compact`` (default): one line per iteration, :func:`compact_line`::

      Learning iteration 12/1500 | reward 3.21 | ep_len 412 | v_err 0.31 m/s (adaptive 0.45) | terrain 1.23 |
      style 0.65 | D_acc 0.91 | 0.98 s/it | ETA 0:24:10

  (one line; wrapped here). A field that is not logged (no episode ended yet, no terrain on the flat task, the CAMP
  discriminator off) is left out;
* ``full``: rsl-rl's block (:func:`full_block`): every loss, every env extra, the timings, with the CAMP statistics
  under their own names. The bold title is an escape sequence only when stdout is a terminal.
"""

from __future__ import annotations

import datetime
import math
from collections.abc import Mapping
from typing import Literal

from legged_gait.gaits import GAIT_NAMES

LogFormat = Literal["compact", "full"]
LOG_FORMATS: tuple[str, ...] = ("compact", "full")

#: Statistics of the update that are not losses: TensorBoard tag and console label.
CAMP_STATISTICS: dict[str, tuple[str, str]] = {
    "disc_accuracy": ("CAMP/disc_accuracy", "D accuracy"),
    "disc_accuracy_expert": ("CAMP/disc_accuracy_expert", "D accuracy (expert)"),
    "disc_accuracy_policy": ("CAMP/disc_accuracy_policy", "D accuracy (policy)"),
    "disc_expert": ("CAMP/disc_expert", "D score (expert)"),
    "disc_policy": ("CAMP/disc_policy", "D score (policy)"),
    "style_reward": ("CAMP/style_reward", "Style reward"),
    "hrl_phase": ("Train/hrl_phase", "HRL phase"),
}
#: Tags of runs logged before the split -> today's tag.
LEGACY_TAGS: dict[str, str] = {f"Loss/{key}": tag for key, (tag, _) in CAMP_STATISTICS.items()}


def split_statistics(stats: Mapping[str, float]) -> tuple[dict[str, float], dict[str, float]]:
    """(losses by key, other statistics by TensorBoard tag) of an update's statistics dict."""
    losses = {k: float(v) for k, v in stats.items() if k not in CAMP_STATISTICS}
    other = {CAMP_STATISTICS[k][0]: float(v) for k, v in stats.items() if k in CAMP_STATISTICS}
    return losses, other


def _finite(x: float | None) -> bool:
    return x is not None and math.isfinite(x)


def _mean(values: list[float]) -> float | None:
    values = [v for v in values if _finite(v)]
    return sum(values) / len(values) if values else None


def _tracked(extras: Mapping[str, float], group: str) -> float | None:
    """``Gait_LinVelError/<group>`` if an episode of the group has ended (its running means read 0 until then: a
    ``Gait_Length_s/<group>`` of 0), else None."""
    err = extras.get(f"Gait_LinVelError/{group}")
    length = extras.get(f"Gait_Length_s/{group}")
    if err is None or (length is not None and length <= 0.0):
        return None
    return err


def eta_seconds(total_time: float, it: int, start_it: int, total_it: int) -> float:
    """Remaining time [s] at the rate so far: iterations ``start_it .. it`` took ``total_time``."""
    done = it + 1 - start_it
    return total_time / max(done, 1) * max(total_it - start_it - done, 0)


def compact_line(
    it: int,
    total_it: int,
    iteration_time: float,
    eta_s: float,
    stats: Mapping[str, float],
    extras: Mapping[str, float],
    mean_reward: float | None,
    mean_length: float | None,
) -> str:
    """One line of an iteration: reward and episode length (last 100 episodes), the velocity-tracking error of the
    common gaits' and the adaptive group's episodes (``Gait_LinVelError/*``), the mean terrain level, the style
    reward, the discriminator's accuracy, seconds per iteration and the ETA; fields without a value are left out (a
    group's tracking error before its first episode ended)."""
    common = _mean([v for v in (_tracked(extras, g) for g in GAIT_NAMES) if v is not None])
    adaptive = _tracked(extras, "adaptive")
    parts = [f"Learning iteration {it}/{total_it}"]  # rsl-rl's numbering
    if _finite(mean_reward):
        parts.append(f"reward {mean_reward:.2f}")
    if _finite(mean_length):
        parts.append(f"ep_len {mean_length:.0f}")
    if _finite(common) or _finite(adaptive):
        err = f"v_err {common:.2f} m/s" if _finite(common) else "v_err -"
        parts.append(err + (f" (adaptive {adaptive:.2f})" if _finite(adaptive) else ""))
    if "Curriculum/terrain_level_mean" in extras:
        parts.append(f"terrain {extras['Curriculum/terrain_level_mean']:.2f}")
    if "style_reward" in stats:
        parts.append(f"style {stats['style_reward']:.2f}")
    if "disc_accuracy" in stats:
        parts.append(f"D_acc {stats['disc_accuracy']:.2f}")
    parts.append(f"{iteration_time:.2f} s/it")
    parts.append(f"ETA {datetime.timedelta(seconds=int(eta_s))}")
    return " | ".join(parts)


def full_block(
    it: int,
    total_it: int,
    run_name: str | None,
    total_steps: int,
    fps: float,
    collect_time: float,
    learn_time: float,
    total_time: float,
    eta_s: float,
    stats: Mapping[str, float],
    extras: Mapping[str, float],
    mean_reward: float | None,
    mean_length: float | None,
    action_std: float,
    tty: bool,
    width: int = 80,
    pad: int = 40,
) -> str:
    """rsl-rl's per-iteration block: performance, losses ("Mean <key> loss"), the CAMP statistics under their names,
    reward, episode length, action std, every env extra, timings. ``tty``: bold title (an escape sequence)."""
    title = f" Learning iteration {it}/{total_it} ".center(width)
    lines = ["#" * width, f"\033[1m{title}\033[0m" if tty else title, ""]
    if run_name:
        lines.append(f"{'Run name:':>{pad}} {run_name}")
    lines += [
        f"{'Total steps:':>{pad}} {total_steps}",
        f"{'Steps per second:':>{pad}} {fps:.0f}",
        f"{'Collection time:':>{pad}} {collect_time:.3f}s",
        f"{'Learning time:':>{pad}} {learn_time:.3f}s",
    ]
    losses = {k: v for k, v in stats.items() if k not in CAMP_STATISTICS}
    lines += [f"{f'Mean {k} loss:':>{pad}} {v:.4f}" for k, v in losses.items()]
    lines += [f"{CAMP_STATISTICS[k][1] + ':':>{pad}} {v:.4f}" for k, v in stats.items() if k in CAMP_STATISTICS]
    if _finite(mean_reward):
        lines.append(f"{'Mean reward:':>{pad}} {mean_reward:.2f}")
    if _finite(mean_length):
        lines.append(f"{'Mean episode length:':>{pad}} {mean_length:.2f}")
    lines.append(f"{'Mean action std:':>{pad}} {action_std:.2f}")
    for key, value in extras.items():
        label = f"{key}:" if "/" in key else f"Mean episode {key}:"
        lines.append(f"{label:>{pad}} {value:.4f}")
    lines += [
        "-" * width,
        f"{'Iteration time:':>{pad}} {collect_time + learn_time:.2f}s",
        f"{'Time elapsed:':>{pad}} {datetime.timedelta(seconds=int(total_time))}",
        f"{'ETA:':>{pad}} {datetime.timedelta(seconds=int(eta_s))}",
    ]
    return "\n".join(lines) + "\n"
