"""CAMP states of a trained policy run under the conditions and commands of a dataset's clips.

One world per clip (``legged_gait.analysis.rollout``: evaluation env, randomization off, common group, the
clip's gait, f, phi_stance, trunk height h_b^cmd and its held velocity command; flat ground), driven by the
policy's deterministic actions. After ``lead_in_s`` the ``camp_state`` observation of every world is recorded for
as many frames as the clip has: the policy's transitions of that condition at that command, i.e. its "in-range"
transitions (commands inside the range of the condition's clips) matched clip by clip. A world that terminates
(fall, trunk contact) before the end is marked invalid.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from legged_gait.gaits import ENV_GAIT_NAMES
from legged_gait.motion.dataset import FPS
from legged_gait.utils.math import vec3


def policy_clips(
    checkpoint: str | Path,
    data: dict[str, np.ndarray],
    clips: np.ndarray | None = None,
    lead_in_s: float = 1.0,
    seed: int = 0,
    device: str = "cpu",
) -> tuple[np.ndarray, np.ndarray]:
    """(states (C, F, 30) float32, valid (C,) bool) of ``checkpoint``'s actor under each clip of ``data`` (all
    clips, or the indices ``clips``; C = their number, F = the dataset's frames)."""
    from legged_gait.algo.policy_io import load_actor
    from legged_gait.analysis.rollout import BatchedPolicy, WorldSpec, eval_env
    from legged_gait.envs.terrain.generator import make_test_terrain

    idx = np.arange(len(data["gait_names"])) if clips is None else np.asarray(clips)
    frames = data["states"].shape[1]
    specs = []
    for c in idx:
        params = data["gait_params"][c]
        command = data["command"][c] if "command" in data else (data["speed"][c], 0.0, 0.0)
        height = float(data["base_height"][c]) if "base_height" in data else 0.3
        specs.append(
            WorldSpec(
                actor=0,
                gait=ENV_GAIT_NAMES[str(data["gait_names"][c])],
                freq=float(params[4]),
                stance=float(params[3]),
                height=height,
                command=vec3(command),
            )
        )
    lead = int(round(lead_in_s * FPS))
    duration = (lead + frames) / FPS
    actor, _ = load_actor(checkpoint, device)
    env, specs = eval_env(checkpoint, specs, make_test_terrain("flat"), duration, seed, device)
    policy = BatchedPolicy([actor], torch.zeros(env.num_envs, dtype=torch.long, device=env.device))
    alive = torch.ones(env.num_envs, dtype=torch.bool, device=env.device)
    out = torch.zeros(env.num_envs, frames, data["states"].shape[2])
    obs = env.get_observations()
    for step in range(lead + frames - 1):
        if step >= lead:
            out[:, step - lead] = obs["camp_state"].cpu()
        obs, _, dones, _ = env.step(policy(obs))
        alive &= ~dones
    out[:, frames - 1] = obs["camp_state"].cpu()
    n = len(idx)
    return out[:n].numpy().astype(np.float32), alive[:n].cpu().numpy()
