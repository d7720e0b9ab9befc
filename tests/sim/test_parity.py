"""mujoco-warp (Warp CPU device) reproduces native MuJoCo on Go1 trajectories: the batch simulator is MuJoCo.

Scenarios over 1 s under constant PD targets (the nominal pose): standing, a drop from 0.55 m with a
10 degree pitch onto the plane, and a landing with the front-left foot on a 8 cm box step. All three run as
three worlds of one BatchSim. Tolerance: base position 2 mm, joint angles 0.01 rad (float32 vs float64;
measured here: 1e-7 m / 1e-6 rad standing and dropping, 0.3 mm / 2.4e-3 rad on the step).
"""

import mujoco
import numpy as np
import torch

from legged_gait.sim import make_sim

T_STEPS, EVERY = 200, 10


def _initial_states(m):
    key = m.key("home").qpos.copy()
    stand = key.copy()
    drop = key.copy()
    drop[2] = 0.55
    drop[3:7] = [0.9961947, 0.0, 0.0871557, 0.0]
    step = key.copy()
    step[0], step[2] = 1.0, 0.40
    return np.stack([stand, drop, step])


def test_warp_matches_native_mujoco(step_scene):
    m = step_scene
    q0 = _initial_states(m)
    ctrl = m.key("home").ctrl.copy()
    native = []
    for q in q0:
        d = mujoco.MjData(m)
        d.qpos[:] = q
        d.ctrl[:] = ctrl
        traj = []
        for _ in range(T_STEPS // EVERY):
            for _ in range(EVERY):
                mujoco.mj_step(m, d)
            traj.append(d.qpos.copy())
        native.append(traj)
    native = np.asarray(native)

    sim = make_sim(m, 3, device="cpu", decimation=EVERY, backend="warp")
    sim.reset_where(
        torch.ones(3, dtype=torch.bool),
        torch.tensor(q0, dtype=torch.float32),
        torch.zeros(3, m.nv),
        torch.tensor(ctrl, dtype=torch.float32).expand(3, -1),
    )
    warp = []
    for _ in range(T_STEPS // EVERY):
        sim.step()
        warp.append(sim.qpos.numpy().copy())
    warp = np.stack(warp, 1)

    assert native[1, 0, 2] < 0.54 and native[1, -1, 2] < 0.3, "the drop scenario must actually fall"
    assert native[2, -1, 2] < 0.3 and abs(native[2, -1, 2] - native[0, -1, 2]) > 0.01, "step scenario must differ"
    np.testing.assert_allclose(warp[..., :3], native[..., :3], atol=2e-3)
    np.testing.assert_allclose(warp[..., 7:], native[..., 7:], atol=1e-2)
    assert not sim.overflowed().any()
