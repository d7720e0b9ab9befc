"""Test scaffolding for legged_gait.algo: a physics-free rsl-rl VecEnv, a synthetic CAMP dataset, a small config.

``DummyEnv`` has exactly the observation groups and dims of docs/architecture.md and a learnable structure:

* joints follow first-order dynamics towards the PD target ``nominal + 0.25 * action``; joint velocity is the
  finite difference, the base angular velocity a fixed function of the hip velocities;
* ``base_lin_vel`` is a fixed linear function of the joint velocities in ``proprio_history`` (learnable by the
  STMEnc + estimator);
* ``camp_state`` = (joint pos, joint vel, base lin vel, base ang vel) and ``camp_cond`` = (phi_2..4, stance, f);
* episodes time out after ``max_episode_length`` steps (staggered), ``extras`` holds ``time_outs``, ``log`` and
  ``camp_terminal_state`` (the state before the reset of done envs); the first half of the envs is group 0
  (common), the second half group 1 (adaptive);
* ``state_dict()`` / ``load_state_dict()`` hold a curriculum counter (to test checkpointing of env state).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from legged_gait.algo.config import TrainCfg
from legged_gait.envs.spec import OBSERVATION_DIMS
from legged_gait.robots import go1

OBS_DIMS = OBSERVATION_DIMS
HISTORY = 5
# phi_2, phi_3, phi_4, phi_stance of walk, trot, pace, pronk, bound (paper Table II)
GAITS = torch.tensor(
    [
        [0.5, 0.25, 0.75, 0.75],
        [0.5, 0.5, 0.0, 0.5],
        [0.5, 0.0, 0.5, 0.5],
        [0.0, 0.0, 0.0, 0.5],
        [0.0, 0.5, 0.5, 0.5],
    ]
)


class DummyEnv(VecEnv):
    """Batched torch-only env; ``fail_after_steps`` makes ``step`` raise (to test save-on-interrupt)."""

    def __init__(
        self,
        num_envs: int = 16,
        device: str = "cpu",
        max_episode_length: int = 40,
        seed: int = 0,
        fail_after_steps: int | None = None,
    ) -> None:
        self.num_envs = num_envs
        self.num_actions = 12
        self.max_episode_length = max_episode_length
        self.device = device
        self.cfg = {"task": "dummy"}
        self.dt = go1.POLICY_DT
        self.fail_after_steps = fail_after_steps
        self.steps_taken = 0
        self.curriculum_level = 0
        self.rng = torch.Generator(device="cpu").manual_seed(seed)
        self.nominal = torch.tensor(go1.NOMINAL_JOINT_POS, dtype=torch.float32, device=device)
        self.velocity_map = (0.05 * torch.randn(12, 3, generator=self.rng)).to(device)
        self.group = (torch.arange(num_envs, device=device) >= num_envs // 2).float().unsqueeze(-1)
        self.height_scan = (0.05 * torch.randn(num_envs, 187, generator=self.rng)).to(device)
        n = num_envs
        self.q = self.nominal.expand(n, 12).clone()
        self.qd = torch.zeros(n, 12, device=device)
        self.history = torch.zeros(n, HISTORY, 42, device=device)
        self.phase = torch.zeros(n, device=device)
        self.gait_params = torch.zeros(n, 4, device=device)
        self.freq = torch.ones(n, device=device)
        self.height_cmd = torch.full((n,), 0.3, device=device)
        self.command = torch.zeros(n, 3, device=device)
        self.external = torch.zeros(n, 18, device=device)
        self.episode_length_buf = torch.zeros(n, dtype=torch.long, device=device)
        self._reset(torch.ones(n, dtype=torch.bool, device=device))
        self.episode_length_buf = torch.randint(0, max_episode_length, (n,), generator=self.rng).to(device)

    # ---------------------------------------------------------------- helpers
    def _rand(self, *shape: int) -> torch.Tensor:
        return torch.rand(*shape, generator=self.rng).to(self.device)

    def base_lin_vel(self) -> torch.Tensor:
        """(N, 3) = mean joint velocity over the history @ fixed map."""
        return self.history[:, :, 18:30].mean(dim=1) @ self.velocity_map

    def base_ang_vel(self) -> torch.Tensor:
        return 0.05 * self.qd[:, [0, 3, 6]]

    def camp_state(self) -> torch.Tensor:
        return torch.cat([self.q, self.qd, self.base_lin_vel(), self.base_ang_vel()], dim=-1)

    def camp_cond(self) -> torch.Tensor:
        return torch.cat([self.gait_params, self.freq.unsqueeze(-1)], dim=-1)

    def _reset(self, mask: torch.Tensor) -> None:
        """Masked, batched reset (no loop over envs)."""
        n = self.num_envs
        m = mask.unsqueeze(-1)
        self.q = torch.where(m, self.nominal + 0.05 * (self._rand(n, 12) - 0.5), self.q)
        self.qd = torch.where(m, torch.zeros_like(self.qd), self.qd)
        self.history = torch.where(mask.view(-1, 1, 1), torch.zeros_like(self.history), self.history)
        self.phase = torch.where(mask, self._rand(n), self.phase)
        gait_id = torch.randint(0, len(GAITS), (n,), generator=self.rng).to(self.device)
        params = GAITS.to(self.device)[gait_id]
        params[:, 3] = 0.25 + 0.5 * self._rand(n)
        self.gait_params = torch.where(m, params, self.gait_params)
        self.freq = torch.where(mask, 1.0 + 3.0 * self._rand(n), self.freq)
        self.command = torch.where(m, 2.0 * self._rand(n, 3) - 1.0, self.command)
        self.external = torch.where(m, self._rand(n, 18) - 0.5, self.external)
        self.episode_length_buf = torch.where(mask, torch.zeros_like(self.episode_length_buf), self.episode_length_buf)
        self.curriculum_level += int(mask.sum())

    # ---------------------------------------------------------------- VecEnv
    def get_observations(self) -> TensorDict:
        n = self.num_envs
        proprio = self.history[:, -1]
        gait = torch.cat(
            [
                torch.sin(2 * torch.pi * self.phase).unsqueeze(-1),
                torch.cos(2 * torch.pi * self.phase).unsqueeze(-1),
                self.gait_params[:, :3],
                self.freq.unsqueeze(-1),
                self.gait_params[:, 3:4],
                self.height_cmd.unsqueeze(-1),
            ],
            dim=-1,
        )
        v = self.base_lin_vel()
        obs = {
            "proprio": proprio,
            "proprio_history": self.history.reshape(n, -1),
            "command": self.command,
            "gait": gait,
            "privileged": torch.cat([v, self.external], dim=-1),
            "height_scan": self.height_scan,
            "group": self.group,
            "camp_state": self.camp_state(),
            "camp_cond": self.camp_cond(),
            "base_lin_vel": v,
        }
        return TensorDict({k: t.clone() for k, t in obs.items()}, batch_size=[n], device=self.device)

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        self.steps_taken += 1
        if self.fail_after_steps is not None and self.steps_taken > self.fail_after_steps:
            raise RuntimeError("DummyEnv: simulated failure")
        a = actions.clamp(-3.0, 3.0)
        scale = 0.25  # the dummy joint-target scale (its dynamics are made up; go1.ACTION_SCALE is the real one)
        q_new = self.q + 0.5 * (self.nominal + scale * a - self.q)
        self.qd = (q_new - self.q) / self.dt
        self.q = q_new
        self.phase = (self.phase + self.freq * self.dt) % 1.0
        gravity = torch.tensor([0.0, 0.0, -1.0], device=self.device).expand(self.num_envs, 3)
        proprio = torch.cat([gravity, self.base_ang_vel(), self.q - self.nominal, self.qd, a], dim=-1)
        self.history = torch.cat([self.history[:, 1:], proprio.unsqueeze(1)], dim=1)

        v = self.base_lin_vel()
        rewards = torch.exp(-(v[:, :2] - self.command[:, :2]).square().sum(-1) / 0.25) - 0.01 * a.square().sum(-1)
        self.episode_length_buf = self.episode_length_buf + 1
        time_outs = self.episode_length_buf >= self.max_episode_length
        terminated = v.norm(dim=-1) > 5.0
        dones = time_outs | terminated
        terminal_state = self.camp_state()
        self._reset(dones)
        extras = {
            "time_outs": time_outs.float(),
            "camp_terminal_state": terminal_state,
            "log": {"/dummy/tracking": rewards.mean(), "/dummy/curriculum_level": float(self.curriculum_level)},
        }
        return self.get_observations(), rewards, dones, extras

    # ---------------------------------------------------------------- curriculum state
    def state_dict(self) -> dict:
        return {"curriculum_level": self.curriculum_level}

    def load_state_dict(self, state: dict) -> None:
        self.curriculum_level = int(state["curriculum_level"])


def write_synthetic_camp_dataset(path: str | Path, clips: int = 4, frames: int = 40, fps: float = 50.0) -> Path:
    """npz in the CAMP dataset format: sinusoidal joint motion per clip, clip-wise gait params."""
    path = Path(path)
    t = np.arange(frames) / fps
    nominal = np.asarray(go1.NOMINAL_JOINT_POS, dtype=np.float64)
    states = np.zeros((clips, frames, 30))
    gait_params = np.zeros((clips, 5))
    names = []
    for c in range(clips):
        f = 2.0 if c % 2 == 0 else 4.0
        g = GAITS[c % len(GAITS)].numpy()
        offsets = np.repeat([0.0, g[0], g[1], g[2]], 3) * 2 * np.pi + np.tile([0.0, 0.5, 1.0], 4)
        arg = 2 * np.pi * f * t[:, None] + offsets[None]
        states[c, :, :12] = nominal + 0.3 * np.sin(arg)
        states[c, :, 12:24] = 0.3 * 2 * np.pi * f * np.cos(arg)
        states[c, :, 24] = 0.5 + 0.2 * c
        gait_params[c] = [g[0], g[1], g[2], g[3], f]
        names.append(f"gait{c % len(GAITS)}_{f:.0f}hz")
    base_pos = np.zeros((clips, frames, 3))
    base_quat = np.zeros((clips, frames, 4))
    base_quat[..., 0] = 1.0
    np.savez(
        path,
        states=states.astype(np.float32),
        base_pos=base_pos.astype(np.float32),
        base_quat=base_quat.astype(np.float32),
        grf=np.zeros((clips, frames, 4, 3), dtype=np.float32),
        gait_params=gait_params.astype(np.float32),
        gait_names=np.array(names),
        speed=np.full(clips, 0.5, dtype=np.float32),
        fps=np.float32(fps),
        joint_names=np.array(go1.JOINT_NAMES),
    )
    return path


def small_train_cfg(dataset_path: str | Path, **algorithm: object) -> dict:
    """rsl-rl train dict from TrainCfg with paper networks but a CPU-sized rollout and discriminator batch."""
    cfg = TrainCfg()
    cfg.runner.num_steps_per_env = 24
    cfg.runner.max_iterations = 100
    cfg.runner.save_interval = 10
    cfg.algorithm.camp.dataset_path = str(dataset_path)
    cfg.algorithm.camp.batch_size = 128
    cfg.algorithm.camp.replay_buffer_size = 4096
    cfg.algorithm.camp.learning_rate = 5e-4
    for key, value in algorithm.items():
        setattr(cfg.algorithm, key, value)
    return cfg.to_rsl_rl_dict()
