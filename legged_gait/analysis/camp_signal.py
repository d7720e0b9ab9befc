"""The signal of the CAMP style reward (issue 13): train the conditional discriminator on the dataset against
policy-like negatives, then score held-out expert transitions and the negatives (`run`; the command line:
``legged_gait.scripts.camp_signal``).

Setup (all with :mod:`legged_gait.algo.camp`'s real classes: ``ConditionalDiscriminator``,
``DiscriminatorTrainer`` with its input-gradient penalty, ``style_reward``):

* expert: the dataset's transitions (s_t, s_{t+1} | g^p of its clip); every ``holdout_every``-th clip (in file
  order) is held out of training and only scored;
* negatives ("policy-like", one third each): (a) *noisy* expert transitions, s_t and s_{t+1} each perturbed by
  Gaussian noise of ``noise`` x the per-dimension std of the expert states; (b) *time-shifted*: s_{t+1} replaced
  by s_{t+k}, k in {-2, -1, 0, 2, 3, 4} (wrong dynamics, same poses); (c) *other gait*: an expert transition of
  one gait under the condition g^p of a clip of another gait;
* conditions: every training transition carries its clip's g^p, i.e. the dataset's grid, which is what the
  common group is sampled from with ``GaitCfg.condition_sampling = "grid"`` (docs/training.md "CAMP
  conditions"); the held-out score is weighted as the env samples (gait uniform, then its (phi_stance, f)
  pairs uniform, then clips of the pair uniform).

Measured (`measure`; the script prints them and draws ``docs/motion/camp_signal.png`` with `plot_signal`): mean
r^s of the held-out expert transitions under the training condition distribution and of each negative kind;
held-out r^s against the command (v_x, |v_y|, |omega_z|, trunk height); and the same for a *baseline*
discriminator trained on the paper's ten clips only (``--subset paper``), also scored on expert transitions under
conditions drawn uniformly from the common group's ranges (f in [1, 4] Hz, phi_stance in [0.25, 0.75]; what issue
13 measured as 0.26).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import numpy as np
import torch

from legged_gait.algo.camp import ConditionalDiscriminator, DiscriminatorTrainer, Transitions, style_reward
from legged_gait.motion.dataset import BASE_LIN_VEL, holdout_split, paper_mask
from legged_gait.utils.config import Ge, Gt, ensure_checked

SHIFTS = (-3, -2, -1, 3, 4, 5)  # frame offsets of the time-shifted negatives (1 would be the expert)
NEGATIVE_KINDS = ("noisy", "time-shifted", "other gait")


@dataclass
class SignalCfg:
    """Discriminator training of the measurement (defaults: CAMPCfg's optimizer and gradient penalty)."""

    steps: Annotated[int, Ge(1)] = 2000
    batch_size: Annotated[int, Ge(1)] = 256
    hidden_dims: Annotated[tuple[int, ...], Gt(0)] = (1024, 512)
    learning_rate: Annotated[float, Gt(0)] = 1e-4
    grad_penalty_coef: Annotated[float, Ge(0)] = 10.0
    noise: Annotated[float, Gt(0)] = 0.5  # std of the noisy negatives, in units of the expert state std per dimension
    holdout_every: Annotated[int, Ge(2)] = 5  # every n-th clip is held out (1 would hold out every clip)
    seed: int = 0


class ClipSet:
    """The dataset's clips as tensors: ``states`` (C, F, S), ``cond`` (C, 5), ``gait`` (C,) long,
    ``command`` (C, 3), ``height`` (C,); transitions (c, t) for t in 0..F-2; the clips are periodic
    (frame F-1 = frame 0 in the CAMP state), so frame indices wrap modulo F-1."""

    def __init__(self, data: dict[str, np.ndarray], clips: np.ndarray) -> None:
        self.states = torch.as_tensor(data["states"][clips], dtype=torch.float32)
        self.cond = torch.as_tensor(data["gait_params"][clips], dtype=torch.float32)
        names = [str(n) for n in data["gait_names"]]
        gaits = sorted(set(names))
        self.gait = torch.tensor([gaits.index(names[c]) for c in clips], dtype=torch.long)
        if "command" in data:
            command = data["command"][clips]
        else:
            command = np.stack([data["speed"][clips], 0 * data["speed"][clips], 0 * data["speed"][clips]], -1)
        self.command = torch.as_tensor(command, dtype=torch.float32)
        self.height = torch.as_tensor(data.get("base_height", np.full(len(data["speed"]), 0.3))[clips])
        self.num_clips, self.frames = self.states.shape[:2]
        self.period = self.frames - 1

    def transitions(self, c: torch.Tensor, t: torch.Tensor, shift: torch.Tensor | int = 1) -> Transitions:
        """(s_t, s_{t+shift} | g^p) of clips ``c`` (B,) at frames ``t`` (B,)."""
        return Transitions(
            self.states[c, t % self.period], self.states[c, (t + shift) % self.period], self.cond[c].clone()
        )

    def all_transitions(self) -> tuple[Transitions, torch.Tensor]:
        """Every transition, and the clip index of each (B,)."""
        c = torch.arange(self.num_clips).repeat_interleave(self.period)
        t = torch.arange(self.period).repeat(self.num_clips)
        return self.transitions(c, t), c

    def sample(self, n: int, gen: torch.Generator) -> tuple[torch.Tensor, torch.Tensor]:
        """Uniform (clip, frame) indices (n,), (n,)."""
        c = torch.randint(self.num_clips, (n,), generator=gen)
        t = torch.randint(self.period, (n,), generator=gen)
        return c, t


def negatives(clips: ClipSet, n: int, std: torch.Tensor, noise: float, gen: torch.Generator) -> list[Transitions]:
    """Policy-like negatives, one batch of ``n`` per kind of :data:`NEGATIVE_KINDS` (see the module docstring)."""
    c, t = clips.sample(n, gen)
    noisy = clips.transitions(c, t)
    noisy = Transitions(
        noisy.state + noise * std * torch.randn(noisy.state.shape, generator=gen),
        noisy.next_state + noise * std * torch.randn(noisy.state.shape, generator=gen),
        noisy.cond,
    )
    c, t = clips.sample(n, gen)
    shift = torch.tensor(SHIFTS)[torch.randint(len(SHIFTS), (n,), generator=gen)]
    shifted = clips.transitions(c, t, shift)
    c, t = clips.sample(n, gen)
    other = clips.transitions(c, t)
    # a clip of another gait: draw until every row differs (at most a few rounds; 2+ gaits needed)
    donor = torch.randint(clips.num_clips, (n,), generator=gen)
    for _ in range(50):
        same = clips.gait[donor] == clips.gait[c]
        donor = torch.where(same, torch.randint(clips.num_clips, (n,), generator=gen), donor)
    other = Transitions(other.state, other.next_state, clips.cond[donor])
    return [noisy, shifted, other]


def train_discriminator(clips: ClipSet, cfg: SignalCfg, log=None) -> tuple[ConditionalDiscriminator, torch.Tensor]:
    """Train a ``ConditionalDiscriminator`` with ``DiscriminatorTrainer`` (gradient penalty) on the expert
    transitions of ``clips`` against the negatives; returns it (eval mode) and the expert state std (S,)."""
    ensure_checked(cfg)
    torch.manual_seed(cfg.seed)
    gen = torch.Generator().manual_seed(cfg.seed)
    std = clips.states.reshape(-1, clips.states.shape[-1]).std(dim=0).clamp_min(1e-3)
    disc = ConditionalDiscriminator(hidden_dims=cfg.hidden_dims)
    trainer = DiscriminatorTrainer(disc, learning_rate=cfg.learning_rate, grad_penalty_coef=cfg.grad_penalty_coef)
    per_kind = max(cfg.batch_size // len(NEGATIVE_KINDS), 1)
    for step in range(cfg.steps):
        expert = clips.transitions(*clips.sample(cfg.batch_size, gen))
        neg = negatives(clips, per_kind, std, cfg.noise, gen)
        policy = Transitions(*(torch.cat(parts) for parts in zip(*neg)))
        loss = trainer.step(expert, policy)
        if log is not None and (step + 1) % max(cfg.steps // 10, 1) == 0:
            log(
                f"step {step + 1}: loss {loss.total:.3f} (gp {loss.grad_penalty:.3f}), D expert "
                f"{loss.expert_score:.2f}, D policy {loss.policy_score:.2f}, accuracy {loss.accuracy:.2f}"
            )
    disc.eval()
    return disc, std


@torch.no_grad()
def style_rewards(disc: ConditionalDiscriminator, batch: Transitions) -> torch.Tensor:
    """r^s (B,) of a batch."""
    return style_reward(disc(batch.state, batch.next_state, batch.cond))


def condition_weights(clips: ClipSet) -> torch.Tensor:
    """(C,) weight of each clip under the env's grid sampling: gait uniform, (phi_stance, f) pair of that gait
    uniform, clips of the pair uniform; sums to 1."""
    weights = torch.zeros(clips.num_clips)
    gaits = clips.gait.unique()
    for g in gaits:
        members = torch.nonzero(clips.gait == g).squeeze(-1)
        pairs = {tuple(np.round(clips.cond[c, 3:5].numpy(), 4)) for c in members.tolist()}
        for pair in pairs:
            in_pair = [c for c in members.tolist() if tuple(np.round(clips.cond[c, 3:5].numpy(), 4)) == pair]
            weights[in_pair] = 1.0 / (len(gaits) * len(pairs) * len(in_pair))
    return weights


def uniform_conditions(batch: Transitions, gen: torch.Generator) -> Transitions:
    """The same transitions under (phi_stance, f) uniform in the common group's ranges ([0.25, 0.75], [1, 4] Hz),
    offsets kept (issue 13's measurement of the paper dataset)."""
    n = batch.cond.shape[0]
    cond = batch.cond.clone()
    cond[:, 3] = 0.25 + 0.5 * torch.rand(n, generator=gen)
    cond[:, 4] = 1.0 + 3.0 * torch.rand(n, generator=gen)
    return Transitions(batch.state, batch.next_state, cond)


def measure(disc, std, train: ClipSet, held: ClipSet, cfg: SignalCfg) -> dict:
    """Numbers of the module docstring for one trained discriminator."""
    gen = torch.Generator().manual_seed(cfg.seed + 1)
    batch, clip_of = held.all_transitions()
    reward = style_rewards(disc, batch)
    per_clip = torch.zeros(held.num_clips).index_add_(0, clip_of, reward) / held.period
    weights = condition_weights(held)
    neg = negatives(held, 4096, std, cfg.noise, gen)
    result = {
        "held_out_expert": float((weights * per_clip).sum()),
        "held_out_expert_unweighted": float(per_clip.mean()),
        "held_out_clips": held.num_clips,
        "train_clips": train.num_clips,
        "negatives": {k: float(style_rewards(disc, b).mean()) for k, b in zip(NEGATIVE_KINDS, neg)},
        "held_out_uniform_conditions": float(style_rewards(disc, uniform_conditions(batch, gen)).mean()),
        "per_clip": {
            "r_s": per_clip.tolist(),
            "vx": held.command[:, 0].tolist(),
            "vy": held.command[:, 1].tolist(),
            "wz": held.command[:, 2].tolist(),
            "height": held.height.tolist(),
            "mean_vx": batch.state[:, BASE_LIN_VEL][:, 0].reshape(held.num_clips, -1).mean(1).tolist(),
        },
    }
    return result


def speed_bins(result: dict, edges: np.ndarray) -> list[tuple[float, float, int]]:
    """(bin centre, mean r^s, clips) of held-out clips binned by commanded v_x."""
    vx, rs = np.array(result["per_clip"]["vx"]), np.array(result["per_clip"]["r_s"])
    out = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = (vx >= lo) & (vx < hi)
        if m.any():
            out.append((0.5 * (lo + hi), float(rs[m].mean()), int(m.sum())))
    return out


def plot_signal(result: dict, baseline: dict | None, path: Path) -> None:
    """Three panels: r^s of held-out expert vs negatives; r^s vs v_x; r^s vs |omega_z|, |v_y| and height."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    labels = ["held-out expert", *NEGATIVE_KINDS, "expert, uniform (f, stance)"]
    values = [result["held_out_expert"], *result["negatives"].values(), result["held_out_uniform_conditions"]]
    x = np.arange(len(labels))
    axes[0].bar(x - 0.2, values, 0.4, label="full dataset")
    if baseline is not None:
        bvals = [baseline["held_out_expert"], *baseline["negatives"].values(), baseline["uniform_on_full"]]
        axes[0].bar(x + 0.2, bvals, 0.4, label="paper's 10 clips (baseline)")
    axes[0].set_xticks(x, labels, rotation=20, ha="right", fontsize=8)
    axes[0].axhline(0.8, color="k", ls=":", lw=1)
    axes[0].set_ylabel("mean r^s")
    axes[0].set_ylim(0, 1.05)
    axes[0].legend(fontsize=8)
    axes[0].set_title("style reward: expert vs policy-like negatives", fontsize=9)
    pc = result["per_clip"]
    axes[1].scatter(pc["vx"], pc["r_s"], s=12, label="held-out clips, full-dataset D")
    if baseline is not None:
        bp = baseline["full_clips_at_paper_conditions"]
        axes[1].scatter(bp["vx"], bp["r_s"], s=12, marker="x", label="same gaits' clips, paper-only D")
    axes[1].set_xlabel("commanded v_x [m/s]")
    axes[1].set_ylabel("r^s (clip mean)")
    axes[1].set_ylim(-0.05, 1.05)
    axes[1].legend(fontsize=8)
    axes[1].set_title("held-out expert r^s vs forward speed", fontsize=9)
    axes[2].scatter(np.abs(pc["wz"]), pc["r_s"], s=12, label="|omega_z| [rad/s]")
    axes[2].scatter(np.abs(pc["vy"]), pc["r_s"], s=12, marker="^", label="|v_y| [m/s]")
    axes[2].scatter(pc["height"], pc["r_s"], s=12, marker="s", label="trunk height [m]")
    axes[2].set_ylim(-0.05, 1.05)
    axes[2].legend(fontsize=8)
    axes[2].set_title("held-out expert r^s vs turn, sideways speed, height", fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80, metadata={"Software": None})
    plt.close(fig)


def run(data: dict[str, np.ndarray], cfg: SignalCfg, baseline: bool = True, log=None) -> tuple[dict, dict | None]:
    """Train on the dataset's training clips, measure on its held-out clips; with ``baseline``, also a
    discriminator trained on the paper clips only, scored on the held-out clips of the paper's conditions."""
    train_idx, held_idx = holdout_split(data, cfg.holdout_every)
    train, held = ClipSet(data, train_idx), ClipSet(data, held_idx)
    disc, std = train_discriminator(train, cfg, log)
    result = measure(disc, std, train, held, cfg)
    base = None
    if baseline:
        paper = np.flatnonzero(paper_mask(data))
        paper_set = ClipSet(data, paper)
        bdisc, bstd = train_discriminator(paper_set, cfg, log)
        base = measure(bdisc, bstd, paper_set, paper_set, cfg)  # its own clips (nothing to hold out of 10)
        gen = torch.Generator().manual_seed(cfg.seed + 2)
        batch, _ = paper_set.all_transitions()
        base["uniform_on_full"] = float(style_rewards(bdisc, uniform_conditions(batch, gen)).mean())
        # held-out clips of the full dataset whose condition is one of the paper's table conditions
        params = np.round(np.asarray(data["gait_params"], dtype=float), 4).tolist()
        table = {tuple(params[i]) for i in paper}
        at_table = [i for i in held_idx if tuple(params[i]) in table]
        base["full_clips_at_paper_conditions"] = {"vx": [], "r_s": []}
        if at_table:
            sub = ClipSet(data, np.array(at_table))
            b, c = sub.all_transitions()
            r = torch.zeros(sub.num_clips).index_add_(0, c, style_rewards(bdisc, b)) / sub.period
            base["full_clips_at_paper_conditions"] = {"vx": sub.command[:, 0].tolist(), "r_s": r.tolist()}
            new = torch.zeros(sub.num_clips).index_add_(0, c, style_rewards(disc, b)) / sub.period
            result["paper_conditions_r_s"] = new.tolist()
    return result, base
