"""Latent-space analysis (paper, Sec. "Latent Space Analysis"): z_t of the gait skills, t-SNE, DTW distances.

Skills (each recorded for ``duration_s`` = 2 s at 50 Hz after a ``warmup_s`` start-up, z_t from ``actor.features``):

* common gaits through the gait encoder: walking, trotting, pacing, pronking, bounding at f = 2, 3, 4 Hz (phi_stance of
  the CAMP table, h_b^cmd 0.3 m) on flat ground, commanded ``common_speed`` forward;
* standing through the gait encoder: f = 0, h_b^cmd rising linearly from 0.1 to 0.4 m over the recording, zero
  command;
* adaptive gaits (AG) through the gait generator: sprinting at 4 m/s on flat ground, climbing stairs (25 cm tread,
  20 cm riser) at 0.4 m/s.

The flat-ground skills run as worlds of one env, the stairs skill in a second. The DTW distance between two skills
is the accumulated Euclidean distance of their z sequences along the optimal warping path
(`legged_gait.analysis.metrics.dtw_distance`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import torch

from legged_gait.analysis.metrics import dtw_matrix
from legged_gait.analysis.rollout import BatchedPolicy, WorldSpec, eval_env
from legged_gait.envs.terrain.generator import make_test_terrain
from legged_gait.gaits import GAIT_TABLE


@dataclass
class Skill:
    """A recorded skill: ``label`` (e.g. ``"Trotting 3Hz"``), ``family`` (colour group), its world spec and track."""

    label: str
    family: str
    spec: WorldSpec
    track: str  # "flat" or "stairs"


def default_skills(
    freqs: tuple[float, ...] = (2.0, 3.0, 4.0),
    common_speed: float = 0.5,
    sprint_speed: float = 4.0,
    stairs_speed: float = 0.4,
    height: float = 0.3,
) -> list[Skill]:
    """The paper's 18 skills: 5 gaits (the table of `legged_gait.gaits`) x 3 frequencies, standing, AG (sprinting),
    AG (climbing stairs)."""
    skills = [
        Skill(
            f"{g.label} {f:g}Hz",
            g.label,
            WorldSpec(gait=g.name, freq=f, height=height, command=(common_speed, 0.0, 0.0)),
            "flat",
        )
        for g in GAIT_TABLE
        for f in freqs
    ]
    skills.append(Skill("Standing", "Standing", WorldSpec(gait="standing", height=0.1), "flat"))
    skills.append(Skill("AG (sprinting)", "AG (sprinting)", WorldSpec(gait=None, command=(sprint_speed, 0, 0)), "flat"))
    skills.append(
        Skill(
            "AG (climbing stairs)", "AG (climbing stairs)", WorldSpec(gait=None, command=(stairs_speed, 0, 0)), "stairs"
        )
    )
    return skills


@torch.inference_mode()
def record_latents(
    actor,
    skills: list[Skill],
    checkpoint=None,
    duration_s: float = 2.0,
    warmup_s: float = 1.0,
    standing_heights: tuple[float, float] = (0.1, 0.4),
    stair_height: float = 0.20,
    stair_width: float = 0.25,
    device: str = "cpu",
    seed: int = 0,
    log: Callable[[str], None] = print,
) -> dict[str, np.ndarray]:
    """z_t (T, latent_dim) per skill label, T = duration_s / dt steps after ``warmup_s`` [s].

    Standing skills hold h_b^cmd = ``standing_heights[0]`` during the warm-up and ramp it linearly to
    ``standing_heights[1]`` over the recording.
    """
    out: dict[str, np.ndarray] = {}
    for track in ("flat", "stairs"):
        group = [s for s in skills if s.track == track]
        if not group:
            continue
        t0 = time.time()
        terrain = (
            make_test_terrain("flat")
            if track == "flat"
            else make_test_terrain("stairs", stair_height, length=6.0, step_width=stair_width, start=0.5)
        )
        total = warmup_s + duration_s
        # standing worlds start at the ramp's first height (the recording ramps it with set_gait, a mid-run change)
        specs = [replace(s.spec, height=standing_heights[0]) if s.spec.gait == "standing" else s.spec for s in group]
        env, specs = eval_env(checkpoint, specs, terrain, total, seed, device)
        policy = BatchedPolicy([actor], torch.zeros(env.num_envs, dtype=torch.long, device=env.device))
        standing = torch.tensor([s.gait == "standing" for s in specs], device=env.device)
        stand_ids = torch.nonzero(standing).flatten()
        warm = int(round(warmup_s / env.dt))
        steps = int(round(duration_s / env.dt))
        zs = []
        obs = env.get_observations()
        for k in range(warm + steps):
            if k >= warm:
                if stand_ids.numel():
                    frac = (k - warm) / max(steps - 1, 1)
                    h = standing_heights[0] + frac * (standing_heights[1] - standing_heights[0])
                    env.set_gait("standing", height=h, env_ids=stand_ids)
                    obs = env.get_observations()  # set_gait refreshed the gait observation
                zs.append(policy.latent(obs))
            obs, _, _, _ = env.step(policy(obs))
        z = torch.stack(zs, dim=1).cpu().numpy()  # (N, T, D)
        for i, s in enumerate(group):
            out[s.label] = z[i]
        log(f"[latent] {track}: {len(group)} skills, {warm + steps} steps, {time.time() - t0:.1f} s")
        del env
    return {s.label: out[s.label] for s in skills}


def tsne_embedding(latents: dict[str, np.ndarray], seed: int = 0, perplexity: float = 30.0) -> np.ndarray:
    """2-D t-SNE (scikit-learn) of all z_t of all skills stacked in order: (sum T_k, 2)."""
    from sklearn.manifold import TSNE

    x = np.concatenate(list(latents.values()), axis=0)
    perp = float(min(perplexity, max(2.0, (len(x) - 1) / 3.0)))
    return TSNE(n_components=2, perplexity=perp, init="pca", random_state=seed).fit_transform(x)


def analyze(
    actor,
    out_dir: str | Path,
    checkpoint=None,
    skills: list[Skill] | None = None,
    duration_s: float = 2.0,
    warmup_s: float = 1.0,
    device: str = "cpu",
    seed: int = 0,
    log: Callable[[str], None] = print,
) -> dict[str, str]:
    """Record the skills, then write ``latents.npz``, ``tsne.png``, ``dtw.png`` and ``dtw.csv`` to ``out_dir``."""
    from legged_gait.analysis.plots import plot_embedding, plot_heatmap
    from legged_gait.analysis.tables import write_csv

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    skills = skills or default_skills()
    lat = record_latents(actor, skills, checkpoint, duration_s, warmup_s, device=device, seed=seed, log=log)
    labels = list(lat)
    families = {s.label: s.family for s in skills}
    np.savez(out / "latents.npz", labels=np.array(labels), z=np.stack([lat[k] for k in labels]))
    t0 = time.time()
    emb = tsne_embedding(lat, seed=seed)
    point_labels = np.concatenate([[k] * len(v) for k, v in lat.items()])
    point_families = np.array([families[k] for k in point_labels])
    plot_embedding(emb, point_labels, point_families, out / "tsne.png")
    log(f"[latent] t-SNE of {len(emb)} points: {time.time() - t0:.1f} s")
    d = dtw_matrix([lat[k] for k in labels])
    plot_heatmap(d, labels, out / "dtw.png")
    write_csv(out / "dtw.csv", ["skill", *labels], [[k, *(f"{v:.6g}" for v in row)] for k, row in zip(labels, d)])
    return {
        "latents": str(out / "latents.npz"),
        "tsne": str(out / "tsne.png"),
        "dtw_png": str(out / "dtw.png"),
        "dtw_csv": str(out / "dtw.csv"),
    }
