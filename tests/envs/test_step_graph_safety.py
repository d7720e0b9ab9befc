"""The env step's post-physics part is CUDA-graph captured on the GPU (``sim.graph_env_step``). A CPU has no
CUDA graphs, so these tests pin the two properties that capture needs, on the code path the GPU runs
(Warp backend):

1. no host<->device synchronisation: nothing in ``_post_physics`` reads a tensor value on the host
   (``.item()``, ``.tolist()``, ``bool(tensor)``, ``nonzero``, ``torch.multinomial``'s checks ...);
2. state carried from one step to the next is updated in place: a replayed graph reads and writes fixed
   addresses, so a buffer that is rebound (``self.x = torch.where(...)``) would silently stop updating;
3. no tensor is made on the host inside it: ``torch.tensor(data, device=cuda)`` and a Python scalar where a tensor
   is expected (``torch.where(mask, x, 0.0)``) make a CPU tensor and copy it to the GPU, which capture refuses
   ("Cannot copy between CPU and CUDA tensors during CUDA graph capture": it stopped the first H100 run's capture).
"""

from __future__ import annotations

import traceback

import pytest
import torch
from torch.utils._python_dispatch import TorchDispatchMode

from legged_gait.envs import make_env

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
    for k, v in env._ema_state.items():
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
