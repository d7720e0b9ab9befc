"""The fair style prior (issue 29, item 2): expert batches with the policy's condition frequencies, so the best style
reward a perfect imitation can get is the same under every condition; the old uniform draw stays available."""

from __future__ import annotations

import dataclasses
import types

import numpy as np
import pytest
import torch

from legged_gait.algo.camp import MotionDataset, condition_key, style_reward, style_reward_ceiling
from legged_gait.algo.config import CAMPCfg, TrainCfg
from legged_gait.algo.runner import GaitRunner
from legged_gait.algo.style_prior import (
    ceiling_summary,
    ceiling_table,
    expert_dataset,
    gait_of_condition,
    policy_condition_probs,
)
from legged_gait.envs.mdp.gait import GaitCfg, GaitClock, condition_probabilities
from legged_gait.gaits import GAIT_NAMES, GAITS
from legged_gait.robots.go1 import CAMP_DATASET
from legged_gait.tasks import task_configs
from legged_gait.utils.config import ConfigError, from_dict
from tests.algo.dummy_env import DummyEnv, small_train_cfg, write_synthetic_camp_dataset

DRAWS = 1_000_000


@pytest.fixture(scope="module")
def default_run():
    """(gait config, CAMP config) of the go1_gaits task's defaults (the grid resolved from the committed dataset)."""
    env_cfg, train_cfg = task_configs("go1_gaits")
    return env_cfg.gait, train_cfg.algorithm.camp


def _sampled_probs(dataset: MotionDataset, draws: int = DRAWS, seed: int = 0) -> np.ndarray:
    """(M,) share of each of ``dataset.conditions`` among ``draws`` expert samples."""
    torch.manual_seed(seed)
    idx = dataset.sample_index(draws)
    return torch.bincount(dataset.condition_index[idx], minlength=len(dataset.conditions)).double().numpy() / draws


def _policy_vector(dataset: MotionDataset, probs: dict) -> np.ndarray:
    return np.array([probs.get(condition_key(c), 0.0) for c in dataset.conditions])


def _assert_within_sampling_error(empirical: np.ndarray, expected: np.ndarray, n: int, sigmas: float = 5.0) -> None:
    std = np.sqrt(expected * (1.0 - expected) / n)
    assert np.all(np.abs(empirical - expected) <= sigmas * std + 1e-12), np.max(np.abs(empirical - expected) / std)


def test_condition_probabilities_are_those_the_gait_clock_draws():
    """P_A of the config = the empirical shares of the stepping common envs of a GaitClock (standing left out; a gait
    listed twice in ``common_gaits`` twice as likely)."""
    for cfg in (GaitCfg(), GaitCfg(common_gaits=["trot", "trot", "pronk"], standing_prob=0.3)):
        probs = condition_probabilities(cfg)
        assert set(probs) == set(cfg.common_gaits) and sum(sum(p.values()) for p in probs.values()) == pytest.approx(1)
        torch.manual_seed(1)
        n = 200_000
        clock = GaitClock(n, cfg)
        everyone = torch.ones(n, dtype=torch.bool)
        clock.resample_where(everyone, everyone)
        stepping = ~clock.is_standing()
        assert abs(stepping.float().mean().item() - (1 - cfg.standing_prob)) < 0.01
        columns = (clock.gait_id[stepping], clock.stance[stepping], clock.freq[stepping])
        counts: dict[tuple, int] = {}
        for gid, stance, freq in zip(*(c.tolist() for c in columns), strict=True):
            key = (GAIT_NAMES[gid], round(stance, 4), round(freq, 4))
            counts[key] = counts.get(key, 0) + 1
        flat = {(g, *pair): p for g, pairs in probs.items() for pair, p in pairs.items()}
        assert set(counts) == set(flat)
        m = int(stepping.sum())
        expected = np.array([flat[k] for k in flat])
        _assert_within_sampling_error(np.array([counts[k] / m for k in flat]), expected, m)
    if cfg.common_gaits.count("trot") == 2:
        assert sum(probs["trot"].values()) == pytest.approx(2 / 3)


def test_default_expert_batches_follow_the_policy_condition_frequencies(default_run):
    """(a) Default config, committed dataset: the expert's condition shares are the policy's P_A (uniform over the
    common gaits, then over the gait's grid conditions) within sampling error; with "clips" they are the clips'."""
    gait_cfg, camp = default_run
    assert camp.expert_weighting == "policy"
    dataset = expert_dataset(camp, gait_cfg)
    probs = policy_condition_probs(gait_cfg, dataset.conditions)
    p_policy = _policy_vector(dataset, probs)
    assert p_policy.sum() == pytest.approx(1.0) and np.all(p_policy > 0)  # every dataset condition is commanded
    for gait in GAIT_NAMES:  # a gait's share is 1/5 whatever its number of clips or conditions
        rows = [m for m, c in enumerate(dataset.conditions) if gait_of_condition(c) == gait]
        assert p_policy[rows].sum() == pytest.approx(1 / len(GAIT_NAMES))
    np.testing.assert_allclose(dataset.condition_probs, p_policy, rtol=1e-9)
    _assert_within_sampling_error(_sampled_probs(dataset), p_policy, DRAWS)
    # the sampled rows are real transitions of the drawn condition
    torch.manual_seed(3)
    idx = dataset.sample_index(4096)
    torch.manual_seed(3)
    batch = dataset.sample(4096)
    torch.testing.assert_close(batch.cond, dataset.transitions.cond[idx])
    torch.testing.assert_close(batch.state, dataset.transitions.state[idx])

    clips = expert_dataset(dataclasses.replace(camp, expert_weighting="clips"), gait_cfg)
    assert clips.weighting == "clips"
    counts = np.bincount(clips.condition_index.numpy(), minlength=len(clips.conditions))
    np.testing.assert_allclose(clips.condition_probs, counts / counts.sum())
    _assert_within_sampling_error(_sampled_probs(clips), counts / counts.sum(), DRAWS)
    assert np.abs(clips.condition_probs - p_policy).max() > 0.005  # the two differ clearly on this dataset


def test_style_reward_ceiling_is_the_same_under_every_condition(default_run):
    """(b) The best r^s of a perfect imitation, from the expert's and the policy's condition shares: 0.75 under
    every condition with the default config (computed and as sampled), 0.19 to 0.89 with "clips"."""
    gait_cfg, camp = default_run
    dataset = expert_dataset(camp, gait_cfg)
    probs = policy_condition_probs(gait_cfg, dataset.conditions)
    p_policy = _policy_vector(dataset, probs)
    np.testing.assert_allclose(style_reward_ceiling(dataset.condition_probs, p_policy), 0.75, atol=1e-9)
    sampled = style_reward_ceiling(_sampled_probs(dataset), p_policy)
    np.testing.assert_allclose(sampled, 0.75, atol=0.01)

    rows = ceiling_table(dataset, probs)
    assert len(rows) == len(dataset.conditions) == 88
    before, after = ceiling_summary(rows, "ceiling_clips"), ceiling_summary(rows, "ceiling")
    assert after["all"][1:] == pytest.approx((0.75, 0.75, 0.75))
    n, low, median, high = before["all"]
    assert n == 88 and (round(low, 2), round(median, 2), round(high, 2)) == (0.19, 0.75, 0.89)
    worst = min(rows, key=lambda r: r["ceiling_clips"])
    assert worst["gait"] == "pronk" and worst["cond"][3:] == (0.375, 2.0)
    clips = expert_dataset(dataclasses.replace(camp, expert_weighting="clips"), gait_cfg)
    varying = style_reward_ceiling(_sampled_probs(clips), p_policy)
    assert varying.max() - varying.min() > 0.5


def test_weighted_expert_sampling_reads_nothing_on_the_host(tmp_path):
    """The weighted draw is batched tensor code: no ``.item()``, no data-dependent shape (benchmark's counter)."""
    from legged_gait.scripts.benchmark import _DeviceSyncCounter

    dataset = MotionDataset(write_synthetic_camp_dataset(tmp_path / "camp.npz", clips=5, frames=6))
    dataset.set_condition_probs(policy_condition_probs(None, dataset.conditions))
    with _DeviceSyncCounter() as counter:
        dataset.sample(256)
    assert counter.count == 0


def test_style_reward_ceiling_formula():
    """D* = (P_E - P_A) / (P_E + P_A), ceiling = r^s(D*): equal shares 0.75, no policy samples 1, no expert 0."""
    pe, pa = np.array([0.1, 0.2, 0.0, 0.3, 0.0]), np.array([0.1, 0.0, 0.2, 0.1, 0.0])
    d = np.array([0.0, 1.0, -1.0, 0.5])
    expected = style_reward(torch.as_tensor(d)).numpy()
    np.testing.assert_allclose(style_reward_ceiling(pe, pa), [*expected, 0.0])


def test_policy_weighting_of_a_partial_config_and_missing_conditions(tmp_path):
    """Dataset conditions the policy never samples get 0; policy conditions without clips: a warning, no samples."""
    path = write_synthetic_camp_dataset(tmp_path / "camp.npz", clips=5, frames=6)
    grid = {"walk": [(0.75, 2.0)], "trot": [(0.5, 4.0)], "pace": [(0.5, 2.0)], "pronk": [(0.5, 4.0)]}
    grid["bound"] = [(0.5, 2.0), (0.25, 3.0)]  # (0.25, 3.0) has no clip
    dataset = MotionDataset(path)
    gait_cfg = GaitCfg(common_gaits=["trot", "pace", "pace"], condition_grid=grid)
    dataset.set_condition_probs(policy_condition_probs(gait_cfg, dataset.conditions))
    shares = {gait_of_condition(c): p for c, p in zip(dataset.conditions, dataset.condition_probs, strict=True)}
    assert shares == pytest.approx({"walk": 0, "trot": 1 / 3, "pace": 2 / 3, "pronk": 0, "bound": 0})
    sampled = {gait_of_condition(c) for c in dataset.sample(2000).cond.numpy()}
    assert sampled == {"trot", "pace"}

    gait_cfg = GaitCfg(common_gaits=["trot", "bound"], condition_grid=grid)
    with pytest.warns(UserWarning, match=r"1 of the policy's conditions g\^p \(25\.0% of its samples\)"):
        dataset.set_condition_probs(policy_condition_probs(gait_cfg, dataset.conditions))
    shares = {gait_of_condition(c): p for c, p in zip(dataset.conditions, dataset.condition_probs, strict=True)}
    assert shares == pytest.approx({"walk": 0, "trot": 2 / 3, "pace": 0, "pronk": 0, "bound": 1 / 3})
    with pytest.raises(ValueError, match="none of the 1 conditions"):
        dataset.set_condition_probs({condition_key([*GAITS["bound"], 0.25, 3.0]): 1.0})
    dataset.set_condition_probs(None)  # back to uniform
    assert dataset.weighting == "clips" and np.allclose(dataset.condition_probs, 1 / 5)
    # no gait config (an env without one): the dataset's own grid, every gait with clips equally likely
    fallback = policy_condition_probs(None, dataset.conditions)
    assert sorted(fallback.values()) == pytest.approx([0.2] * 5)
    # continuous (phi_stance, f): the gait shares of common_gaits, spread over the gait's dataset conditions
    uniform = policy_condition_probs(GaitCfg(condition_sampling="uniform", common_gaits=["walk"]), dataset.conditions)
    assert uniform == {condition_key([*GAITS["walk"], 0.75, 2.0]): 1.0}  # the dataset's one walking condition


class _GaitEnv(DummyEnv):
    """The dummy env with an env config that has a gait section (as `GaitEnv.cfg`)."""

    def __init__(self, gait: GaitCfg, **kwargs) -> None:
        super().__init__(**kwargs)
        self.cfg = types.SimpleNamespace(gait=gait)


def test_the_runner_gives_camp_ppo_the_env_gait_config(tmp_path):
    path = write_synthetic_camp_dataset(tmp_path / "camp.npz", clips=5, frames=40)
    grid = {"walk": [(0.75, 2.0)], "trot": [(0.5, 4.0)], "pace": [(0.5, 2.0)], "pronk": [(0.5, 4.0)]}
    grid["bound"] = [(0.5, 2.0)]
    env = _GaitEnv(GaitCfg(common_gaits=["pronk", "trot", "trot", "trot"], condition_grid=grid), num_envs=8)
    cfg = small_train_cfg(path)
    runner = GaitRunner(env, cfg)
    data = runner.alg.motion_data
    assert data.weighting == "policy" and "gait_cfg" not in runner.cfg["algorithm"]
    shares = {gait_of_condition(c): p for c, p in zip(data.conditions, data.condition_probs, strict=True)}
    assert shares == pytest.approx({"walk": 0, "trot": 0.75, "pace": 0, "pronk": 0.25, "bound": 0})
    cfg["algorithm"]["camp_cfg"]["expert_weighting"] = "clips"
    clips = GaitRunner(_GaitEnv(GaitCfg(condition_grid=grid), num_envs=8), cfg).alg.motion_data
    assert clips.weighting == "clips" and np.allclose(clips.condition_probs, 1 / 5)


def test_expert_weighting_config_field():
    assert CAMPCfg().expert_weighting == "policy" and not CAMPCfg().grad_penalty_condition
    with pytest.raises(ConfigError, match=r"^algorithm\.camp\.expert_weighting: 'uniform' .*\['policy', 'clips'\]"):
        from_dict(TrainCfg, {"algorithm": {"camp": {"expert_weighting": "uniform"}}})
    old = from_dict(TrainCfg, {"algorithm": {"camp": {"batch_size": 256}}})  # a train.yaml from before the field
    assert old.algorithm.camp.expert_weighting == "policy" and not old.algorithm.camp.grad_penalty_condition


@pytest.mark.parametrize("run", ["go1_gaits", "go1_trot_cpu"])
def test_shipped_discriminators_load_and_train_with_the_new_penalty(run):
    """Old checkpoints: their train.yaml lacks the new fields (defaults), their discriminator loads strictly (no
    parameter changed shape) and takes a step with the condition in the penalty (``grad_penalty_condition``)."""
    from legged_gait.algo.camp import ConditionalDiscriminator, DiscriminatorTrainer
    from legged_gait.robots.go1 import REPO_ROOT
    from legged_gait.utils.config import load_yaml

    folder = REPO_ROOT / "resources" / "policies" / run
    camp = load_yaml(TrainCfg, folder / "train.yaml").algorithm.camp
    assert camp.expert_weighting == "policy"
    state = torch.load(folder / "model.pt", map_location="cpu", weights_only=False)["camp_state_dict"]
    disc = ConditionalDiscriminator(30, 5, camp.hidden_dims, camp.activation, camp.state_normalization)
    trainer = DiscriminatorTrainer(disc, grad_penalty_coef=camp.grad_penalty_coef, grad_penalty_condition=True)
    trainer.load_state_dict(state)
    dataset = MotionDataset(CAMP_DATASET, expected_fps=50.0)
    torch.manual_seed(0)
    loss = trainer.step(dataset.sample(64), dataset.sample(64))
    assert torch.isfinite(loss.total) and loss.grad_penalty > 0
