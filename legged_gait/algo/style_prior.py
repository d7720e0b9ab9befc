"""The expert's condition prior (issue 29, item 2): expert batches drawn with the policy's condition frequencies.

The discriminator sees expert transitions with condition shares P_E(c) and policy transitions (the replay: the common
group's stepping envs) with shares P_A(c). For a policy that moves exactly as the expert within c, the LSGAN optimum
is D*(c) = (P_E - P_A) / (P_E + P_A), so the best style reward it can get is ``style_reward_ceiling`` (0.75 where
P_E = P_A). Sampling the clips uniformly makes P_E the clip counts while P_A is uniform per gait, then uniform over
the gait's conditions: the ceiling then depends on the condition (0.19 to 0.86 on the committed dataset,
docs/training.md "Fair style prior"). ``algorithm.camp.expert_weighting = "policy"`` (default) gives the expert
dataset P_E = P_A (:func:`policy_condition_probs` -> `MotionDataset.set_condition_probs`); ``"clips"`` keeps the
uniform draw.

P_A is that of the gait sampling of the env config (`legged_gait.envs.mdp.gait.condition_probabilities`, the same
draw as `GaitClock`), taken per condition sample, not per transition: conditions whose episodes end early (falls)
contribute fewer transitions to the replay than their share of the draws.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import torch

from legged_gait.algo.camp import MotionDataset, condition_key, style_reward_ceiling
from legged_gait.algo.config import CAMPCfg
from legged_gait.envs.mdp.gait import GaitCfg, condition_probabilities
from legged_gait.gaits import GAIT_NAMES, GAITS


def gait_of_condition(cond: Any, tol: float = 1e-3) -> str | None:
    """The gait of the table whose offsets (varphi_2, varphi_3, varphi_4) are those of ``cond`` (g^p layout), or
    None."""
    offsets = np.asarray(cond, dtype=np.float64).reshape(-1)[:3]
    for name, table in GAITS.items():
        diff = np.abs(offsets - np.asarray(table)) % 1.0
        if np.all(np.minimum(diff, 1.0 - diff) < tol):
            return name
    return None


def _spread(gaits: list[str], by_gait: dict[str, list[tuple[float, ...]]]) -> dict[tuple[float, ...], float]:
    """A gait uniformly from ``gaits`` (entries: a repeated gait counts twice), then one of its conditions uniformly."""
    out: dict[tuple[float, ...], float] = {}
    for gait in gaits:
        keys = by_gait.get(gait, [])
        for key in keys:
            out[key] = out.get(key, 0.0) + 1.0 / len(gaits) / len(keys)
    return out


def policy_condition_probs(gait_cfg: GaitCfg | None, dataset_conditions: np.ndarray) -> dict[tuple[float, ...], float]:
    """P_A(c) of the discriminator's policy samples, keyed by g^p (:func:`condition_key`), summing to 1.

    * ``gait_cfg`` with ``condition_sampling="grid"``: :func:`~legged_gait.envs.mdp.gait.condition_probabilities`
      (gait uniform over ``common_gaits``, then uniform over its grid pairs), conditions the dataset lacks included
      (`MotionDataset.set_condition_probs` warns about them);
    * ``condition_sampling="uniform"`` (continuous (phi_stance, f), no table to match): the gait shares of
      ``common_gaits``, each spread uniformly over the gait's conditions in ``dataset_conditions`` (M, C);
    * None (an env without a `GaitCfg`, e.g. the tests' dummy env): the default config with the dataset's own grid,
      which the task layer resolves (`legged_gait.tasks.resolve_condition_grid`): every table gait that has clips,
      uniformly, then its conditions uniformly.
    """
    by_gait: dict[str, list[tuple[float, ...]]] = {}
    for cond in np.asarray(dataset_conditions, dtype=np.float64):
        gait = gait_of_condition(cond)
        if gait is not None:
            by_gait.setdefault(gait, []).append(condition_key(cond))
    if gait_cfg is None:
        return _spread([g for g in GAIT_NAMES if g in by_gait], by_gait)
    if gait_cfg.condition_sampling != "grid":
        return _spread(list(gait_cfg.common_gaits), by_gait)
    out: dict[tuple[float, ...], float] = {}
    for gait, pairs in condition_probabilities(gait_cfg).items():
        for (stance, freq), p in pairs.items():
            key = condition_key([*GAITS[gait], stance, freq])
            out[key] = out.get(key, 0.0) + p
    return out


def expert_dataset(cfg: CAMPCfg, gait_cfg: GaitCfg | None = None, device: str | torch.device = "cpu") -> MotionDataset:
    """The expert `MotionDataset` of ``cfg`` (``algorithm.camp``) as `CAMPPPO` builds it: the dataset file and
    subset at the policy rate, and with ``expert_weighting == "policy"`` the condition probabilities
    :func:`policy_condition_probs` of ``gait_cfg`` (the env's gait sampling)."""
    dataset = MotionDataset(cfg.resolved_dataset_path(), device, expected_fps=1.0 / cfg.dt, subset=cfg.dataset_subset)
    if cfg.expert_weighting == "policy":  # P_E(c) = P_A(c): the same style-reward ceiling under every condition
        dataset.set_condition_probs(policy_condition_probs(gait_cfg, dataset.conditions))
    return dataset


def ceiling_table(
    dataset: MotionDataset, policy_probs: Mapping[tuple[float, ...], float], p_expert: np.ndarray | None = None
) -> list[dict[str, Any]]:
    """One row per condition the policy samples (P_A > 0; those without clips get P_E 0): ``gait``, ``cond`` (g^p),
    ``p_policy`` P_A, ``p_clips`` (uniform sampling's P_E), ``p_expert`` (``p_expert`` (M,) over
    ``dataset.conditions``, default ``dataset.condition_probs``), ``ceiling_clips`` and ``ceiling`` (the style
    reward ceiling with each P_E, :func:`~legged_gait.algo.camp.style_reward_ceiling`)."""
    expert = dataset.condition_probs if p_expert is None else np.asarray(p_expert, dtype=np.float64)
    row_of = {condition_key(c): m for m, c in enumerate(dataset.conditions)}
    rows = []
    for key, pa in sorted(policy_probs.items()):
        if pa <= 0:
            continue
        m = row_of.get(condition_key(key))
        pc = 0.0 if m is None else float(dataset.clip_condition_probs[m])
        pe = 0.0 if m is None else float(expert[m])
        rows.append(
            {
                "gait": gait_of_condition(key),
                "cond": condition_key(key),
                "p_policy": float(pa),
                "p_clips": pc,
                "p_expert": pe,
                "ceiling_clips": float(style_reward_ceiling([pc], [pa])[0]),
                "ceiling": float(style_reward_ceiling([pe], [pa])[0]),
            }
        )
    return rows


def ceiling_summary(rows: list[dict[str, Any]], column: str) -> dict[str, tuple[int, float, float, float]]:
    """Per gait and ``"all"``: (conditions, min, median, max) of ``column`` of :func:`ceiling_table` rows."""
    groups: dict[str, list[float]] = {}
    for row in rows:
        groups.setdefault(str(row["gait"]), []).append(row[column])
    order = [g for g in GAIT_NAMES if g in groups] + sorted(set(groups) - set(GAIT_NAMES))
    groups = {g: groups[g] for g in order} | {"all": [row[column] for row in rows]}
    return {g: (len(v), float(np.min(v)), float(np.median(v)), float(np.max(v))) for g, v in groups.items()}
