"""Configuration of the go1_gaits environment: typed dataclasses whose defaults are the paper's values.

Where the paper is silent, the values are those customary for Go1 sim-to-real in legged_gym and
walk-these-ways (noted per field). Load/dump with `legged_gait.utils.config` (strict keys, YAML). The configs
of the MDP terms live next to their code (`envs/mdp/*`, `envs/terrain/config.py`); `EnvCfg` assembles them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Annotated, Literal, get_args

from legged_gait.envs.mdp.commands import CommandCfg
from legged_gait.envs.mdp.curriculum import TerrainCurriculumCfg
from legged_gait.envs.mdp.gait import GaitCfg
from legged_gait.envs.mdp.observations import NoiseCfg
from legged_gait.envs.mdp.randomization import DomainRandCfg
from legged_gait.envs.mdp.rewards import RewardCfg
from legged_gait.envs.mdp.terminations import TerminationCfg
from legged_gait.envs.terrain.config import TerrainCfg
from legged_gait.envs.worlds import WorldCfg, check_worlds
from legged_gait.robots import go1
from legged_gait.utils.config import ConfigError, Ge, Gt, Lt

SimBackend = Literal["auto", "mujoco", "warp"]
SIM_BACKENDS = get_args(SimBackend)  # = legged_gait.sim.native.BACKENDS (kept import-free of the simulator)


@dataclass
class SimCfg:
    """Physics: 200 Hz MuJoCo steps, policy at 50 Hz (decimation 4). ``nconmax`` >= 8 and ``njmax`` >= 32: fewer are
    too few for a quadruped."""

    physics_dt: Annotated[float, Gt(0)] = go1.PHYSICS_DT  # s, one MuJoCo step (200 Hz)
    decimation: Annotated[int, Ge(1)] = 4  # physics steps per policy step (policy dt = physics_dt x decimation)
    nconmax: Annotated[int, Ge(8)] = 32  # contacts per world (pool of nconmax * num_envs)
    njmax: Annotated[int, Ge(32)] = 160  # constraint rows per world
    use_graph: bool = True  # CUDA-graph the physics step (GPU only)
    # CUDA-graph the env's post-physics tensor code too (GPU only; training): true (a failed capture is logged once to
    # stdout and as the scalar Perf/env_step_graph = 0, and the run goes on eagerly), "required" (a failed capture, or
    # a device without CUDA graphs, stops the run with the error), false (eager)
    graph_env_step: Literal[True, False, "required"] = True
    # physics backend: "auto" (native MuJoCo on the CPU, mujoco-warp on CUDA), "mujoco" (CPU only) or "warp"
    backend: SimBackend = "auto"


@dataclass
class ControlCfg:
    """Joint PD targets q* = q_nominal + action_scale * a (paper: Kp 20, Kd 0.5 in the model's actuators).

    ``action_scale`` per joint type (hip, thigh, calf) [rad]: with the actor's tanh mean, |a| < 1 must reach
    every target the task needs (see ``go1.ACTION_SCALE_HIP_THIGH_CALF``). ``clip_actions`` bounds a sampled
    action (mean + noise) so that no target leaves the reachable band by more than the noise.
    """

    action_scale: Annotated[tuple[float, float, float], Gt(0)] = go1.ACTION_SCALE_HIP_THIGH_CALF  # hip, thigh, calf
    clip_actions: Annotated[float, Gt(0)] = 1.5  # |a| bound of a sampled action (mean + noise), action units

    def joint_scale(self) -> list[float]:
        """The scale of each of the 12 joints, model order."""
        return [s for _ in go1.LEG_NAMES for s in self.action_scale]


@dataclass
class InitCfg:
    """Spawn state: nominal joints, height above the terrain, random yaw and xy offset in the tile."""

    base_height: Annotated[float, Gt(0)] = 0.34  # m above the terrain under the spawn point
    xy_noise: Annotated[float, Ge(0)] = 1.0  # m, uniform offset around the origin
    random_yaw: bool = True  # spawn facing a uniformly random heading (False: +x)
    joint_pos_noise: Annotated[float, Ge(0)] = 0.1  # rad, uniform; legged_gym/walk-these-ways-style variation
    base_vel_noise: Annotated[float, Ge(0)] = 0.2  # m/s and rad/s, uniform


@dataclass
class EnvCfg:
    """The whole go1_gaits env."""

    num_envs: Annotated[int, Ge(2)] = 4096  # one env per group at least
    seed: int = 0  # torch generator of the env: initial states, commands, gaits, randomization
    common_fraction: Annotated[float, Gt(0), Lt(1)] = 0.5  # paper: the agents are split in half (common / adaptive)
    sim: SimCfg = field(default_factory=SimCfg)
    control: ControlCfg = field(default_factory=ControlCfg)
    init: InitCfg = field(default_factory=InitCfg)
    terrain: TerrainCfg = field(default_factory=TerrainCfg)
    terrain_curriculum: TerrainCurriculumCfg = field(default_factory=TerrainCurriculumCfg)
    gait: GaitCfg = field(default_factory=GaitCfg)
    commands: CommandCfg = field(default_factory=CommandCfg)
    rewards: RewardCfg = field(default_factory=RewardCfg)
    noise: NoiseCfg = field(default_factory=NoiseCfg)
    domain_rand: DomainRandCfg = field(default_factory=DomainRandCfg)
    termination: TerminationCfg = field(default_factory=TerminationCfg)
    # per-world groups, gaits and commands applied at construction (evaluation, play; `legged_gait.envs.worlds`):
    # [] = training (sampled), one world = every world, else one per world
    worlds: list[WorldCfg] = field(default_factory=list)

    @property
    def dt(self) -> float:
        """Policy step [s]."""
        return self.sim.physics_dt * self.sim.decimation

    def validate(self) -> None:
        """Cross-field checks (field bounds are declared; see ``legged_gait.utils.config``)."""
        if abs(self.gait.dt - self.dt) > 1e-9:
            raise ConfigError(f"gait.dt: must equal sim.physics_dt * sim.decimation = {self.dt}, got {self.gait.dt}")
        check_worlds(self.worlds, self.num_envs, self.common_fraction)


def play_variant(cfg: EnvCfg) -> EnvCfg:
    """The play / evaluation variant of an env config, in place (like mjlab's ``_PLAY`` configs); returns ``cfg``.

    Off: domain randomization (friction, added mass, COM shift, motor strength, pushes, external forces), observation
    noise, the terrain curriculum and its heading commands, periodic gait resampling within episodes, and the CUDA
    graph of the env step (play
    changes gaits, groups and commands between steps). Spawn without xy offset, facing +x (along a test track). Kept:
    the initial-state noise (joint positions, base velocity) and the random initial gait phase phi_1, the per-world
    randomness behind evaluation runs and seeds. ``worlds`` and ``num_envs`` are left to the caller.
    """
    cfg.domain_rand.enabled = False
    cfg.noise.enabled = False
    cfg.sim.graph_env_step = False
    cfg.init.xy_noise = 0.0
    cfg.init.random_yaw = False
    cfg.terrain_curriculum.enabled = False
    cfg.commands.adaptive_heading = False  # the commands given (set_commands, worlds) are the yaw rates driven
    cfg.gait.resample_time_s = None
    return cfg


__all__ = [
    "ControlCfg",
    "DomainRandCfg",
    "EnvCfg",
    "InitCfg",
    "NoiseCfg",
    "SimCfg",
    "TerminationCfg",
    "play_variant",
]
