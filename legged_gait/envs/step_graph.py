"""The CUDA-graphed env step of `GaitEnv` (a mixin): ``step`` runs the post-physics code eagerly for a few warm-up
steps, then captures it once as two torch CUDA graphs (`_update_and_reset`, `_observe`) around the captured forward
pass and replays them (``cfg.sim.graph_env_step``; GPU only). A failed capture is said once in the run's log and as
the scalar ``Perf/env_step_graph`` = 0, and the env runs eagerly from there (or raises, with ``"required"``).
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

import torch
from tensordict import TensorDict
from torch import Tensor

if TYPE_CHECKING:
    from legged_gait.envs.config import EnvCfg
    from legged_gait.sim.base import SimBase

#: Eager env steps before the post-physics graph is captured (warms the allocator and lazy buffers).
GRAPH_WARMUP_STEPS = 3
#: ``extras["log"]`` key (TensorBoard scalar): 1 while the env step runs (or warms up to run) as a CUDA graph, 0 eager.
GRAPH_FLAG_KEY = "Perf/env_step_graph"


class GraphedStep:
    """`GaitEnv`'s ``step`` and its graph capture (the attributes below are the env's)."""

    cfg: EnvCfg
    device: torch.device
    sim: SimBase
    extras: dict
    _dones: Tensor
    use_env_graph: bool
    _eager_steps: int
    _log_keys: list[str] | None
    _post_graphs: tuple | None  # torch CUDA graphs of `_update_and_reset` and `_observe`
    _graph_out: tuple | None

    def _pre_physics(self, actions: Tensor) -> None: ...  # the env's

    def _update_and_reset(self) -> None: ...

    def _observe(self) -> tuple[TensorDict, Tensor, Tensor, dict]:
        raise NotImplementedError

    def _post_physics(self) -> tuple[TensorDict, Tensor, Tensor, dict]:
        """The step after the physics, eagerly: `_update_and_reset`, forward pass, `_observe`."""
        self._update_and_reset()
        self.sim.forward(self._dones)
        return self._observe()

    def step(self, actions: Tensor) -> tuple[TensorDict, Tensor, Tensor, dict]:
        self._pre_physics(actions)
        self.sim.step()
        if self._post_graphs is None:
            if self.use_env_graph:
                if self._eager_steps < GRAPH_WARMUP_STEPS:  # warm-up: allocator, lazily built buffers, kernels
                    self._eager_steps += 1
                else:
                    self._capture_or_fall_back()
            elif self.cfg.sim.graph_env_step == "required":
                raise RuntimeError(
                    f"sim.graph_env_step='required': the env step cannot be CUDA-graphed on device {self.device} "
                    "(graphs need CUDA); use true or false there"
                )
        if self._post_graphs is None:
            obs, rewards, dones, extras = self._post_physics()
            extras["log"][GRAPH_FLAG_KEY] = 1.0 if self.use_env_graph else 0.0  # 1 during the warm-up steps
            return obs, rewards, dones, extras
        update, observe = self._post_graphs
        update.replay()
        self.sim.forward(self._dones)
        observe.replay()
        return self._graph_outputs()

    def _capture_or_fall_back(self) -> None:
        """Capture the post-physics step; on failure say so once in the run's log (stdout) and in TensorBoard
        (``Perf/env_step_graph`` = 0) and run eagerly from here on, or raise if ``sim.graph_env_step`` is
        ``"required"``."""
        try:
            self._capture_post_physics()
        except Exception as e:  # a capture-unsafe op (RuntimeError / torch.AcceleratorError), or anything else
            self.use_env_graph, self._post_graphs, self._graph_out = False, None, None
            why = f"CUDA graph capture of the env step failed: {type(e).__name__}: {e}"
            if self.cfg.sim.graph_env_step == "required":
                raise RuntimeError(f"sim.graph_env_step='required': {why}") from e
            msg = f"[GaitEnv] WARNING: {why} -- running the env step eagerly (slower; {GRAPH_FLAG_KEY} = 0)"
            print(msg, flush=True)  # the training log
            print(msg, file=sys.stderr, flush=True)
            return
        print(f"[GaitEnv] env step captured as CUDA graphs after {self._eager_steps} eager steps", flush=True)

    def _capture_post_physics(self) -> None:
        """Capture `_update_and_reset` and `_observe` as torch CUDA graphs. The physics of this step has been
        launched (capturing executes nothing); the caller replays the graphs right after, around the forward
        pass, which performs this step."""
        stream = torch.cuda.current_stream(self.device)
        update, observe = torch.cuda.CUDAGraph(), torch.cuda.CUDAGraph()
        with torch.cuda.graph(update, stream=stream):
            self._update_and_reset()
        with torch.cuda.graph(observe, stream=stream):
            out = self._observe()
        self._post_graphs = (update, observe)
        self._graph_out = out

    def _graph_outputs(self) -> tuple[TensorDict, Tensor, Tensor, dict]:
        """Copies of the graph's output buffers (they are overwritten by the next replay; rsl-rl keeps
        references to observations across a step)."""
        assert self._graph_out is not None and self._log_keys is not None
        obs, rewards, dones, extras = self._graph_out
        out_extras = {k: v.clone() for k, v in extras.items() if k != "log"}
        log_buf = extras["log_buffer"].clone()
        out_extras["log"] = {k: log_buf[i] for i, k in enumerate(self._log_keys)}
        out_extras["log"][GRAPH_FLAG_KEY] = 1.0
        out_extras.pop("log_buffer")
        return obs.clone(), rewards.clone(), dones.clone(), out_extras
