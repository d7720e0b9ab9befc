"""Statistics over a mini-batch with optional 0/1 per-sample weights (the HRL ablation masks samples out)."""

from __future__ import annotations

import torch


def weighted_mean(x: torch.Tensor, weights: torch.Tensor | None) -> torch.Tensor:
    """Mean of (B,) ``x``; with (B,) 0/1 ``weights`` the mean over the weighted rows."""
    if weights is None:
        return x.mean()
    return (x * weights).sum() / weights.sum().clamp_min(1.0)


def weighted_standardize(x: torch.Tensor, weights: torch.Tensor | None, eps: float = 1e-8) -> torch.Tensor:
    """(x - mean) / (std + eps) with statistics over the weighted rows (``weights`` broadcastable to ``x``)."""
    if weights is None:
        return (x - x.mean()) / (x.std() + eps)
    w = weights.expand_as(x)
    n = w.sum().clamp_min(2.0)
    mean = (x * w).sum() / n
    var = ((x - mean).square() * w).sum() / (n - 1.0)
    return (x - mean) / (var.sqrt() + eps)
