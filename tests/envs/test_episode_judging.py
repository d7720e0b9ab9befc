"""The terrain curriculum judges whole episodes only (issue 29, item 5).

rsl-rl starts a fresh run with random ``episode_length_buf`` values, so the first episode of every world is the tail
of an episode. Judged as a whole one (the run fraction read off ``episode_length_buf``), a world that walked a few
seconds was promoted or demoted on them; now those tails keep their level, and the episodes after them are judged.
"""

from __future__ import annotations

import torch

from legged_gait.tasks import make_env


def _terrain_env():
    # 1 s episodes, every commanded displacement judged (min_command_distance 0) so that the verdicts show
    return make_env(
        "go1_gaits",
        num_envs=8,
        device="cpu",
        overrides=[
            "terrain.num_rows=2",
            "termination.episode_length_s=1.0",
            "terrain_curriculum.min_command_distance=0.0",
            "common_fraction=0.25",
        ],
    )


def test_a_fresh_runs_random_first_episodes_are_not_judged_the_next_ones_are():
    env = _terrain_env()
    n, length = env.num_envs, env.max_episode_length
    tc = env.terrain_curriculum
    tc.counts.zero_()
    m = int(tc.active.sum())  # the adaptive group: the worlds the terrain curriculum judges
    # what rsl-rl's runner does at the start of a fresh run (init_at_random_ep_len): episodes 10 steps from the end
    env.episode_length_buf = torch.full((n,), length - 10, dtype=torch.long)
    assert not bool(env.whole_episode().any())
    zero = torch.zeros(n, env.num_actions)
    with torch.inference_mode():
        for _ in range(10):
            env.step(zero)
    episodes, up, down, unjudged = tc.counts.sum(dim=(0, 1)).tolist()
    assert episodes == m and unjudged == m and up == 0 and down == 0  # before the fix: all judged (0 unjudged)
    assert bool(env.whole_episode().all()) and float(env.run_fraction().max()) == 0.0
    with torch.inference_mode():
        for _ in range(length):
            env.step(zero)
    episodes, up, down, unjudged = tc.counts.sum(dim=(0, 1)).tolist()
    assert episodes >= 2 * m and unjudged == m  # the whole episodes are all judged


def test_run_fraction_counts_the_steps_since_reset():
    env = _terrain_env()
    n, length = env.num_envs, env.max_episode_length
    env.episode_length_buf = torch.full((n,), length // 2, dtype=torch.long)
    with torch.inference_mode():
        for _ in range(5):
            env.step(torch.zeros(n, env.num_actions))
    alive = env.run_fraction() * length
    assert torch.allclose(alive[env.episode_length_buf > 5], torch.tensor(5.0))
