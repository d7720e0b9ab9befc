"""The two BatchSim backends on the CPU (native MuJoCo, mujoco-warp) agree on Go1 trajectories.

Scenes (1 s, constant nominal PD targets, three worlds of one BatchSim per backend): standing, a drop from
0.55 m with a 10 degree pitch, a landing with the front-left foot on an 8 cm box step. Then the terrain env
``go1_gaits`` (8 worlds on a 4-level grid, zero actions) for 1 s (50 policy steps).

Tolerances and why: both backends are MuJoCo, but mujoco-warp runs in float32 with its own solver kernels
(fixed Newton iterations, its own contact generation, warm start carried inside the step) while the native
backend runs MuJoCo's float64 C solver and warm-starts each policy step from the last substep's acceleration.
On smooth contact (standing, the flat drop) this leaves float32 round-off: measured 1e-7 m / 1e-6 rad, checked
at 1e-4 m / 1e-3 rad. Impacts on an edge (the box step) amplify solver differences: measured 0.3 mm / 2.4e-3
rad, checked at 2 mm / 0.01 rad (the same bound as Warp vs native `mujoco.mj_step` in test_parity.py). On the
terrain, height-field contacts are generated differently (mujoco-warp's height-field collider vs MuJoCo's
prism decomposition) and a landing from the spawn height amplifies that: measured up to 13 mm / 0.074 rad (half
of the worlds, 1e-5 m / 1e-5 rad the others), checked at 4 cm / 0.25 rad for every world and 1 mm / 0.01 rad
for at least 3 of the 8.
"""

import numpy as np
import torch

from legged_gait.sim import make_sim
from legged_gait.tasks import make_env

EVERY = 10  # substeps per BatchSim.step (20 steps = 1 s at 5 ms)


def _initial_states(m) -> np.ndarray:
    key = m.key("home").qpos.copy()
    stand, drop, step = key.copy(), key.copy(), key.copy()
    drop[2] = 0.55
    drop[3:7] = [0.9961947, 0.0, 0.0871557, 0.0]
    step[0], step[2] = 1.0, 0.40
    return np.stack([stand, drop, step])


def _scene_trajectory(m, backend: str) -> np.ndarray:
    """(3 scenes, 20 steps, nq) qpos of the three scenes over 1 s."""
    sim = make_sim(m, 3, device="cpu", decimation=EVERY, backend=backend)
    ctrl = torch.tensor(m.key("home").ctrl, dtype=torch.float32).expand(3, -1)
    sim.reset_where(
        torch.ones(3, dtype=torch.bool),
        torch.tensor(_initial_states(m), dtype=torch.float32),
        torch.zeros(3, m.nv),
        ctrl,
    )
    traj = []
    for _ in range(20):
        sim.step()
        traj.append(sim.qpos.numpy().copy())
    assert not sim.overflowed().any()
    return np.stack(traj, 1)


def test_backends_agree_on_scenes(step_scene):
    native = _scene_trajectory(step_scene, "mujoco")
    warp = _scene_trajectory(step_scene, "warp")
    assert native[1, -1, 2] < 0.3 and abs(native[2, -1, 2] - native[0, -1, 2]) > 0.01, "drop and step must differ"
    for scene, (pos_tol, joint_tol) in enumerate([(1e-4, 1e-3), (1e-4, 1e-3), (2e-3, 1e-2)]):
        np.testing.assert_allclose(native[scene, :, :3], warp[scene, :, :3], atol=pos_tol, err_msg=f"scene {scene}")
        np.testing.assert_allclose(native[scene, :, 7:], warp[scene, :, 7:], atol=joint_tol, err_msg=f"scene {scene}")


def test_backends_agree_on_the_terrain_env():
    runs = {}
    for backend in ("mujoco", "warp"):
        env = make_env(
            "go1_gaits", num_envs=8, device="cpu", overrides=[f"sim.backend={backend}", "terrain.num_rows=4"]
        )
        actions = torch.zeros(8, 12)
        pos, dof, done = [], [], torch.zeros(8, dtype=torch.bool)
        for _ in range(50):
            _, _, dones, _ = env.step(actions)
            done |= dones
            pos.append(env.data.base_pos_w.clone())
            dof.append(env.data.joint_pos.clone())
        runs[backend] = torch.stack(pos, 1), torch.stack(dof, 1), done
    (p_n, j_n, d_n), (p_w, j_w, d_w) = runs["mujoco"], runs["warp"]
    assert not (d_n | d_w).any(), "no world may fall or reset within 1 s"
    assert (p_n[:, -1, :2] - p_n[:, 0, :2]).abs().max() < 0.5  # standing, not sliding away
    dp = (p_n - p_w).abs().amax(dim=(1, 2))  # (8,) worst base-position error over the second
    dj = (j_n - j_w).abs().amax(dim=(1, 2))
    assert torch.all(dp < 4e-2) and torch.all(dj < 0.25), (dp, dj)
    assert (dp < 1e-3).sum() >= 3 and (dj < 1e-2).sum() >= 3, (dp, dj)  # smooth landings agree to round-off
