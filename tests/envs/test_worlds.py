"""Per-world settings given at construction (``EnvCfg.worlds``) and the play tasks (``go1_gaits[_flat]_play``)."""

import pytest
import torch

from legged_gait.envs.config import EnvCfg
from legged_gait.envs.worlds import WORLD_GAITS, WorldCfg
from legged_gait.gaits import CAMP_STANCE, GAITS, STANDING_STANCE
from legged_gait.tasks import get_task, list_tasks, make_env
from legged_gait.utils.config import ConfigError, dump_yaml, load_yaml

WORLDS = [
    WorldCfg(gait="walk", freq=3.0, command=(1.0, 0.0, 0.0), hold_command=True),
    WorldCfg(group="adaptive", command=(2.0, 0.0, 0.5), hold_command=True),
    WorldCfg(gait="standing", height=0.2, command=(0.5, 0.0, 0.0)),  # not held: a reset resamples it (standing: 0)
    WorldCfg(gait="bound", stance=0.4, height=0.25, hold_command=True),  # the drawn command, held
]


def _cfg(worlds, num_envs: int, **changes) -> EnvCfg:
    cfg = get_task("go1_gaits_flat_play").env_cfg()
    cfg.num_envs = num_envs
    cfg.worlds = list(worlds)
    cfg.termination.episode_length_s = changes.pop("episode_length_s", cfg.termination.episode_length_s)
    return cfg


def _gait_columns(env) -> torch.Tensor:
    """(N, 6) offsets, f, phi_stance, h_b^cmd of the gait observation."""
    return env.get_observations()["gait"][:, 2:]


@pytest.fixture(scope="module")
def worlds_env():
    """WORLDS on the flat play task, episodes of 5 steps (every world resets after the 5th)."""
    return make_env("go1_gaits_flat_play", device="cpu", env_cfg=_cfg(WORLDS, 4, episode_length_s=0.1))


def test_world_gaits_are_the_env_gaits():
    assert WORLD_GAITS == (*GAITS, "standing")


def test_the_first_observation_shows_every_world(worlds_env):
    env = worlds_env
    obs = env.get_observations()
    assert obs["group"].flatten().tolist() == [0.0, 1.0, 0.0, 0.0]
    g = env.cfg.gait
    expected = torch.tensor(
        [
            [*GAITS["walk"], 3.0, CAMP_STANCE["walk"], g.adaptive_height],
            [*GAITS[g.adaptive_gait], g.adaptive_freq, g.adaptive_stance, g.adaptive_height],
            [0.0, 0.0, 0.0, 0.0, STANDING_STANCE, 0.2],
            [*GAITS["bound"], 2.0, 0.4, 0.25],
        ]
    )
    torch.testing.assert_close(_gait_columns(env), expected)
    torch.testing.assert_close(obs["command"][:3], torch.tensor([[1.0, 0.0, 0.0], [2.0, 0.0, 0.5], [0.5, 0.0, 0.0]]))
    torch.testing.assert_close(obs["command"], env.commands)
    assert env.command_held.tolist() == [True, True, False, True] and env.forced_gait


def test_held_commands_and_fixed_gaits_survive_resets(worlds_env):
    env = worlds_env
    gait0, cmd0 = _gait_columns(env).clone(), env.commands.clone()
    reset = torch.zeros(4, dtype=torch.bool)
    for _ in range(6):
        obs, _, dones, _ = env.step(torch.zeros(4, 12))
        reset |= dones
    assert reset.all()  # every world has started a new episode
    held = torch.tensor([0, 1, 3])
    torch.testing.assert_close(obs["command"][held], cmd0[held])
    torch.testing.assert_close(obs["command"][2], torch.zeros(3))  # resampled: a standing world's command is zero
    torch.testing.assert_close(_gait_columns(env), gait0)  # no gait redrawn at the resets
    assert obs["group"].flatten().tolist() == [0.0, 1.0, 0.0, 0.0]


def test_one_world_is_given_to_every_world():
    world = WorldCfg(gait="pace", freq=4.0, command=(0.7, 0.0, 0.0), hold_command=True)
    env = make_env("go1_gaits_flat_play", device="cpu", env_cfg=_cfg([world], 3))
    obs = env.get_observations()
    assert obs["group"].flatten().tolist() == [0.0, 0.0, 0.0]  # a world naming a gait is common
    torch.testing.assert_close(_gait_columns(env), torch.tensor([[*GAITS["pace"], 4.0, 0.5, 0.3]] * 3))
    torch.testing.assert_close(obs["command"], torch.tensor([[0.7, 0.0, 0.0]] * 3))


def test_no_worlds_is_training(flat_env):
    assert flat_env.cfg.worlds == [] and not flat_env.command_held.any() and not flat_env.forced_gait
    assert flat_env.get_observations()["group"].flatten().tolist() == [0.0] * 4 + [1.0] * 4


@pytest.mark.parametrize(
    "worlds,match",
    [
        ([WorldCfg()] * 3, r"worlds: 3 worlds for num_envs = 4; give 0 \(training\), 1 \(every world\) or num_envs"),
        ([WorldCfg(gait="gallop")], r"worlds\[0\]\.gait: 'gallop' is not allowed; choose one of \['walk'.*'standing'"),
        ([WorldCfg(), WorldCfg(group="middle")] + [WorldCfg()] * 2, r"worlds\[1\]\.group: .*\['common', 'adaptive'\]"),
        ([WorldCfg(freq=3.0)], r"worlds\[0\]\.freq: needs worlds\[0\]\.gait"),
        ([WorldCfg(gait="standing", freq=2.0)], r"worlds\[0\]\.freq: the standing gait has f = 0"),
        ([WorldCfg(gait="trot", freq=-1.0)], r"worlds\[0\]\.freq: must be > 0 Hz"),
        ([WorldCfg(gait="trot", stance=1.2)], r"worlds\[0\]\.stance: must lie in \(0, 1\)"),
        ([WorldCfg(gait="trot", height=0.0)], r"worlds\[0\]\.height: must be > 0"),
        ([WorldCfg(command=(1.0, 0.0))], r"worlds\[0\]\.command: expected 3 items, got 2"),  # (v_x, v_y, omega_z)
        ([WorldCfg(gait="trot"), WorldCfg(group="common")] * 2, r"worlds\[1\]\.gait: a common world needs a gait"),
        ([{"gait": "trot"}], r"worlds\[0\]: expected a WorldCfg"),
    ],
)
def test_bad_worlds_are_rejected_before_any_sim(worlds, match, monkeypatch):
    import legged_gait.envs.legged_env as legged_env

    def no_sim(*args, **kwargs):
        raise AssertionError("the simulator was built before the config was checked")

    monkeypatch.setattr(legged_env, "make_sim", no_sim)
    monkeypatch.setattr(legged_env, "load_robot_spec", no_sim)
    with pytest.raises(ConfigError, match=match):
        legged_env.GaitEnv(_cfg(worlds, 4), device="cpu")


def test_bad_worlds_in_yaml_name_the_field():
    with pytest.raises(ConfigError, match=r"worlds\[1\]\.gait: 'gallop' is not allowed"):
        load_yaml(EnvCfg, "num_envs: 2\nworlds: [{gait: trot}, {gait: gallop}]\n")
    with pytest.raises(ConfigError, match=r"worlds\[0\]\.command: .*expected 3 items"):
        load_yaml(EnvCfg, "num_envs: 2\nworlds: [{command: [1.0, 0.0]}]\n")
    with pytest.raises(ConfigError, match=r"worlds\[0\]\.speed: unknown key"):
        load_yaml(EnvCfg, "num_envs: 2\nworlds: [{speed: 1.0}]\n")


def test_worlds_yaml_round_trip(tmp_path):
    cfg = _cfg(WORLDS, 4)
    path = tmp_path / "env.yaml"
    dump_yaml(cfg, path)
    back = load_yaml(EnvCfg, path)
    assert back.worlds == WORLDS and back == cfg
    assert isinstance(back.worlds[0], WorldCfg) and back.worlds[0].command == (1.0, 0.0, 0.0)
    # an env.yaml written before worlds existed loads as training (no worlds)
    text = path.read_text().split("worlds:")[0]
    assert load_yaml(EnvCfg, text).worlds == []


def test_play_tasks_are_registered_and_build():
    assert {"go1_gaits_play", "go1_gaits_flat_play"} <= set(list_tasks())
    for name, n, overrides in (("go1_gaits_flat_play", 2, []), ("go1_gaits_play", 4, ["terrain.num_rows=2"])):
        env = make_env(name, num_envs=n, device="cpu", overrides=overrides)
        cfg = env.cfg
        assert not cfg.domain_rand.enabled and not cfg.noise.enabled and not cfg.terrain_curriculum.enabled
        assert cfg.init.xy_noise == 0.0 and not cfg.init.random_yaw and cfg.gait.resample_time_s is None
        assert not cfg.sim.graph_env_step and cfg.worlds == []
        obs, *_ = env.step(torch.zeros(n, 12))
        assert obs["proprio"].shape == (n, 42) and torch.isfinite(obs["proprio"]).all()
    # the training tasks are unchanged
    assert get_task("go1_gaits").env_cfg().domain_rand.enabled and get_task("go1_gaits_flat").env_cfg().noise.enabled
