"""Load trained models from checkpoints without building an env (export, play, evaluation, sim2sim)."""

from __future__ import annotations

import contextlib
import io
import os
from pathlib import Path
from typing import Any

import torch
from rsl_rl.utils import resolve_obs_groups
from rsl_rl.utils.utils import resolve_class

from legged_gait.algo.config import TrainCfg
from legged_gait.envs.spec import NUM_ACTIONS, zero_observations
from legged_gait.utils.cli import CLIError


def run_train_cfg(checkpoint: str | Path) -> TrainCfg:
    """The train config of a checkpoint's run (``train.yaml`` beside it, else the one saved in it:
    `legged_gait.algo.run_files`), or the defaults if there is none."""
    from legged_gait.algo.run_files import run_train_cfg as saved_train_cfg

    cfg, _ = saved_train_cfg(checkpoint)
    return cfg if cfg is not None else TrainCfg()


def build_actor(train_cfg: TrainCfg, device: str | torch.device = "cpu", groups: dict[str, Any] | None = None):
    """A freshly initialised actor of ``train_cfg`` on the observation table ``groups`` (the run's,
    ``tasks.Run.observation_groups``; None: the default table of `legged_gait.envs.spec`)."""
    cfg = train_cfg.to_rsl_rl_dict()
    obs = zero_observations(1, device, groups)
    # rsl-rl prints its "Resolved observation sets" table (the same for every actor of the project): not on stdout,
    # which is the tools' result, nor between a tool's one-line error and its command
    with contextlib.redirect_stdout(io.StringIO()):
        obs_groups = resolve_obs_groups(obs, cfg["obs_groups"], ["actor", "critic"])
    actor_class, actor_cfg = resolve_class(cfg["actor"])
    return actor_class(obs, obs_groups, "actor", NUM_ACTIONS, **actor_cfg).to(device)


def load_actor(
    checkpoint: str | Path,
    device: str | torch.device = "cpu",
    train_cfg: TrainCfg | None = None,
    groups: dict[str, Any] | None = None,
):
    """The trained actor of ``checkpoint`` (eval mode) and the checkpoint's iteration; ``train_cfg`` and ``groups``
    are its run's (``tasks.Run.train_cfg`` / ``observation_groups``; None: the saved train config / the default
    table)."""
    if not Path(checkpoint).is_file():
        raise FileNotFoundError(f"checkpoint: no file at {checkpoint}")
    train_cfg = train_cfg or run_train_cfg(checkpoint)
    actor = build_actor(train_cfg, device, groups)
    state = torch.load(checkpoint, map_location=device, weights_only=False)
    actor.load_state_dict(state["actor_state_dict"])
    actor.eval()
    return actor, int(state.get("iter", 0))


def check_actor_weights(
    ckpt: dict[str, Any], train_cfg: Any, path: str | os.PathLike, flag: str, groups: dict[str, Any] | None = None
) -> None:
    """Raise :class:`CLIError` if the checkpoint's actor weights do not fit the actor of ``train_cfg`` on the
    observation table ``groups`` (None: the default)."""
    actor = build_actor(train_cfg, "cpu", groups)
    try:
        actor.load_state_dict(ckpt["actor_state_dict"])
    except Exception as e:
        lines = [ln.strip() for ln in str(e).strip().splitlines() if ln.strip()]
        detail = " ".join(lines[1:2] or lines[:1])[:160]
        raise CLIError(
            f"{flag}: {os.fspath(path)}: the actor weights do not fit the configured network ({detail})"
        ) from e
