"""GaitEnv: the go1_gaits task as an `rsl_rl.env.VecEnv` on the mujoco-warp batch simulator.

The env class assembles. The terms live in `legged_gait.envs.mdp` and read the env through the typed contract of
`legged_gait.envs.data` (``env.data``: `RobotData`, frame-suffixed; ``env.commands``, ``env.gait``, ...):
observations (`mdp.observations.OBSERVATION_GROUPS`), rewards (`mdp.rewards`), terminations (`mdp.terminations`),
commands, curricula, randomization; the terrain in `legged_gait.envs.terrain`. Around them: the episode logger
(`envs/episode_log.py`), the terrain curriculum's episodes (`envs/terrain_episodes.py`) and the play API
(`envs/play.py`). One policy step:

    actions -> PD targets (ctrl view) -> BatchSim.step (captured graph, 4 substeps)
    -> RobotData from the zero-copy views -> gait clock -> terminations -> rewards
    -> masked resets (no index lists, no host sync) -> sim.forward (sensors of the reset worlds)
    -> observations

Everything after the physics is batched torch code without host syncs; on CUDA it is captured once as two
torch CUDA graphs (``cfg.sim.graph_env_step``: `_update_and_reset`, `_observe`) around the captured forward
pass, so a step costs five launches instead of ~1000. State that lives across steps is therefore only ever
updated in place (``copy_``/``masked_fill_``), never rebound: a graph replays reads and writes of fixed
addresses.

Env ids ``[0, num_common)`` form the common group (flat area, gait encoder, r^c and r^s), the rest the
adaptive group (terrain curriculum, gait generator). Membership is fixed for the whole run.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict
from torch import Tensor

from legged_gait.envs.config import EnvCfg
from legged_gait.envs.data import CONTACT_BODIES, MDPEnv, RobotData
from legged_gait.envs.episode_log import EpisodeLogger
from legged_gait.envs.mdp.commands import CommandSampler, curriculum_ids, gait_agreement
from legged_gait.envs.mdp.curriculum import TerrainCurriculum
from legged_gait.envs.mdp.gait import GaitClock
from legged_gait.envs.mdp.observations import OBSERVATION_GROUPS, Group, ObservationManager, group_dim
from legged_gait.envs.mdp.randomization import RANDOMIZED_FIELDS, DynamicsRandomizer
from legged_gait.envs.mdp.rewards import RewardManager, ang_vel_error, lin_vel_error
from legged_gait.envs.mdp.terminations import TerminationManager
from legged_gait.envs.play import PlayAPI
from legged_gait.envs.spec import NUM_ACTIONS
from legged_gait.envs.step_graph import GRAPH_FLAG_KEY, GRAPH_WARMUP_STEPS, GraphedStep
from legged_gait.envs.terrain import HeightMap, Terrain, add_terrain_to_spec, generate_terrain
from legged_gait.envs.terrain.height import NUM_SCAN_POINTS
from legged_gait.envs.terrain_episodes import TerrainEpisodes
from legged_gait.envs.worlds import apply_worlds
from legged_gait.robots import go1
from legged_gait.sim import make_sim
from legged_gait.sim.scene import load_robot_spec
from legged_gait.utils.config import ensure_checked
from legged_gait.utils.math import quat_from_yaw, quat_to_mat, rotate_inverse, uniform, yaw_from_quat

__all__ = ["GRAPH_FLAG_KEY", "GRAPH_WARMUP_STEPS", "GaitEnv", "terrain_summary"]


class GaitEnv(GraphedStep, PlayAPI, VecEnv):
    """Go1 learning many gaits on flat ground (common group) and terrains (adaptive group).

    Args:
        cfg: the env config (`EnvCfg`); checked here (unless already checked), before any device work.
        device: ``"cuda:0"`` or ``"cpu"``.
        terrain: a prebuilt `Terrain` instead of ``generate_terrain(cfg.terrain)`` (evaluation tracks from
            `make_test_terrain`: every env then spawns at the track's start).
        observation_groups: the observation table (`mdp.observations.Group` per name) instead of the gait tasks'
            ``OBSERVATION_GROUPS`` (a task's own table: ``tasks.register(..., observation_groups=...)``).
    """

    # narrower than rsl-rl's VecEnv declares them: what the MDPEnv Protocol promises the terms
    cfg: EnvCfg
    device: torch.device
    max_episode_length: int

    def __init__(
        self,
        cfg: EnvCfg,
        device: str = "cuda:0",
        terrain: Terrain | None = None,
        observation_groups: dict[str, Group] | None = None,
    ):
        ensure_checked(cfg)  # a no-op on a config checked at its boundary (make_env, task_configs)
        self.cfg = cfg
        self.device = torch.device(device)
        self.num_envs = cfg.num_envs
        self.num_actions = NUM_ACTIONS
        self.dt = cfg.dt
        self.max_episode_length = int(math.ceil(cfg.termination.episode_length_s / self.dt))
        torch.manual_seed(cfg.seed)
        n, dev = self.num_envs, self.device
        self.num_common = int(round(n * cfg.common_fraction))
        self.is_common = torch.arange(n, device=dev) < self.num_common

        # ---------------------------------------------------------------- scene and simulator
        spec = load_robot_spec()
        spec.option.timestep = cfg.sim.physics_dt
        self.terrain = terrain if terrain is not None else generate_terrain(cfg.terrain)
        add_terrain_to_spec(spec, self.terrain)
        self.mjm = spec.compile()
        self.sim = make_sim(
            self.mjm,
            n,
            device=device,
            decimation=cfg.sim.decimation,
            nconmax=cfg.sim.nconmax,
            njmax=cfg.sim.njmax,
            randomized_fields=RANDOMIZED_FIELDS,
            use_graph=cfg.sim.use_graph,
            backend=cfg.sim.backend,
        )
        self.height_map = HeightMap.from_terrain(self.terrain, device=dev)
        sim = self.sim
        self._foot_force_cols = sim.sensor_slices([f"{f}_force" for f in go1.FOOT_NAMES])  # (4, 3)
        self._foot_vel_cols = sim.sensor_slices([f"{f}_vel" for f in go1.FOOT_NAMES])
        self._contact_cols = sim.sensor_slices([f"{b}_contact" for b in CONTACT_BODIES])  # (9, 3)
        self.trunk_body = sim.body_id("trunk")
        self.randomizer = DynamicsRandomizer(
            sim, cfg.domain_rand, [sim.geom_id(f) for f in go1.FOOT_NAMES], self.trunk_body
        )

        # ---------------------------------------------------------------- terms
        self.gait = GaitClock(n, cfg.gait, device=dev)
        self.command_sampler = CommandSampler(n, cfg.commands, dt=self.dt, device=dev)
        self.has_terrain = cfg.terrain.mesh_type == "terrain"
        self.terrain_episodes = TerrainEpisodes(
            self.terrain, cfg.terrain_curriculum, self.is_common, self.has_terrain, cfg.terrain.tile_size, dev
        )
        self.terrain_curriculum: TerrainCurriculum = self.terrain_episodes.curriculum
        self.reward_manager = RewardManager.from_cfg(cfg.rewards, self.dt, num_envs=n, device=dev)
        self.termination_manager = TerminationManager(cfg.termination, n, dev)
        self.observation_groups = dict(OBSERVATION_GROUPS if observation_groups is None else observation_groups)
        self.observation_manager = ObservationManager(n, cfg.noise, dev, groups=self.observation_groups)

        # ---------------------------------------------------------------- buffers
        self.nominal_joint_pos = torch.tensor(go1.NOMINAL_JOINT_POS, dtype=torch.float32, device=dev)
        self.action_scale = torch.tensor(cfg.control.joint_scale(), dtype=torch.float32, device=dev)
        self.home_qpos = torch.tensor(self.mjm.key("home").qpos, dtype=torch.float32, device=dev)
        self.data = RobotData.zeros(n, NUM_SCAN_POINTS, dev)
        self.commands = torch.zeros(n, 3, device=dev)
        self.command_held = torch.zeros(n, dtype=torch.bool, device=dev)  # worlds never resampling it (cfg.worlds)
        self.env_origins = torch.zeros(n, 3, device=dev)
        self._episode_length_buf = torch.zeros(n, dtype=torch.long, device=dev)
        # steps each episode has really run since its reset (rsl-rl randomizes episode_length_buf at the start of a
        # fresh run, so the first episodes are shorter than their episode_length_buf says)
        self._steps_alive = torch.zeros(n, dtype=torch.long, device=dev)
        self.time_outs = torch.zeros(n, dtype=torch.bool, device=dev)
        self.overflowed = torch.zeros(n, dtype=torch.bool, device=dev)
        # policy steps since training started (drives the reward-kernel curriculum; saved with the checkpoint)
        self.common_step_counter = torch.zeros((), dtype=torch.long, device=dev)
        self._rewards = torch.zeros(n, device=dev)  # this step's r_t and dones, kept between the two graph stages
        self._dones = torch.zeros(n, dtype=torch.bool, device=dev)
        self._camp_terminal = torch.zeros(n, group_dim("camp_state", self.observation_groups), device=dev)
        self._push_steps = max(1, int(round(cfg.domain_rand.push_interval_s / self.dt)))
        self.extras: dict = {"log": {}}
        self.episode_log = EpisodeLogger(n, dev)
        self.forced_gait = False  # play/eval: keep the gait set by `set_gait`, don't resample on reset
        self._log_keys: list[str] | None = None
        self._post_graphs: tuple | None = None  # torch CUDA graphs of `_update_and_reset` and `_observe`
        self._graph_out: tuple | None = None
        self._eager_steps = 0
        self.use_env_graph = cfg.sim.graph_env_step and self.device.type == "cuda"

        everyone = torch.ones(n, dtype=torch.bool, device=dev)
        self._reset_where(everyone, log=False)
        self.sim.forward(everyone)
        self._refresh_state()
        self._compute_observations(reset_mask=everyone)
        apply_worlds(self)  # cfg.worlds (evaluation / play): groups, gaits, commands; none in training

    # ------------------------------------------------------------------ episode length (in-place setter)
    @property
    def episode_length_buf(self) -> Tensor:
        """(N,) long steps since each env's reset. Assigning copies in place (rsl-rl's runner assigns random
        lengths at start), so the captured step graph keeps reading the same buffer."""
        return self._episode_length_buf

    @episode_length_buf.setter
    def episode_length_buf(self, value: Tensor) -> None:
        self._episode_length_buf.copy_(value)

    # ------------------------------------------------------------------ VecEnv
    def get_observations(self) -> TensorDict:
        return self.obs

    def _pre_physics(self, actions: Tensor) -> None:
        """Actions -> PD targets and the external force (eager: a few kernels)."""
        cfg, d = self.cfg, self.data
        d.last_action.copy_(d.action)
        d.action.copy_(actions.clamp(-cfg.control.clip_actions, cfg.control.clip_actions))
        d.last_joint_vel.copy_(d.joint_vel)
        d.last_joint_pos.copy_(d.joint_pos)
        self.sim.ctrl.copy_(self.nominal_joint_pos + self.action_scale * d.action)
        self.randomizer.apply_external_force(d.base_pos_w, d.base_rot_w)

    def _update_and_reset(self) -> None:
        """State, terminations, rewards, resets, commands and pushes of the step just simulated (results in
        ``_rewards``, ``_dones``, ``_camp_terminal`` and ``extras``)."""
        cfg = self.cfg
        self.episode_length_buf += 1
        self._steps_alive += 1
        self.common_step_counter += 1
        self.gait.step()
        self._refresh_state()
        # heading commands (adaptive group on terrains): the yaw rate follows the heading error, before rewards
        wz = self.command_sampler.heading_yaw_rate(yaw_from_quat(self.data.base_quat_w), self.commands[:, 2])
        self.commands[:, 2].copy_(torch.where(self.command_held, self.commands[:, 2], wz))

        terminated, time_outs = self.termination_manager.compute(self)
        lost = self.termination_manager.cause("physics")
        self.overflowed.copy_(self.sim.overflowed())
        self.time_outs.copy_(time_outs)
        dones = terminated | time_outs

        # rewards (before reset: they score the transition that just happened)
        rewards = self.reward_manager.compute(self)
        if cfg.rewards.total == "sum" and cfg.rewards.termination_penalty > 0.0:
            rewards = rewards - cfg.rewards.termination_penalty * terminated.float()
        rewards = torch.where(lost, torch.zeros_like(rewards), rewards)
        lin_err, ang_err = lin_vel_error(self), ang_vel_error(self)
        agreement = gait_agreement(
            self.data.foot_force_w, self.gait.contact_des(), cfg.commands.contact_force_threshold
        )
        self.command_sampler.accumulate(lin_err, ang_err, agreement)
        self.command_sampler.set_fell(terminated & ~time_outs)
        self.episode_log.accumulate(lin_err, self.reward_manager.raw)
        self.terrain_episodes.step(yaw_from_quat(self.data.base_quat_w), self.commands[:, :2], self.dt)

        self._camp_terminal.copy_(self.observation_manager.group(self, "camp_state"))  # s_{t+1} before the reset
        self.extras = {"log": {}, "time_outs": self.time_outs.clone(), "overflowed": self.overflowed.clone()}
        self._reset_where(dones, log=True)

        # command resampling inside episodes, pushes
        segment_done = (self.episode_length_buf % self.command_sampler.segment_steps == 0) & ~dones
        self._resample_commands(segment_done)
        push = (self.episode_length_buf % self._push_steps == 0) & ~dones
        self.randomizer.push(self.sim.qvel, push)
        self._rewards.copy_(torch.nan_to_num(rewards, nan=0.0, posinf=0.0, neginf=0.0))
        self._dones.copy_(dones)

    def _observe(self) -> tuple[TensorDict, Tensor, Tensor, dict]:
        """After the forward pass: the state of reset and pushed worlds, observations, the step's outputs."""
        dones = self._dones
        self._refresh_state(reset_mask=dones)
        self._compute_observations(reset_mask=dones)
        self.extras["camp_terminal_state"] = torch.where(
            dones.unsqueeze(-1), self._camp_terminal, self.obs["camp_state"]
        )
        if self.use_env_graph:  # one buffer for all logged scalars: one copy per step instead of one per scalar
            log = self.extras["log"]
            self._log_keys = list(log)
            self.extras["log_buffer"] = torch.stack([log[k].float() for k in self._log_keys])
        return self.obs, self._rewards.clone(), dones.clone(), self.extras

    # ------------------------------------------------------------------ state
    def _refresh_state(self, reset_mask: Tensor | None = None) -> None:
        """Read the simulator views into `RobotData` (base frame quantities included).

        Without ``reset_mask`` (after the physics): everything. With it (after resets, pushes and the forward
        pass): the kinematics of every world, the sensors only of the worlds in ``reset_mask`` (the others keep
        the readings of the step just simulated), and those worlds' previous-step buffers restart from their
        new state."""
        sim, d = self.sim, self.data
        qpos, qvel = sim.qpos, sim.qvel
        d.base_pos_w.copy_(qpos[:, :3])
        d.base_quat_w.copy_(qpos[:, 3:7] / torch.linalg.norm(qpos[:, 3:7], dim=-1, keepdim=True).clamp(min=1e-6))
        d.base_rot_w.copy_(quat_to_mat(d.base_quat_w))
        d.base_lin_vel_b.copy_(rotate_inverse(d.base_rot_w, qvel[:, :3]))
        d.base_ang_vel_b.copy_(qvel[:, 3:6])  # free joint: angular velocity in the body frame
        d.projected_gravity_b.copy_(d.base_rot_w[:, 2, :].neg())  # R^T (0, 0, -1): minus the third row of R
        d.joint_pos.copy_(qpos[:, 7:])
        d.joint_vel.copy_(qvel[:, 6:])
        if self.has_terrain:
            yaw = yaw_from_quat(d.base_quat_w)
            d.height_scan.copy_(d.base_pos_w[:, 2:3] - self.height_map.scan(d.base_pos_w, yaw))
            d.base_height.copy_(d.base_pos_w[:, 2] - self.height_map.query(d.base_pos_w[:, :2]))
        else:  # the plane at z = 0: no lookups (they were ~45 % of the flat task's torch work)
            d.height_scan.copy_(d.base_pos_w[:, 2:3].expand_as(d.height_scan))
            d.base_height.copy_(d.base_pos_w[:, 2])
        sd = sim.sensordata
        sensors = (
            (d.joint_torque, sim.actuator_force),
            (d.foot_force_w, -sd[:, self._foot_force_cols]),  # sensor: force of the ground on the foot
            (d.foot_vel_w, sd[:, self._foot_vel_cols]),
            (d.contact_force_w, sd[:, self._contact_cols]),
        )
        if reset_mask is None:
            for dst, src in sensors:
                dst.copy_(src)
            return
        for dst, src in sensors:
            dst.copy_(torch.where(reset_mask.view(-1, *([1] * (dst.dim() - 1))), src, dst))
        m = reset_mask.unsqueeze(-1)
        d.last_joint_vel.copy_(torch.where(m, d.joint_vel, d.last_joint_vel))
        d.last_joint_pos.copy_(torch.where(m, d.joint_pos, d.last_joint_pos))

    def _compute_observations(self, reset_mask: Tensor) -> None:
        groups = self.observation_manager.compute(self, reset_mask)
        self.obs = TensorDict(groups, batch_size=[self.num_envs], device=self.device)

    # ------------------------------------------------------------------ resets
    def _reset_where(self, mask: Tensor, log: bool) -> None:
        """Reset the worlds in ``mask (N,)``: curricula from the finished episode, new origin, state, gait,
        command and dynamics. Everything is masked tensor code; worlds outside ``mask`` are untouched."""
        n, dev, cfg = self.num_envs, self.device, self.cfg
        if log:
            self.episode_log.log_ended(self, mask, self.extras["log"])
        # terrain curriculum from the episode that just ended (adaptive group): distance from the spawn point
        ended = mask & (self.episode_length_buf > 0)
        self.terrain_episodes.end_episodes(
            ended, self.data.base_pos_w[:, :2], self.run_fraction(), self.whole_episode()
        )
        # origins: adaptive envs on their tile, common envs on the flat area
        origin = self.terrain_episodes.origins(self.is_common)
        self.env_origins.copy_(torch.where(mask.unsqueeze(-1), origin, self.env_origins))

        # new state
        ic = cfg.init
        xy = self.env_origins[:, :2] + uniform((n, 2), -ic.xy_noise, ic.xy_noise, dev)
        self.terrain_episodes.start_episodes(mask, xy)
        ground = self.height_map.query(xy) if self.has_terrain else torch.zeros(n, device=dev)
        qpos = self.home_qpos.expand(n, -1).clone()
        qpos[:, :2] = xy
        qpos[:, 2] = ground + ic.base_height
        if ic.random_yaw:
            qpos[:, 3:7] = quat_from_yaw(uniform(n, -math.pi, math.pi, dev))
        qpos[:, 7:] += uniform((n, 12), -ic.joint_pos_noise, ic.joint_pos_noise, dev)
        qvel = torch.zeros(n, self.mjm.nv, device=dev)
        qvel[:, :6] = uniform((n, 6), -ic.base_vel_noise, ic.base_vel_noise, dev)
        self.sim.reset_where(mask, qpos, qvel, self.nominal_joint_pos.expand(n, -1))

        # gait, command, dynamics
        if not self.forced_gait:
            self.gait.resample_where(mask, self.is_common)
        self._resample_commands(mask)
        self.randomizer.randomize(mask)
        m1 = mask.unsqueeze(-1)
        self.data.action.masked_fill_(m1, 0.0)
        self.data.last_action.masked_fill_(m1, 0.0)
        self.episode_length_buf.masked_fill_(mask, 0)
        self._steps_alive.masked_fill_(mask, 0)
        self.episode_log.restart(mask)

    def whole_episode(self) -> Tensor:
        """(N,) bool: the episode started at step 0. rsl-rl starts a fresh run with random ``episode_length_buf``,
        so its first episodes are the tails of episodes: the terrain curriculum does not judge them (as the
        command curriculum does not judge a segment cut short)."""
        return self.episode_length_buf == self._steps_alive

    def run_fraction(self) -> Tensor:
        """(N,) fraction of the episode length that each episode has really run (steps since its reset)."""
        return self._steps_alive.float() / float(self.max_episode_length)

    def _resample_commands(self, mask: Tensor) -> None:
        mask = mask & ~self.command_held  # held commands (cfg.worlds) survive segments and resets
        cids = curriculum_ids(self.gait.gait_id, self.is_common, self.terrain_curriculum.agile)
        self.command_sampler.finish_segment_where(mask & (self.episode_length_buf > 0))
        new = self.command_sampler.sample_where(mask, cids)
        self.commands.copy_(torch.where(mask.unsqueeze(-1), new, self.commands))

    # ------------------------------------------------------------------ checkpoint state
    #: Per-env episode state of the env restored on resume, so that the episodes in flight continue under the
    #: commands and origins they were scored against; the spawn points and commanded displacements are the terrain
    #: curriculum's (``terrain_curriculum``), the diagnostic sums the episode logger's (``episode_log``).
    _EPISODE_STATE = ("commands", "env_origins", "episode_length_buf", "_steps_alive")
    #: Checkpoints before the terrain curriculum and the logger owned theirs kept them in ``episode``: old key ->
    #: (owner's state_dict key, its name there).
    _LEGACY_EPISODE_KEYS = {
        "spawn_xy": ("terrain_curriculum", "spawn_xy"),
        "_cmd_disp_w": ("terrain_curriculum", "cmd_disp_w"),
        "_lin_err_sum": ("episode_log", "lin_err_sum"),
    }

    def state_dict(self) -> dict:
        return {
            "terrain_curriculum": self.terrain_episodes.state_dict(),
            "command_sampler": self.command_sampler.state_dict(),
            "gait": self.gait.state_dict(),
            "episode": {name: getattr(self, name).clone() for name in self._EPISODE_STATE},
            "episode_log": self.episode_log.state_dict(),
            "common_step_counter": self.common_step_counter.clone(),
        }

    def load_state_dict(self, state: dict) -> None:
        """Restore the curricula, gait clock and episode state. A state saved with another ``num_envs`` (resume
        CPU -> GPU, 1 -> N GPUs) loads too: per-env tensors are re-initialised, the command grids kept
        (``TensorState``), episodes start afresh. Older checkpoints' layouts load (``_LEGACY_EPISODE_KEYS``)."""
        episode = dict(state.get("episode", {}))  # absent in checkpoints written before it existed
        owners = {
            "terrain_curriculum": dict(state["terrain_curriculum"]),
            "episode_log": dict(state.get("episode_log", {})),
        }
        for old, (owner, name) in self._LEGACY_EPISODE_KEYS.items():
            if old in episode:
                owners[owner].setdefault(name, episode.pop(old))
        self.terrain_episodes.load_state_dict(owners["terrain_curriculum"])
        self.command_sampler.load_state_dict(state["command_sampler"], per_env="reinit")
        self.gait.load_state_dict(state["gait"], per_env="reinit")
        self.episode_log.load_state_dict(owners["episode_log"])
        if "common_step_counter" in state:  # absent before 2026-12-17: the kernel curriculum starts at the resume
            self.common_step_counter.copy_(state["common_step_counter"].to(self.device))
        if all(v.shape[0] == self.num_envs for v in episode.values()):  # other num_envs: episodes start afresh
            for name, value in episode.items():
                current = getattr(self, name, None) if name in self._EPISODE_STATE else None
                if current is not None and current.shape == value.shape:  # older checkpoints: other accumulators
                    current.copy_(value.to(self.device))
            if "_steps_alive" not in episode and "episode_length_buf" in episode:  # before 2026-12-18: whole episodes
                self._steps_alive.copy_(self.episode_length_buf)
            self._set_obs("command", self.commands.clone())


def terrain_summary(env: GaitEnv) -> dict[str, float | int]:
    """Sizes that drive the physics cost per world (for benchmarks and logs)."""
    return {
        "ngeom": int(env.mjm.ngeom),
        "nhfield": int(env.mjm.nhfield),
        "hfield_cells": int(np.sum(env.mjm.hfield_nrow * env.mjm.hfield_ncol)),
        "num_boxes": int(env.terrain.num_boxes),
    }


def _as_mdp_env(env: GaitEnv) -> MDPEnv:
    """The type checker's proof that `GaitEnv` provides the `MDPEnv` Protocol the terms read (CI runs mypy)."""
    return env
