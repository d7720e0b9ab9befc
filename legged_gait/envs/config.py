"""Configuration of the go1_gaits environment: typed dataclasses whose defaults are the paper's values.

Where the paper is silent, the values are those customary for Go1 sim-to-real in legged_gym and
walk-these-ways (noted per field). Load/dump with `legged_gait.utils.config` (strict keys, YAML).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from legged_gait.envs.mdp.commands import CommandCfg
from legged_gait.envs.mdp.curriculum import TerrainCurriculumCfg
from legged_gait.envs.mdp.gait import GaitCfg
from legged_gait.envs.mdp.rewards import RewardCfg
from legged_gait.envs.terrain.config import TerrainCfg
from legged_gait.envs.worlds import WorldCfg, check_worlds
from legged_gait.robots import go1
from legged_gait.utils.config import ConfigError

SIM_BACKENDS = ("auto", "mujoco", "warp")  # = legged_gait.sim.native.BACKENDS (kept import-free of the simulator)


@dataclass
class SimCfg:
    """Physics: 200 Hz MuJoCo steps, policy at 50 Hz (decimation 4)."""

    physics_dt: float = go1.PHYSICS_DT
    decimation: int = 4
    nconmax: int = 32  # contacts per world (pool of nconmax * num_envs)
    njmax: int = 160  # constraint rows per world
    use_graph: bool = True  # CUDA-graph the physics step (GPU only)
    graph_env_step: bool = True  # CUDA-graph the env's post-physics tensor code too (GPU only; training)
    # physics backend: "auto" (native MuJoCo on the CPU, mujoco-warp on CUDA), "mujoco" (CPU only) or "warp"
    backend: str = "auto"

    def validate(self) -> None:
        if self.decimation < 1:
            raise ConfigError(f"sim.decimation: must be >= 1, got {self.decimation}")
        if self.physics_dt <= 0:
            raise ConfigError(f"sim.physics_dt: must be > 0, got {self.physics_dt}")
        if self.nconmax < 8 or self.njmax < 32:
            raise ConfigError(f"sim.nconmax/njmax: too small for a quadruped ({self.nconmax}, {self.njmax})")
        if self.backend not in SIM_BACKENDS:
            raise ConfigError(f"sim.backend: {self.backend!r} is not allowed; choose from {list(SIM_BACKENDS)}")


@dataclass
class ControlCfg:
    """Joint PD targets q* = q_nominal + action_scale * a (paper: Kp 20, Kd 0.5 in the model's actuators).

    ``action_scale`` per joint type (hip, thigh, calf) [rad]: with the actor's tanh mean, |a| < 1 must reach
    every target the task needs (see ``go1.ACTION_SCALE_HIP_THIGH_CALF``). ``clip_actions`` bounds a sampled
    action (mean + noise) so that no target leaves the reachable band by more than the noise.
    """

    action_scale: tuple[float, float, float] = go1.ACTION_SCALE_HIP_THIGH_CALF
    clip_actions: float = 1.5

    def validate(self) -> None:
        if len(self.action_scale) != 3 or any(s <= 0 for s in self.action_scale):
            raise ConfigError(
                f"control.action_scale: need 3 positive values (hip, thigh, calf), got {self.action_scale}"
            )
        if self.clip_actions <= 0:
            raise ConfigError(f"control.clip_actions: must be > 0, got {self.clip_actions}")

    def joint_scale(self) -> list[float]:
        """The scale of each of the 12 joints, model order."""
        return [s for _ in go1.LEG_NAMES for s in self.action_scale]


@dataclass
class InitCfg:
    """Spawn state: nominal joints, height above the terrain, random yaw and xy offset in the tile."""

    base_height: float = 0.34  # m above the terrain under the spawn point
    xy_noise: float = 1.0  # m, uniform offset around the origin
    random_yaw: bool = True
    joint_pos_noise: float = 0.1  # rad, uniform; legged_gym/walk-these-ways-style variation
    base_vel_noise: float = 0.2  # m/s and rad/s, uniform


@dataclass
class NoiseCfg:
    """Additive uniform observation noise of the actor's inputs (legged_gym's Go1 noise scales)."""

    enabled: bool = True
    level: float = 1.0
    projected_gravity: float = 0.05
    ang_vel: float = 0.2  # rad/s
    dof_pos: float = 0.01  # rad
    dof_vel: float = 1.5  # rad/s
    height_scan: float = 0.1  # m (critic only)


@dataclass
class DomainRandCfg:
    """Dynamics randomization and perturbations (walk-these-ways' Go1 ranges; the paper cites [wjzamp])."""

    enabled: bool = True
    friction_range: tuple[float, float] = (0.4, 1.25)  # foot friction coefficient
    added_mass_range: tuple[float, float] = (-1.0, 2.0)  # kg on the trunk
    com_offset_range: tuple[float, float] = (-0.03, 0.03)  # m, trunk COM shift per axis
    motor_strength_range: tuple[float, float] = (0.9, 1.1)  # scale of Kp and Kd
    push_interval_s: float = 8.0  # s, velocity kicks (legged_gym)
    max_push_vel: float = 0.5  # m/s, xy
    ext_force_prob: float = 0.3  # fraction of episodes with a constant external force on the trunk
    max_ext_force: float = 20.0  # N, per axis (x, y), z up to half of it
    ext_force_point_range: tuple[float, float] = (-0.1, 0.1)  # m, point of application in the base frame


@dataclass
class TerminationCfg:
    """Episode end: 20 s, trunk contact with the ground, lost physics (overflow / non-finite)."""

    episode_length_s: float = 20.0
    trunk_contact_force: float = 1.0  # N
    min_base_height: float = 0.05  # m above the terrain: fell through / collapsed


@dataclass
class EnvCfg:
    """The whole go1_gaits env."""

    num_envs: int = 4096
    seed: int = 0
    common_fraction: float = 0.5  # paper: the agents are split in half (common / adaptive)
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
        if self.num_envs < 2:
            raise ConfigError(f"num_envs: must be >= 2 (one env per group at least), got {self.num_envs}")
        if not 0.0 < self.common_fraction < 1.0:
            raise ConfigError(f"common_fraction: must lie in (0, 1), got {self.common_fraction}")
        for part in (
            self.sim,
            self.control,
            self.terrain,
            self.terrain_curriculum,
            self.gait,
            self.commands,
            self.rewards,
        ):
            part.validate()
        if abs(self.gait.dt - self.dt) > 1e-9:
            raise ConfigError(f"gait.dt: must equal sim.physics_dt * sim.decimation = {self.dt}, got {self.gait.dt}")
        check_worlds(self.worlds, self.num_envs, self.common_fraction)


def play_variant(cfg: EnvCfg) -> EnvCfg:
    """The play / evaluation variant of an env config, in place (like mjlab's ``_PLAY`` configs); returns ``cfg``.

    Off: domain randomization (friction, added mass, COM shift, motor strength, pushes, external forces), observation
    noise, the terrain curriculum, periodic gait resampling within episodes, and the CUDA graph of the env step (play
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
    cfg.gait.resample_time_s = None
    return cfg
