"""GaitRunner: rsl-rl's OnPolicyRunner plus what it cannot do.

* atomic checkpoints: write ``path.tmp``, then ``os.replace`` (a crash never leaves a half-written ``model_*.pt``);
* ``save_on_interrupt`` (train cfg key, default True): Ctrl-C or an exception during :meth:`learn` writes
  ``interrupted_model_<it>.pt`` to the log dir and re-raises;
* env curriculum state: if the env has ``state_dict()`` / ``load_state_dict()`` it is saved with the checkpoint
  (``env_state_dict``) and restored by :meth:`load` (``load_cfg["env"]``; always when ``load_cfg`` is None);
* resuming: :meth:`load` sets ``current_learning_iteration`` to the checkpoint's ``iter`` + 1 (``iter`` is the last
  completed iteration; the stock runner would repeat it);
* the TensorBoard writer is flushed when :meth:`learn` returns or raises;
* multi-GPU / multi-process (``WORLD_SIZE`` > 1, as torchrun sets it with ``RANK`` and ``LOCAL_RANK``): the stock
  setup with the NCCL backend on CUDA (device must be ``cuda:<LOCAL_RANK>``) and the gloo backend on the CPU (device
  ``"cpu"``, e.g. several processes on one machine or tests); an already initialized process group of the same
  world size and rank is reused. Rank 0 alone logs and saves (rsl-rl's Logger); every rank may :meth:`load` the same
  checkpoint and :meth:`learn` broadcasts rank 0's parameters before the first rollout.

Logging needs nothing extra: CAMPPPO's loss dict (``disc``, ``disc_accuracy``, ``estimator``, ``style_reward``, ...)
goes to ``Loss/<key>`` and the env's ``extras["log"]`` (per-gait tracking) to TensorBoard through rsl-rl's Logger.
"""

from __future__ import annotations

import os

import torch
from rsl_rl.env import VecEnv
from rsl_rl.runners import OnPolicyRunner


def atomic_torch_save(obj: object, path: str | os.PathLike) -> None:
    """``torch.save`` to ``path.tmp`` then rename over ``path`` (atomic on POSIX)."""
    path = os.fspath(path)
    tmp = path + ".tmp"
    torch.save(obj, tmp)
    os.replace(tmp, path)


class GaitRunner(OnPolicyRunner):
    """On-policy runner with atomic checkpoints, save-on-interrupt and env curriculum state."""

    def __init__(self, env: VecEnv, train_cfg: dict, log_dir: str | None = None, device: str = "cpu") -> None:
        super().__init__(env, train_cfg, log_dir=log_dir, device=device)
        self.save_on_interrupt = bool(train_cfg.get("save_on_interrupt", True))
        self.last_interrupt_checkpoint: str | None = None

    def _configure_multi_gpu(self) -> None:
        """rsl-rl's multi-GPU setup, with the gloo backend (and no GPU) when ``device == "cpu"``."""
        world_size = int(os.getenv("WORLD_SIZE", "1"))
        if world_size <= 1:
            super()._configure_multi_gpu()  # not distributed: ranks 0, cfg["multi_gpu"] = None
            return
        self.gpu_world_size = world_size
        self.is_distributed = True
        self.gpu_local_rank = int(os.getenv("LOCAL_RANK", "0"))
        self.gpu_global_rank = int(os.getenv("RANK", "0"))
        self.cfg["multi_gpu"] = {
            "global_rank": self.gpu_global_rank,
            "local_rank": self.gpu_local_rank,
            "world_size": self.gpu_world_size,
        }
        on_cpu = str(self.device) == "cpu"
        expected = "cpu" if on_cpu else f"cuda:{self.gpu_local_rank}"
        if str(self.device) != expected:
            raise ValueError(
                f"Device '{self.device}' does not match expected device for local rank '{self.gpu_local_rank}' "
                f"(use '{expected}')."
            )
        if self.gpu_local_rank >= self.gpu_world_size:
            raise ValueError(
                f"Local rank '{self.gpu_local_rank}' is greater than or equal to world size '{self.gpu_world_size}'."
            )
        if self.gpu_global_rank >= self.gpu_world_size:
            raise ValueError(
                f"Global rank '{self.gpu_global_rank}' is greater than or equal to world size '{self.gpu_world_size}'."
            )
        dist = torch.distributed
        backend = "gloo" if on_cpu else "nccl"
        if dist.is_initialized():
            found = (dist.get_backend(), dist.get_world_size(), dist.get_rank())
            if found != (backend, self.gpu_world_size, self.gpu_global_rank):
                raise ValueError(
                    f"torch.distributed is initialized as (backend, world size, rank) = {found}, expected "
                    f"{(backend, self.gpu_world_size, self.gpu_global_rank)} from the device and WORLD_SIZE / RANK"
                )
        else:
            dist.init_process_group(backend=backend, rank=self.gpu_global_rank, world_size=self.gpu_world_size)
        if not on_cpu:
            torch.cuda.set_device(self.gpu_local_rank)

    def _env_has_state(self) -> bool:
        return callable(getattr(self.env, "state_dict", None)) and callable(getattr(self.env, "load_state_dict", None))

    def learn(self, num_learning_iterations: int, init_at_random_ep_len: bool = False) -> None:
        """OnPolicyRunner.learn; on KeyboardInterrupt / exception save a checkpoint (if logging) and re-raise."""
        try:
            super().learn(num_learning_iterations, init_at_random_ep_len)
        except BaseException:
            log_dir = self.logger.log_dir
            if self.save_on_interrupt and log_dir is not None and self.logger.writer is not None:
                path = os.path.join(log_dir, f"interrupted_model_{self.current_learning_iteration}.pt")
                self.save(path)
                self.last_interrupt_checkpoint = path
                print(f"[GaitRunner] training interrupted; checkpoint saved to {path}")
            raise
        finally:
            flush = getattr(self.logger.writer, "flush", None)
            if callable(flush):
                flush()

    def save(self, path: str, infos: dict | None = None) -> None:
        """Atomically save models, optimizers, iteration, infos and the env curriculum state."""
        saved = self.alg.save()
        saved["iter"] = self.current_learning_iteration
        saved["infos"] = infos
        if self._env_has_state():
            saved["env_state_dict"] = self.env.state_dict()  # type: ignore[attr-defined]
        atomic_torch_save(saved, path)
        self.logger.save_model(path, self.current_learning_iteration)

    def load(
        self, path: str, load_cfg: dict | None = None, strict: bool = True, map_location: str | None = None
    ) -> dict:
        """Load a checkpoint (see OnPolicyRunner.load) and restore the env curriculum state if present."""
        loaded = torch.load(path, weights_only=False, map_location=map_location)
        if self.alg.load(loaded, load_cfg, strict):
            # "iter" is the last completed iteration: continue with the next one (rsl-rl would repeat it)
            self.current_learning_iteration = loaded["iter"] + 1
        if (load_cfg is None or load_cfg.get("env")) and "env_state_dict" in loaded and self._env_has_state():
            self.env.load_state_dict(loaded["env_state_dict"])  # type: ignore[attr-defined]
        return loaded["infos"]
