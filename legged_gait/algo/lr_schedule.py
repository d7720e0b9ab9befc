"""rsl-rl's adaptive-KL learning rate of PPO, computed on the host (rsl-rl's code) or on the device.

rsl-rl's rule, after each PPO mini-batch: KL > 2 * desired_kl divides the rate by 1.5 (not below 1e-5),
0 < KL < desired_kl / 2 multiplies it by 1.5 (not above 1e-2). On the host the KL is read every mini-batch (a sync
on CUDA). On the device the same comparisons in float64 give the same rates from a device tensor that a fused
optimizer reads directly, so the mini-batch loop never waits for the GPU (:class:`~legged_gait.algo.camp_ppo.CAMPPPO`
reads the rate once per update, to log it). With several ranks the KL is the ranks' mean and rank 0 decides.
"""

from __future__ import annotations

import torch

from legged_gait.algo.optim import lr_accepts_tensor

LR_MIN, LR_MAX, LR_FACTOR = 1e-5, 1e-2, 1.5


class AdaptiveKLRate:
    """The rate's state: a host float (rsl-rl's ``learning_rate``) and its float64 device copy.

    ``active`` (passed by the owner, which knows its ``schedule`` and ``desired_kl``): the device schedule is in use,
    so the device tensor is the truth and the host float is read from it."""

    def __init__(self, optimizer: torch.optim.Optimizer, value: float, device: str | torch.device) -> None:
        self.optimizer = optimizer
        self.host = float(value)
        self.rate = torch.tensor(self.host, dtype=torch.float64, device=device)  # the schedule's state
        self.opt_rate = torch.tensor(self.host, dtype=torch.float32, device=device)  # what fused kernels read

    def read(self, active: bool) -> float:
        """The current rate (a host sync when ``active`` on CUDA)."""
        return float(self.rate) if active else self.host

    def set(self, value: float, active: bool) -> None:
        self.host = float(value)
        self.rate.fill_(self.host)
        self.bind(active)

    def bind(self, active: bool) -> None:
        """Give the optimizer the schedule's rate: the device tensor itself where its kernels read one there (fused),
        else a host float (free on the CPU, a sync on CUDA). Called again after an optimizer state load, which
        replaces the groups' rates by the checkpoint's (rsl-rl goes on from ``learning_rate``)."""
        if not active:
            return
        if lr_accepts_tensor(self.optimizer):
            self.opt_rate.copy_(self.rate)
            lr: float | torch.Tensor = self.opt_rate
        else:
            lr = float(self.rate)
        for group in self.optimizer.param_groups:
            group["lr"] = lr

    def step(self, kl_mean: torch.Tensor, desired_kl: float, active: bool, rank: int, world_size: int) -> None:
        """One application of the rule to the (rank-averaged) mean KL ``kl_mean``."""
        multi = world_size > 1
        if active:
            if rank == 0:
                down = (self.rate / LR_FACTOR).clamp(min=LR_MIN)
                up = (self.rate * LR_FACTOR).clamp(max=LR_MAX)
                grow = (desired_kl / 2.0 > kl_mean) & (kl_mean > 0.0)
                self.rate.copy_(torch.where(kl_mean > desired_kl * 2.0, down, torch.where(grow, up, self.rate)))
            if multi:
                torch.distributed.broadcast(self.rate, src=0)
            self.bind(active)
            return
        if rank == 0:
            if kl_mean > desired_kl * 2.0:
                self.host = max(LR_MIN, self.host / LR_FACTOR)
            elif desired_kl / 2.0 > kl_mean > 0.0:
                self.host = min(LR_MAX, self.host * LR_FACTOR)
        if multi:
            lr = torch.tensor(self.host, dtype=torch.float64, device=self.rate.device)  # exact (rsl-rl: fp32)
            torch.distributed.broadcast(lr, src=0)
            self.host = lr.item()
        self.rate.fill_(self.host)
        for group in self.optimizer.param_groups:
            group["lr"] = self.host
