"""Checkpointing of objects whose state is a fixed set of tensor attributes (curricula, gait clock)."""

from __future__ import annotations

from torch import Tensor


class TensorState:
    """Mixin: ``state_dict()`` / ``load_state_dict()`` over the tensor attributes named in ``_STATE``.

    The owner defines ``_STATE: tuple[str, ...]`` and ``device``; loading moves tensors to that device and
    dtype, copies in place (so views and references stay valid) and rejects shape mismatches by name.
    """

    _STATE: tuple[str, ...] = ()

    def state_dict(self) -> dict[str, Tensor]:
        """Copies of the state tensors."""
        return {name: getattr(self, name).clone() for name in self._STATE}

    def load_state_dict(self, state: dict[str, Tensor]) -> None:
        """Restore from ``state_dict()`` (same sizes, e.g. the same num_envs)."""
        for name in self._STATE:
            cur = getattr(self, name)
            value = state[name].to(device=self.device, dtype=cur.dtype)
            if value.shape != cur.shape:
                raise ValueError(
                    f"{type(self).__name__}.load_state_dict: {name} has shape {tuple(value.shape)}, "
                    f"not {tuple(cur.shape)}"
                )
            cur.copy_(value)
