"""The env step's post-physics part is CUDA-graph captured on the GPU (``sim.graph_env_step``). A CPU has no
CUDA graphs, so these tests pin the two properties that capture needs, on the code path the GPU runs
(Warp backend):

1. no host<->device synchronisation: nothing in ``_post_physics`` reads a tensor value on the host
   (``.item()``, ``.tolist()``, ``bool(tensor)``, ``nonzero``, ``torch.multinomial``'s checks ...);
2. state carried from one step to the next is updated in place: a replayed graph reads and writes fixed
   addresses, so a buffer that is rebound (``self.x = torch.where(...)``) would silently stop updating;
3. no tensor is made on the host inside it: ``torch.tensor(data, device=cuda)`` and a Python scalar where a tensor
   is expected (``torch.where(mask, x, 0.0)``) make a CPU tensor and copy it to the GPU, which capture refuses
   ("Cannot copy between CPU and CUDA tensors during CUDA graph capture": it stopped the first H100 run's capture);
4. at the dispatcher, below Python: no op that reads a value on the host (``_local_scalar_dense``, also the ones C++
   makes itself, e.g. ``torch.randint(0, tensor)`` or a tensor passed where an int is expected), no op with a
   data-dependent output shape (``nonzero``, boolean-mask indexing, ``masked_select``, ``unique``,
   ``repeat_interleave`` without ``output_size``), no random draw from a non-default generator (capture registers
   only the default one), no Python or NumPy random number (a replay would repeat the captured value);
5. the logging state is complete after the first step: a key first made during capture would be created by a kernel
   that every replay re-runs (an EMA reset to NaN each step).
"""

from __future__ import annotations

import random
import traceback

import numpy as np
import pytest
import torch
from torch.utils._python_dispatch import TorchDispatchMode

from legged_gait.tasks import make_env

SYNCING = {
    (torch.Tensor, "item"),
    (torch.Tensor, "tolist"),
    (torch.Tensor, "cpu"),
    (torch.Tensor, "numpy"),
    (torch.Tensor, "__bool__"),
    (torch.Tensor, "__int__"),
    (torch.Tensor, "__float__"),
    (torch.Tensor, "nonzero"),
    (torch, "nonzero"),
    (torch, "multinomial"),
    (torch, "unique"),
    (torch, "masked_select"),
}


@pytest.fixture(scope="module")
def env():
    e = make_env(
        "go1_gaits",
        num_envs=6,
        device="cpu",
        overrides=["sim.backend=warp", "terrain.num_rows=2", "termination.episode_length_s=0.1"],
    )
    for _ in range(2):
        e.step(torch.zeros(6, 12))
    return e


def _forbid(monkeypatch):
    def boom(name):
        def f(*args, **kwargs):
            raise AssertionError(f"host sync in the env step: {name}")

        return f

    for owner, name in SYNCING:
        monkeypatch.setattr(owner, name, boom(name))


def test_post_physics_never_syncs_with_the_host(env, monkeypatch):
    """Five steps (episodes of 5 steps: every env resets, resamples its gait and command, the curricula move)."""
    resets = torch.zeros(6, dtype=torch.bool)
    for _ in range(6):
        env._pre_physics(torch.zeros(6, 12))
        env.sim.step()
        with monkeypatch.context() as m:
            _forbid(m)
            obs, rew, done, extras = env._post_physics()
        resets |= done
    assert bool(resets.all())  # every env reset inside the checked region


def _persistent_buffers(env) -> dict[str, int]:
    """data_ptr of every tensor the step reads again at the next step (env, terms, curricula, simulator)."""
    owners = {
        "env": env,
        "gait": env.gait,
        "commands": env.command_sampler,
        "terrain": env.terrain_curriculum,
        "terrain_episodes": env.terrain_episodes,
        "episode_log": env.episode_log,
        "rand": env.randomizer,
        "data": env.data,
        "terminations": env.termination_manager,
    }
    ptrs = {}
    for prefix, obj in owners.items():
        for k, v in vars(obj).items():
            if isinstance(v, torch.Tensor) and k not in ("obs",):
                ptrs[f"{prefix}.{k}"] = v.data_ptr()
    for k, v in env.reward_manager.episode_sums.items():
        ptrs[f"rewards.{k}"] = v.data_ptr()
    for k, v in env.episode_log.ema_state.items():
        ptrs[f"ema.{k}"] = v.data_ptr()
    for k, v in env.observation_manager.history.items():
        ptrs[f"history.{k}"] = v.data_ptr()
    return ptrs


# rebound each step by design: outputs of the step, not read by the next one
OUTPUTS = {"env.time_outs", "env.overflowed"}


def test_state_is_updated_in_place(env):
    before = _persistent_buffers(env)
    for _ in range(6):
        env.step(torch.zeros(6, 12))
    after = _persistent_buffers(env)
    moved = sorted(k for k in before if k not in OUTPUTS and after.get(k) != before[k])
    assert not moved, f"rebound instead of updated in place: {moved}"


class _HostTensors(TorchDispatchMode):
    """Records ops that make a tensor from host data: ``lift_fresh`` (``torch.tensor(data)``) and
    ``scalar_tensor`` with an explicit CPU device (a Python scalar standing in for a tensor operand)."""

    def __init__(self):
        super().__init__()
        self.seen: list[str] = []

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        kwargs = kwargs or {}
        name = str(func)
        if "lift_fresh" in name or ("scalar_tensor" in name and kwargs.get("device") == torch.device("cpu")):
            where = [f for f in traceback.extract_stack() if "legged_gait" in f.filename][-1:]
            self.seen.append(f"{name} at {where[0].filename.split('legged_gait/')[-1]}:{where[0].lineno}")
        return func(*args, **kwargs)


class _CaptureUnsafe(TorchDispatchMode):
    """Records, at the dispatcher, the ops that a CUDA graph capture refuses or would replay wrongly."""

    HOST_READS = {  # is_nonzero / item: bool() and .item() under inference mode (the rollout's) dispatch these
        *("_local_scalar_dense", "is_nonzero", "item", "nonzero", "masked_select"),
        *("unique", "_unique2", "unique_dim", "multinomial"),
    }

    def __init__(self):
        super().__init__()
        self.seen: list[str] = []

    def _record(self, what: str) -> None:
        where = [f for f in traceback.extract_stack() if "legged_gait" in f.filename][-1:]
        at = f"{where[0].filename.split('legged_gait/')[-1]}:{where[0].lineno}" if where else "?"
        self.seen.append(f"{what} at {at}")

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        kwargs = kwargs or {}
        name = func._schema.name.split("::")[-1]
        if name in self.HOST_READS:
            self._record(name)
        elif name == "repeat_interleave" and kwargs.get("output_size") is None:
            self._record("repeat_interleave without output_size")
        elif name in ("index", "index_put", "index_put_", "_index_put_impl_") and len(args) > 1:
            if any(isinstance(i, torch.Tensor) and i.dtype in (torch.bool, torch.uint8) for i in args[1] or []):
                self._record(f"boolean-mask {name}")
        if kwargs.get("generator") is not None:
            self._record(f"{name} with its own generator")
        return func(*args, **kwargs)


def _no_host_random(monkeypatch):
    def boom(name):
        def f(*args, **kwargs):
            raise AssertionError(f"host random number in the env step: {name}")

        return f

    for name in ("rand", "randn", "random", "uniform", "normal", "randint", "choice"):
        if hasattr(np.random, name):
            monkeypatch.setattr(np.random, name, boom(f"np.random.{name}"))
    monkeypatch.setattr(np.random, "default_rng", boom("np.random.default_rng"))
    monkeypatch.setattr(random, "random", boom("random.random"))
    monkeypatch.setattr(random, "uniform", boom("random.uniform"))


@pytest.mark.parametrize("inference", [True, False], ids=["rollout (inference mode)", "plain"])
def test_post_physics_has_no_capture_unsafe_op_below_python(env, monkeypatch, inference):
    """The rollout steps (and captures) the env under ``torch.inference_mode``, where ``bool(tensor)`` dispatches
    ``is_nonzero`` instead of ``_local_scalar_dense``: both modes are checked."""
    spy = _CaptureUnsafe()
    resets = torch.zeros(6, dtype=torch.bool)
    for _ in range(6):  # episodes of 5 steps: resets, resampling and curricula are inside the checked region
        with torch.inference_mode(inference), monkeypatch.context() as m:
            env._pre_physics(torch.zeros(6, 12))
            env.sim.step()
            _no_host_random(m)
            with spy:
                env._update_and_reset()
            env.sim.forward(env._dones)
            with spy:
                _, _, done, _ = env._observe()
        resets |= done
    assert bool(resets.all())
    assert not spy.seen, f"capture-unsafe ops in the step: {sorted(set(spy.seen))}"


def test_logging_state_is_complete_after_the_first_step():
    """What a captured step logs and keeps must exist before the capture (after the eager warm-up steps)."""
    e = make_env("go1_gaits", num_envs=4, device="cpu", overrides=["sim.backend=warp", "terrain.num_rows=2"])
    e.step(torch.zeros(4, 12))
    ema, log = set(e.episode_log.ema_state), set(e.extras["log"])
    for _ in range(3):
        e.step(torch.zeros(4, 12))
        assert set(e.episode_log.ema_state) == ema and set(e.extras["log"]) == log


def test_post_physics_makes_no_tensor_from_host_data(env):
    spy = _HostTensors()
    for _ in range(6):  # episodes of 5 steps: resets, resampling and curricula are inside the checked region
        env._pre_physics(torch.zeros(6, 12))
        env.sim.step()
        with spy:
            env._update_and_reset()
        env.sim.forward(env._dones)
        with spy:
            env._observe()
    assert not spy.seen, f"host tensors in the captured step: {sorted(set(spy.seen))}"
