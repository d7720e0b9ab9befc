"""How well a fresh classifier tells two sets of CAMP transitions apart (the motion prior's "gap").

A motion prior only carries a gradient where the discriminator cannot separate the expert's transitions from
what the robot can do. :func:`separability` measures that directly: a fresh MLP (the project's
``ConditionalDiscriminator`` network and state normalizer, trained here as a plain logistic classifier with
binary cross-entropy, no gradient penalty) learns to separate transitions (s_t, s_{t+1} | g^p) of set A (label
1, e.g. the dataset) from set B (label 0, e.g. the simulated robot tracking the same clips, or a policy run under
the same conditions and commands), and is scored on *held-out clips*: the two sets are paired clip by clip
(clip i of A and clip i of B share condition and command) and every ``holdout_every``-th clip index of both
(``motion.dataset.holdout_split``, as in ``analysis.camp_signal``) is never trained on. Reported: the balanced
held-out accuracy (0.5 = indistinguishable, 1 = always told apart) on the whole state and on each part of it
(joint positions, joint velocities, base velocities).

Inputs are clip arrays ``states`` (C, F, 30) with a per-clip validity mask (a fallen or missing rollout is left
out of both sets), ``gait_params`` (C, 5) and ``gait_names`` (C,).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

import numpy as np
import torch
import torch.nn.functional as F

from legged_gait.algo.camp import ConditionalDiscriminator
from legged_gait.motion.dataset import BASE_ANG_VEL, BASE_LIN_VEL, JOINT_POS, JOINT_VEL, STATE_DIM, holdout_split
from legged_gait.utils.config import Ge, Gt, ensure_checked

#: parts of the CAMP state a classifier may be restricted to (indices into the 30-d state)
STATE_PARTS: dict[str, np.ndarray] = {
    "all": np.arange(STATE_DIM),
    "joint_pos": np.arange(STATE_DIM)[JOINT_POS],
    "joint_vel": np.arange(STATE_DIM)[JOINT_VEL],
    "base_vel": np.concatenate([np.arange(STATE_DIM)[BASE_LIN_VEL], np.arange(STATE_DIM)[BASE_ANG_VEL]]),
}


@dataclass(frozen=True)
class ClassifierCfg:
    """The classifier and its training (Adam, binary cross-entropy, balanced batches)."""

    hidden_dims: Annotated[tuple[int, ...], Gt(0)] = (256, 256)
    steps: Annotated[int, Ge(1)] = 2000
    batch_size: Annotated[int, Ge(2)] = 512  # per class
    learning_rate: Annotated[float, Gt(0)] = 1e-3
    weight_decay: Annotated[float, Ge(0)] = 1e-4
    holdout_every: Annotated[int, Ge(2)] = 5  # every n-th clip index is held out (holdout_split)
    seed: int = 0


def clip_transitions(states: np.ndarray, cond: np.ndarray, clips: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
    """(s_t, s_{t+1}) concatenated (N, 60) and the condition (N, 5) of every transition of ``clips``."""
    s = np.asarray(states[clips], dtype=np.float32)
    pairs = np.concatenate([s[:, :-1], s[:, 1:]], axis=-1).reshape(-1, 2 * s.shape[-1])
    c = np.repeat(np.asarray(cond[clips], dtype=np.float32), s.shape[1] - 1, axis=0)
    return torch.from_numpy(pairs), torch.from_numpy(c)


def _train_and_score(
    train: tuple[tuple[torch.Tensor, torch.Tensor], tuple[torch.Tensor, torch.Tensor]],
    test: tuple[tuple[torch.Tensor, torch.Tensor], tuple[torch.Tensor, torch.Tensor]],
    columns: np.ndarray,
    cfg: ClassifierCfg,
) -> float:
    """Train on (A, B) pairs of (transitions, conditions) restricted to state ``columns``; balanced held-out
    accuracy on ``test``."""
    torch.manual_seed(cfg.seed)
    gen = torch.Generator().manual_seed(cfg.seed)
    dim = STATE_DIM
    cols = torch.as_tensor(np.concatenate([columns, columns + dim]), dtype=torch.long)
    width = len(columns)
    net = ConditionalDiscriminator(state_dim=width, hidden_dims=cfg.hidden_dims)
    opt = torch.optim.Adam(net.parameters(), lr=cfg.learning_rate, weight_decay=cfg.weight_decay)
    (xa, ca), (xb, cb) = train
    xa, xb = xa[:, cols], xb[:, cols]
    with torch.no_grad():
        net.update_normalization(torch.cat([xa[:, :width], xb[:, :width]]))
    net.state_normalizer.eval()
    labels = torch.cat([torch.ones(cfg.batch_size), torch.zeros(cfg.batch_size)])
    for _ in range(cfg.steps):
        ia = torch.randint(xa.shape[0], (cfg.batch_size,), generator=gen)
        ib = torch.randint(xb.shape[0], (cfg.batch_size,), generator=gen)
        x = torch.cat([xa[ia], xb[ib]])
        c = torch.cat([ca[ia], cb[ib]])
        logits = net(x[:, :width], x[:, width:], c)
        loss = F.binary_cross_entropy_with_logits(logits, labels)
        opt.zero_grad()
        loss.backward()
        opt.step()
    (ta, tca), (tb, tcb) = test
    with torch.no_grad():
        ta, tb = ta[:, cols], tb[:, cols]
        hit_a = (net(ta[:, :width], ta[:, width:], tca) > 0).float().mean()
        hit_b = (net(tb[:, :width], tb[:, width:], tcb) < 0).float().mean()
    return float(0.5 * (hit_a + hit_b))


def separability(
    states_a: np.ndarray,
    states_b: np.ndarray,
    gait_params: np.ndarray,
    gait_names: np.ndarray,
    cfg: ClassifierCfg = ClassifierCfg(),
    valid: np.ndarray | None = None,
    parts: tuple[str, ...] = ("all", "joint_pos", "joint_vel", "base_vel"),
) -> dict:
    """Held-out accuracy of a fresh classifier separating set A from set B (see the module docstring).

    ``states_a``, ``states_b`` (C, F, 30): clip i of A and clip i of B are under the same condition
    ``gait_params[i]`` (and command); ``valid`` (C,) bool leaves clips out of both sets. Returns
    ``{"accuracy": {part: acc}, "train_clips": n, "held_out_clips": n}``.
    """

    ensure_checked(cfg)
    if states_a.shape != states_b.shape:
        raise ValueError(f"separability: sets A {states_a.shape} and B {states_b.shape} must be paired clip by clip")
    unknown = [p for p in parts if p not in STATE_PARTS]
    if unknown:
        raise ValueError(f"separability: unknown state parts {unknown}; known: {list(STATE_PARTS)}")
    valid = np.ones(states_a.shape[0], dtype=bool) if valid is None else np.asarray(valid, dtype=bool)
    train_idx, held_idx = holdout_split({"gait_names": np.asarray(gait_names)}, cfg.holdout_every)
    train_idx, held_idx = train_idx[valid[train_idx]], held_idx[valid[held_idx]]
    if len(train_idx) == 0 or len(held_idx) == 0:
        raise ValueError("separability: needs valid clips in both the training and the held-out split")
    train = (clip_transitions(states_a, gait_params, train_idx), clip_transitions(states_b, gait_params, train_idx))
    test = (clip_transitions(states_a, gait_params, held_idx), clip_transitions(states_b, gait_params, held_idx))
    accuracy = {part: _train_and_score(train, test, STATE_PARTS[part], cfg) for part in parts}
    return {"accuracy": accuracy, "train_clips": int(len(train_idx)), "held_out_clips": int(len(held_idx))}
