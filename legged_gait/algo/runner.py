"""GaitRunner: rsl-rl's OnPolicyRunner plus what it cannot do.

* atomic checkpoints: write ``<path>.<pid>.tmp`` (one temporary name per process), then ``os.replace`` (a crash
  never leaves a half-written ``model_*.pt``); temporary files left by killed writers (dead pid, or the old
  ``<path>.tmp`` name) are removed by the next save into that directory;
* ``save_on_interrupt`` (train cfg key, default True): Ctrl-C / ``kill -INT`` (SIGINT, handled even when the process
  inherited it as ignored, as a job started with ``&`` by a script does), SIGTERM (what cluster schedulers send before
  killing a job; raised as :class:`Terminated`, a ``KeyboardInterrupt``) or an exception during :meth:`learn` writes
  ``interrupted_model_<it>.pt`` to the log dir and re-raises. ``<it>`` and the checkpoint's ``iter`` are the last
  *completed* iteration, so a resume repeats the interrupted one; if no iteration of this :meth:`learn` completed
  the file is ``interrupted_model_before_<start>.pt`` with ``iter = start - 1`` (a resume starts at ``start``);
* env curriculum state: if the env has ``state_dict()`` / ``load_state_dict()`` it is saved with the checkpoint
  (``env_state_dict``) and restored by :meth:`load` (``load_cfg["env"]``; always when ``load_cfg`` is None);
* resuming: :meth:`load` sets ``current_learning_iteration`` to the checkpoint's ``iter`` + 1 (``iter`` is the last
  completed iteration; the stock runner would repeat it);
* the TensorBoard writer is flushed when :meth:`learn` returns or raises;
* the total step count (rsl-rl's ``Total steps``) is saved (``tot_timesteps``) and restored, so it keeps counting
  across resumes; ``task_name`` (set by the caller, e.g. ``train.py``) is saved as ``task``;
* library chatter (rsl-rl's network summary, observation sets, git-repository notes) goes to stderr: stdout keeps
  the per-iteration training log;
* multi-GPU / multi-process (``WORLD_SIZE`` > 1, as torchrun sets it with ``RANK`` and ``LOCAL_RANK``): the stock
  setup with the NCCL backend on CUDA (device must be ``cuda:<LOCAL_RANK>``) and the gloo backend on the CPU (device
  ``"cpu"``, e.g. several processes on one machine or tests); an already initialized process group of the same
  world size and rank is reused. Rank 0 alone logs and saves (rsl-rl's Logger); every rank may :meth:`load` the same
  checkpoint and :meth:`learn` broadcasts rank 0's parameters before the first rollout.

Logging (:class:`GaitLogger`): CAMPPPO's statistics go to TensorBoard as ``Loss/<key>`` (the losses: PPO, estimator,
mirror, discriminator) and ``CAMP/<key>`` (discriminator scores and accuracies, style reward), the env's
``extras["log"]`` (per-gait tracking, curricula) as they are; the console shows one line per iteration
(``log_format`` of the train cfg, default ``compact``; ``full``: rsl-rl's block; `legged_gait.algo.train_log`).
``last_checkpoint`` is the path of the last checkpoint saved (the final one after :meth:`learn`).
"""

from __future__ import annotations

import glob
import os
import pathlib
import signal
import statistics
import sys
import threading
from typing import Any, cast

import torch
from rsl_rl.env import VecEnv
from rsl_rl.runners import OnPolicyRunner
from rsl_rl.utils.log_writer import LogWriter
from rsl_rl.utils.logger import Logger
from rsl_rl.utils.wandb_log_writer import WandbLogWriter

from legged_gait.algo.run_files import CONFIGS_KEY
from legged_gait.algo.train_log import LogFormat, compact_line, eta_seconds, full_block, split_statistics
from legged_gait.utils.cli import Terminated, interrupt_reason, stdout_to_stderr  # noqa: F401  (re-exported)
from legged_gait.utils.cli import raise_interrupted as _raise_interrupted


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, another user's
        return True
    return True


def remove_stale_tmp(directory: str | os.PathLike) -> list[str]:
    """Remove ``*.tmp`` checkpoint files of killed writers in ``directory``: ``<name>.<pid>.tmp`` whose process is
    gone and the old single-name ``<name>.pt.tmp``. Returns the removed paths."""
    removed = []
    for tmp in glob.glob(os.path.join(glob.escape(os.fspath(directory)), "*.pt*.tmp")):
        stem = tmp[: -len(".tmp")]
        name, _, pid = stem.rpartition(".")
        stale = (name.endswith(".pt") and not _pid_alive(int(pid))) if pid.isdigit() else stem.endswith(".pt")
        if stale:
            try:
                os.remove(tmp)
                removed.append(tmp)
            except FileNotFoundError:
                pass
    return removed


def atomic_torch_save(obj: object, path: str | os.PathLike) -> None:
    """``torch.save`` to ``<path>.<pid>.tmp`` then rename over ``path`` (atomic on POSIX). Stale temporary files of
    killed writers in the same directory are removed first (:func:`remove_stale_tmp`)."""
    path = os.fspath(path)
    remove_stale_tmp(os.path.dirname(path) or ".")
    tmp = f"{path}.{os.getpid()}.tmp"
    try:
        torch.save(obj, tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


class GaitLogger(Logger):
    """rsl-rl's Logger with

    * the iteration's console log in ``log_format`` (`legged_gait.algo.train_log`: ``compact``, one line, by default;
      ``full``: rsl-rl's block), escape codes only when stdout is a terminal;
    * the update's statistics filed by what they are: losses under ``Loss/``, the discriminator's scores and
      accuracies and the style reward under ``CAMP/`` (`legged_gait.algo.train_log.split_statistics`);
    * code-state notes ("Storing git diff ...") on stderr, and the git diff of git checkouts only (rsl-rl's own
      package is none when pip-installed: "Could not find git repository ... Skipping." on every run).
    """

    git_status_repos: list[str]
    log_format: LogFormat = "compact"

    def _store_code_state(self) -> list[str]:
        self.git_status_repos = [p for p in self.git_status_repos if _in_git_checkout(p)]
        with stdout_to_stderr():
            return super()._store_code_state()

    def _episode_extras(self, it: int) -> dict[str, float]:
        """The mean of every episode extra over the iteration's steps, written to TensorBoard (as rsl-rl does:
        keys with a ``/`` as they are, others under ``Episode/``); the buffer is cleared."""
        assert self.writer is not None
        means: dict[str, float] = {}
        for key in dict.fromkeys(k for ep_info in self.ep_extras for k in ep_info):
            values = []
            for ep_info in self.ep_extras:
                if key not in ep_info:
                    continue
                v = ep_info[key]
                v = v if isinstance(v, torch.Tensor) else torch.tensor([float(v)])
                values.append(v.reshape(-1).float().to(self.device))
            means[key] = float(torch.cat(values).mean())
            self.writer.add_scalar(key if "/" in key else f"Episode/{key}", means[key], it)
        self.ep_extras.clear()
        return means

    def log(
        self,
        it: int,
        start_it: int,
        total_it: int,
        collect_time: float,
        learn_time: float,
        loss_dict: dict,
        learning_rate: float,
        action_std: torch.Tensor,
        rnd_weight: float | None,
        print_minimal: bool = False,
        width: int = 80,
        pad: int = 40,
    ) -> None:
        """Write the iteration's scalars to TensorBoard and print its log line (or block); rank 0 only."""
        if self.writer is None:
            return
        collection_size = self.cfg["num_steps_per_env"] * self.num_envs * self.gpu_world_size
        iteration_time = collect_time + learn_time
        self.tot_timesteps += collection_size
        self.tot_time += iteration_time  # type: ignore[assignment]  # seconds; rsl-rl starts it at the int 0
        extras = self._episode_extras(it)
        losses, other = split_statistics(loss_dict)
        for key, value in losses.items():
            self.writer.add_scalar(f"Loss/{key}", value, it)
        for tag, value in other.items():
            self.writer.add_scalar(tag, value, it)
        self.writer.add_scalar("Loss/learning_rate", learning_rate, it)
        self.writer.add_scalar("Policy/mean_std", action_std.mean().item(), it)
        fps = int(collection_size / max(iteration_time, 1e-9))
        self.writer.add_scalar("Perf/total_fps", fps, it)
        self.writer.add_scalar("Perf/collection_time", collect_time, it)
        self.writer.add_scalar("Perf/learning_time", learn_time, it)
        mean_reward = statistics.mean(self.rewbuffer) if self.rewbuffer else None
        mean_length = statistics.mean(self.lenbuffer) if self.lenbuffer else None
        if mean_reward is not None and mean_length is not None:
            if self.cfg["algorithm"].get("rnd_cfg"):
                self.writer.add_scalar("Rnd/mean_extrinsic_reward", statistics.mean(self.erewbuffer), it)
                self.writer.add_scalar("Rnd/mean_intrinsic_reward", statistics.mean(self.irewbuffer), it)
                self.writer.add_scalar("Rnd/weight", rnd_weight, it)  # type: ignore[arg-type]
            self.writer.add_scalar("Train/mean_reward", mean_reward, it)
            self.writer.add_scalar("Train/mean_episode_length", mean_length, it)
            if not isinstance(self.writer, WandbLogWriter):
                self.writer.add_scalar("Train/mean_reward/time", mean_reward, int(self.tot_time))
                self.writer.add_scalar("Train/mean_episode_length/time", mean_length, int(self.tot_time))
        eta = eta_seconds(self.tot_time, it, start_it, total_it)
        stats = {k: float(v) for k, v in loss_dict.items()}
        if self.log_format == "full":
            text = full_block(
                it,
                total_it,
                self.cfg.get("run_name"),
                self.tot_timesteps,
                fps,
                collect_time,
                learn_time,
                self.tot_time,
                eta,
                stats,
                {} if print_minimal else extras,
                mean_reward,
                mean_length,
                action_std.mean().item(),
                tty=sys.stdout.isatty(),
                width=width,
                pad=pad,
            )
        else:
            text = compact_line(it, total_it, iteration_time, eta, stats, extras, mean_reward, mean_length)
        print(text, flush=True)
        if isinstance(self.writer, LogWriter):  # W&B / Neptune: the videos of the run directory
            for video in pathlib.Path(str(self.log_dir)).rglob("*.mp4"):
                self.writer.save_video(video, it)


class GaitRunner(OnPolicyRunner):
    """On-policy runner with atomic checkpoints, save-on-interrupt and env curriculum state."""

    current_learning_iteration: int

    def __init__(self, env: VecEnv, train_cfg: dict, log_dir: str | None = None, device: str = "cpu") -> None:
        with stdout_to_stderr():  # rsl-rl prints the actor and critic (~70 lines) and the observation sets
            super().__init__(env, train_cfg, log_dir=log_dir, device=device)
        # the stock Logger's constructor only sets buffers: the same one, with the notes on stderr
        self.logger = GaitLogger(
            log_dir=log_dir,
            cfg=self.cfg,
            env_cfg=self.env.cfg,
            num_envs=self.env.num_envs,
            is_distributed=self.is_distributed,
            gpu_world_size=self.gpu_world_size,
            gpu_global_rank=self.gpu_global_rank,
            device=self.device,
        )
        self.logger.log_format = train_cfg.get("log_format", "compact")
        self.save_on_interrupt = bool(train_cfg.get("save_on_interrupt", True))
        self.last_interrupt_checkpoint: str | None = None
        self.last_checkpoint: str | None = None
        self.task_name: str | None = None
        # {"env": dict, "train": dict}, the run's resolved configs (set by the caller, e.g. train.py): saved in every
        # checkpoint, so that one copied out of its run directory still knows what it was trained on
        self.run_configs: dict[str, dict] | None = None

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

    def _updates_done(self) -> int | None:
        """Policy updates the algorithm has finished (`CAMPPPO.learning_iteration`); None for an algorithm that does
        not count them (rsl-rl's PPO)."""
        count = getattr(self.alg, "learning_iteration", None)
        return int(count) if count is not None else None

    def _last_completed(self, start: int, updates_before: int | None) -> int:
        """The last iteration whose policy update finished during the :meth:`learn` that started at ``start``
        (``start - 1``: none). Without the algorithm's count: the last iteration the stock loop recorded, less one
        (an interrupt checkpoint never claims an unfinished update; a resume may repeat one)."""
        now = self._updates_done()
        if now is not None and updates_before is not None:
            return start - 1 + (now - updates_before)
        return max(start, self.current_learning_iteration) - 1

    def _env_has_state(self) -> bool:
        return callable(getattr(self.env, "state_dict", None)) and callable(getattr(self.env, "load_state_dict", None))

    def learn(self, num_learning_iterations: int, init_at_random_ep_len: bool = False) -> None:
        """OnPolicyRunner.learn; on KeyboardInterrupt, SIGTERM or an exception save a checkpoint (if logging) of the
        last completed iteration and re-raise (see the module docstring)."""
        start = self.current_learning_iteration
        updates_before = self._updates_done()
        previous: dict[int, Any] = {}
        if threading.current_thread() is threading.main_thread():
            # SIGINT too: a process started with `&` by a non-interactive shell inherits SIGINT as *ignored*, and
            # Python then installs no KeyboardInterrupt handler, so `kill -INT` would do nothing
            previous = {s: signal.signal(s, _raise_interrupted) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            super().learn(num_learning_iterations, init_at_random_ep_len)
        except BaseException as e:
            for signum, handler in previous.items():  # a second signal during the save acts as before learn()
                signal.signal(signum, handler)
            previous = {}
            log_dir = self.logger.log_dir
            if self.save_on_interrupt and log_dir is not None and self.logger.writer is not None:
                last = self._last_completed(start, updates_before)
                name = f"interrupted_model_{last}.pt" if last >= start else f"interrupted_model_before_{start}.pt"
                path = os.path.join(log_dir, name)
                self.current_learning_iteration = last
                self.save(path)
                self.last_interrupt_checkpoint = path
                what = (
                    f"checkpoint of iteration {last}"
                    if last >= start
                    else f"no iteration completed; checkpoint of the state before iteration {start}"
                )
                print(
                    f"[GaitRunner] training interrupted ({interrupt_reason(e)}); {what} saved to {path}",
                    file=sys.stderr,
                    flush=True,
                )
            raise
        finally:
            for signum, handler in previous.items():
                signal.signal(signum, handler)
            flush = getattr(self.logger.writer, "flush", None)
            if callable(flush):
                flush()

    def save(self, path: str, infos: dict | None = None) -> None:
        """Atomically save models, optimizers, iteration, infos and the env curriculum state."""
        saved = self.alg.save()
        saved["iter"] = self.current_learning_iteration
        saved["infos"] = infos
        saved["tot_timesteps"] = int(self.logger.tot_timesteps)
        if self.task_name is not None:
            saved["task"] = self.task_name
        if self.run_configs is not None:  # the resolved configs travel with the checkpoint (algo/run_files.py)
            saved[CONFIGS_KEY] = self.run_configs
        if self._env_has_state():
            saved["env_state_dict"] = cast(Any, self.env).state_dict()
        atomic_torch_save(saved, path)
        self.last_checkpoint = path
        self.logger.save_model(path, self.current_learning_iteration)

    def load(
        self, path: str, load_cfg: dict | None = None, strict: bool = True, map_location: str | None = None
    ) -> dict:
        """Load a checkpoint (see OnPolicyRunner.load) and restore the env curriculum state if present. Tensors are
        mapped to this runner's device unless ``map_location`` says otherwise (a GPU run resumes on a CPU)."""
        loaded = torch.load(path, weights_only=False, map_location=map_location or self.device)
        if self.alg.load(loaded, load_cfg, strict):
            # "iter" is the last completed iteration: continue with the next one (rsl-rl would repeat it)
            self.current_learning_iteration = loaded["iter"] + 1
            self.logger.tot_timesteps = int(loaded.get("tot_timesteps", 0))
        if (load_cfg is None or load_cfg.get("env")) and "env_state_dict" in loaded and self._env_has_state():
            cast(Any, self.env).load_state_dict(loaded["env_state_dict"])
        return loaded["infos"]


def _in_git_checkout(path: str) -> bool:
    d = os.path.dirname(os.path.abspath(path))
    while True:
        if os.path.exists(os.path.join(d, ".git")):
            return True
        parent = os.path.dirname(d)
        if parent == d:
            return False
        d = parent
