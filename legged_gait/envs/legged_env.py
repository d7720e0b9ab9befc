"""GaitEnv: the go1_gaits task as an `rsl_rl.env.VecEnv` on the mujoco-warp batch simulator.

The env class assembles; the terms live in `legged_gait.envs.mdp` (gait clock, rewards, commands,
curricula, randomization) and `legged_gait.envs.terrain`. One policy step:

    actions -> PD targets (ctrl view) -> BatchSim.step (captured graph, 4 substeps)
    -> state from the zero-copy views -> gait clock -> terminations -> rewards
    -> masked resets (no index lists, no host sync) -> observations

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
from legged_gait.envs.mdp.commands import CommandSampler, curriculum_ids
from legged_gait.envs.mdp.curriculum import TERRAIN_TYPES as CURRICULUM_TYPES
from legged_gait.envs.mdp.curriculum import TerrainCurriculum
from legged_gait.envs.mdp.gait import GAIT_NAMES, GaitClock
from legged_gait.envs.mdp.randomization import RANDOMIZED_FIELDS, DynamicsRandomizer
from legged_gait.envs.mdp.rewards import RewardManager
from legged_gait.envs.spec import HISTORY_LEN, NUM_ACTIONS, PROPRIO_DIM
from legged_gait.envs.terrain import HeightMap, Terrain, add_terrain_to_spec, generate_terrain
from legged_gait.robots import go1
from legged_gait.sim import BatchSim
from legged_gait.sim.scene import load_robot_spec
from legged_gait.utils.math import quat_from_yaw, quat_to_mat, rotate_inverse, uniform, yaw_from_quat

PENALIZED_SENSORS = tuple(f"{leg}_{part}_contact" for leg in go1.LEG_NAMES for part in ("thigh", "calf")) + (
    "trunk_contact",
)


class GaitEnv(VecEnv):
    """Go1 learning many gaits on flat ground (common group) and terrains (adaptive group).

    Args:
        cfg: the env config (`EnvCfg`); validated here, before any device work.
        device: ``"cuda:0"`` or ``"cpu"``.
        terrain: a prebuilt `Terrain` instead of ``generate_terrain(cfg.terrain)`` (evaluation tracks from
            `make_test_terrain`: every env then spawns at the track's start).
    """

    def __init__(self, cfg: EnvCfg, device: str = "cuda:0", terrain: Terrain | None = None):
        cfg.validate()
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
        self.sim = BatchSim(
            self.mjm,
            n,
            device=device,
            decimation=cfg.sim.decimation,
            nconmax=cfg.sim.nconmax,
            njmax=cfg.sim.njmax,
            randomized_fields=RANDOMIZED_FIELDS,
            use_graph=cfg.sim.use_graph,
        )
        self.height_map = HeightMap.from_terrain(self.terrain, device=dev)
        sim = self.sim
        self._foot_force_cols = sim.sensor_slices([f"{f}_force" for f in go1.FOOT_NAMES])  # (4, 3)
        self._foot_vel_cols = sim.sensor_slices([f"{f}_vel" for f in go1.FOOT_NAMES])
        self._penalized_cols = sim.sensor_slices(PENALIZED_SENSORS)  # (9, 3)
        self.trunk_body = sim.body_id("trunk")
        self.randomizer = DynamicsRandomizer(
            sim, cfg.domain_rand, [sim.geom_id(f) for f in go1.FOOT_NAMES], self.trunk_body
        )

        # ---------------------------------------------------------------- terms
        self.gait = GaitClock(n, cfg.gait, device=dev)
        self.command_sampler = CommandSampler(n, cfg.commands, dt=self.dt, device=dev)
        col_types = [CURRICULUM_TYPES[max(int(t), 0)] for t in self.terrain.col_types]
        self.terrain_curriculum = TerrainCurriculum(
            self.terrain.num_rows,
            self.terrain.num_cols,
            n,
            cfg.terrain_curriculum,
            active=~self.is_common.cpu(),
            column_types=col_types,
            device=dev,
        )
        self.has_terrain = cfg.terrain.mesh_type == "terrain"
        self.tile_origins = torch.as_tensor(self.terrain.tile_origins, dtype=torch.float32, device=dev)
        self.flat_origins = torch.as_tensor(self.terrain.flat_origins, dtype=torch.float32, device=dev)
        self.reward_manager = RewardManager.from_cfg(cfg.rewards, self.dt, num_envs=n, device=dev)

        # ---------------------------------------------------------------- buffers
        self.nominal = torch.tensor(go1.NOMINAL_JOINT_POS, dtype=torch.float32, device=dev)
        self.home_qpos = torch.tensor(self.mjm.key("home").qpos, dtype=torch.float32, device=dev)
        z3 = lambda: torch.zeros(n, 3, device=dev)  # noqa: E731
        z12 = lambda: torch.zeros(n, 12, device=dev)  # noqa: E731
        self.actions, self.last_actions = z12(), z12()
        self.dof_pos, self.dof_vel, self.last_dof_vel, self.torques = z12(), z12(), z12(), z12()
        self.base_pos, self.base_lin_vel, self.base_ang_vel, self.projected_gravity = z3(), z3(), z3(), z3()
        self.base_quat = torch.zeros(n, 4, device=dev)
        self.base_rot = torch.eye(3, device=dev).repeat(n, 1, 1)
        self.base_height = torch.zeros(n, device=dev)
        self.foot_forces = torch.zeros(n, 4, 3, device=dev)
        self.foot_vel = torch.zeros(n, 4, 3, device=dev)
        self.penalized_contact_forces = torch.zeros(n, len(PENALIZED_SENSORS), 3, device=dev)
        self.commands = z3()
        self.env_origins = z3()
        self.episode_length_buf = torch.zeros(n, dtype=torch.long, device=dev)
        self.proprio_history = torch.zeros(n, HISTORY_LEN, PROPRIO_DIM, device=dev)
        self.height_scan = torch.zeros(n, 187, device=dev)
        self.time_outs = torch.zeros(n, dtype=torch.bool, device=dev)
        self.overflowed = torch.zeros(n, dtype=torch.bool, device=dev)
        self._lin_track_sum = torch.zeros(n, device=dev)
        self._cmd_speed_sum = torch.zeros(n, device=dev)
        self._push_steps = max(1, int(round(cfg.domain_rand.push_interval_s / self.dt)))
        self.extras: dict = {"log": {}}
        self._ema_state: dict[str, Tensor] = {}
        self.forced_gait = False  # play/eval: keep the gait set by `set_gait`, don't resample on reset

        everyone = torch.ones(n, dtype=torch.bool, device=dev)
        self._reset_where(everyone, log=False)
        self.sim.step()
        self._refresh_state()
        self._compute_observations(reset_mask=everyone)

    # ------------------------------------------------------------------ VecEnv
    def get_observations(self) -> TensorDict:
        return self.obs

    def step(self, actions: Tensor) -> tuple[TensorDict, Tensor, Tensor, dict]:
        cfg = self.cfg
        self.last_actions.copy_(self.actions)
        self.actions.copy_(actions.clamp(-cfg.control.clip_actions, cfg.control.clip_actions))
        self.last_dof_vel.copy_(self.dof_vel)
        self.sim.ctrl.copy_(self.nominal + cfg.control.action_scale * self.actions)
        self.randomizer.apply_external_force(self.base_pos, self.base_rot)
        self.sim.step()
        self.episode_length_buf += 1
        self.gait.step()
        self._refresh_state()

        # terminations
        trunk_force = torch.linalg.norm(self.penalized_contact_forces[:, -1], dim=-1)
        self.overflowed = self.sim.overflowed()
        nonfinite = ~torch.isfinite(self.sim.qpos).all(dim=1) | ~torch.isfinite(self.sim.qvel).all(dim=1)
        fell = self.base_height < cfg.termination.min_base_height
        terminated = (trunk_force > cfg.termination.trunk_contact_force) | self.overflowed | nonfinite | fell
        self.time_outs = self.episode_length_buf >= self.max_episode_length
        dones = terminated | self.time_outs

        # rewards (before reset: they score the transition that just happened)
        rewards = self.reward_manager.compute(self)
        rewards = torch.where(nonfinite | self.overflowed, torch.zeros_like(rewards), rewards)
        raw = self.reward_manager.raw
        self.command_sampler.accumulate(raw["tracking_lin_vel"], raw["tracking_ang_vel"])
        self._lin_track_sum += raw["tracking_lin_vel"]
        self._cmd_speed_sum += torch.linalg.norm(self.commands[:, :2], dim=-1)

        camp_terminal = self._camp_state()
        self.extras = {"log": {}, "time_outs": self.time_outs.clone(), "overflowed": self.overflowed.clone()}
        self._reset_where(dones, log=True)

        # command resampling inside episodes, pushes
        segment_done = (self.episode_length_buf % self.command_sampler.segment_steps == 0) & ~dones
        self._resample_commands(segment_done)
        push = (self.episode_length_buf % self._push_steps == 0) & ~dones
        self.randomizer.push(self.sim.qvel, push)

        self._refresh_state(reset_mask=dones)
        self._compute_observations(reset_mask=dones)
        self.extras["camp_terminal_state"] = torch.where(dones.unsqueeze(-1), camp_terminal, self.obs["camp_state"])
        rewards = torch.nan_to_num(rewards, nan=0.0, posinf=0.0, neginf=0.0)
        return self.obs, rewards, dones, self.extras

    # ------------------------------------------------------------------ state
    def _refresh_state(self, reset_mask: Tensor | None = None) -> None:
        """Read the simulator views into the named state tensors (base frame quantities included)."""
        sim = self.sim
        qpos, qvel = sim.qpos, sim.qvel
        self.base_pos.copy_(qpos[:, :3])
        self.base_quat.copy_(qpos[:, 3:7] / torch.linalg.norm(qpos[:, 3:7], dim=-1, keepdim=True).clamp(min=1e-6))
        self.base_rot.copy_(quat_to_mat(self.base_quat))
        self.base_lin_vel.copy_(rotate_inverse(self.base_rot, qvel[:, :3]))
        self.base_ang_vel.copy_(qvel[:, 3:6])  # free joint: angular velocity in the body frame
        self.projected_gravity.copy_(self.base_rot[:, 2, :].neg())  # R^T (0, 0, -1): minus the third row of R
        self.dof_pos.copy_(qpos[:, 7:])
        self.dof_vel.copy_(qvel[:, 6:])
        yaw = yaw_from_quat(self.base_quat)
        self.height_scan.copy_(self.base_pos[:, 2:3] - self.height_map.scan(self.base_pos, yaw))
        self.base_height.copy_(self.base_pos[:, 2] - self.height_map.query(self.base_pos[:, :2]))
        if reset_mask is not None:
            # worlds reset this step: their previous-step buffers restart from the new state; sensor readings
            # (contact forces, foot velocities) are refreshed by the next physics step
            self.last_dof_vel.copy_(torch.where(reset_mask.unsqueeze(-1), self.dof_vel, self.last_dof_vel))
            return
        self.torques.copy_(sim.actuator_force)
        sd = sim.sensordata
        self.foot_forces.copy_(-sd[:, self._foot_force_cols])  # sensor: force of the foot on the ground
        self.foot_vel.copy_(sd[:, self._foot_vel_cols])
        self.penalized_contact_forces.copy_(sd[:, self._penalized_cols])

    def _camp_state(self) -> Tensor:
        """(N, 30) CAMP state: joint pos (absolute), joint vel, base lin vel, base ang vel (base frame)."""
        return torch.cat([self.dof_pos, self.dof_vel, self.base_lin_vel, self.base_ang_vel], dim=-1)

    def _proprio(self) -> Tensor:
        """(N, 42) o_t^p with observation noise: gravity, ang vel, joint pos - nominal, joint vel, last action."""
        nc = self.cfg.noise
        parts = [
            (self.projected_gravity, nc.projected_gravity),
            (self.base_ang_vel, nc.ang_vel),
            (self.dof_pos - self.nominal, nc.dof_pos),
            (self.dof_vel, nc.dof_vel),
            (self.actions, 0.0),
        ]
        if nc.enabled:
            parts = [(x + (2 * torch.rand_like(x) - 1) * s * nc.level, 0.0) if s > 0 else (x, 0.0) for x, s in parts]
        return torch.cat([p for p, _ in parts], dim=-1)

    def _compute_observations(self, reset_mask: Tensor) -> None:
        proprio = self._proprio()
        hist = torch.cat([self.proprio_history[:, 1:], proprio.unsqueeze(1)], dim=1)
        fresh = proprio.unsqueeze(1).expand(-1, HISTORY_LEN, -1)
        self.proprio_history.copy_(torch.where(reset_mask.view(-1, 1, 1), fresh, hist))
        d = self.randomizer
        privileged = torch.cat(
            [self.base_lin_vel, self.foot_forces.flatten(1), d.ext_force, d.ext_point], dim=-1
        )  # (N, 21)
        scan = self.height_scan
        if self.cfg.noise.enabled:
            scan = scan + (2 * torch.rand_like(scan) - 1) * self.cfg.noise.height_scan * self.cfg.noise.level
        self.obs = TensorDict(
            {
                "proprio": proprio,
                "proprio_history": self.proprio_history.flatten(1),
                "command": self.commands.clone(),
                "gait": self.gait.gait_obs(),
                "privileged": privileged,
                "height_scan": scan,
                "group": (~self.is_common).float().unsqueeze(-1),
                "camp_state": self._camp_state(),
                "camp_cond": self.gait.camp_cond(),
                "base_lin_vel": self.base_lin_vel.clone(),
            },
            batch_size=[self.num_envs],
            device=self.device,
        )

    # ------------------------------------------------------------------ resets
    def _reset_where(self, mask: Tensor, log: bool) -> None:
        """Reset the worlds in ``mask (N,)``: curricula from the finished episode, new origin, state, gait,
        command and dynamics. Everything is masked tensor code; worlds outside ``mask`` are untouched."""
        n, dev, cfg = self.num_envs, self.device, self.cfg
        if log:
            self._log_episodes(mask)
        # terrain curriculum from the episode that just ended (adaptive group)
        if self.has_terrain:
            steps = self.episode_length_buf.clamp(min=1).float()
            lin = self._lin_track_sum / steps
            dist = torch.linalg.norm(self.base_pos[:, :2] - self.env_origins[:, :2], dim=-1)
            cmd_dist = self._cmd_speed_sum * self.dt
            up, down = self.terrain_curriculum.judge(lin, dist, cmd_dist)
            ran = self.episode_length_buf > 0
            self.terrain_curriculum.update(
                torch.arange(n, device=dev), up & mask & ran, down & mask & ran & ~self.time_outs
            )

        # origins: adaptive envs on their tile, common envs on the flat area
        if self.has_terrain:
            tile = self.tile_origins[self.terrain_curriculum.levels, self.terrain_curriculum.types]
            slot = torch.arange(n, device=dev) % self.flat_origins.shape[0]
            origin = torch.where(self.is_common.unsqueeze(-1), self.flat_origins[slot], tile)
        else:
            origin = torch.zeros(n, 3, device=dev)
        self.env_origins.copy_(torch.where(mask.unsqueeze(-1), origin, self.env_origins))

        # new state
        ic = cfg.init
        xy = self.env_origins[:, :2] + uniform((n, 2), -ic.xy_noise, ic.xy_noise, dev)
        ground = self.height_map.query(xy)
        qpos = self.home_qpos.expand(n, -1).clone()
        qpos[:, :2] = xy
        qpos[:, 2] = ground + ic.base_height
        if ic.random_yaw:
            qpos[:, 3:7] = quat_from_yaw(uniform(n, -math.pi, math.pi, dev))
        qpos[:, 7:] += uniform((n, 12), -ic.joint_pos_noise, ic.joint_pos_noise, dev)
        qvel = torch.zeros(n, self.mjm.nv, device=dev)
        qvel[:, :6] = uniform((n, 6), -ic.base_vel_noise, ic.base_vel_noise, dev)
        self.sim.reset_where(mask, qpos, qvel, self.nominal.expand(n, -1))

        # gait, command, dynamics
        if not self.forced_gait:
            self.gait.resample_where(mask, self.is_common)
        self._resample_commands(mask)
        self.randomizer.randomize(mask)
        m1 = mask.unsqueeze(-1)
        self.actions.copy_(torch.where(m1, torch.zeros_like(self.actions), self.actions))
        self.last_actions.copy_(torch.where(m1, torch.zeros_like(self.last_actions), self.last_actions))
        self.episode_length_buf.masked_fill_(mask, 0)
        self._lin_track_sum.masked_fill_(mask, 0.0)
        self._cmd_speed_sum.masked_fill_(mask, 0.0)

    def _resample_commands(self, mask: Tensor) -> None:
        cids = curriculum_ids(self.gait.gait_id, self.is_common, self.terrain_curriculum.agile)
        self.command_sampler.finish_segment_where(mask & (self.episode_length_buf > 0))
        new = self.command_sampler.sample_where(mask, cids)
        self.commands.copy_(torch.where(mask.unsqueeze(-1), new, self.commands))

    def _log_episodes(self, mask: Tensor) -> None:
        """Episode statistics into ``extras["log"]`` as 0-dim tensors (no host sync).

        The runner averages ``extras["log"]`` over the steps of an iteration, most of which end no episode;
        episode quantities are therefore logged as a running mean (EMA over finished episodes, updated only
        on steps where some env of the selection finished), curriculum quantities as they are.
        """
        log = self.extras["log"]
        count = mask.float().sum()
        for key, value in self.reward_manager.reset_where(mask).items():
            log[key] = self._ema(key, value, count)
        steps = self.episode_length_buf.clamp(min=1).float()
        lin = self._lin_track_sum / steps
        groups = {name: self.is_common & (self.gait.gait_id == gid) for gid, name in enumerate(GAIT_NAMES)}
        groups["adaptive"] = ~self.is_common
        for name, sel in groups.items():
            w = (mask & sel).float()
            c = w.sum()
            log[f"Gait_Tracking/{name}"] = self._ema(f"Gait_Tracking/{name}", (lin * w).sum() / c.clamp(min=1.0), c)
        log["Episode/length_s"] = self._ema(
            "Episode/length_s", (steps * mask).sum() / count.clamp(min=1.0) * self.dt, count
        )
        log.update(self.terrain_curriculum.stats())
        log.update(self.command_sampler.range_stats())
        log["Episode/overflowed_worlds"] = self.overflowed.float().sum()

    def _ema(self, key: str, value: Tensor, count: Tensor, rate: float = 0.05) -> Tensor:
        """Running mean of ``value`` over steps with ``count > 0`` (first sample taken as is)."""
        prev = self._ema_state.get(key)
        if prev is None:
            prev = torch.full((), float("nan"), device=self.device)
        new = torch.where(torch.isnan(prev), value, prev + rate * (value - prev))
        self._ema_state[key] = torch.where(count > 0, new, prev)
        return torch.nan_to_num(self._ema_state[key], nan=0.0)

    # ------------------------------------------------------------------ play / evaluation API
    def set_gait(
        self,
        gait: str,
        freq: float | None = None,
        stance: float | None = None,
        height: float | None = None,
        env_ids: Tensor | None = None,
    ) -> None:
        """Fix the gait of ``env_ids`` (all if None) for play/evaluation; resets no longer resample it."""
        self.forced_gait = True
        self.gait.set(env_ids, gait, freq=freq, stance=stance, height=height)

    def set_groups(self, is_common: Tensor) -> None:
        """Reassign worlds to the common (gait encoder) or adaptive (gait generator) group (play/evaluation).

        ``is_common (N,)`` bool: True = common group (``obs["group"] == 0``, z_t from the gait encoder under the
        actor's ``"group"`` source), False = adaptive group (``obs["group"] == 1``, gait generator). Updates the
        current observation at once. Spawn origins and command sampling of later resets follow the new groups;
        the terrain curriculum's set of active worlds (training only) is left as built.
        """
        mask = torch.as_tensor(is_common, dtype=torch.bool, device=self.device).reshape(self.num_envs)
        self.is_common.copy_(mask)
        self.gait.is_common.copy_(mask)
        self.num_common = int(mask.sum())  # a count from here on: common worlds need not be ids [0, num_common)
        self.obs["group"] = (~self.is_common).float().unsqueeze(-1)

    def set_commands(self, commands: Tensor) -> None:
        """Overwrite the velocity commands (N, 3) (play/evaluation; resampling still happens every segment
        unless ``cfg.commands.resample_time_s`` is raised)."""
        self.commands.copy_(commands.to(self.device).expand_as(self.commands))
        self.obs["command"] = self.commands.clone()

    # ------------------------------------------------------------------ checkpointing of curricula
    def state_dict(self) -> dict:
        return {
            "terrain_curriculum": self.terrain_curriculum.state_dict(),
            "command_sampler": self.command_sampler.state_dict(),
            "gait": self.gait.state_dict(),
        }

    def load_state_dict(self, state: dict) -> None:
        """Restore the curricula and gait clock. A state saved with another ``num_envs`` (resume CPU -> GPU,
        1 -> N GPUs) loads too: per-env tensors are re-initialised, the command grids kept (``TensorState``)."""
        self.terrain_curriculum.load_state_dict(state["terrain_curriculum"], per_env="reinit")
        self.command_sampler.load_state_dict(state["command_sampler"], per_env="reinit")
        self.gait.load_state_dict(state["gait"], per_env="reinit")


def terrain_summary(env: GaitEnv) -> dict[str, float | int]:
    """Sizes that drive the physics cost per world (for benchmarks and logs)."""
    return {
        "ngeom": int(env.mjm.ngeom),
        "nhfield": int(env.mjm.nhfield),
        "hfield_cells": int(np.sum(env.mjm.hfield_nrow * env.mjm.hfield_ncol)),
        "num_boxes": int(env.terrain.num_boxes),
    }
