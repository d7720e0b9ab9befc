"""CAMP parts: style reward, discriminator loss and input-gradient penalty, dataset, replay buffer, trainer."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import torch
import torch.nn as nn
from torch.utils._python_dispatch import TorchDispatchMode

from legged_gait.algo.camp import (
    ConditionalDiscriminator,
    DiscriminatorTrainer,
    MotionDataset,
    ReplayBuffer,
    Transitions,
    discriminator_loss,
    style_reward,
)
from tests.algo.dummy_env import write_synthetic_camp_dataset


def random_transitions(n: int, seed: int, dtype: torch.dtype = torch.float32) -> Transitions:
    g = torch.Generator().manual_seed(seed)
    return Transitions(
        torch.randn(n, 30, generator=g, dtype=dtype),
        torch.randn(n, 30, generator=g, dtype=dtype),
        torch.rand(n, 5, generator=g, dtype=dtype),
    )


def test_style_reward_formula():
    d = torch.tensor([1.0, -1.0, 3.0, 0.0, 2.0, -5.0])
    torch.testing.assert_close(style_reward(d), torch.tensor([1.0, 0.0, 0.0, 0.75, 0.75, 0.0]))


def test_discriminator_shapes_match_the_paper_table():
    disc = ConditionalDiscriminator()
    linears = [(m.in_features, m.out_features) for m in disc.modules() if isinstance(m, nn.Linear)]
    assert linears == [(30 + 30 + 5, 1024), (1024, 512), (512, 1)]
    assert all(isinstance(m, nn.ReLU) for m in list(disc.net)[1:-1:2])
    assert disc.head is disc.net[-1]
    t = random_transitions(7, 0)
    assert disc(*t).shape == (7,)


def test_lsgan_loss_of_a_constant_discriminator():
    disc = ConditionalDiscriminator(hidden_dims=(16,), state_normalization=False)
    nn.init.zeros_(disc.head.weight)
    nn.init.constant_(disc.head.bias, 0.5)
    loss = discriminator_loss(disc, random_transitions(32, 1), random_transitions(32, 2), grad_penalty_coef=10.0)
    torch.testing.assert_close(loss.lsgan, torch.tensor((0.5 - 1.0) ** 2 + (0.5 + 1.0) ** 2))
    assert loss.grad_penalty == 0.0  # D is flat
    assert loss.accuracy == 0.5  # expert all > 0, policy none < 0
    assert loss.expert_accuracy == 1.0 and loss.policy_accuracy == 0.0
    torch.testing.assert_close(loss.total, loss.lsgan)


def _finite_difference_gradient(f, x: torch.Tensor, h: float = 1e-6) -> torch.Tensor:
    """(B, K) central finite differences of the (B,) scores ``f(x)`` w.r.t. each column of ``x``."""
    grad = torch.zeros_like(x)
    for j in range(x.shape[1]):
        e = torch.zeros_like(x)
        e[:, j] = h
        with torch.no_grad():
            grad[:, j] = (f(x + e) - f(x - e)) / (2 * h)
    return grad


@pytest.mark.parametrize("penalize_condition", [True, False])
def test_gradient_penalty_is_half_alpha_squared_input_gradient(penalize_condition):
    """Default: the gradient w.r.t. the normalized states only; ``penalize_condition=True``: states and g^p."""
    torch.manual_seed(0)
    disc = ConditionalDiscriminator(hidden_dims=(32, 16), activation="elu", state_normalization=True).double()
    disc.update_normalization(torch.randn(100, 30, dtype=torch.float64) * 2.0 + 1.0)
    expert = random_transitions(6, 3, torch.float64)
    alpha = 10.0
    loss = discriminator_loss(
        disc, expert, random_transitions(6, 4, torch.float64), alpha, penalize_condition=penalize_condition
    )

    x = disc.normalized_states(expert.state, expert.next_state).detach()
    grad_states = _finite_difference_gradient(lambda v: disc.score_normalized(v, expert.cond), x)
    grad_cond = _finite_difference_gradient(lambda c: disc.score_normalized(x, c), expert.cond)
    assert grad_cond.abs().sum() > 0  # D depends on g^p
    squared = grad_states.square().sum(-1) + (grad_cond.square().sum(-1) if penalize_condition else 0.0)
    torch.testing.assert_close(loss.grad_penalty, 0.5 * alpha * squared.mean(), rtol=1e-6, atol=1e-9)


def test_gradient_penalty_depends_on_the_condition():
    """A D whose score depends on g^p only: with the condition in the penalty, the penalty is its squared g^p
    gradient; left out (the default), 0."""
    torch.manual_seed(0)
    disc = ConditionalDiscriminator(hidden_dims=(16,), activation="elu", state_normalization=False).double()
    first = disc.net[0]
    with torch.no_grad():
        first.weight[:, :60] = 0.0  # the state columns: D(s_t, s_{t+1} | g^p) = D(g^p)
    expert, policy = random_transitions(8, 5, torch.float64), random_transitions(8, 6, torch.float64)
    cond = expert.cond.clone().requires_grad_(True)
    (grad,) = torch.autograd.grad(disc.score_normalized(torch.zeros(8, 60, dtype=torch.float64), cond).sum(), cond)
    expected = 0.5 * 10.0 * grad.square().sum(-1).mean()
    loss = discriminator_loss(disc, expert, policy, 10.0, penalize_condition=True)
    assert loss.grad_penalty > 1e-6
    torch.testing.assert_close(loss.grad_penalty, expected)
    (w_grad,) = torch.autograd.grad(loss.grad_penalty, first.weight)  # the penalty pulls on the condition weights
    assert w_grad[:, 60:].abs().sum() > 0
    assert discriminator_loss(disc, expert, policy, 10.0).grad_penalty == 0.0  # default: states only
    # the trainer's switch (algorithm.camp.grad_penalty_condition) reaches the loss
    for on in (False, True):
        trainer = DiscriminatorTrainer(copy.deepcopy(disc), grad_penalty_coef=10.0, grad_penalty_condition=on)
        penalty = trainer.step(expert, policy).grad_penalty
        assert penalty > 1e-6 if on else penalty == 0.0


def test_motion_dataset_builds_consecutive_in_clip_transitions(tmp_path):
    path = write_synthetic_camp_dataset(tmp_path / "camp.npz", clips=3, frames=10)
    data = np.load(path)
    ds = MotionDataset(path, expected_fps=50.0)
    assert len(ds) == 3 * 9 and ds.state_dim == 30 and ds.cond_dim == 5
    states = torch.as_tensor(data["states"])
    torch.testing.assert_close(ds.transitions.state[9:18], states[1, :-1])
    torch.testing.assert_close(ds.transitions.next_state[9:18], states[1, 1:])
    torch.testing.assert_close(ds.transitions.cond[9:18], torch.as_tensor(data["gait_params"])[1].expand(9, 5))
    batch = ds.sample(64)
    assert batch.state.shape == (64, 30) and batch.next_state.shape == (64, 30) and batch.cond.shape == (64, 5)
    assert batch.state.device == torch.device("cpu")


def test_motion_dataset_rejects_bad_files(tmp_path):
    path = write_synthetic_camp_dataset(tmp_path / "camp.npz", clips=2, frames=5)
    with pytest.raises(ValueError, match="fps"):
        MotionDataset(path, expected_fps=100.0)
    with pytest.raises(FileNotFoundError):
        MotionDataset(tmp_path / "missing.npz")
    np.savez(tmp_path / "bad.npz", states=np.zeros((2, 5, 30)))
    with pytest.raises(ValueError, match="gait_params"):
        MotionDataset(tmp_path / "bad.npz")
    np.savez(tmp_path / "bad2.npz", states=np.zeros((2, 30)), gait_params=np.zeros((2, 5)))
    with pytest.raises(ValueError, match="states must be"):
        MotionDataset(tmp_path / "bad2.npz")
    states = np.zeros((2, 5, 30), dtype=np.float32)
    states[1, 2:] = np.nan  # padded clip: transitions touching NaN frames are dropped
    np.savez(tmp_path / "nan.npz", states=states, gait_params=np.zeros((2, 5)))
    assert len(MotionDataset(tmp_path / "nan.npz")) == 4 + 1


def test_motion_dataset_paper_subset_keeps_exactly_the_table_clips():
    from legged_gait.gaits import CAMP_GAITS
    from legged_gait.motion.dataset import CAMP_FREQS, load_camp_dataset
    from legged_gait.robots.go1 import CAMP_DATASET

    full = MotionDataset(CAMP_DATASET, expected_fps=50.0)
    paper = MotionDataset(CAMP_DATASET, expected_fps=50.0, subset="paper")
    data = load_camp_dataset(CAMP_DATASET)
    frames = data["states"].shape[1]
    # all ten table clips (since dataset 7: pronking at 2 Hz by the per-clip offset search, docs/motion/fidelity.md)
    assert paper.num_clips == len(CAMP_GAITS) * len(CAMP_FREQS) == 10
    assert len(paper) == 10 * (frames - 1) and full.num_clips > paper.num_clips
    table = {(*np.round(v, 6), round(f, 6)) for v in CAMP_GAITS.values() for f in CAMP_FREQS}
    conds = {tuple(np.round(c, 6)) for c in paper.transitions.cond.numpy()}
    assert conds == table
    keep = np.flatnonzero(data["paper"])
    torch.testing.assert_close(paper.transitions.state[: frames - 1], torch.as_tensor(data["states"][keep[0], :-1]))
    with pytest.raises(ValueError, match="subset 'some'"):
        MotionDataset(CAMP_DATASET, subset="some")


def test_motion_dataset_paper_subset_of_a_file_without_flags(tmp_path):
    """Older files (no ``paper`` array): the table clips are found by gait name, parameters and speed."""
    path = write_synthetic_camp_dataset(tmp_path / "camp.npz", clips=3, frames=10)
    with pytest.raises(ValueError, match="subset 'paper' selects no clip"):
        MotionDataset(path, subset="paper")
    data = dict(np.load(path))
    data["gait_names"] = np.array(["trotting", "trotting", "gallop"])
    data["gait_params"] = np.array([[0.5, 0.5, 0.0, 0.5, 2.0], [0.5, 0.5, 0.0, 0.5, 3.0], [0.5, 0.5, 0, 0.5, 2.0]])
    data["speed"] = np.array([0.5, 0.5, 0.5])
    np.savez(tmp_path / "old.npz", **data)
    ds = MotionDataset(tmp_path / "old.npz", subset="paper")
    assert ds.num_clips == 1
    torch.testing.assert_close(ds.transitions.state, torch.as_tensor(data["states"][0, :-1]))


def test_camp_cfg_dataset_subset_is_validated():
    from legged_gait.algo.config import AlgorithmCfg, CAMPCfg
    from legged_gait.utils.config import ConfigError, from_dict

    assert CAMPCfg().dataset_subset == "all"
    assert from_dict(CAMPCfg, {"dataset_subset": "paper"}).dataset_subset == "paper"
    with pytest.raises(ConfigError, match="dataset_subset"):
        from_dict(AlgorithmCfg, {"camp": {"dataset_subset": "table"}})
    assert AlgorithmCfg().to_rsl_rl_dict()["camp_cfg"]["dataset_subset"] == "all"


def test_replay_buffer_is_a_ring():
    buf = ReplayBuffer(capacity=5, state_dim=30, cond_dim=5)
    with pytest.raises(RuntimeError, match="empty"):
        buf.sample(1)

    def rows(values: list[float]) -> Transitions:
        v = torch.tensor(values, dtype=torch.float32).unsqueeze(-1)
        return Transitions(v.expand(-1, 30), -v.expand(-1, 30), v.expand(-1, 5))

    buf.insert(rows([1, 2, 3]))
    assert len(buf) == 3
    assert set(buf.sample(200).state[:, 0].tolist()) == {1.0, 2.0, 3.0}
    buf.insert(rows([4, 5, 6, 7]))
    assert len(buf) == 5
    assert buf.latest(5).state[:, 0].tolist() == [3.0, 4.0, 5.0, 6.0, 7.0]
    torch.testing.assert_close(buf.latest(5).next_state, -buf.latest(5).state)
    buf.insert(rows([10, 11, 12, 13, 14, 15, 16]))  # larger than the capacity: the newest 5 stay
    assert buf.latest(5).state[:, 0].tolist() == [12.0, 13.0, 14.0, 15.0, 16.0]


def test_replay_buffer_masked_insert_keeps_valid_rows_in_order_without_host_sync():
    """The valid rows go contiguously to the cursor (wrapping), the others nowhere; the cursor and the fill level
    stay on the device: no host read, no boolean indexing (data-dependent shapes) in insert or sample."""
    buf = ReplayBuffer(capacity=6, state_dim=30, cond_dim=5)

    def rows(values: list[float]) -> Transitions:
        v = torch.tensor(values, dtype=torch.float32).unsqueeze(-1)
        return Transitions(v.expand(-1, 30), -v.expand(-1, 30), v.expand(-1, 5))

    with HostSyncSpy() as spy:
        buf.insert(rows([1, 2, 3, 4]), valid=torch.tensor([True, False, True, False]))
        buf.insert(rows([5, 6, 7, 8, 9]), valid=torch.tensor([True, True, False, True, True]))
        buf.insert(rows([10, 11]), valid=torch.tensor([False, False]))  # nothing kept
        sample = buf.sample(300, check=False)
    assert not spy.seen, spy.seen
    assert int(buf.size) == 6  # 2 + 4 kept rows
    assert buf.latest(6).state[:, 0].tolist() == [1.0, 3.0, 5.0, 6.0, 8.0, 9.0]
    assert set(sample.state[:, 0].tolist()) == {1.0, 3.0, 5.0, 6.0, 8.0, 9.0}
    buf.insert(rows([20, 21, 22]), valid=torch.tensor([True, False, True]))  # wraps: overwrites the oldest two
    assert buf.latest(6).state[:, 0].tolist() == [5.0, 6.0, 8.0, 9.0, 20.0, 22.0]
    many = torch.arange(30.0).tolist()
    buf.insert(rows(many), valid=torch.arange(30) % 2 == 1)  # 15 kept rows > capacity: the newest 6 stay
    assert buf.latest(6).state[:, 0].tolist() == [19.0, 21.0, 23.0, 25.0, 27.0, 29.0]
    torch.testing.assert_close(buf.latest(6).next_state, -buf.latest(6).state)


class HostSyncSpy(TorchDispatchMode):
    """Records the ops that read a tensor on the host or make data-dependent shapes (host syncs on a GPU)."""

    SYNCING = ("_local_scalar_dense", "is_nonzero", "item", "nonzero", "masked_select", "unique", "_unique2")

    def __init__(self):
        super().__init__()
        self.seen: list[str] = []

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        name = func._schema.name.split("::")[-1]
        bool_index = name in ("index", "index_put", "index_put_") and any(
            isinstance(i, torch.Tensor) and i.dtype == torch.bool for i in (args[1] if len(args) > 1 else [])
        )
        if name in self.SYNCING or bool_index:
            self.seen.append(name)
        return func(*args, **(kwargs or {}))


def test_trainer_step_updates_discriminator_and_fits_normalizer_on_expert_and_policy():
    torch.manual_seed(0)
    disc = ConditionalDiscriminator(hidden_dims=(64, 32))
    trainer = DiscriminatorTrainer(disc, learning_rate=1e-3)
    params = {id(p) for group in trainer.optimizer.param_groups for p in group["params"]}
    assert params == {id(p) for p in disc.parameters()}
    assert [g["weight_decay"] for g in trainer.optimizer.param_groups] == [1e-3, 1e-1]
    expert, policy = random_transitions(64, 5), random_transitions(64, 6)
    expert = Transitions(expert.state + 3.0, expert.next_state + 3.0, expert.cond)
    before = [p.detach().clone() for p in disc.parameters()]
    out = trainer.step(expert, policy)
    assert all(not torch.equal(b, p) for b, p in zip(before, disc.parameters()))
    assert int(disc.state_normalizer.count) == 128
    torch.testing.assert_close(disc.state_normalizer.mean, torch.cat([expert.state, policy.state]).mean(0))
    assert not out.total.requires_grad
    losses = [trainer.step(expert, policy).total.item() for _ in range(30)]
    assert losses[-1] < out.total.item()
