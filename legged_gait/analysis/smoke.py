"""Randomly initialised checkpoints in the training run layout (``model_0.pt`` + ``train.yaml`` + ``env.yaml``).

For pipeline checks and tests of evaluation, play, export and sim2sim without training: the actor is built the
way training builds it (``policy_io.build_actor``), so every consumer loads it with ``policy_io.load_actor``.
"""

from __future__ import annotations

from pathlib import Path

import torch


def write_random_checkpoint(out_dir: str | Path, task: str = "go1_gaits_flat", seed: int = 0) -> Path:
    """Write ``out_dir/model_0.pt`` (actor weights only, ``iter`` 0) with the task's configs; returns its path.

    Idempotent: an existing ``model_0.pt`` in ``out_dir`` is returned as is.
    """
    from legged_gait.algo.policy_io import build_actor
    from legged_gait.algo.run_files import write_run_files
    from legged_gait.tasks import task_configs

    out = Path(out_dir)
    path = out / "model_0.pt"
    if path.is_file():
        return path
    out.mkdir(parents=True, exist_ok=True)
    env_cfg, train_cfg = task_configs(task)
    torch.manual_seed(seed)
    actor = build_actor(train_cfg, "cpu")
    write_run_files(out, env_cfg, train_cfg)
    tmp = path.with_name(path.name + ".tmp")
    torch.save({"actor_state_dict": actor.state_dict(), "iter": 0}, tmp)
    tmp.replace(path)
    return path
