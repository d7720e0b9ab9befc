"""Checkpointing of objects whose state is a fixed set of tensor attributes (curricula, gait clock)."""

from __future__ import annotations

import warnings
from typing import Literal

import torch
from torch import Tensor


class TensorState:
    """Mixin: ``state_dict()`` / ``load_state_dict()`` over the tensor attributes named in ``_STATE``.

    The owner defines ``_STATE: tuple[str, ...]``, ``device`` and (for per-env state) ``num_envs``; loading moves
    tensors to that device and dtype, copies in place (so views and references stay valid) and rejects shape
    mismatches by name.

    **Another env count** (resuming with another ``num_envs``: CPU -> GPU, 1 -> N GPUs; ``per_env="reinit"``, as
    ``GaitEnv.load_state_dict`` passes; the default ``"error"`` rejects it like any shape mismatch): a *per-env*
    tensor, one whose leading dimension is ``num_envs`` now and was another count in the saved state (other
    dimensions equal), is **re-initialised**: it keeps the value the owner's constructor gave it for the new env
    count (e.g. fresh terrain levels, gait clocks, tracking accumulators), with a ``UserWarning`` naming the
    tensors. Remapping old envs onto new ones is not attempted: which env belongs to which group, terrain column or
    gait is laid out from the env count, so an old env's row need not fit the new env of the same index. State that
    is not per env (the command grid weights per curriculum, levels per type) is restored as usual.
    """

    _STATE: tuple[str, ...] = ()
    device: torch.device  # the owner's

    def state_dict(self) -> dict[str, Tensor]:
        """Copies of the state tensors."""
        return {name: getattr(self, name).clone() for name in self._STATE}

    def _is_per_env_resize(self, cur: Tensor, saved: Tensor) -> bool:
        num_envs = getattr(self, "num_envs", None)
        return (
            num_envs is not None
            and cur.ndim >= 1
            and saved.ndim == cur.ndim
            and cur.shape[0] == num_envs
            and saved.shape[0] != num_envs
            and tuple(saved.shape[1:]) == tuple(cur.shape[1:])
        )

    def load_state_dict(self, state: dict[str, Tensor], per_env: Literal["error", "reinit"] = "error") -> list[str]:
        """Restore from ``state_dict()``. With ``per_env="reinit"``, per-env tensors of a saved state with another
        env count are re-initialised (see the class docstring) and their names returned; every other shape mismatch
        raises ``ValueError`` naming the tensor."""
        if per_env not in ("error", "reinit"):
            raise ValueError(f"per_env: {per_env!r} is not allowed; choose 'error' or 'reinit'")
        reinit, old_n = [], None
        missing = [name for name in self._STATE if name not in state]
        if missing:  # state added after the checkpoint was written: keeps the constructor's value
            warnings.warn(
                f"{type(self).__name__}: saved state lacks {', '.join(missing)} (an older checkpoint); kept as built",
                stacklevel=2,
            )
        for name in self._STATE:
            if name in missing:
                continue
            cur = getattr(self, name)
            value = state[name].to(device=self.device, dtype=cur.dtype)
            if value.shape != cur.shape:
                if per_env == "reinit" and self._is_per_env_resize(cur, value):
                    reinit.append(name)
                    old_n = value.shape[0]
                    continue
                raise ValueError(
                    f"{type(self).__name__}.load_state_dict: {name} has shape {tuple(value.shape)}, "
                    f"not {tuple(cur.shape)}"
                )
            cur.copy_(value)
        if reinit:
            warnings.warn(
                f"{type(self).__name__}: saved state has {old_n} envs, this one {self.num_envs}: per-env "  # type: ignore[attr-defined]
                f"{', '.join(reinit)} re-initialised"
                + (
                    f", {', '.join(n for n in self._STATE if n not in reinit and n not in missing)} restored"
                    if len(reinit) + len(missing) < len(self._STATE)
                    else ""
                ),
                stacklevel=2,
            )
        return reinit
