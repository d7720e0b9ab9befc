"""Conditional adversarial motion priors (CAMP, paper Sec. II-D): discriminator, its loss, data and style reward.

Shapes: S = CAMP state dim (30: joint pos 12, joint vel 12, base lin vel 3, base ang vel 3, base frame),
C = condition dim (5: g^p = phi_2, phi_3, phi_4, phi_stance, f), B = batch.

* :class:`ConditionalDiscriminator` D_theta(s_t, s_{t+1} | g^p): MLP [1024, 512] (ReLU, as AMP's discriminator) on
  concat(norm(s_t), norm(s_{t+1}), g^p) -> scalar score. ``norm`` is one running normalizer of s (rsl-rl's
  EmpiricalNormalization) fitted on expert *and* policy states; g^p is already O(1) and enters raw.
* :func:`discriminator_loss`: least-squares GAN (expert -> +1, policy -> -1, the two expectations summed as in the
  paper) + (alpha^gp / 2) E_expert[|grad D|^2]. The paper writes grad_theta; as AMP (Peng et al. 2021) we penalize
  the gradient w.r.t. the discriminator's *state inputs* (normalized s_t, s_{t+1}), squared. The condition g^p is
  left out of the penalty by default so that D can stay sharp across conditions (a flat D in g^p cannot tell "trot
  motion under the bound condition" from the expert's bound: measured in docs/training.md "Fair style prior");
  ``penalize_condition=True`` (``algorithm.camp.grad_penalty_condition``) adds d D / d g^p (issue 29, item 2).
* :func:`style_reward`: r^s = max(0, 1 - 0.25 (d - 1)^2); :func:`style_reward_ceiling`: its best value per condition
  for a policy that matches the expert there, given the expert's and the policy's condition frequencies.
* :class:`MotionDataset`: the npz (``states`` [clips, frames, S], ``gait_params`` [clips, C]) as consecutive
  transitions on the device, sampled uniformly (P_E(c) = the clips' share) or with given condition probabilities
  (``set_condition_probs``: P_E(c) = P_A(c), the policy's, issue 29); :class:`ReplayBuffer`: fixed-size ring of
  policy transitions on the device.
* :class:`DiscriminatorTrainer`: the discriminator's own Adam optimizer and one update step.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import NamedTuple, cast

import numpy as np
import torch
import torch.nn as nn
from rsl_rl.modules import MLP, EmpiricalNormalization

from legged_gait.algo.optim import apply_impl, resolve_impl


class Transitions(NamedTuple):
    """A batch of CAMP transitions."""

    state: torch.Tensor
    """s_t, (B, S)."""
    next_state: torch.Tensor
    """s_{t+1}, (B, S)."""
    cond: torch.Tensor
    """g^p, (B, C)."""


def style_reward(score: torch.Tensor) -> torch.Tensor:
    """r^s = max(0, 1 - 0.25 (d - 1)^2) elementwise; d = 1 -> 1, d = -1 -> 0, d = 3 -> 0."""
    return torch.clamp(1.0 - 0.25 * (score - 1.0).square(), min=0.0)


def style_reward_ceiling(p_expert: np.ndarray | Sequence[float], p_policy: np.ndarray | Sequence[float]) -> np.ndarray:
    """Best r^s per condition c of a policy whose transitions match the expert's within c, from the share of c among
    the expert samples ``p_expert`` (P_E) and among the policy samples ``p_policy`` (P_A) of the discriminator.

    The LSGAN optimum (targets +1 / -1, the two expectations summed) where both densities are P(c) p(s | c) with
    the same p(s | c) is D*(c) = (P_E(c) - P_A(c)) / (P_E(c) + P_A(c)), so the ceiling is
    max(0, 1 - 0.25 (D* - 1)^2): 0.75 wherever P_E = P_A, lower where the policy visits c more often than the expert
    batches show it. A condition in neither gives 0."""
    pe, pa = np.asarray(p_expert, dtype=np.float64), np.asarray(p_policy, dtype=np.float64)
    total = pe + pa
    d = np.divide(pe - pa, total, out=np.zeros_like(total), where=total > 0)
    return np.where(total > 0, np.clip(1.0 - 0.25 * (d - 1.0) ** 2, 0.0, None), 0.0)


def condition_key(cond: Sequence[float] | np.ndarray) -> tuple[float, ...]:
    """A condition g^p as a dict key: its values rounded to 1e-4 (the condition grid's convention)."""
    return tuple(round(float(v), 4) for v in np.asarray(cond, dtype=np.float64).reshape(-1))


class ConditionalDiscriminator(nn.Module):
    """D_theta(s_t, s_{t+1} | g^p) -> score (B,), with a running normalizer of s inside (saved in its state dict)."""

    def __init__(
        self,
        state_dim: int = 30,
        cond_dim: int = 5,
        hidden_dims: tuple[int, ...] | list[int] = (1024, 512),
        activation: str = "relu",
        state_normalization: bool = True,
    ) -> None:
        super().__init__()
        self.state_dim, self.cond_dim = state_dim, cond_dim
        self.state_normalization = state_normalization
        self.state_normalizer = EmpiricalNormalization(state_dim) if state_normalization else nn.Identity()
        self.net = MLP(2 * state_dim + cond_dim, 1, hidden_dims, activation)

    @property
    def head(self) -> nn.Linear:
        """The output (logit) layer."""
        return cast(nn.Linear, self.net[-1])

    def trunk_parameters(self) -> list[nn.Parameter]:
        """All parameters except the output layer's."""
        head = {id(p) for p in self.head.parameters()}
        return [p for p in self.net.parameters() if id(p) not in head]

    def normalized_states(self, state: torch.Tensor, next_state: torch.Tensor) -> torch.Tensor:
        """(B, S), (B, S) -> concat(norm(s_t), norm(s_{t+1})) (B, 2S)."""
        return torch.cat([self.state_normalizer(state), self.state_normalizer(next_state)], dim=-1)

    def score_normalized(self, states_n: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        """(B, 2S) normalized states, (B, C) -> (B,) scores."""
        return self.net(torch.cat([states_n, cond], dim=-1)).squeeze(-1)

    def forward(self, state: torch.Tensor, next_state: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        """(B, S), (B, S), (B, C) -> d_score (B,)."""
        return self.score_normalized(self.normalized_states(state, next_state), cond)

    @torch.no_grad()
    def update_normalization(self, states: torch.Tensor) -> None:
        """Fit the state normalizer on (N, S) states (call with expert and policy states)."""
        if self.state_normalization:
            self.state_normalizer.update(states)  # type: ignore[operator]


class DiscriminatorLoss(NamedTuple):
    """Discriminator loss terms (scalars)."""

    total: torch.Tensor
    lsgan: torch.Tensor
    grad_penalty: torch.Tensor
    expert_score: torch.Tensor
    """Mean D on expert samples."""
    policy_score: torch.Tensor
    """Mean D on policy samples."""
    accuracy: torch.Tensor
    """Mean of P(D(expert) > 0) and P(D(policy) < 0)."""
    expert_accuracy: torch.Tensor
    """P(D(expert) > 0): expert samples recognised as expert."""
    policy_accuracy: torch.Tensor
    """P(D(policy) < 0): policy samples recognised as policy."""


def discriminator_loss(
    disc: ConditionalDiscriminator,
    expert: Transitions,
    policy: Transitions,
    grad_penalty_coef: float,
    penalize_condition: bool = False,
) -> DiscriminatorLoss:
    """E_D[(D - 1)^2] + E_A[(D + 1)^2] + (alpha^gp / 2) E_D[|d D / d(norm s_t, norm s_{t+1})|^2].

    ``penalize_condition``: the gradient is taken w.r.t. (norm s_t, norm s_{t+1}, g^p), so the penalty also holds
    D's slope in the condition down."""
    expert_in = disc.normalized_states(expert.state, expert.next_state).detach().requires_grad_(True)
    expert_cond = expert.cond.detach().clone().requires_grad_(penalize_condition)
    d_expert = disc.score_normalized(expert_in, expert_cond)
    d_policy = disc(policy.state, policy.next_state, policy.cond)
    lsgan = (d_expert - 1.0).square().mean() + (d_policy + 1.0).square().mean()
    inputs = (expert_in, expert_cond) if penalize_condition else (expert_in,)
    grads = torch.autograd.grad(d_expert.sum(), inputs, create_graph=True)
    grad_sq = sum(g.square().sum(dim=-1) for g in grads)
    grad_penalty = 0.5 * grad_penalty_coef * cast(torch.Tensor, grad_sq).mean()
    with torch.no_grad():
        expert_acc, policy_acc = (d_expert > 0).float().mean(), (d_policy < 0).float().mean()
        accuracy = 0.5 * (expert_acc + policy_acc)
    return DiscriminatorLoss(
        total=lsgan + grad_penalty,
        lsgan=lsgan,
        grad_penalty=grad_penalty,
        expert_score=d_expert.detach().mean(),
        policy_score=d_policy.detach().mean(),
        accuracy=accuracy,
        expert_accuracy=expert_acc,
        policy_accuracy=policy_acc,
    )


# plausibility bounds of the CAMP state beyond validate_camp_dataset (a scaled or unit-confused clip)
MAX_JOINT_VEL = 100.0  # rad/s (Go1 limits 20-30 rad/s)
MAX_BASE_LIN_VEL = 10.0  # m/s
MAX_BASE_ANG_VEL = 50.0  # rad/s


def _is_camp_file(path: Path) -> bool:
    """Validate on load unless the file is a bare ``states`` + ``gait_params`` npz (the minimal loader format of unit
    tests); the shipped dataset and anything holding other keys must be a valid CAMP dataset."""
    from legged_gait.robots.go1 import CAMP_DATASET

    try:
        if path.resolve() == Path(CAMP_DATASET).resolve():
            return True
        with np.load(path, allow_pickle=False) as data:
            return not set(data.files) <= {"states", "gait_params"}
    except Exception:
        return True  # unreadable: let the check say why


def _clip_problems(data: dict[str, np.ndarray]) -> list[str]:
    """One message per bad clip: ``clip <i> (<gait name>): <problems>``."""
    from legged_gait.motion.dataset import validate_camp_dataset

    states = data.get("states")
    if not isinstance(states, np.ndarray) or states.ndim != 3:
        return []
    n = states.shape[0]
    names = data.get("gait_names")
    out = []
    for c in range(n):
        clip = {
            k: (v[c : c + 1] if k != "joint_names" and isinstance(v, np.ndarray) and v.ndim >= 1 and len(v) == n else v)
            for k, v in data.items()
        }
        problems = []
        try:
            validate_camp_dataset(clip)
        except ValueError as e:
            problems.append(str(e))
        s = np.asarray(states[c], dtype=np.float64)
        if np.isfinite(s).all() and s.shape[-1] >= 30:
            for label, sl, bound in (
                ("joint velocities", slice(12, 24), MAX_JOINT_VEL),
                ("base linear velocities", slice(24, 27), MAX_BASE_LIN_VEL),
                ("base angular velocities", slice(27, 30), MAX_BASE_ANG_VEL),
            ):
                peak = float(np.abs(s[:, sl]).max(initial=0.0))
                if peak > bound:
                    problems.append(f"{label} up to {peak:.4g} (> {bound:g}; wrong units or scale?)")
        if problems:
            name = f" ({names[c]})" if isinstance(names, np.ndarray) and names.shape == (n,) else ""
            out.append(f"clip {c}{name}: {'; '.join(problems)}")
    return out


def check_camp_dataset_file(path: str | Path) -> None:
    """Raise ``ValueError`` (one line naming the file and the first bad clip) unless ``path`` is a valid CAMP
    dataset: :func:`legged_gait.motion.dataset.validate_camp_dataset` (keys, shapes, finite values, joint names,
    fps, quaternions, gait parameters, joint limits) plus plausible velocity magnitudes, clip by clip."""
    from legged_gait.motion.dataset import validate_camp_dataset

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"CAMP dataset not found: {path} (generate it with scripts/generate_camp_dataset)")
    try:
        with np.load(path, allow_pickle=False) as f:
            data = {k: f[k] for k in f.files}
    except Exception as e:
        raise ValueError(f"{path}: not a readable CAMP dataset .npz ({type(e).__name__}: {e})") from e
    whole = None
    try:
        validate_camp_dataset(data)
    except ValueError as e:
        whole = str(e)
        if "misses keys" in whole or "must be (clips" in whole:
            raise ValueError(f"{path}: {whole}") from e
    bad = _clip_problems(data)
    n = data["states"].shape[0] if isinstance(data.get("states"), np.ndarray) and data["states"].ndim == 3 else 0
    if bad and not (whole is not None and len(bad) == n):  # some clips bad (every clip bad: a file-wide problem)
        more = (
            f" (and {len(bad) - 1} more bad clip(s): {', '.join(b.split(':')[0] for b in bad[1:6])}"
            f"{', ...' if len(bad) > 6 else ''})"
            if len(bad) > 1
            else ""
        )
        raise ValueError(f"{path}: {bad[0]}{more}")
    if whole is not None:
        raise ValueError(f"{path}: {whole}")


class MotionDataset:
    """Expert CAMP transitions from the dataset npz, kept on ``device``.

    Every clip of ``states`` [clips, frames, S] gives frames - 1 transitions (s_t, s_{t+1}) with the clip's
    ``gait_params`` [clips, C] as condition; transitions never cross clips and those with non-finite values are
    dropped. ``fps`` (if stored) must equal ``expected_fps`` (1 / policy dt), otherwise s_{t+1} would not be one
    policy step after s_t. ``subset``: ``"all"`` clips or ``"paper"``, the paper's ten table clips
    (``legged_gait.motion.dataset.select_subset``; ``CAMPCfg.dataset_subset``).

    ``validate`` (default: unless the file is a bare ``states`` + ``gait_params`` npz; always for the shipped
    dataset): :func:`check_camp_dataset_file` first, so a corrupt dataset (NaN/Inf clips,
    scaled states, missing keys) fails on load with the file and the bad clip named instead of training silently.

    Conditions: ``conditions`` (M, C) the distinct g^p of the transitions (rounded to 1e-4, sorted),
    ``clip_condition_probs`` (M,) their share of the transitions. :meth:`sample` draws transitions uniformly
    (P_E(c) = ``clip_condition_probs``) until :meth:`set_condition_probs` (or ``condition_probs``) gives the
    conditions probabilities: then a condition is drawn from ``condition_probs`` (M,) by inverse CDF (cumsum +
    searchsorted, computed once) and a transition uniformly among its own, in batched tensor code without a host sync.
    """

    def __init__(
        self,
        path: str | Path,
        device: str | torch.device = "cpu",
        expected_fps: float | None = None,
        validate: bool | None = None,
        subset: str = "all",
        condition_probs: Mapping[tuple[float, ...], float] | None = None,
    ) -> None:
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"CAMP dataset not found: {path} (generate it with scripts/generate_camp_dataset)")
        if validate if validate is not None else _is_camp_file(path):
            check_camp_dataset_file(path)  # the whole file format; names the file and the bad clip
        with np.load(path, allow_pickle=False) as data:
            for key in ("states", "gait_params"):
                if key not in data:
                    raise ValueError(f"{path}: missing array {key!r}; found {sorted(data.keys())}")
            if subset != "all":
                keep = _subset_mask(data, subset, path)
            states = np.asarray(data["states"], dtype=np.float32)
            cond = np.asarray(data["gait_params"], dtype=np.float32)
            fps = float(data["fps"]) if "fps" in data else None
        if subset != "all":
            states, cond = states[keep], cond[keep]
        if states.ndim != 3 or states.shape[1] < 2:
            raise ValueError(f"{path}: states must be [clips, frames >= 2, state_dim], got {states.shape}")
        if cond.ndim != 2 or cond.shape[0] != states.shape[0]:
            raise ValueError(f"{path}: gait_params must be [clips={states.shape[0]}, cond_dim], got {cond.shape}")
        if expected_fps is not None and fps is not None and abs(fps - expected_fps) > 1e-6 * expected_fps:
            raise ValueError(f"{path}: fps {fps} != policy rate {expected_fps} (1 / dt)")
        clips, frames, state_dim = states.shape
        s = states[:, :-1].reshape(-1, state_dim)
        s_next = states[:, 1:].reshape(-1, state_dim)
        c = np.repeat(cond, frames - 1, axis=0)
        finite = np.isfinite(s).all(1) & np.isfinite(s_next).all(1) & np.isfinite(c).all(1)
        if not finite.any():
            raise ValueError(f"{path}: no finite transitions")
        self.path, self.fps, self.device, self.subset = path, fps, device, subset
        self.state_dim, self.cond_dim, self.num_clips = state_dim, cond.shape[1], clips
        self.transitions = Transitions(
            torch.as_tensor(s[finite], device=device),
            torch.as_tensor(s_next[finite], device=device),
            torch.as_tensor(c[finite], device=device),
        )
        keys = np.round(c[finite].astype(np.float64), 4)
        conditions, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
        inverse = inverse.reshape(-1)
        self.conditions: np.ndarray = conditions
        """(M, C) float64: the distinct conditions g^p of the transitions, rounded to 1e-4, sorted."""
        self.condition_index = torch.as_tensor(inverse, dtype=torch.long, device=device)
        """(N,) long: the row of ``conditions`` of each transition."""
        self.clip_condition_probs: np.ndarray = counts / counts.sum()
        """(M,) float64: each condition's share of the transitions (P_E of uniform sampling)."""
        self.condition_probs: np.ndarray = self.clip_condition_probs.copy()
        """(M,) float64: P_E(c) of :meth:`sample`."""
        self.weighting = "clips"
        """``"clips"`` (uniform over transitions) or ``"policy"`` (``condition_probs`` given)."""
        # the transitions grouped by condition: condition m owns _order[_cond_start[m] : _cond_start[m] + count]
        self._order = torch.as_tensor(np.argsort(inverse, kind="stable"), dtype=torch.long, device=device)
        self._cond_count = torch.as_tensor(counts, dtype=torch.long, device=device)
        self._cond_start = torch.as_tensor(np.cumsum(counts) - counts, dtype=torch.long, device=device)
        self._cond_cdf: torch.Tensor | None = None
        if condition_probs is not None:
            self.set_condition_probs(condition_probs)

    def __len__(self) -> int:
        return self.transitions.state.shape[0]

    def set_condition_probs(self, probs: Mapping[tuple[float, ...], float] | None) -> None:
        """Draw conditions with the probabilities ``probs`` (g^p key, :func:`condition_key`, -> P(c) >= 0; e.g. the
        policy's, `legged_gait.algo.style_prior.policy_condition_probs`) from now on; None: uniform over transitions
        again. Conditions of the dataset missing in ``probs`` get 0; conditions of ``probs`` with P > 0 that the
        dataset lacks get no expert samples (a warning names them; the others are renormalized to sum 1).
        ``ValueError`` if no condition of ``probs`` is in the dataset."""
        if probs is None:
            self.condition_probs, self.weighting, self._cond_cdf = self.clip_condition_probs.copy(), "clips", None
            return
        table: dict[tuple[float, ...], float] = {}
        for key, p in probs.items():
            table[condition_key(key)] = table.get(condition_key(key), 0.0) + max(float(p), 0.0)
        known = [condition_key(c) for c in self.conditions]
        weights = np.array([table.get(k, 0.0) for k in known], dtype=np.float64)
        present = set(known)
        missing = [k for k, p in table.items() if p > 0 and k not in present]
        if weights.sum() <= 0:
            raise ValueError(
                f"{self.path}: none of the {sum(p > 0 for p in table.values())} conditions to sample has expert "
                f"transitions (the dataset has {len(known)}, e.g. {known[0]})"
            )
        if missing:
            share = sum(table[k] for k in missing) / sum(table.values())
            warnings.warn(
                f"{self.path}: {len(missing)} of the policy's conditions g^p ({share:.1%} of its samples) have no "
                f"expert transition, so no expert samples and an uninformed style reward: "
                f"{', '.join(map(str, missing[:5]))}{', ...' if len(missing) > 5 else ''}",
                stacklevel=2,
            )
        self.condition_probs = weights / weights.sum()
        self.weighting = "policy"
        cdf = np.cumsum(self.condition_probs)
        self._cond_cdf = torch.as_tensor(cdf / cdf[-1], dtype=torch.float32, device=self.device)

    def sample_index(self, batch_size: int) -> torch.Tensor:
        """(batch_size,) long rows of ``transitions`` drawn with replacement: uniformly (``weighting == "clips"``,
        the one ``torch.randint`` of before) or condition ~ ``condition_probs`` (inverse CDF), then one of its
        transitions uniformly. Batched tensor code, no host sync."""
        if self._cond_cdf is None:
            return torch.randint(0, len(self), (batch_size,), device=self.device)
        cdf = self._cond_cdf
        u = torch.rand(batch_size, device=self.device, dtype=cdf.dtype) * cdf[-1]
        cond = torch.searchsorted(cdf, u, right=True).clamp(max=cdf.shape[0] - 1)
        count = self._cond_count[cond]
        pick = torch.minimum((torch.rand(batch_size, device=self.device) * count).long(), count - 1)
        return self._order[self._cond_start[cond] + pick]

    def sample(self, batch_size: int) -> Transitions:
        """Batch of ``batch_size`` expert transitions drawn with replacement (:meth:`sample_index`)."""
        idx = self.sample_index(batch_size)
        return Transitions(*(t[idx] for t in self.transitions))


def _subset_mask(data, subset: str, path: Path) -> np.ndarray:
    """(clips,) bool mask of ``subset`` of an opened npz (see ``legged_gait.motion.dataset.paper_mask``)."""
    from legged_gait.motion.dataset import DATASET_SUBSETS, paper_mask

    if subset not in DATASET_SUBSETS:
        raise ValueError(f"CAMP dataset subset {subset!r} is not one of {list(DATASET_SUBSETS)}")
    keys = ("paper",) if "paper" in data else ("gait_names", "gait_params", "speed")
    missing = [k for k in keys if k not in data]
    if missing:
        raise ValueError(f"{path}: subset {subset!r} needs the arrays {missing}")
    mask = paper_mask({k: np.asarray(data[k]) for k in keys})
    if not mask.any():
        raise ValueError(f"{path}: subset {subset!r} selects no clip")
    return mask


class ReplayBuffer:
    """Fixed-capacity ring buffer of policy transitions on ``device``; insert and sample are batched tensor code
    without host syncs.

    ``insert(batch, valid)`` writes the rows where ``valid (n,)`` is True contiguously at the cursor (a cumsum gives
    each its slot; the others go to a scratch row past the end), so the kept rows need no boolean indexing and the
    count of a masked insert never has to be known on the host. Cursor and fill level are device tensors
    (``size``); ``len()`` reads the fill level (a host sync: for inspection and once per update, not per step).
    """

    def __init__(self, capacity: int, state_dim: int, cond_dim: int, device: str | torch.device = "cpu") -> None:
        if capacity < 1:
            raise ValueError(f"replay buffer capacity must be >= 1, got {capacity}")
        self.capacity, self.device = capacity, device
        # one scratch row at index `capacity`: the target of rows that are not kept
        self._rows = Transitions(
            torch.zeros(capacity + 1, state_dim, device=device),
            torch.zeros(capacity + 1, state_dim, device=device),
            torch.zeros(capacity + 1, cond_dim, device=device),
        )
        self._data = Transitions(*(t[:capacity] for t in self._rows))
        self._next = torch.zeros((), dtype=torch.long, device=device)
        self.size = torch.zeros((), dtype=torch.long, device=device)
        """Filled rows (0-dim long tensor on the device)."""

    def __len__(self) -> int:
        return int(self.size)

    def insert(self, batch: Transitions, valid: torch.Tensor | None = None) -> None:
        """Write the rows of (n, .) ``batch`` where ``valid (n,)`` bool is True (all if None) at the cursor, in
        order, overwriting the oldest; of more than ``capacity`` kept rows only the last ``capacity`` stay."""
        n = batch.state.shape[0]
        if n == 0:
            return
        if valid is None:
            valid = torch.ones(n, dtype=torch.bool, device=self.device)
        valid = valid.to(self.device, torch.bool).reshape(n)
        order = torch.cumsum(valid, dim=0)  # 1-based position of each kept row among the kept rows
        count = order[-1]
        keep = valid & (order > count - self.capacity)  # the newest `capacity` kept rows
        slot = torch.where(keep, (self._next + order - 1) % self.capacity, torch.full_like(order, self.capacity))
        for buf, rows in zip(self._rows, batch):
            buf.index_copy_(0, slot, rows.to(buf.dtype))
        self._next.copy_((self._next + count) % self.capacity)
        self.size.copy_((self.size + count).clamp(max=self.capacity))

    def latest(self, n: int) -> Transitions:
        """The ``n`` most recently inserted rows, oldest first (for inspection; reads the fill level)."""
        n = min(n, len(self))
        idx = (self._next - n + torch.arange(n, device=self.device)) % self.capacity
        return Transitions(*(t[idx] for t in self._data))

    def sample(self, batch_size: int, check: bool = True) -> Transitions:
        """Uniform batch (with replacement) from the filled part. ``check``: raise if the buffer is empty (a host
        read of the fill level); without it an empty buffer gives its zero rows (the caller knows it has data)."""
        if check and len(self) == 0:
            raise RuntimeError("replay buffer is empty")
        u = torch.rand(batch_size, device=self.device)
        idx = torch.minimum((u * self.size).long(), (self.size - 1).clamp(min=0))
        return Transitions(*(t[idx] for t in self._data))


class DiscriminatorTrainer:
    """Owns the discriminator's Adam optimizer (L2 on trunk and logit layer) and performs one update.

    ``optimizer_impl``: torch's kernels for the Adam step (`legged_gait.algo.optim`; ``"auto"``: fused on CUDA).
    ``grad_penalty_condition``: the penalty includes the gradient w.r.t. g^p (default: the states only)."""

    def __init__(
        self,
        disc: ConditionalDiscriminator,
        learning_rate: float = 1e-4,
        weight_decay: float = 1e-3,
        logit_weight_decay: float = 1e-1,
        grad_penalty_coef: float = 10.0,
        optimizer_impl: str = "auto",
        grad_penalty_condition: bool = False,
    ) -> None:
        self.disc = disc
        self.grad_penalty_coef = grad_penalty_coef
        self.grad_penalty_condition = grad_penalty_condition
        """Whether the gradient penalty includes d D / d g^p (:func:`discriminator_loss`)."""
        self.optimizer = torch.optim.Adam(
            [
                {"params": disc.trunk_parameters(), "weight_decay": weight_decay},
                {"params": list(disc.head.parameters()), "weight_decay": logit_weight_decay},
            ],
            lr=learning_rate,
        )
        device = next(disc.parameters()).device
        self.optimizer_impl = resolve_impl(optimizer_impl, self.optimizer, device)
        apply_impl(self.optimizer, self.optimizer_impl)

    def step(self, expert: Transitions, policy: Transitions) -> DiscriminatorLoss:
        """One Adam step on the loss, then fit the state normalizer on both batches; returns detached terms."""
        loss = discriminator_loss(self.disc, expert, policy, self.grad_penalty_coef, self.grad_penalty_condition)
        self.optimizer.zero_grad()
        loss.total.backward()
        self.optimizer.step()
        self.disc.update_normalization(torch.cat([expert.state, policy.state], dim=0))
        return DiscriminatorLoss(*(t.detach() for t in loss))

    def state_dict(self) -> dict:
        return {"discriminator": self.disc.state_dict(), "optimizer": self.optimizer.state_dict()}

    def load_state_dict(self, state: dict, strict: bool = True) -> None:
        self.disc.load_state_dict(state["discriminator"], strict=strict)
        self.optimizer.load_state_dict(state["optimizer"])
        apply_impl(self.optimizer, self.optimizer_impl)  # the checkpoint's kernels may have been others
