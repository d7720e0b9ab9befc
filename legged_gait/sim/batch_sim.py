"""Batched MuJoCo on NVIDIA Warp (mujoco-warp), exposed to torch without copies.

`BatchSim` wraps one `mujoco.MjModel` as a mujoco-warp `Model`/`Data` pair with ``nworld = num_envs``
and gives torch views (``wp.to_torch``, shared memory) of the state and outputs the env needs. Writes into
these views are writes into the simulator: ``sim.ctrl[:] = targets`` is the whole actuation path.

On CUDA, the ``decimation`` physics substeps are captured once as a CUDA graph and replayed by `step()`.
The masked world reset is plain torch code on the views (a few ``torch.where`` writes of the state that the
next step starts from), so it costs a handful of elementwise kernels and can itself be captured in the
env's torch CUDA graph. torch and warp share one CUDA stream, so no synchronisation is needed between the
env's tensor code and the physics. On the CPU (tests, CI) the same calls run eagerly on Warp's CPU device.
"""

from __future__ import annotations

import mujoco
import torch
import warp as wp

wp.config.log_level = wp.LOG_WARNING  # before warp initialises: no banner, no per-module load lines

import mujoco_warp as mjw  # noqa: E402

from legged_gait.sim.base import SimArgs, SimBase  # noqa: E402

# Overflow bits that mean lost contacts/constraints (the world's physics is wrong until it is reset).
# ITERATIONS / LS_ITERATIONS only say the solver used all its iterations; they are not data loss.
LOST_DATA_OVERFLOW = int(
    mjw.OverflowType.NEFC
    | mjw.OverflowType.NJMAX_NNZ
    | mjw.OverflowType.BROADPHASE
    | mjw.OverflowType.NARROWPHASE
    | mjw.OverflowType.CCD
    | mjw.OverflowType.HFIELD
    | mjw.OverflowType.CONTACT_MATCH
    | mjw.OverflowType.NVMAX
    | mjw.OverflowType.EPA_HORIZON
)


def _warp_device(device: str | torch.device) -> str:
    dev = torch.device(device)
    if dev.type == "cuda":
        return f"cuda:{dev.index or 0}"
    if dev.type == "cpu":
        return "cpu"
    raise ValueError(f"device: {device!r} is not supported; use 'cpu' or 'cuda[:N]'")


class BatchSim(SimBase):
    """`num_envs` copies of one MuJoCo model stepped together on one device.

    Args:
        mjm: the compiled host model (build it with `mujoco.MjSpec` so terrain can be added first).
        num_envs: number of worlds.
        device: ``"cuda:0"`` or ``"cpu"``.
        args: the options (`SimArgs`); this backend reads ``decimation``, ``nconmax``, ``njmax``,
            ``randomized_fields`` and ``use_graph`` (ignored on the CPU).

    Torch views (all shaped ``(num_envs, ...)``, float32 unless said): ``qpos (N, nq)``, ``qvel (N, nv)``,
    ``qacc (N, nv)``, ``ctrl (N, nu)``, ``actuator_force (N, nu)``, ``xpos (N, nbody, 3)``,
    ``xquat (N, nbody, 4)`` (w, x, y, z), ``site_xpos (N, nsite, 3)``, ``sensordata (N, nsensordata)``,
    ``xfrc_applied (N, nbody, 6)`` (force, torque in world frame, applied at the body's COM),
    ``overflow (N,)`` int32 bitmask of `mujoco_warp.OverflowType` since the world's last reset
    (`overflowed()` tells which worlds lost contacts or constraints and must be reset).

    The mujoco-warp backend; build it with `legged_gait.sim.make_sim` (``backend="warp"``, or ``"auto"`` on CUDA).
    """

    backend = "warp"

    def __init__(
        self,
        mjm: mujoco.MjModel,
        num_envs: int,
        device: str,
        args: SimArgs,
    ) -> None:
        args.check(num_envs)
        decimation, nconmax, njmax = args.decimation, args.nconmax, args.njmax
        randomized_fields, use_graph = args.randomized_fields, args.use_graph
        self.mjm = mjm
        self.num_envs = num_envs
        self.decimation = decimation
        self.torch_device = torch.device(device)
        self.wp_device = _warp_device(device)
        self.is_cuda = self.torch_device.type == "cuda"
        self.use_graph = use_graph and self.is_cuda

        wp.init()
        self._stream = None
        with wp.ScopedDevice(self.wp_device):
            if self.is_cuda:
                # one stream for torch and warp: env tensor code and physics are ordered without syncs
                self._stream = wp.get_stream(self.wp_device)
                torch.cuda.set_stream(wp.stream_to_torch(self._stream))
            self.model = mjw.put_model(mjm, batch_sizes={f: num_envs for f in randomized_fields})
            self.model.opt.warn_overflow = 0  # overflow is reported per world through `overflow`, not printed
            self.data = mjw.make_data(mjm, nworld=num_envs, nconmax=nconmax, njmax=njmax)
        self.nconmax, self.njmax = nconmax, njmax

        d = self.data
        self.qpos = wp.to_torch(d.qpos)
        self.qvel = wp.to_torch(d.qvel)
        self.qacc = wp.to_torch(d.qacc)
        self.qacc_warmstart = wp.to_torch(d.qacc_warmstart)
        self.qfrc_applied = wp.to_torch(d.qfrc_applied)
        self.time = wp.to_torch(d.time)
        self.act = wp.to_torch(d.act) if mjm.na > 0 else None
        self.ctrl = wp.to_torch(d.ctrl)
        self.actuator_force = wp.to_torch(d.actuator_force)
        self.xpos = wp.to_torch(d.xpos)
        self.xquat = wp.to_torch(d.xquat)
        self.site_xpos = wp.to_torch(d.site_xpos)
        self.sensordata = wp.to_torch(d.sensordata)
        self.xfrc_applied = wp.to_torch(d.xfrc_applied)
        self.overflow = wp.to_torch(d.overflow)
        self.model_fields = {f: wp.to_torch(getattr(self.model, f)) for f in randomized_fields}

        # defaults of per-world fields, to randomize around (kept on the device)
        self.default_fields = {f: v.clone() for f, v in self.model_fields.items()}

        self._step_graph = None
        self._forward_graph = None
        self._compile()

    # names -> indices, sensor() and sensor_slices(): `SimBase`

    # ------------------------------------------------------------------ stepping
    def _physics(self) -> None:
        for _ in range(self.decimation):
            mjw.step(self.model, self.data)

    def _compile(self) -> None:
        """Compile kernels (first call) and, on CUDA, capture the step graph."""
        with wp.ScopedDevice(self.wp_device):
            mjw.reset_data(self.model, self.data)  # every world at the model defaults (qpos0), once
            self._physics()
            mjw.reset_data(self.model, self.data)
            mjw.forward(self.model, self.data)
            mjw.reset_data(self.model, self.data)
            if self.use_graph:
                with wp.ScopedCapture(device=self.wp_device, stream=self._stream) as cap:
                    self._physics()
                self._step_graph = cap.graph
                with wp.ScopedCapture(device=self.wp_device, stream=self._stream) as cap:
                    mjw.forward(self.model, self.data)
                self._forward_graph = cap.graph

    def step(self) -> None:
        """Advance every world by ``decimation`` physics steps with the current ``ctrl``."""
        if self._step_graph is not None:
            wp.capture_launch(self._step_graph, stream=self._stream)
        else:
            with wp.ScopedDevice(self.wp_device):
                self._physics()

    def forward(self, mask: torch.Tensor | None = None) -> None:
        """Recompute derived quantities (kinematics, contacts, sensors, actuator forces) from the current state.

        ``mask (N,)`` names the worlds that need it (e.g. those just reset); on the GPU every world is recomputed
        (one captured graph, no host sync), so the sensors of the others then describe their current state
        rather than the start of the last substep: read what you need from those before. Integrates nothing.
        """
        if self._forward_graph is not None:
            wp.capture_launch(self._forward_graph, stream=self._stream)
        else:
            with wp.ScopedDevice(self.wp_device):
                mjw.forward(self.model, self.data)

    def reset_where(
        self, mask: torch.Tensor, qpos: torch.Tensor, qvel: torch.Tensor, ctrl: torch.Tensor | None = None
    ) -> None:
        """Reset the worlds where ``mask (N,)`` is True to ``qpos (N, nq)``, ``qvel (N, nv)`` and ``ctrl (N, nu)``
        (zero if None); rows of other worlds are ignored and those worlds are left untouched.

        Writes everything the next step starts from: qpos, qvel, ctrl, activations, the solver's warm start,
        applied forces, time and the overflow flags. Contacts, constraints and sensors are recomputed from
        these by `forward()` or the next `step()` (until then the reset worlds' derived quantities are stale).
        Pure torch on the views: no index lists, no host sync, no kernel over unrelated arrays (capturable in a
        CUDA graph).
        """
        m = mask.unsqueeze(-1)
        # one kernel per array: where(out=) writes the views in place (no temporary and copy)
        torch.where(m, qpos, self.qpos, out=self.qpos)
        torch.where(m, qvel, self.qvel, out=self.qvel)
        if ctrl is None:
            self.ctrl.masked_fill_(m, 0.0)
        else:
            torch.where(m, ctrl, self.ctrl, out=self.ctrl)
        self.qacc_warmstart.masked_fill_(m, 0.0)
        self.qfrc_applied.masked_fill_(m, 0.0)
        self.xfrc_applied.masked_fill_(m.unsqueeze(-1), 0.0)
        self.time.masked_fill_(mask, 0.0)
        self.overflow.masked_fill_(mask, 0)
        if self.act is not None:
            self.act.masked_fill_(m, 0.0)

    def overflowed(self) -> torch.Tensor:
        """``(N,)`` bool: worlds that lost contacts or constraints (buffer overflow) since their last reset.

        Solver-iteration flags (the solver ran all its iterations) are not counted: the state stays valid.
        """
        return (self.overflow & LOST_DATA_OVERFLOW) != 0
