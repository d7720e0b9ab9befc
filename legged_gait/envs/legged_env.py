"""GaitEnv: the go1_gaits task as an `rsl_rl.env.VecEnv` on the mujoco-warp batch simulator.

The env class assembles; the terms live in `legged_gait.envs.mdp` (gait clock, rewards, commands,
curricula, randomization) and `legged_gait.envs.terrain`. One policy step:

    actions -> PD targets (ctrl view) -> BatchSim.step (captured graph, 4 substeps)
    -> state from the zero-copy views -> gait clock -> terminations -> rewards
    -> masked resets (no index lists, no host sync) -> observations

Everything after the physics (`_post_physics`) is batched torch code without host syncs; on CUDA it is
captured once as a torch CUDA graph (``cfg.sim.graph_env_step``) and replayed every step, so a step costs
three launches (the eager pre-physics writes, the physics graph, the post-physics graph) instead of ~1000.
State that lives across steps is therefore only ever updated in place (``copy_``/``masked_fill_``), never
rebound: a graph replays reads and writes of fixed addresses.

Env ids ``[0, num_common)`` form the common group (flat area, gait encoder, r^c and r^s), the rest the
adaptive group (terrain curriculum, gait generator). Membership is fixed for the whole run.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict
from torch import Tensor

from legged_gait.envs.config import EnvCfg
from legged_gait.envs.mdp.commands import CommandSampler, curriculum_ids
from legged_gait.envs.mdp.curriculum import TERRAIN_TYPES as CURRICULUM_TYPES
from legged_gait.envs.mdp.curriculum import TerrainCurriculum
from legged_gait.envs.mdp.gait import GAIT_NAMES, STANDING_ID, GaitClock
from legged_gait.envs.mdp.randomization import RANDOMIZED_FIELDS, DynamicsRandomizer
from legged_gait.envs.mdp.rewards import RewardManager
from legged_gait.envs.spec import HISTORY_LEN, NUM_ACTIONS, PROPRIO_DIM
from legged_gait.envs.terrain import HeightMap, Terrain, add_terrain_to_spec, generate_terrain
from legged_gait.envs.worlds import apply_worlds
from legged_gait.robots import go1
from legged_gait.sim import BatchSim
from legged_gait.sim.scene import load_robot_spec
from legged_gait.utils.math import quat_from_yaw, quat_to_mat, rotate_inverse, uniform, yaw_from_quat

PENALIZED_SENSORS = tuple(f"{leg}_{part}_contact" for leg in go1.LEG_NAMES for part in ("thigh", "calf")) + (
    "trunk_contact",
)
#: Why an episode ended (logged per gait): trunk contact, base below ``min_base_height``, lost physics
#: (overflow or non-finite state), time-out.
TERMINATION_CAUSES = ("trunk_contact", "fell", "physics", "time_out")
#: Eager env steps before the post-physics graph is captured (warms the allocator and lazy buffers).
GRAPH_WARMUP_STEPS = 3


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
            backend=cfg.sim.backend,
        )
        self.height_map = HeightMap.from_terrain(self.terrain, device=dev)
        sim = self.sim
        self._foot_force_cols = sim.sensor_slices([f"{f}_force" for f in go1.FOOT_NAMES])  # (4, 3)
        self._foot_vel_cols = sim.sensor_slices([f"{f}_vel" for f in go1.FOOT_NAMES])
        self._penalized_cols = sim.sensor_slices(PENALIZED_SENSORS)  # (9, 3)
        self._trunk_sensor = PENALIZED_SENSORS.index("trunk_contact")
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
        self._all_ids = torch.arange(n, device=dev)
        self._flat_slot = self._all_ids % self.flat_origins.shape[0]
        self.reward_manager = RewardManager.from_cfg(cfg.rewards, self.dt, num_envs=n, device=dev)

        # ---------------------------------------------------------------- buffers
        self.nominal = torch.tensor(go1.NOMINAL_JOINT_POS, dtype=torch.float32, device=dev)
        self.action_scale = torch.tensor(cfg.control.joint_scale(), dtype=torch.float32, device=dev)
        self.home_qpos = torch.tensor(self.mjm.key("home").qpos, dtype=torch.float32, device=dev)
        z3 = lambda: torch.zeros(n, 3, device=dev)  # noqa: E731
        z12 = lambda: torch.zeros(n, 12, device=dev)  # noqa: E731
        self.actions, self.last_actions = z12(), z12()
        self.dof_pos, self.dof_vel, self.last_dof_vel, self.torques = z12(), z12(), z12(), z12()
        self.last_dof_pos = z12()
        self.base_pos, self.base_lin_vel, self.base_ang_vel, self.projected_gravity = z3(), z3(), z3(), z3()
        self.base_quat = torch.zeros(n, 4, device=dev)
        self.base_rot = torch.eye(3, device=dev).repeat(n, 1, 1)
        self.base_height = torch.zeros(n, device=dev)
        self.foot_forces = torch.zeros(n, 4, 3, device=dev)
        self.foot_vel = torch.zeros(n, 4, 3, device=dev)
        self.penalized_contact_forces = torch.zeros(n, len(PENALIZED_SENSORS), 3, device=dev)
        self.commands = z3()
        self.command_held = torch.zeros(n, dtype=torch.bool, device=dev)  # worlds never resampling it (cfg.worlds)
        self.env_origins = z3()
        self.spawn_xy = torch.zeros(n, 2, device=dev)  # where the episode started (terrain curriculum distance)
        self._episode_length_buf = torch.zeros(n, dtype=torch.long, device=dev)
        self.proprio_history = torch.zeros(n, HISTORY_LEN, PROPRIO_DIM, device=dev)
        self.height_scan = torch.zeros(n, 187, device=dev)
        self.time_outs = torch.zeros(n, dtype=torch.bool, device=dev)
        self.overflowed = torch.zeros(n, dtype=torch.bool, device=dev)
        self._lin_track_sum = torch.zeros(n, device=dev)
        self._cmd_speed_sum = torch.zeros(n, device=dev)
        self._contact_sum = torch.zeros(n, device=dev)  # episode sum of the unweighted r^c (gait diagnostics)
        self._term_cause = torch.zeros(n, len(TERMINATION_CAUSES), dtype=torch.bool, device=dev)
        self._push_steps = max(1, int(round(cfg.domain_rand.push_interval_s / self.dt)))
        self.extras: dict = {"log": {}}
        self._ema_state: dict[str, Tensor] = {}
        self.forced_gait = False  # play/eval: keep the gait set by `set_gait`, don't resample on reset
        self._log_keys: list[str] | None = None
        self._post_graph = None  # torch.cuda.CUDAGraph of `_post_physics` (captured at the first step)
        self._graph_out: tuple | None = None
        self._eager_steps = 0
        self.use_env_graph = cfg.sim.graph_env_step and self.device.type == "cuda"

        everyone = torch.ones(n, dtype=torch.bool, device=dev)
        self._reset_where(everyone, log=False)
        self.sim.step()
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

    def step(self, actions: Tensor) -> tuple[TensorDict, Tensor, Tensor, dict]:
        self._pre_physics(actions)
        self.sim.step()
        if not self.use_env_graph:
            return self._post_physics()
        if self._post_graph is None:
            if self._eager_steps < GRAPH_WARMUP_STEPS:  # warm-up: allocator, lazily built buffers, kernels
                self._eager_steps += 1
                return self._post_physics()
            try:
                self._capture_post_physics()
            except RuntimeError as e:  # a capture-unsafe op: say so and run eagerly from here on
                print(f"[GaitEnv] CUDA graph capture of the env step failed, running eagerly: {e}", file=sys.stderr)
                self.use_env_graph, self._post_graph = False, None
                return self._post_physics()
        self._post_graph.replay()
        return self._graph_outputs()

    def _pre_physics(self, actions: Tensor) -> None:
        """Actions -> PD targets and the external force (eager: a few kernels)."""
        cfg = self.cfg
        self.last_actions.copy_(self.actions)
        self.actions.copy_(actions.clamp(-cfg.control.clip_actions, cfg.control.clip_actions))
        self.last_dof_vel.copy_(self.dof_vel)
        self.last_dof_pos.copy_(self.dof_pos)
        self.sim.ctrl.copy_(self.nominal + self.action_scale * self.actions)
        self.randomizer.apply_external_force(self.base_pos, self.base_rot)

    def _capture_post_physics(self) -> None:
        """Capture `_post_physics` as a torch CUDA graph. The physics of this step has been launched (it is
        not executed by capturing); the caller replays the graph right after, which performs this step."""
        graph = torch.cuda.CUDAGraph()
        with torch.cuda.graph(graph, stream=torch.cuda.current_stream(self.device)):
            out = self._post_physics()
        self._post_graph = graph
        obs, rewards, dones, extras = out
        self._graph_out = (obs, rewards, dones, extras)

    def _graph_outputs(self) -> tuple[TensorDict, Tensor, Tensor, dict]:
        """Copies of the graph's output buffers (they are overwritten by the next replay; rsl-rl keeps
        references to observations across a step)."""
        obs, rewards, dones, extras = self._graph_out
        out_extras = {k: v.clone() for k, v in extras.items() if k != "log"}
        log_buf = extras["log_buffer"].clone()
        out_extras["log"] = {k: log_buf[i] for i, k in enumerate(self._log_keys)}
        out_extras.pop("log_buffer")
        return obs.clone(), rewards.clone(), dones.clone(), out_extras

    def _post_physics(self) -> tuple[TensorDict, Tensor, Tensor, dict]:
        """State, terminations, rewards, resets, commands, pushes and observations of the step just simulated."""
        cfg = self.cfg
        self.episode_length_buf += 1
        self.gait.step()
        self._refresh_state()

        # terminations
        trunk_force = torch.linalg.norm(self.penalized_contact_forces[:, self._trunk_sensor], dim=-1)
        self.overflowed = self.sim.overflowed()
        nonfinite = ~torch.isfinite(self.sim.qpos).all(dim=1) | ~torch.isfinite(self.sim.qvel).all(dim=1)
        fell = self.base_height < cfg.termination.min_base_height
        trunk = trunk_force > cfg.termination.trunk_contact_force
        terminated = trunk | self.overflowed | nonfinite | fell
        self.time_outs = (self.episode_length_buf >= self.max_episode_length) & ~terminated
        dones = terminated | self.time_outs
        self._term_cause.copy_(torch.stack([trunk, fell, self.overflowed | nonfinite, self.time_outs], dim=-1))

        # rewards (before reset: they score the transition that just happened)
        rewards = self.reward_manager.compute(self)
        if cfg.rewards.total == "sum" and cfg.rewards.termination_penalty > 0.0:
            rewards = rewards - cfg.rewards.termination_penalty * terminated.float()
        rewards = torch.where(nonfinite | self.overflowed, torch.zeros_like(rewards), rewards)
        raw = self.reward_manager.raw
        self.command_sampler.accumulate(raw["tracking_lin_vel"], raw["tracking_ang_vel"])
        self._lin_track_sum += raw["tracking_lin_vel"]
        self._cmd_speed_sum += torch.linalg.norm(self.commands[:, :2], dim=-1)
        if "gait_contact" in raw:
            self._contact_sum += raw["gait_contact"]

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
        if self.use_env_graph:  # one buffer for all logged scalars: one copy per step instead of one per scalar
            log = self.extras["log"]
            self._log_keys = list(log)
            self.extras["log_buffer"] = torch.stack([log[k].float() for k in self._log_keys])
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
        if self.has_terrain:
            yaw = yaw_from_quat(self.base_quat)
            self.height_scan.copy_(self.base_pos[:, 2:3] - self.height_map.scan(self.base_pos, yaw))
            self.base_height.copy_(self.base_pos[:, 2] - self.height_map.query(self.base_pos[:, :2]))
        else:  # the plane at z = 0: no lookups (they were ~45 % of the flat task's torch work)
            self.height_scan.copy_(self.base_pos[:, 2:3].expand_as(self.height_scan))
            self.base_height.copy_(self.base_pos[:, 2])
        if reset_mask is not None:
            # worlds reset this step: their previous-step buffers restart from the new state; sensor readings
            # (contact forces, foot velocities) are refreshed by the next physics step
            m = reset_mask.unsqueeze(-1)
            self.last_dof_vel.copy_(torch.where(m, self.dof_vel, self.last_dof_vel))
            self.last_dof_pos.copy_(torch.where(m, self.dof_pos, self.last_dof_pos))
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
        ext_force_b = rotate_inverse(self.base_rot, d.ext_force)  # the force is drawn in the world frame
        privileged = torch.cat(
            [self.base_lin_vel, self.foot_forces.flatten(1), ext_force_b, d.ext_point], dim=-1
        )  # (N, 21): base lin vel, foot contact forces (world), external force and its point (base frame)
        scan = self.height_scan.clone()
        if self.cfg.noise.enabled:
            scan = scan + (2 * torch.rand_like(scan) - 1) * self.cfg.noise.height_scan * self.cfg.noise.level
        self.obs = TensorDict(
            {
                "proprio": proprio,
                # copies: rsl-rl keeps a reference to these observations until after the next step, which updates
                # the history buffer in place (a view would hand PPO the next step's history for this action)
                "proprio_history": self.proprio_history.flatten(1).clone(),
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
        # terrain curriculum from the episode that just ended (adaptive group): distance from the spawn point
        if self.has_terrain:
            steps = self.episode_length_buf.clamp(min=1).float()
            lin = self._lin_track_sum / steps
            dist = torch.linalg.norm(self.base_pos[:, :2] - self.spawn_xy, dim=-1)
            cmd_dist = self._cmd_speed_sum * self.dt
            up, down = self.terrain_curriculum.judge(lin, dist, cmd_dist)
            ran = self.episode_length_buf > 0
            self.terrain_curriculum.update(self._all_ids, up & mask & ran, down & mask & ran)

        # origins: adaptive envs on their tile, common envs on the flat area
        if self.has_terrain:
            tile = self.tile_origins[self.terrain_curriculum.levels, self.terrain_curriculum.types]
            origin = torch.where(self.is_common.unsqueeze(-1), self.flat_origins[self._flat_slot], tile)
        else:
            origin = torch.zeros(n, 3, device=dev)
        self.env_origins.copy_(torch.where(mask.unsqueeze(-1), origin, self.env_origins))

        # new state
        ic = cfg.init
        xy = self.env_origins[:, :2] + uniform((n, 2), -ic.xy_noise, ic.xy_noise, dev)
        self.spawn_xy.copy_(torch.where(mask.unsqueeze(-1), xy, self.spawn_xy))
        ground = self.height_map.query(xy) if self.has_terrain else torch.zeros(n, device=dev)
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
        self.actions.masked_fill_(m1, 0.0)
        self.last_actions.masked_fill_(m1, 0.0)
        self.episode_length_buf.masked_fill_(mask, 0)
        for acc in (self._lin_track_sum, self._cmd_speed_sum, self._contact_sum):
            acc.masked_fill_(mask, 0.0)

    def _resample_commands(self, mask: Tensor) -> None:
        mask = mask & ~self.command_held  # held commands (cfg.worlds) survive segments and resets
        cids = curriculum_ids(self.gait.gait_id, self.is_common, self.terrain_curriculum.agile)
        self.command_sampler.finish_segment_where(mask & (self.episode_length_buf > 0))
        new = self.command_sampler.sample_where(mask, cids)
        self.commands.copy_(torch.where(mask.unsqueeze(-1), new, self.commands))

    def _log_episodes(self, mask: Tensor) -> None:
        """Episode statistics into ``extras["log"]`` as 0-dim tensors (no host sync).

        The runner averages ``extras["log"]`` over the steps of an iteration, most of which end no episode;
        episode quantities are therefore logged as a running mean (EMA over finished episodes, updated only
        on steps where some env of the selection finished), curriculum quantities as they are.

        Per gait (``walk`` .. ``bound``, ``standing``) and for the adaptive group: episode length [s],
        tracking (mean unweighted r^g_lin), contact-schedule match (mean unweighted r^c, 0 = perfect, common
        gaits only) and the fraction of episodes that ended by each cause (``TERMINATION_CAUSES``).
        """
        log = self.extras["log"]
        count = mask.float().sum()
        for key, value in self.reward_manager.reset_where(mask).items():
            log[key] = self._ema(key, value, count)
        steps = self.episode_length_buf.clamp(min=1).float()
        lin = self._lin_track_sum / steps
        contact = self._contact_sum / steps
        groups = {name: self.is_common & (self.gait.gait_id == gid) for gid, name in enumerate(GAIT_NAMES)}
        groups["standing"] = self.is_common & (self.gait.gait_id == STANDING_ID)
        groups["adaptive"] = ~self.is_common
        causes = self._term_cause.float()
        for name, sel in groups.items():
            w = (mask & sel).float()
            c = w.sum()
            cc = c.clamp(min=1.0)
            log[f"Gait_Tracking/{name}"] = self._ema(f"Gait_Tracking/{name}", (lin * w).sum() / cc, c)
            log[f"Gait_Length_s/{name}"] = self._ema(f"Gait_Length_s/{name}", (steps * w).sum() / cc * self.dt, c)
            if name not in ("adaptive", "standing"):
                log[f"Gait_Contact/{name}"] = self._ema(f"Gait_Contact/{name}", (contact * w).sum() / cc, c)
            ends = (causes * w.unsqueeze(-1)).sum(0) / cc
            for i, cause in enumerate(TERMINATION_CAUSES):
                log[f"Termination_{cause}/{name}"] = self._ema(f"Termination_{cause}/{name}", ends[i], c)
        log["Episode/length_s"] = self._ema(
            "Episode/length_s", (steps * mask).sum() / count.clamp(min=1.0) * self.dt, count
        )
        ends = (causes * mask.float().unsqueeze(-1)).sum(0) / count.clamp(min=1.0)
        for i, cause in enumerate(TERMINATION_CAUSES):
            log[f"Episode/termination_{cause}"] = self._ema(f"Episode/termination_{cause}", ends[i], count)
        log.update(self.terrain_curriculum.stats())
        log.update(self.command_sampler.range_stats())
        log["Episode/overflowed_worlds"] = self.overflowed.float().sum()

    def _ema(self, key: str, value: Tensor, count: Tensor, rate: float = 0.05) -> Tensor:
        """Running mean of ``value`` over steps with ``count > 0`` (first sample taken as is). The state is
        updated in place (it is read again by the next captured step)."""
        prev = self._ema_state.get(key)
        if prev is None:  # a normal tensor even when first made under inference mode: later steps update it in place
            with torch.inference_mode(False):
                prev = self._ema_state[key] = torch.full((), float("nan"), device=self.device)
        new = torch.where(torch.isnan(prev), value, prev + rate * (value - prev))
        prev.copy_(torch.where(count > 0, new, prev))
        return torch.nan_to_num(prev, nan=0.0)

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
        self._set_obs("gait", self.gait.gait_obs())  # the current observation shows the new gait at once
        self._set_obs("camp_cond", self.gait.camp_cond())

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
        self._set_obs("group", (~self.is_common).float().unsqueeze(-1))

    def set_commands(self, commands: Tensor) -> None:
        """Overwrite the velocity commands (N, 3) (play/evaluation; resampling still happens every segment
        unless ``cfg.commands.resample_time_s`` is raised)."""
        self.commands.copy_(commands.to(self.device).expand_as(self.commands))
        self._set_obs("command", self.commands.clone())

    def _set_obs(self, key: str, value: Tensor) -> None:
        """Overwrite one observation group now: in place once the step is graph-captured (the graph keeps writing
        the captured buffer), else by rebinding (observations made under ``torch.inference_mode`` cannot be
        written in place outside it)."""
        if self._post_graph is not None:
            self.obs[key].copy_(value)
        else:
            self.obs[key] = value

    # ------------------------------------------------------------------ checkpointing of curricula
    #: Per-env episode state restored on resume, so that the episodes in flight continue under the commands,
    #: origins and spawn points they were scored against (``episode_length_buf`` included).
    _EPISODE_STATE = ("commands", "env_origins", "spawn_xy", "episode_length_buf", "_lin_track_sum", "_cmd_speed_sum")

    def state_dict(self) -> dict:
        return {
            "terrain_curriculum": self.terrain_curriculum.state_dict(),
            "command_sampler": self.command_sampler.state_dict(),
            "gait": self.gait.state_dict(),
            "episode": {name: getattr(self, name).clone() for name in self._EPISODE_STATE},
        }

    def load_state_dict(self, state: dict) -> None:
        """Restore the curricula, gait clock and episode state. A state saved with another ``num_envs`` (resume
        CPU -> GPU, 1 -> N GPUs) loads too: per-env tensors are re-initialised, the command grids kept
        (``TensorState``), episodes start afresh."""
        self.terrain_curriculum.load_state_dict(state["terrain_curriculum"], per_env="reinit")
        self.command_sampler.load_state_dict(state["command_sampler"], per_env="reinit")
        self.gait.load_state_dict(state["gait"], per_env="reinit")
        episode = state.get("episode", {})  # absent in checkpoints written before it existed
        if all(v.shape[0] == self.num_envs for v in episode.values()):  # other num_envs: episodes start afresh
            for name, value in episode.items():
                getattr(self, name).copy_(value.to(self.device))
            self._set_obs("command", self.commands.clone())


def terrain_summary(env: GaitEnv) -> dict[str, float | int]:
    """Sizes that drive the physics cost per world (for benchmarks and logs)."""
    return {
        "ngeom": int(env.mjm.ngeom),
        "nhfield": int(env.mjm.nhfield),
        "hfield_cells": int(np.sum(env.mjm.hfield_nrow * env.mjm.hfield_ncol)),
        "num_boxes": int(env.terrain.num_boxes),
    }
