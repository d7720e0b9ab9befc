"""The files of a run directory and what a checkpoint saved of its run: its task and its env / train configs.

Read and written here, resolved in one place above (`legged_gait.tasks.run.Run`: the task, the fallbacks, the
observation table).

A run directory holds ``env.yaml`` and ``train.yaml`` (the resolved configs) beside its checkpoints, and every
checkpoint written since 2026-12-18 also carries them (``configs``: the same two mappings) and its ``task``, so a
checkpoint copied out of its run directory still knows what it was trained on. Tools look, in this order:

1. ``env.yaml`` / ``train.yaml`` beside the checkpoint (``source = "run_dir"``);
2. the configs inside the checkpoint (``"checkpoint"``);
3. none: the caller falls back to a task's current config and says so (``"none"``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal, TypeVar

import torch

from legged_gait.algo.config import TrainCfg
from legged_gait.envs.config import EnvCfg
from legged_gait.utils.config import ConfigError, dump_yaml, from_dict, load_yaml

ENV_YAML = "env.yaml"
TRAIN_YAML = "train.yaml"
#: Checkpoint key of the embedded configs: {"env": dict, "train": dict}.
CONFIGS_KEY = "configs"
ConfigSource = Literal["run_dir", "checkpoint", "none"]
T = TypeVar("T")


def load_checkpoint_state(checkpoint: str | Path) -> dict[str, Any]:
    """The checkpoint's saved dict, on the CPU."""
    return torch.load(checkpoint, map_location="cpu", weights_only=False)


def checkpoint_task(checkpoint: str | Path, state: dict[str, Any] | None = None) -> str | None:
    """The task a checkpoint recorded (``task``), or None (checkpoints before 2026-12-16)."""
    state = load_checkpoint_state(checkpoint) if state is None else state
    task = state.get("task")
    return str(task) if task else None


def _embedded(state: dict[str, Any], key: str) -> dict | None:
    configs = state.get(CONFIGS_KEY)
    return configs.get(key) if isinstance(configs, dict) and isinstance(configs.get(key), dict) else None


def _run_cfg(
    cls: type[T], filename: str, key: str, checkpoint: str | Path, state: dict[str, Any] | None, validate: bool
) -> tuple[T | None, ConfigSource]:
    """(config of ``cls``, where it came from): ``filename`` beside the checkpoint, else ``configs[key]`` in it."""
    path = Path(checkpoint).parent / filename
    if path.is_file():
        return load_yaml(cls, path, validate=validate), "run_dir"
    state = load_checkpoint_state(checkpoint) if state is None else state
    data = _embedded(state, key)
    if data is None:
        return None, "none"
    return from_dict(cls, data, prefix=f"{checkpoint}:configs.{key}", validate=validate), "checkpoint"


def run_env_cfg(
    checkpoint: str | Path, state: dict[str, Any] | None = None, validate: bool = False
) -> tuple[EnvCfg | None, ConfigSource]:
    """(env config, where it came from) of ``checkpoint``'s run; (None, "none") if neither the run directory nor the
    checkpoint has one. ``state``: the loaded checkpoint, if the caller has it (else it is read only when needed)."""
    return _run_cfg(EnvCfg, ENV_YAML, "env", checkpoint, state, validate)


def run_train_cfg(
    checkpoint: str | Path, state: dict[str, Any] | None = None, validate: bool = True
) -> tuple[TrainCfg | None, ConfigSource]:
    """(train config, where it came from) of ``checkpoint``'s run, as :func:`run_env_cfg`."""
    return _run_cfg(TrainCfg, TRAIN_YAML, "train", checkpoint, state, validate)


def describe_source(source: ConfigSource, checkpoint: str | Path, fallback: str) -> str:
    """Words for a log line: where a tool's config came from (``fallback``: what it used for "none")."""
    if source == "run_dir":
        return f"the run's {ENV_YAML} / {TRAIN_YAML} beside {checkpoint}"
    if source == "checkpoint":
        return f"the configs saved in {checkpoint} (no {ENV_YAML} beside it)"
    return f"{fallback} (neither {ENV_YAML} beside {checkpoint} nor configs saved in it)"


def write_run_files(run_dir: str | Path, env_cfg: Any, train_cfg: Any) -> None:
    """``env.yaml`` and ``train.yaml`` (the resolved configs) of a run directory."""
    dump_yaml(env_cfg, Path(run_dir) / ENV_YAML)
    dump_yaml(train_cfg, Path(run_dir) / TRAIN_YAML)


def check_run_pair(run_dir: str | Path) -> None:
    """ConfigError if the run directory has only one of ``env.yaml`` / ``train.yaml`` (a resume needs both)."""
    files = [Path(run_dir) / ENV_YAML, Path(run_dir) / TRAIN_YAML]
    if any(f.is_file() for f in files):
        for f in files:
            if not f.is_file():
                raise ConfigError(
                    f"--resume: {f} is missing (the run directory has only one of {ENV_YAML} / {TRAIN_YAML})"
                )


def raw_run_files(run_dir: str | Path) -> dict[str, dict]:
    """The run directory's ``env.yaml`` / ``train.yaml`` as plain mappings (for the fields they lack)."""
    import yaml

    out = {}
    for key, name in (("env", ENV_YAML), ("train", TRAIN_YAML)):
        f = Path(run_dir) / name
        data = yaml.safe_load(f.read_text()) if f.is_file() else None
        out[key] = data if isinstance(data, dict) else {}
    return out


def env_yaml_near(path: str | Path, levels: int = 2) -> Path | None:
    """The ``env.yaml`` beside ``path`` or up to ``levels - 1`` folders above it (an export in ``<run>/exported/``)."""
    here = Path(path).resolve().parent
    for folder in [here, *here.parents][:levels]:
        if (folder / ENV_YAML).is_file():
            return folder / ENV_YAML
    return None
