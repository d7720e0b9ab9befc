"""One run: its task, its env / train configs and its observation table, resolved in one place.

Every tool that trains, plays, evaluates, calibrates, exports or deploys a policy starts from a :class:`Run`:

    run = Run.from_task("go1_gaits_flat", overrides=["env.seed=3"], num_envs=16)   # a new run
    run = Run.from_checkpoint("logs/go1_gaits/<run>/model_500.pt")               # the run that wrote it
    env = run.make_env("cpu")            # the task's env class, with the task's observation table
    run.write(log_dir)                   # env.yaml + train.yaml of the run directory
    runner.task_name, runner.run_configs = run.task, run.configs()   # saved with every checkpoint

What a checkpoint's run trained with (`legged_gait.algo.run_files` reads the files): the task it recorded (``task``;
a checkpoint before 2026-12-16: its run directory's parent, ``<log_root>/<task>/<run>/``), its configs from
``env.yaml`` / ``train.yaml`` beside it (``source = "run_dir"``), else those saved in it (``"checkpoint"``), else the
task's current ones (``"none"``: the caller says so, :meth:`Run.describe_source`). The observation table is the
task's (``tasks.register(..., observation_groups=...)``), else the env's default (`OBSERVATION_GROUPS`): the env, the
learner (through the env), the exporters and the deploy side all take it from here.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from legged_gait.algo import run_files
from legged_gait.algo.config import TrainCfg
from legged_gait.envs.config import EnvCfg
from legged_gait.envs.mdp.observations import OBSERVATION_GROUPS, Group
from legged_gait.tasks.configs import get_task, list_tasks, split_overrides, task_configs
from legged_gait.tasks.registry import DEFAULT_TASK, Task
from legged_gait.utils.config import apply_overrides, check_config, to_dict

__all__ = ["DEFAULT_TASK", "Run", "RunSource", "task_of_run_dir"]

#: Where a run's configs came from: a task (a new run), or a checkpoint's run (`run_files.ConfigSource`).
RunSource = Literal["task", "run_dir", "checkpoint", "none"]


def task_of_run_dir(checkpoint: str | Path) -> str | None:
    """Task of a checkpoint saved before checkpoints recorded it: ``<log_root>/<task>/<run>/model_<it>.pt``."""
    name = Path(checkpoint).resolve().parent.parent.name
    return name if name in list_tasks() else None


def _apply(env_cfg: EnvCfg, train_cfg: TrainCfg, overrides, num_envs: int | None) -> None:
    env_o, train_o = split_overrides(list(overrides or []))
    apply_overrides(env_cfg, env_o, validate=False)
    apply_overrides(train_cfg, train_o, validate=False)
    if num_envs is not None:
        env_cfg.num_envs = num_envs


@dataclass
class Run:
    """A run's task, configs and observation table (build one with :meth:`from_task` or :meth:`from_checkpoint`).

    ``source``: where the configs came from (``"task"``: a new run's; else the checkpoint's run, see the module
    docstring); ``recorded_task``: the task the checkpoint recorded (None: a new run, or a checkpoint that did not);
    ``raw``: the saved configs as plain mappings ({"env": ..., "train": ...}, for the fields they lack), if any.
    """

    task: str
    env_cfg: EnvCfg
    train_cfg: TrainCfg
    checkpoint: Path | None = None
    source: RunSource = "task"
    recorded_task: str | None = None
    raw: dict[str, Any] | None = field(default=None, repr=False)

    # ------------------------------------------------------------------ resolution
    @classmethod
    def from_task(
        cls, name: str | None = None, overrides=None, num_envs: int | None = None, *, validate: bool = True
    ) -> Run:
        """A new run of task ``name`` (None: `DEFAULT_TASK`): defaults, ``num_envs``, then ``overrides`` (``env.*``
        and train keys, `tasks.split_overrides`), the condition grid of its CAMP dataset; checked once
        (``validate=False``: the caller changes the configs further and calls :meth:`check`)."""
        name = name or DEFAULT_TASK
        env_cfg, train_cfg = task_configs(name, list(overrides or []), num_envs=num_envs, validate=validate)
        return cls(name, env_cfg, train_cfg)

    @classmethod
    def from_checkpoint(
        cls,
        checkpoint: str | Path,
        task: str | None = None,
        overrides=None,
        num_envs: int | None = None,
        *,
        fresh_config: bool = False,
        state: dict[str, Any] | None = None,
        pair: bool = False,
    ) -> Run:
        """The run that wrote ``checkpoint``: its recorded task (else ``task``, else `DEFAULT_TASK`) and its saved
        configs (else the task's current ones: ``task`` first, then the recorded one), then ``overrides`` and
        ``num_envs``. Not checked: the caller changes them further and calls :meth:`check`.

        ``fresh_config``: the configs of ``task`` (else the recorded task) as it is now, not the run's (train's
        ``--fresh_config``, calibrate's ``--task``). ``state``: the loaded checkpoint, if the caller has it.
        ``pair``: the run directory must have both ``env.yaml`` and ``train.yaml`` or neither (a resume).
        """
        path = Path(checkpoint)
        state = run_files.load_checkpoint_state(path) if state is None else state
        recorded = run_files.checkpoint_task(path, state) or task_of_run_dir(path)
        env_cfg: EnvCfg | None = None
        train_cfg: TrainCfg | None = None
        source: RunSource = "none"
        raw = None
        if not fresh_config:
            if pair:
                run_files.check_run_pair(path.parent)
            env_cfg, env_source = run_files.run_env_cfg(path, state)
            train_cfg, _ = run_files.run_train_cfg(path, state, validate=False)
            source = env_source
            if source == "run_dir":
                raw = run_files.raw_run_files(path.parent)
            elif source == "checkpoint":
                raw = state.get(run_files.CONFIGS_KEY)
        if env_cfg is None:
            name = task or recorded or DEFAULT_TASK
        else:
            name = recorded or task or DEFAULT_TASK
        spec = get_task(name)
        if env_cfg is None:
            env_cfg = spec.env_cfg()
        if train_cfg is None:
            train_cfg = spec.train_cfg()
        _apply(env_cfg, train_cfg, overrides, num_envs)
        return cls(name, env_cfg, train_cfg, path, source, recorded, raw)

    # ------------------------------------------------------------------ what the run is
    @property
    def spec(self) -> Task:
        """The registered task."""
        return get_task(self.task)

    @property
    def observation_groups(self) -> dict[str, Group]:
        """The run's observation table: the task's own, else the env's default (`OBSERVATION_GROUPS`)."""
        factory = self.spec.observation_groups
        return dict(OBSERVATION_GROUPS if factory is None else factory())

    def check(self) -> Run:
        """Check both configs once (`legged_gait.utils.config.check_config`); returns the run."""
        check_config(self.env_cfg)
        check_config(self.train_cfg)
        return self

    def make_env(self, device: str = "cuda:0", **env_kwargs):
        """The task's env of ``env_cfg`` with the run's observation table (``env_kwargs`` go to the env class,
        e.g. ``terrain=``); the env config must be checked (`legged_gait.utils.config.ensure_checked`)."""
        from legged_gait.utils.config import ensure_checked

        ensure_checked(self.env_cfg)
        env_kwargs.setdefault("observation_groups", self.observation_groups)
        return self.spec.env_cls(self.env_cfg, device=device, **env_kwargs)

    def load_actor(self, device: str = "cpu"):
        """(actor in eval mode, iteration) of the run's checkpoint, built from its train config on its table."""
        from legged_gait.algo.policy_io import load_actor

        if self.checkpoint is None:
            raise ValueError(f"run of task {self.task}: no checkpoint to load an actor from")
        return load_actor(self.checkpoint, device, self.train_cfg, self.observation_groups)

    # ------------------------------------------------------------------ the run directory's files
    def configs(self) -> dict[str, dict]:
        """The resolved configs as saved in every checkpoint (`run_files.CONFIGS_KEY`): {"env": ..., "train": ...}."""
        return {"env": to_dict(self.env_cfg), "train": to_dict(self.train_cfg)}

    def write(self, run_dir: str | Path) -> None:
        """``env.yaml`` and ``train.yaml`` of the run directory (`run_files.write_run_files`)."""
        run_files.write_run_files(run_dir, self.env_cfg, self.train_cfg)

    def describe_source(self, fallback: str | None = None) -> str:
        """Words for a log line: where the configs came from (``fallback``: what stood in for none)."""
        if self.source == "task" or self.checkpoint is None:
            return f"task {self.task}'s configs"
        return run_files.describe_source(self.source, self.checkpoint, fallback or f"task {self.task}'s defaults")
