"""Left-right mirror test of the MDP (issue 21, item 11): the env commutes with the mirror of `legged_gait.envs.mirror`.

Pairs of worlds of one env hold a hand-made state, command and gait and their left-right mirror; stepped with mirrored
actions, the observations mirror (every group, column by column), every reward term is unchanged and the physics stays
mirrored. Randomization and noise are off, the backend is native MuJoCo on the CPU. The symmetric model makes the
mirrored worlds agree to float rounding (qpos and qvel bitwise: MuJoCo's arithmetic is mirror-exact here); each of the
model's former asymmetries (right calves' COM not mirrored, trunk COM 2 mm left, trunk products of inertia) failed it
at the initial state's foot forces (0.001-0.024 N), and they moved the joints 3e-2 rad apart in ten random steps.
"""

import math

import mujoco
import pytest
import torch
from tensordict import TensorDict

from legged_gait.envs.mdp.observations import OBSERVATION_GROUPS, HistoryGroup, ObsGroup
from legged_gait.envs.mdp.rewards import RewardCfg
from legged_gait.envs.mirror import (
    augment_mirror,
    group_mirror,
    mirror_actions,
    mirror_column,
    mirror_command,
    mirror_gait,
    mirror_group,
    mirror_leg_name,
    mirror_observations,
    mirror_qpos,
    mirror_qvel,
)
from legged_gait.gaits import GAITS, leg_phases
from legged_gait.robots import go1
from legged_gait.sim.scene import go1_on_floor
from legged_gait.tasks import make_env

# tolerances: observations and rewards are float32 sums in another order; the physics is float32 state
OBS_TOL = dict(atol=2e-5, rtol=1e-5)
PHYS_TOL = dict(atol=1e-5, rtol=0.0)
STEPS = 20
SWAP = [1, 0, 3, 2]  # leg i of a world is leg SWAP[i] of its mirror (FL <-> FR, RL <-> RR)

# (gait or explicit offsets, f [Hz], phi_stance, h_b^cmd [m], command); pairs 0-3 are common, 4-7 adaptive
CASES = [
    ("trot", 2.0, 0.5, 0.30, (0.8, 0.3, -0.5)),
    ("walk", 3.0, 0.75, 0.27, (0.3, -0.4, 1.0)),
    ((0.3, 0.6, 0.15), 2.5, 0.6, 0.32, (-0.4, 0.2, 0.6)),  # no gait of the paper: its mirror is another gait
    ("pace", 4.0, 0.5, 0.28, (1.2, 0.0, -1.5)),
    ("bound", 3.0, 0.5, 0.30, (1.0, -0.2, 0.3)),
    ("pronk", 2.0, 0.4, 0.31, (0.5, 0.5, 0.0)),
    ("standing", None, None, 0.25, (0.0, 0.0, 0.0)),
    ("trot", 2.0, 0.5, 0.30, (0.6, -0.1, 0.9)),
]


def _close(actual, expected, what: str, **tol) -> None:
    """``torch.testing.assert_close`` whose failure names ``what`` (the column, term or body compared)."""
    try:
        torch.testing.assert_close(actual, expected, **tol)
    except AssertionError as e:
        raise AssertionError(f"{what}: {e}") from None


# ---------------------------------------------------------------- the maps


def test_every_observation_column_has_a_mirror_and_the_maps_are_involutions():
    g = torch.Generator().manual_seed(0)
    for name, group in OBSERVATION_GROUPS.items():
        if isinstance(group, ObsGroup):
            m = group_mirror(name)
            assert sorted(m.perm) == list(range(group.dim)), name  # a permutation of the group's columns
            dim = group.dim
        else:
            assert isinstance(group, HistoryGroup)
            dim = group.length * OBSERVATION_GROUPS[group.source].dim
        x = torch.randn(64, dim, generator=g)
        if name in ("gait", "camp_cond"):  # valid phases: offsets in [0, 1), (sin, cos) of one angle
            phase_cols = (2, 3, 4) if name == "gait" else (0, 1, 2)
            x[:, phase_cols] = torch.rand(64, 3, generator=g)
            if name == "gait":
                angle = 2 * math.pi * torch.rand(64, generator=g)
                x[:, 0], x[:, 1] = torch.sin(angle), torch.cos(angle)
        torch.testing.assert_close(mirror_group(name, mirror_group(name, x)), x, atol=1e-5, rtol=0, msg=name)
    a = torch.randn(8, 12, generator=g)
    torch.testing.assert_close(mirror_actions(mirror_actions(a)), a, atol=0, rtol=0)


def test_mirror_rules_read_from_the_column_names():
    assert mirror_leg_name("FL_hip_joint") == "FR_hip_joint" and mirror_leg_name("RR_foot") == "RL_foot"
    assert mirror_leg_name("FLOOR") == "FLOOR"
    # the robot's joint table (go1.MIRROR_JOINT_PERM / _SIGN, which the dataset's mirror reads) is the names' rule
    names = list(go1.JOINT_NAMES)
    assert list(go1.MIRROR_JOINT_PERM) == [names.index(mirror_leg_name(j)) for j in names]
    assert [mirror_column(f"{j}_pos-nominal")[1] for j in names] == list(go1.MIRROR_JOINT_SIGN)
    assert [go1.FOOT_NAMES[i] for i in go1.MIRROR_LEGS] == [mirror_leg_name(f) for f in go1.FOOT_NAMES]
    assert mirror_column("FL_hip_joint_pos-nominal") == ("FR_hip_joint_pos-nominal", -1.0)  # abduction about x
    assert mirror_column("RR_thigh_joint_vel") == ("RL_thigh_joint_vel", 1.0)
    assert mirror_column("RL_calf_joint_prev_action") == ("RR_calf_joint_prev_action", 1.0)
    assert mirror_column("FR_foot_force_w_y") == ("FL_foot_force_w_y", -1.0)
    assert mirror_column("FR_foot_force_w_z") == ("FL_foot_force_w_z", 1.0)
    assert mirror_column("gravity_b_y") == ("gravity_b_y", -1.0)
    assert [mirror_column(f"ang_vel_b_{a}")[1] for a in "xyz"] == [-1.0, 1.0, -1.0]  # axial vector
    assert [mirror_column(c)[1] for c in ("v_x_cmd", "v_y_cmd", "omega_z_cmd")] == [1.0, -1.0, -1.0]
    # the height scan: point (x, y) <- (x, -y); scan y runs from -0.5 to 0.5 in 11 rows
    assert mirror_column("height_scan[0]") == ("height_scan[10]", 1.0)
    assert mirror_column("height_scan[16]") == ("height_scan[16]", 1.0)  # y = 0
    with pytest.raises(KeyError, match="no mirror rule"):
        mirror_column("yaw_error")
    td = TensorDict({k: torch.zeros(2, OBSERVATION_GROUPS[k].dim) for k in ("command", "group")}, batch_size=[2])
    aug, act = augment_mirror(obs=td, actions=torch.ones(2, 12))
    assert aug.batch_size[0] == 4 and act.shape == (4, 12) and act[2:, 0].eq(-1).all()
    with pytest.raises(KeyError, match="not in the observation table"):
        mirror_observations(TensorDict({"unknown": torch.zeros(2, 1)}, batch_size=[2]))


def test_the_gaits_of_the_paper_are_mirror_closed_and_the_legs_swap_phases():
    phi1 = torch.rand(16)
    for offsets in [*GAITS.values(), (0.3, 0.6, 0.15)]:
        o = torch.tensor(offsets).expand(16, 3)
        p2, o2 = mirror_gait(phi1, o)
        # the mirrored world's leg i has the phase of the original's leg SWAP[i]
        torch.testing.assert_close(leg_phases(p2, o2), leg_phases(phi1, o)[:, SWAP], atol=1e-6, rtol=0)
        if tuple(offsets) in GAITS.values():
            torch.testing.assert_close(o2, o, atol=0, rtol=0)  # the paper's five gaits map onto themselves


def test_the_model_is_mirror_symmetric():
    """Every body, joint, actuator, geom and sensor of the model matches its mirror image (x-z plane, legs swapped)."""
    m = go1_on_floor()
    M = torch.diag(torch.tensor([1.0, -1.0, 1.0], dtype=torch.float64))

    def mid(obj, i):
        name = mujoco.mj_id2name(m, obj, i)
        j = mujoco.mj_name2id(m, obj, mirror_leg_name(name)) if name else i
        assert j >= 0, name
        return name, j

    def inertia(b):
        r = torch.zeros(9, dtype=torch.float64)
        mujoco.mju_quat2Mat(r.numpy(), m.body_iquat[b])
        r = r.view(3, 3)
        return r @ torch.diag(torch.as_tensor(m.body_inertia[b])) @ r.T

    def t(x):
        return torch.as_tensor(x, dtype=torch.float64)

    for b in range(1, m.nbody):
        name, j = mid(mujoco.mjtObj.mjOBJ_BODY, b)
        msg = f"body {name} vs its mirror"
        _close(M @ t(m.body_pos[b]), t(m.body_pos[j]), msg, atol=1e-9, rtol=0)
        _close(M @ t(m.body_ipos[b]), t(m.body_ipos[j]), f"{msg} (COM)", atol=1e-9, rtol=0)
        _close(M @ inertia(b) @ M, inertia(j), f"{msg} (inertia)", atol=1e-9, rtol=0)
        assert m.body_mass[b] == m.body_mass[j], msg

    def rot(quat):
        r = torch.zeros(9, dtype=torch.float64)
        mujoco.mju_quat2Mat(r.numpy(), quat)
        return r.view(3, 3)

    for g in range(m.ngeom):  # geoms by body and place (visual geoms have no name)
        body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g])
        twin = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, mirror_leg_name(body)) if body else 0
        same = ("geom_type", "geom_size", "geom_friction", "geom_priority", "geom_condim", "geom_contype", "geom_group")
        matches = [
            j
            for j in range(m.ngeom)
            if m.geom_bodyid[j] == twin
            and torch.allclose(M @ t(m.geom_pos[g]), t(m.geom_pos[j]), atol=1e-9, rtol=0)
            and torch.allclose((M @ rot(m.geom_quat[g]) @ M).abs(), rot(m.geom_quat[j]).abs(), atol=1e-9, rtol=0)
            and all((getattr(m, f)[g] == getattr(m, f)[j]).all() for f in same)
        ]
        assert matches, (
            f"geom {g} ({mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g)!r} of body {body!r}): no mirror twin"
        )
    for k in range(m.njnt):
        name, j = mid(mujoco.mjtObj.mjOBJ_JOINT, k)
        a = m.dof_jntid.tolist().index(k)
        b_ = m.dof_jntid.tolist().index(j)
        assert (m.jnt_axis[k] == m.jnt_axis[j]).all() and (m.jnt_range[k] == m.jnt_range[j]).all(), name
        assert m.dof_armature[a] == m.dof_armature[b_] and m.dof_damping[a] == m.dof_damping[b_], name
        if "_hip_" in name:  # abduction: the range must be symmetric about 0 (its angle flips)
            assert m.jnt_range[k][0] == -m.jnt_range[k][1], name
    for u in range(m.nu):
        name, j = mid(mujoco.mjtObj.mjOBJ_ACTUATOR, u)
        for field in ("actuator_gainprm", "actuator_biasprm", "actuator_ctrlrange", "actuator_forcerange"):
            assert (getattr(m, field)[u] == getattr(m, field)[j]).all(), f"actuator {name}: {field}"
    for s in range(m.nsensor):
        name, j = mid(mujoco.mjtObj.mjOBJ_SENSOR, s)
        assert m.sensor_type[s] == m.sensor_type[j] and m.sensor_objtype[s] == m.sensor_objtype[j], name
        assert m.sensor_dim[s] == m.sensor_dim[j] and (m.sensor_intprm[s] == m.sensor_intprm[j]).all(), name
    # the nominal pose (the actions' zero) and the action scales are symmetric
    nominal = torch.tensor(go1.NOMINAL_JOINT_POS)
    torch.testing.assert_close(mirror_actions(nominal), nominal, atol=0, rtol=0)
    scale = torch.tensor(go1.ACTION_SCALE)
    torch.testing.assert_close(mirror_actions(scale).abs(), scale, atol=0, rtol=0)


# ---------------------------------------------------------------- the MDP


@pytest.fixture(scope="module")
def mirror_env():
    env = make_env(
        "go1_gaits_flat",
        num_envs=2 * len(CASES),
        device="cpu",
        overrides=["noise.enabled=false", "domain_rand.enabled=false", "sim.backend=mujoco"],
    )
    assert env.num_common == len(CASES)  # pairs 0-3 common, 4-7 adaptive
    return env


def _quat_from_rpy(rpy: torch.Tensor) -> torch.Tensor:
    half = 0.5 * rpy
    cr, sr = torch.cos(half[:, 0]), torch.sin(half[:, 0])
    cp, sp = torch.cos(half[:, 1]), torch.sin(half[:, 1])
    cy, sy = torch.cos(half[:, 2]), torch.sin(half[:, 2])
    return torch.stack(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ],
        dim=-1,
    )


def _set_mirrored_pairs(env, g: torch.Generator) -> tuple[torch.Tensor, torch.Tensor]:
    """Worlds 2k hold case k (a perturbed stance, its command and gait), worlds 2k + 1 its mirror image."""
    n, k = env.num_envs, len(CASES)
    src, dst = torch.arange(0, n, 2), torch.arange(1, n, 2)

    def u(*shape, a):
        return (2.0 * torch.rand(*shape, generator=g) - 1.0) * a

    q = env.home_qpos.expand(n, -1).clone()
    q[src, 0:2] = u(k, 2, a=0.5)
    q[src, 2] = 0.31 + u(k, a=0.01)  # feet pressed into the floor: most feet loaded
    q[src, 3:7] = _quat_from_rpy(u(k, 3, a=0.15))
    q[src, 7:] += u(k, 12, a=0.15)
    v = torch.zeros(n, env.mjm.nv)
    v[src] = u(k, env.mjm.nv, a=0.5)
    q[dst], v[dst] = mirror_qpos(q[src]), mirror_qvel(v[src])
    everyone = torch.ones(n, dtype=torch.bool)
    env.sim.reset_where(everyone, q, v, env.nominal_joint_pos.expand(n, -1))

    commands = torch.zeros(n, 3)
    env.forced_gait = True
    for i, (gait, freq, stance, height, command) in enumerate(CASES):
        commands[src[i]] = torch.tensor(command)
        env.gait.set(
            src[i : i + 1], gait, freq=freq, stance=stance, height=height, phi1=float(torch.rand(1, generator=g))
        )
        phi1, offsets = mirror_gait(env.gait.phi1[src[i : i + 1]], env.gait.offsets[src[i : i + 1]])
        mirrored = gait if isinstance(gait, str) else tuple(offsets[0].tolist())  # the paper's gaits: themselves
        env.gait.set(dst[i : i + 1], mirrored, freq=freq, stance=stance, height=height, phi1=float(phi1))
    commands[dst] = mirror_command(commands[src])
    env.set_commands(commands)
    env.command_held.fill_(True)
    env.data.action[src] = u(k, 12, a=0.3)
    env.data.action[dst] = mirror_actions(env.data.action[src])
    env.episode_length_buf.zero_()
    env.sim.forward()
    env._refresh_state()
    env._compute_observations(reset_mask=everyone)
    return src, dst


def _assert_observations_mirror(obs, src, dst, when: str) -> None:
    for name in OBSERVATION_GROUPS:
        expected = mirror_group(name, obs[name][src])
        got = obs[name][dst]
        if isinstance(OBSERVATION_GROUPS[name], ObsGroup):
            columns = OBSERVATION_GROUPS[name].columns()
        else:
            source = OBSERVATION_GROUPS[name].source
            columns = [f"{c} (frame {f})" for f in range(5) for c in OBSERVATION_GROUPS[source].columns()]
        for c, col in enumerate(columns):
            _close(got[:, c], expected[:, c], f"{when}: {name}.{col}", **OBS_TOL)


def test_observations_rewards_and_physics_commute_with_the_mirror(mirror_env):
    env = mirror_env
    g = torch.Generator().manual_seed(3)
    src, dst = _set_mirrored_pairs(env, g)
    _assert_observations_mirror(env.get_observations(), src, dst, "initial state")
    # the mirrored worlds' desired contacts are the originals' with the legs swapped
    c_des = env.gait.contact_des()
    torch.testing.assert_close(c_des[dst], c_des[src][:, SWAP], atol=1e-6, rtol=0)
    loaded = env.data.foot_force_w[src].norm(dim=-1) > 1.0
    assert loaded.any(dim=0).all() and loaded.float().mean() > 0.5  # the foot-force columns are tested

    actions = torch.zeros(env.num_envs, 12)
    for step in range(STEPS):
        actions[src] = (2.0 * torch.rand(len(src), 12, generator=g) - 1.0) * 0.4
        actions[dst] = mirror_actions(actions[src])
        obs, rewards, dones, _ = env.step(actions)
        when = f"step {step}"
        assert not dones.any(), f"{when}: a world ended its episode ({dones.nonzero().flatten().tolist()})"
        # (c) physics: the state stays the mirror image of its partner's
        _close(env.sim.qpos[dst], mirror_qpos(env.sim.qpos[src]), f"{when}: qpos", **PHYS_TOL)
        _close(env.sim.qvel[dst], mirror_qvel(env.sim.qvel[src]), f"{when}: qvel", **PHYS_TOL)
        # (a) observations, every group column by column
        _assert_observations_mirror(obs, src, dst, when)
        # (b) rewards: every term of the manager and of the reward table (zero-weight ones too), and the total
        for term, raw in env.reward_manager.raw.items():
            _close(raw[dst], raw[src], f"{when}: reward {term}", **OBS_TOL)
        for term, cfg in RewardCfg().term_dict().items():
            assert cfg.func is not None
            r = cfg.func(env)
            _close(r[dst], r[src], f"{when}: reward function {term}", **OBS_TOL)
        _close(rewards[dst], rewards[src], f"{when}: total reward", **OBS_TOL)
    # the robots moved: the test compared a trajectory, not a resting pose
    assert (env.data.joint_vel.abs().amax(dim=1) > 0.5).all()
