"""Metrics on rollouts: velocity-tracking RMSE, gait fidelity from foot contacts, DTW between latent sequences.

Pure numpy (inputs may be any array-likes). The circular statistics and the gait fidelity from foot contacts live
on the ground floor (`legged_gait.utils.contacts`, shared with the CAMP dataset's measurement,
`legged_gait.motion.dataset_fidelity`) and are re-exported here; the phase convention is that module's.
"""

from __future__ import annotations

import numpy as np

from legged_gait.utils.contacts import (
    TWO_PI,
    GaitFidelity,
    circular_distance,
    circular_mean,
    contacts_from_forces,
    fill_short_gaps,
    gait_fidelity,
    schedule_contacts,
    touchdowns,
)

__all__ = [
    "TWO_PI",
    "GaitFidelity",
    "circular_distance",
    "circular_mean",
    "contacts_from_forces",
    "dtw_distance",
    "dtw_matrix",
    "fill_short_gaps",
    "gait_fidelity",
    "rmse",
    "schedule_contacts",
    "touchdowns",
]


# ---------------------------------------------------------------- tracking


def rmse(error: np.ndarray, axis: int = -1, mask: np.ndarray | None = None) -> np.ndarray:
    """Root mean square of ``error`` along ``axis`` over the samples where ``mask`` is True (NaN if none)."""
    e = np.asarray(error, dtype=np.float64)
    m = np.ones_like(e, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
    n = m.sum(axis=axis)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.sqrt(np.where(m, e * e, 0.0).sum(axis=axis) / n)
    return np.where(n > 0, out, np.nan)


# ---------------------------------------------------------------- dynamic time warping


def dtw_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """DTW distances between sequence pairs, Euclidean local cost, steps (1,0), (0,1), (1,1) with unit weights.

    ``a (P, T, D)`` and ``b (P, S, D)`` (or single sequences (T, D), (S, D)) -> (P,) (or a scalar): the minimum
    over warping paths from (0, 0) to (T-1, S-1) of the summed ||a_i - b_j||. Vectorized over the pairs and along
    anti-diagonals of the cost matrix (T + S iterations).
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    single = a.ndim == 2
    if single:
        a, b = a[None], b[None]
    p, t, _ = a.shape
    s = b.shape[1]
    cost = np.linalg.norm(a[:, :, None, :] - b[:, None, :, :], axis=-1)  # (P, T, S)
    acc = np.full((p, t + 1, s + 1), np.inf)
    acc[:, 0, 0] = 0.0
    for k in range(2, t + s + 1):  # k = i + j in the padded (1-based) indices
        i = np.arange(max(1, k - s), min(t, k - 1) + 1)
        j = k - i
        best = np.minimum(np.minimum(acc[:, i - 1, j], acc[:, i, j - 1]), acc[:, i - 1, j - 1])
        acc[:, i, j] = cost[:, i - 1, j - 1] + best
    out = acc[:, t, s]
    return out[0] if single else out


def dtw_matrix(sequences: list[np.ndarray]) -> np.ndarray:
    """(K, K) symmetric DTW distance matrix between K sequences (each (T_k, D); equal lengths are batched)."""
    k = len(sequences)
    out = np.zeros((k, k))
    pairs = [(i, j) for i in range(k) for j in range(i + 1, k)]
    by_shape: dict[tuple[int, int], list[tuple[int, int]]] = {}
    for i, j in pairs:
        by_shape.setdefault((len(sequences[i]), len(sequences[j])), []).append((i, j))
    for group in by_shape.values():
        a = np.stack([sequences[i] for i, _ in group])
        b = np.stack([sequences[j] for _, j in group])
        d = dtw_distance(a, b)
        for (i, j), v in zip(group, d):
            out[i, j] = out[j, i] = v
    return out
