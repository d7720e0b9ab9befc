"""Multi-process CAMPPPO on the CPU (gloo, 2 ranks): gradient averaging, normalizer sync, rank-0 logging, resume.

Every rank has its own DummyEnv seed (its own data) and its own torch seed (its own initial weights, which
``broadcast_parameters`` replaces by rank 0's). The exactness test uses one epoch and one mini-batch: the distributed
update must equal one optimizer step, from rank 0's initial weights, with the mean of the gradients that the
unchanged single-process code computes on each rank's batch (recorded by a step pre-hook on the optimizers of a
single-process CAMPPPO replaying that rank's rollout, replay buffer and RNG state).
"""

from __future__ import annotations

import os
import socket
from pathlib import Path

import pytest
import torch
import torch.nn as nn

from legged_gait.algo.camp_ppo import CAMPPPO
from legged_gait.algo.runner import GaitRunner
from legged_gait.scripts import train
from tests.algo.dummy_env import DummyEnv, small_train_cfg, write_synthetic_camp_dataset

WORLD = 2
NUM_ENVS = 16
# one gradient step per update; fixed learning rate (the adaptive rule's decision at KL ~ 0 is float noise)
EXACT = {"num_learning_epochs": 1, "num_mini_batches": 1, "schedule": "fixed"}
TORCHRUN_VARS = ("WORLD_SIZE", "RANK", "LOCAL_RANK", "MASTER_ADDR", "MASTER_PORT")


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return write_synthetic_camp_dataset(tmp_path_factory.mktemp("camp") / "camp_dataset.npz")


@pytest.fixture
def one_thread():
    """The workers' thread count: the same float summation order, so the reference gradients match bitwise (Adam's
    first step, lr * g / (|g| + eps) with g including the weight decay, turns last-bit differences at g ~ 0 into
    differences of order lr)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


# ---------------------------------------------------------------------------------------------- helpers
def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _spawn(fn, *args) -> None:
    """Run ``fn(rank, port, *args)`` in WORLD processes (torchrun's variables are set by each worker)."""
    torch.multiprocessing.spawn(fn, args=(_free_port(), *args), nprocs=WORLD, join=True)


def _init_rank(rank: int, port: int) -> None:
    os.environ.update(
        MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port), WORLD_SIZE=str(WORLD), RANK=str(rank), LOCAL_RANK=str(rank)
    )
    torch.set_num_threads(1)


def _states(alg: CAMPPPO) -> dict[str, dict[str, torch.Tensor]]:
    models = {"actor": alg.actor, "critic": alg.critic, "disc": alg.discriminator}
    return {name: {k: v.detach().clone() for k, v in m.state_dict().items()} for name, m in models.items()}


def _load_states(alg: CAMPPPO, states: dict) -> None:
    alg.actor.load_state_dict(states["actor"])
    alg.critic.load_state_dict(states["critic"])
    alg.discriminator.load_state_dict(states["disc"])


def _rollout(runner: GaitRunner) -> None:
    """One rollout as OnPolicyRunner.learn collects it."""
    alg, env = runner.alg, runner.env
    obs = env.get_observations()
    with torch.inference_mode():
        for _ in range(runner.cfg["num_steps_per_env"]):
            obs, rewards, dones, extras = env.step(alg.act(obs))
            alg.process_env_step(obs, rewards, dones, extras)
        alg.compute_returns(obs)


def _single_process_alg(dataset, **algorithm) -> CAMPPPO:
    assert int(os.environ.get("WORLD_SIZE", "1")) == 1 and not torch.distributed.is_initialized()
    return GaitRunner(DummyEnv(num_envs=NUM_ENVS, seed=0), small_train_cfg(dataset, **algorithm)).alg


def _params(opt: torch.optim.Optimizer) -> list[torch.Tensor]:
    return [p for group in opt.param_groups for p in group["params"]]


def _record_grads(opt: torch.optim.Optimizer, into: list) -> None:
    opt.register_step_pre_hook(
        lambda o, *_: into.append([None if p.grad is None else p.grad.clone() for p in _params(o)])
    )


def _mean_grads(per_rank: list[list[torch.Tensor | None]]) -> list[torch.Tensor | None]:
    out = []
    for grads in zip(*per_rank):
        present = [g for g in grads if g is not None]
        out.append(None if not present else sum(present) / len(grads))  # a missing gradient counts as zero
    return out


def _assert_states_equal(a: dict, b: dict) -> None:
    for name in a:
        assert a[name].keys() == b[name].keys()
        for key, value in a[name].items():
            assert torch.equal(value, b[name][key]), f"{name}.{key} differs between ranks"


def _named(name: str, key: str):
    """assert_close message: the tensor's name in front of the default mismatch report."""
    return lambda report: f"{name}.{key}: {report}"


def _pooled(norms: list[dict[str, torch.Tensor]]) -> dict[str, torch.Tensor]:
    """Count, mean and (population) variance of the union of batches whose moments the normalizers hold."""
    n = [s["count"].double() for s in norms]
    total = sum(n)
    mean = sum(ni * s["_mean"].double() for ni, s in zip(n, norms)) / total
    var = sum(ni * (s["_var"].double() + (s["_mean"].double() - mean).square()) for ni, s in zip(n, norms)) / total
    return {"count": total, "_mean": mean, "_var": var}


# ---------------------------------------------------------------------------------------------- workers
def _update_worker(rank: int, port: int, dataset: Path, out: Path) -> None:
    _init_rank(rank, port)
    torch.manual_seed(100 + rank)  # different initial weights on each rank
    runner = GaitRunner(DummyEnv(num_envs=NUM_ENVS, seed=rank), small_train_cfg(dataset, **EXACT))
    alg = runner.alg
    assert runner.is_distributed and alg.is_multi_gpu and torch.distributed.get_backend() == "gloo"
    before = _states(alg)
    alg.train_mode()
    alg.broadcast_parameters()
    init = _states(alg)
    _rollout(runner)
    pre = {"before": before, "init": init, "storage": alg.storage, "replay": alg.replay, "rng": torch.get_rng_state()}
    torch.save(pre, out / f"pre{rank}.pt")
    losses = alg.update()
    post = {"final": _states(alg), "lr": alg.learning_rate, "losses": losses}

    # adaptive KL rule on the rank-averaged KL: alone, rank 0 (KL 0.004 < desired_kl / 2) would raise the rate;
    # the mean (0.004 + 0.06) / 2 = 0.032 > 2 * desired_kl lowers it on both ranks
    alg.schedule, lr = "adaptive", alg.learning_rate
    kl = 0.004 if rank == 0 else 0.06
    old = (torch.zeros(4, 12), torch.ones(4, 12))
    new = (torch.zeros(4, 12), torch.ones(4, 12))
    new[0][:, 0] = (2.0 * kl) ** 0.5  # KL(N(0, 1) || N(d, 1)) = d^2 / 2
    alg._adapt_learning_rate(old, new, None)
    post["kl_lr"] = (lr, alg.learning_rate, alg.optimizer.param_groups[0]["lr"], alg.desired_kl)
    torch.save(post, out / f"post{rank}.pt")
    torch.distributed.destroy_process_group()


def _learn_worker(rank: int, port: int, dataset: Path, out: Path) -> None:
    """GaitRunner.learn (adaptive KL, several mini-batches), then every rank resumes from rank 0's checkpoint."""
    _init_rank(rank, port)
    torch.manual_seed(200 + rank)
    cfg = small_train_cfg(dataset, num_learning_epochs=2, num_mini_batches=2)
    log_dir = str(out / "run") if rank == 0 else None
    runner = GaitRunner(DummyEnv(num_envs=NUM_ENVS, seed=10 + rank), cfg, log_dir=log_dir)
    runner.learn(2)
    record = {
        "learned": _states(runner.alg),
        "lr": runner.alg.learning_rate,
        "camp_state": runner.alg.storage.observations["camp_state"].clone(),
        "writer": runner.logger.writer is not None,
    }
    torch.distributed.barrier()  # rank 0 has written its last checkpoint

    torch.manual_seed(300 + rank)
    resume_dir = str(out / "resumed") if rank == 0 else None
    resumed = GaitRunner(DummyEnv(num_envs=NUM_ENVS, seed=20 + rank), cfg, log_dir=resume_dir)
    resumed.load(str(out / "run" / "model_1.pt"))
    record["loaded"] = _states(resumed.alg)
    record["start_it"] = resumed.current_learning_iteration
    resumed.learn(1)
    record["resumed"] = _states(resumed.alg)
    record["camp_iteration"] = resumed.alg.learning_iteration
    torch.save(record, out / f"learn{rank}.pt")
    torch.distributed.destroy_process_group()


# ---------------------------------------------------------------------------------------------- tests
def test_distributed_update_averages_gradients_and_syncs_normalizers(dataset, tmp_path, one_thread):
    _spawn(_update_worker, dataset, tmp_path)
    pre = [torch.load(tmp_path / f"pre{r}.pt", weights_only=False) for r in range(WORLD)]
    post = [torch.load(tmp_path / f"post{r}.pt", weights_only=False) for r in range(WORLD)]

    # start: rank 0's weights everywhere; the ranks' data differ
    assert not torch.equal(pre[0]["before"]["actor"]["mlp.0.weight"], pre[1]["before"]["actor"]["mlp.0.weight"])
    for r in range(WORLD):
        _assert_states_equal(pre[r]["init"], pre[0]["before"])
    obs = [p["storage"].observations.flatten(0, 1) for p in pre]
    assert not torch.allclose(obs[0]["camp_state"], obs[1]["camp_state"])

    # (a) identical models (weights and all normalizers) on both ranks after the update
    _assert_states_equal(post[0]["final"], post[1]["final"])
    assert post[0]["lr"] == post[1]["lr"]
    for p in post:
        lr, new_lr, group_lr, desired_kl = p["kl_lr"]
        assert desired_kl == 0.01 and new_lr == group_lr == lr / 1.5

    # (b) single-process gradients of each rank's batch (same weights, rollout, replay buffer and RNG state) ...
    ppo_grads, disc_grads, refs = [], [], []
    for p in pre:
        ref = _single_process_alg(dataset, **EXACT, max_grad_norm=1e9)  # raw (unclipped) gradients
        _load_states(ref, p["init"])
        ref.storage, ref.replay = p["storage"], p["replay"]
        _record_grads(ref.optimizer, ppo_grads)
        _record_grads(ref.disc_trainer.optimizer, disc_grads)
        ref.train_mode()
        torch.set_rng_state(p["rng"])
        ref.update()
        refs.append(ref)
    assert len(ppo_grads) == len(disc_grads) == WORLD  # one PPO and one discriminator step per rank
    assert not torch.allclose(ppo_grads[0][0], ppo_grads[1][0]) and not torch.allclose(
        disc_grads[0][0], disc_grads[1][0]
    )

    # ... averaged, clipped and applied in one step from the common initial weights
    expected = _single_process_alg(dataset, **EXACT)
    _load_states(expected, pre[0]["init"])
    for param, grad in zip(_params(expected.optimizer), _mean_grads(ppo_grads)):
        param.grad = grad
    nn.utils.clip_grad_norm_(expected.actor.parameters(), expected.max_grad_norm)
    nn.utils.clip_grad_norm_(expected.critic.parameters(), expected.max_grad_norm)
    expected.optimizer.step()
    for param, grad in zip(_params(expected.disc_trainer.optimizer), _mean_grads(disc_grads)):
        param.grad = grad
    expected.disc_trainer.optimizer.step()
    final = post[0]["final"]
    models = {"actor": expected.actor, "critic": expected.critic, "disc": expected.discriminator}
    for name, model in models.items():
        for key, param in model.named_parameters():
            assert not torch.equal(param, pre[0]["init"][name][key]) or param.grad.abs().max() == 0, f"{name}.{key}"
            torch.testing.assert_close(final[name][key], param.detach(), rtol=1e-5, atol=1e-6, msg=_named(name, key))

    # (c) normalizers = single-process normalizers fitted on both ranks' data
    expected_norm = _single_process_alg(dataset, **EXACT)
    _load_states(expected_norm, pre[0]["init"])
    expected_norm.train_mode()
    all_obs = torch.cat(obs, dim=0)
    expected_norm.actor.update_normalization(all_obs)
    expected_norm.critic.update_normalization(all_obs)
    for name in ("actor", "critic"):
        buffers = dict(getattr(expected_norm, name).named_buffers())
        assert any(key.endswith("_mean") for key in buffers)
        for key, buf in buffers.items():
            if key.endswith("count"):  # fitted for the first time in this update
                assert int(pre[0]["init"][name][key]) == 0 and int(buf) == all_obs.batch_size[0]
            torch.testing.assert_close(final[name][key], buf, rtol=1e-5, atol=1e-6, msg=_named(name, key))
    # discriminator: each single-process reference fitted its (fresh) normalizer on its rank's batch only
    prefix = "state_normalizer."
    per_rank = [ref.discriminator.state_normalizer.state_dict() for ref in refs]
    assert int(pre[0]["init"]["disc"][prefix + "count"]) == 0
    pooled = _pooled(per_rank)
    batch_size = small_train_cfg(dataset)["algorithm"]["camp_cfg"]["batch_size"]
    assert int(final["disc"][prefix + "count"]) == int(pooled["count"]) == WORLD * 2 * batch_size  # expert + policy
    for key in ("_mean", "_var"):
        torch.testing.assert_close(final["disc"][prefix + key].double(), pooled[key], rtol=1e-4, atol=1e-5)


def test_runner_learns_logs_on_rank0_and_resumes_on_all_ranks(dataset, tmp_path):
    _spawn(_learn_worker, dataset, tmp_path)
    rec = [torch.load(tmp_path / f"learn{r}.pt", weights_only=False) for r in range(WORLD)]
    assert not torch.allclose(rec[0]["camp_state"], rec[1]["camp_state"])  # the ranks' envs differ
    for stage in ("learned", "loaded", "resumed"):
        _assert_states_equal(rec[0][stage], rec[1][stage])
    assert rec[0]["lr"] == rec[1]["lr"]
    _assert_states_equal(rec[0]["loaded"], rec[0]["learned"])  # the checkpoint holds the trained models
    assert any(not torch.equal(v, rec[0]["learned"]["actor"][k]) for k, v in rec[0]["resumed"]["actor"].items())
    assert [r["writer"] for r in rec] == [True, False]
    assert [r["start_it"] for r in rec] == [2, 2] and [r["camp_iteration"] for r in rec] == [3, 3]
    assert sorted(p.name for p in (tmp_path / "run").glob("model_*.pt")) == ["model_0.pt", "model_1.pt"]
    assert (tmp_path / "resumed" / "model_2.pt").is_file()
    assert sorted(p.name for p in tmp_path.iterdir() if p.is_dir()) == ["resumed", "run"]  # rank 1 wrote no run dir


def test_runner_checks_the_device_of_the_local_rank(dataset, monkeypatch):
    for key, value in {"WORLD_SIZE": "2", "RANK": "1", "LOCAL_RANK": "1"}.items():
        monkeypatch.setenv(key, value)
    with pytest.raises(ValueError, match="use 'cuda:1'"):
        GaitRunner(DummyEnv(num_envs=NUM_ENVS), small_train_cfg(dataset), device="cuda:0")
    assert not torch.distributed.is_initialized()


def test_train_distributed_flag_needs_torchrun_variables(monkeypatch, capsys):
    for key in TORCHRUN_VARS:
        monkeypatch.delenv(key, raising=False)
    with pytest.raises(SystemExit) as e:
        train.main(["--device", "cpu", "--distributed"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "--distributed" in err and "WORLD_SIZE" in err and "torchrun" in err

    monkeypatch.setenv("WORLD_SIZE", "2")
    with pytest.raises(SystemExit) as e:
        train.main(["--device", "cpu"])
    assert e.value.code == 2
    assert "pass --distributed" in capsys.readouterr().err


def test_train_distributed_offsets_seeds_by_rank(monkeypatch):
    for key in TORCHRUN_VARS:
        monkeypatch.delenv(key, raising=False)
    argv = ["--task", "go1_gaits", "--device", "cpu", "--seed", "5"]
    base_env, base_train = train.resolve_configs(train.parse_args(argv))
    for key, value in {"WORLD_SIZE": "2", "RANK": "1", "LOCAL_RANK": "1", "MASTER_ADDR": "127.0.0.1"}.items():
        monkeypatch.setenv(key, value)
    monkeypatch.setenv("MASTER_PORT", "29500")
    args = train.parse_args([*argv, "--distributed"])
    env_cfg, train_cfg = train.resolve_configs(args)
    assert (args.rank, args.world_size, args.local_rank, args.device) == (1, 2, 1, "cpu")
    assert (train_cfg.seed, env_cfg.seed, env_cfg.terrain.seed) == (6, 6, base_env.terrain.seed + 1)
    assert (base_train.seed, base_env.seed) == (5, 5)
