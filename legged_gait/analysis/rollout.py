"""Evaluation rollouts: envs with randomization off, per-world gaits and groups, batched actors, latent injection.

A *world spec* says how one world of a batched `GaitEnv` is driven: which actor, whether z_t comes from the gait
encoder (a commanded gait: name, f [Hz], phi_stance, h_b^cmd [m]) or from the gait generator (adaptive gait), and
its velocity command (held for the run). Its env part is a `legged_gait.envs.worlds.WorldCfg`
(:meth:`WorldSpec.world`): :func:`eval_env` builds the env with those worlds in its config (``EnvCfg.worlds``), so the
env starts with every world's group, gait and command, and no setter is called afterwards. :class:`BatchedPolicy`
evaluates several actors on their worlds of one env (the actor's ``"group"`` gait source then picks encoder /
generator per world from ``obs["group"]``).

Latent injection (play's smooth transitions): :func:`low_level_actions` runs the actor's own sub-modules (STMEnc,
estimator, low-level network) on an explicit z_t, :func:`encode_gait` / :func:`generate_latent` give the two
latent sources, :func:`slerp` interpolates on the unit sphere.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import torch
from tensordict import TensorDict
from torch import Tensor

from legged_gait.algo.models import GaitActor, unit_latent
from legged_gait.envs.config import EnvCfg, play_variant
from legged_gait.envs.worlds import WorldCfg
from legged_gait.utils.config import apply_overrides, check_config
from legged_gait.utils.math import vec3

#: What evaluation switches off (`legged_gait.envs.config.play_variant`), reported with every result.
EVAL_NOTES = (
    "domain randomization off (friction, added mass, COM shift, motor strength, pushes, external forces); "
    "observation noise off; spawn at the track start facing +x (no xy offset, no random yaw); "
    "kept: joint-position (+-0.1 rad) and base-velocity (+-0.2) noise of the initial state and a random initial "
    "gait phase phi_1, the per-world randomness behind runs and seeds"
)


# ---------------------------------------------------------------- env construction


def eval_run(
    checkpoint: str | Path | None = None,
    task: str | None = None,
    num_envs: int | None = None,
    duration_s: float = 20.0,
    overrides: Sequence[str] = (),
    seed: int = 0,
    test_track: bool = True,
    worlds: Sequence[WorldCfg] = (),
):
    """The checkpoint's `legged_gait.tasks.run.Run` for evaluation (its task, observation table, train config), its
    env config the run's (``Run.from_checkpoint``: ``env.yaml`` beside ``checkpoint``, else the config saved in it,
    else the defaults of ``task``, else of the checkpoint's recorded task, else the default task's; no checkpoint:
    ``task``'s) in its `play_variant`, with commands not resampled within the run and no time-out before
    ``duration_s`` [s].

    ``test_track``: the env will get a prebuilt track (``make_test_terrain``), so ``terrain.mesh_type`` is set to
    ``terrain``; False keeps the config's own terrain (grid or plane). ``worlds``: ``EnvCfg.worlds`` (none: sampled
    as in training). ``num_envs`` (default: one per world) is raised to 2 if smaller (the env needs both groups to
    exist at construction).
    """
    from legged_gait.tasks.run import Run

    if checkpoint is not None and Path(checkpoint).is_file():
        run = Run.from_checkpoint(checkpoint, task)
    else:
        run = Run.from_task(task, validate=False)
    cfg = run.env_cfg
    play_variant(cfg)
    if test_track:
        cfg.terrain.mesh_type = "terrain"
    cfg.commands.resample_time_s = max(1000.0, duration_s + 1.0)
    cfg.termination.episode_length_s = max(cfg.termination.episode_length_s, duration_s + 1.0)
    cfg.seed = int(seed)
    cfg.worlds = []  # worlds of the run's env.yaml (if any) are not the evaluation's
    apply_overrides(cfg, list(overrides), validate=False)
    cfg.num_envs = max(2, int(len(worlds) if num_envs is None else num_envs))
    if worlds:
        cfg.worlds = list(worlds)
    check_config(cfg)  # once, here
    return run


def eval_env_cfg(checkpoint: str | Path | None = None, task: str | None = None, **kwargs) -> EnvCfg:
    """The env config of :func:`eval_run` (same arguments)."""
    return eval_run(checkpoint, task, **kwargs).env_cfg


def make_eval_env(cfg, terrain=None, device: str = "cpu"):
    """The env of ``cfg`` (an `EnvCfg`: a `GaitEnv` with the default observation table; a `tasks.run.Run`: its
    task's env with its table) on a prebuilt test track (``make_test_terrain``; None: the config's terrain)."""
    from legged_gait.envs.legged_env import GaitEnv

    if isinstance(cfg, EnvCfg):
        return GaitEnv(cfg, device=device, terrain=terrain)
    return cfg.make_env(device, terrain=terrain)


def eval_env(
    checkpoint,
    specs: Sequence[WorldSpec],
    terrain=None,
    duration_s: float = 20.0,
    seed: int = 0,
    device: str = "cpu",
    overrides: Sequence[str] = (),
):
    """(env, specs): an evaluation env whose worlds are ``specs`` (padded to at least 2 by :func:`pad_specs`),
    built with them in its config, on ``terrain`` (see :func:`eval_env_cfg`, :func:`make_eval_env`); ``overrides``:
    env config keys (e.g. ``domain_rand.fixed_foot_friction=1.0``)."""
    specs = pad_specs(specs, max(2, len(specs)))
    run = eval_run(checkpoint, duration_s=duration_s, seed=seed, worlds=[s.world() for s in specs], overrides=overrides)
    return make_eval_env(run, terrain, device=device), specs


# ---------------------------------------------------------------- per-world specs


@dataclass
class WorldSpec:
    """How one world is driven.

    actor: index into the actor list of :class:`BatchedPolicy`.
    gait: a name of ``GAITS``, ``"standing"``, or None for the adaptive gait (gait generator).
    freq: f [Hz] (ignored for standing); stance: phi_stance (None: the CAMP ratio); height: h_b^cmd [m].
    command: (v_x [m/s], v_y [m/s], omega_z [rad/s]) in the base frame.
    tags: free labels carried through to the results (condition, column, seed, run ...).
    """

    actor: int = 0
    gait: str | None = None
    freq: float = 2.0
    stance: float | None = None
    height: float = 0.3
    command: tuple[float, float, float] = (0.0, 0.0, 0.0)
    tags: dict = field(default_factory=dict)

    @property
    def adaptive(self) -> bool:
        return self.gait is None

    def world(self) -> WorldCfg:
        """The env's part: group, gait (fixed for the run) and held command (``EnvCfg.worlds``)."""
        if self.gait is None:
            return WorldCfg(group="adaptive", command=vec3(self.command), hold_command=True)
        return WorldCfg(
            group="common",
            gait=self.gait,
            freq=None if self.gait == "standing" else self.freq,
            stance=self.stance,
            height=self.height,
            command=vec3(self.command),
            hold_command=True,
        )


def pad_specs(specs: Sequence[WorldSpec], num_envs: int) -> list[WorldSpec]:
    """``specs`` extended to ``num_envs`` with copies of the first (filler worlds; their results are dropped)."""
    out = list(specs)
    while len(out) < num_envs:
        out.append(WorldSpec(**{**specs[0].__dict__, "tags": {"filler": True}}))
    return out


# ---------------------------------------------------------------- actors


class BatchedPolicy:
    """Deterministic actions of several actors, each on its own worlds of one env.

    ``actors``: the actors (their gait source is set to ``"group"``: ``obs["group"]`` picks encoder / generator
    per world); ``actor_index (N,)`` long: which actor drives each world.
    """

    def __init__(self, actors: Sequence[GaitActor], actor_index: Tensor):
        self.actors = list(actors)
        for a in self.actors:
            a.set_gait_source("group")
            a.eval()
        self.actor_index = actor_index
        self._ids = [torch.nonzero(actor_index == k).flatten() for k in range(len(self.actors))]

    @torch.inference_mode()
    def __call__(self, obs: TensorDict) -> Tensor:
        if len(self.actors) == 1:
            return self.actors[0](obs)
        out = None
        for actor, ids in zip(self.actors, self._ids):
            if ids.numel() == 0:
                continue
            a = actor(obs[ids])
            if out is None:
                out = torch.zeros(obs.batch_size[0], a.shape[-1], device=a.device)
            out[ids] = a
        assert out is not None  # the actors' worlds cover the batch
        return out

    @torch.inference_mode()
    def latent(self, obs: TensorDict) -> Tensor:
        """(N, latent_dim) z_t of every world from its own actor (``actor.features(obs).latent``)."""
        if len(self.actors) == 1:
            return self.actors[0].features(obs).latent
        out = None
        for actor, ids in zip(self.actors, self._ids):
            if ids.numel() == 0:
                continue
            z = actor.features(obs[ids]).latent
            if out is None:
                out = torch.zeros(obs.batch_size[0], z.shape[-1], device=z.device)
            out[ids] = z
        assert out is not None
        return out


# ---------------------------------------------------------------- latent injection


def encode_gait(actor: GaitActor, gait_obs: Tensor) -> Tensor:
    """z (B, latent_dim) of the gait encoder for explicit gait observations ``gait_obs (B, 8)``."""
    g = actor.input_normalizers[actor.gait_group](gait_obs)
    return unit_latent(actor.gait_encoder(g), actor.latent_eps)


def generate_latent(actor: GaitActor, obs: TensorDict) -> Tensor:
    """z (B, latent_dim) of the gait generator on (command, proprio) of ``obs``."""
    norms = actor.input_normalizers
    x = torch.cat(
        [norms[actor.command_group](obs[actor.command_group]), norms[actor.proprio_group](obs[actor.proprio_group])],
        dim=-1,
    )
    return unit_latent(actor.gait_generator(x), actor.latent_eps)


def low_level_actions(actor: GaitActor, obs: TensorDict, z: Tensor) -> Tensor:
    """Deterministic actions (B, 12) of ``actor`` with the latent replaced by ``z (B, latent_dim)``.

    Same computation as ``actor(obs)`` (STMEnc -> h_t, estimator -> v_hat, low-level on (c_t, h_t, v_hat, z_t),
    tanh, the distribution's deterministic output) with z_t given instead of taken from encoder / generator.
    """
    norms = actor.input_normalizers
    command_n = norms[actor.command_group](obs[actor.command_group])
    h = actor.stm_encoder(norms[actor.history_group](obs[actor.history_group]))
    v_hat = actor.velocity_estimator(h)
    out = actor.mlp(torch.cat([command_n, h, v_hat, z], dim=-1))
    return cast(Any, actor.distribution).deterministic_output(out)


def slerp(z0: Tensor, z1: Tensor, alpha: Tensor | float, eps: float = 1e-6) -> Tensor:
    """Spherical interpolation between unit vectors ``z0``, ``z1`` (B, D) at ``alpha`` in [0, 1] (scalar or (B,)).

    Result is on the unit sphere; nearly (anti)parallel pairs fall back to normalized linear interpolation.
    """
    a = torch.as_tensor(alpha, dtype=z0.dtype, device=z0.device)
    if a.dim() == 0:
        a = a.expand(z0.shape[0])
    a = a.unsqueeze(-1)
    z0 = unit_latent(z0)
    z1 = unit_latent(z1)
    cos = (z0 * z1).sum(-1, keepdim=True).clamp(-1.0, 1.0)
    theta = torch.arccos(cos)
    sin = torch.sin(theta)
    safe = sin.abs() > eps
    w0 = torch.where(safe, torch.sin((1 - a) * theta) / torch.where(safe, sin, torch.ones_like(sin)), 1 - a)
    w1 = torch.where(safe, torch.sin(a * theta) / torch.where(safe, sin, torch.ones_like(sin)), a)
    return unit_latent(w0 * z0 + w1 * z1)
