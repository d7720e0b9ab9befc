"""The env's checkpoint state after the terrain curriculum and the episode logger took theirs (issue 33, item 2):
each owner saves its own part, and a state in the layout of older checkpoints (spawn points, commanded displacement
and the lin-error sum under ``episode``) still loads into the same places."""

from __future__ import annotations

import torch

from legged_gait.tasks import make_env


def _stepped(seed: int = 0, n: int = 4):
    env = make_env("go1_gaits_flat", num_envs=n, device="cpu", overrides=[f"seed={seed}"])
    for _ in range(3):
        env.step(torch.zeros(n, 12))
    return env


def test_each_owner_saves_its_part():
    env = _stepped()
    state = env.state_dict()
    assert {"spawn_xy", "cmd_disp_w", "levels", "types", "agile", "active"} <= set(state["terrain_curriculum"])
    assert set(state["episode"]) == {"commands", "env_origins", "episode_length_buf", "_steps_alive"}
    assert set(state["episode_log"]) == {"lin_err_sum", "contact_sum"}
    b = make_env("go1_gaits_flat", num_envs=4, device="cpu", overrides=["seed=7"])
    b.load_state_dict(state)
    for name in ("spawn_xy", "cmd_disp_w"):
        torch.testing.assert_close(getattr(b.terrain_episodes, name), getattr(env.terrain_episodes, name))
    for name in ("lin_err_sum", "contact_sum"):
        torch.testing.assert_close(getattr(b.episode_log, name), getattr(env.episode_log, name))


def test_an_older_checkpoints_env_state_loads():
    a = _stepped()
    a.terrain_episodes.cmd_disp_w[:] = torch.tensor([1.0, -2.0])
    a.episode_log.lin_err_sum[:] = 0.25
    new = a.state_dict()
    tc = {k: v for k, v in new["terrain_curriculum"].items() if k not in ("spawn_xy", "cmd_disp_w")}
    old = {  # the layout written before 2026-12-19
        "terrain_curriculum": tc,
        "command_sampler": new["command_sampler"],
        "gait": new["gait"],
        "episode": {
            **new["episode"],
            "spawn_xy": new["terrain_curriculum"]["spawn_xy"],
            "_cmd_disp_w": new["terrain_curriculum"]["cmd_disp_w"],
            "_lin_err_sum": new["episode_log"]["lin_err_sum"],
        },
        "common_step_counter": new["common_step_counter"],
    }
    b = make_env("go1_gaits_flat", num_envs=4, device="cpu", overrides=["seed=7"])
    b.load_state_dict(old)
    torch.testing.assert_close(b.terrain_episodes.spawn_xy, a.terrain_episodes.spawn_xy)
    torch.testing.assert_close(b.terrain_episodes.cmd_disp_w, torch.tensor([[1.0, -2.0]] * 4))
    torch.testing.assert_close(b.episode_log.lin_err_sum, torch.full((4,), 0.25))
    for name in ("commands", "env_origins", "episode_length_buf"):
        torch.testing.assert_close(getattr(b, name), getattr(a, name))
    # still older: no episode state at all (and no common step counter) loads too; the episodes run on
    b2 = make_env("go1_gaits_flat", num_envs=4, device="cpu")
    b2.load_state_dict({k: old[k] for k in ("terrain_curriculum", "command_sampler", "gait")})
    b2.step(torch.zeros(4, 12))
