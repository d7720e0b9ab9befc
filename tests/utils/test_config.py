"""Typed configs: strict keys, Literal choices, type checks, declared bounds, cross-field checks run once per
build, dotted overrides, YAML round trip; the project's configs: defaults pass, bad values name their full path."""

import collections
import dataclasses
from dataclasses import dataclass, field
from typing import Annotated, ClassVar, Literal

import pytest

from legged_gait.algo.config import TrainCfg
from legged_gait.envs.config import EnvCfg
from legged_gait.robots.go1 import REPO_ROOT
from legged_gait.tasks import get_task, list_tasks, make_env, task_configs
from legged_gait.utils.config import (
    ConfigError,
    Ge,
    Gt,
    Le,
    Lt,
    NonEmpty,
    Ordered,
    apply_overrides,
    check_config,
    dump_yaml,
    ensure_checked,
    from_dict,
    is_checked,
    load_yaml,
    to_dict,
    update,
)


@dataclass
class Inner:
    gain: float = 20.0
    dims: list[int] = field(default_factory=lambda: [256, 128])


@dataclass
class Outer:
    mode: Literal["concurrent", "hrl"] = "concurrent"
    steps: int = 24
    flag: bool = True
    rng: tuple[float, float] = (1.0, 4.0)
    inner: Inner = field(default_factory=Inner)


def test_defaults_and_nested_partial_update():
    cfg = from_dict(Outer, {"inner": {"gain": 5}})
    assert cfg.inner.gain == 5.0 and isinstance(cfg.inner.gain, float) and cfg.inner.dims == [256, 128]
    assert cfg.mode == "concurrent" and cfg.rng == (1.0, 4.0)


def test_unknown_key_names_the_field_and_the_allowed_keys():
    with pytest.raises(ConfigError, match=r"inner\.gian: unknown key.*'gain'"):
        from_dict(Outer, {"inner": {"gian": 1.0}})


def test_literal_and_types_are_checked():
    with pytest.raises(
        ConfigError, match=r"mode: 'hierarchical' is not allowed; choose one of \['concurrent', 'hrl'\]"
    ):
        from_dict(Outer, {"mode": "hierarchical"})
    with pytest.raises(ConfigError, match="steps: expected an integer"):
        from_dict(Outer, {"steps": "many"})
    with pytest.raises(ConfigError, match="flag: expected true/false"):
        from_dict(Outer, {"flag": 1})
    with pytest.raises(ConfigError, match="rng: expected 2 items"):
        from_dict(Outer, {"rng": [1.0]})


def test_command_line_overrides_parse_yaml_values_and_exponents():
    cfg = apply_overrides(Outer(), ["inner.gain=-2e-4", "mode=hrl", "inner.dims=[64, 32]", "flag=false"])
    assert cfg.inner.gain == pytest.approx(-2e-4) and cfg.mode == "hrl" and cfg.inner.dims == [64, 32]
    assert cfg.flag is False
    with pytest.raises(ConfigError, match="key=value"):
        apply_overrides(Outer(), ["inner.gain"])


def test_yaml_round_trip(tmp_path):
    cfg = apply_overrides(Outer(), ["steps=48", "rng=[0.5, 2.0]"])
    dump_yaml(cfg, tmp_path / "c.yaml")
    back = load_yaml(Outer, tmp_path / "c.yaml")
    assert to_dict(back) == to_dict(cfg) and back.rng == (0.5, 2.0)


@pytest.mark.parametrize(
    "text, message",
    [
        ("", "the file is empty"),
        ("   \n# only a comment\n", "the file is empty"),
        ("steps: [1,\n", "malformed YAML at line"),
        ("- 1\n- 2\n", "expected a mapping of Outer keys, got list"),
        ("stepz: 3\n", "stepz: unknown key"),
    ],
)
def test_load_yaml_file_errors_name_the_file(tmp_path, text, message):
    path = tmp_path / "env.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message) as e:
        load_yaml(Outer, path)
    assert str(e.value).startswith(f"{path}: ") and "\n" not in str(e.value)


# ---------------------------------------------------------------- declared bounds and the one check per build


@dataclass
class Limits:
    gain: Annotated[float, Gt(0), Le(100)] = 20.0
    share: Annotated[float, Ge(0), Lt(1)] = 0.5
    dims: Annotated[list[int], NonEmpty(), Gt(0)] = field(default_factory=lambda: [64, 32])
    band: Annotated[tuple[float, float], Ordered(), Ge(0)] = (0.4, 1.25)
    period: Annotated[float, Gt(0)] | None = None
    mode: Literal["a", "b"] = "a"
    calls: ClassVar[int] = 0

    def validate(self) -> None:  # cross-field; may rely on the field bounds (gain > 0)
        type(self).calls += 1
        if self.share > self.gain / 10:
            raise ConfigError(f"share: must be <= gain / 10 = {self.gain / 10}, got {self.share}")


@dataclass
class Tree:
    steps: Annotated[int, Ge(1)] = 24
    limits: Limits = field(default_factory=Limits)


@pytest.mark.parametrize(
    "data, message",
    [
        ({"steps": 0}, r"^steps: 0 is not allowed; must be >= 1$"),
        ({"limits": {"gain": 0}}, r"^limits\.gain: 0\.0 is not allowed; must be > 0$"),
        ({"limits": {"gain": 101}}, r"^limits\.gain: 101\.0 is not allowed; must be <= 100$"),
        ({"limits": {"share": 1.0}}, r"^limits\.share: 1\.0 is not allowed; must be < 1$"),
        ({"limits": {"share": -0.1}}, r"^limits\.share: -0\.1 is not allowed; must be >= 0$"),
        ({"limits": {"dims": []}}, r"^limits\.dims: \[\] is not allowed; must not be empty$"),
        ({"limits": {"dims": [64, 0]}}, r"^limits\.dims\[1\]: 0 is not allowed; must be > 0$"),
        ({"limits": {"band": [2, 1]}}, r"^limits\.band: lower bound 2\.0 > upper bound 1\.0; need \(low, high\)"),
        ({"limits": {"band": [-1, 1]}}, r"^limits\.band\[0\]: -1\.0 is not allowed; must be >= 0$"),
        ({"limits": {"period": -1}}, r"^limits\.period: -1\.0 is not allowed; must be > 0 \(or null\)$"),
        ({"limits": {"mode": "c"}}, r"^limits\.mode: 'c' is not allowed; choose one of \['a', 'b'\]$"),
        ({"limits": {"gain": 1, "share": 0.5}}, r"^limits\.share: must be <= gain / 10 = 0\.1, got 0\.5$"),
    ],
)
def test_bounds_name_the_full_path_and_the_bound(data, message):
    with pytest.raises(ConfigError, match=message):
        from_dict(Tree, data)


def test_bounds_accept_valid_values_optional_none_and_check_yaml_and_overrides(tmp_path):
    cfg = from_dict(Tree, {"limits": {"period": 2, "band": [0, 0], "dims": [1]}})
    assert cfg.limits.period == 2.0 and cfg.limits.band == (0.0, 0.0)
    assert apply_overrides(cfg, ["limits.period=null"]).limits.period is None
    with pytest.raises(ConfigError, match=r"^limits\.band: lower bound 3\.0 > upper bound 1\.0"):
        apply_overrides(Tree(), ["limits.band=[3, 1]"])
    with pytest.raises(ConfigError, match=r"^limits\.dims\[0\]: -4 is not allowed; must be > 0$"):
        load_yaml(Tree, "limits:\n  dims: [-4]\n")
    path = tmp_path / "tree.yaml"
    path.write_text("steps: 0\n")
    with pytest.raises(ConfigError, match=rf"^{path}: steps: 0 is not allowed; must be >= 1$"):
        load_yaml(Tree, path)


def test_load_yaml_takes_text_longer_than_a_file_name():
    text = "limits:\n  dims: [1]\n" + "".join(f"# comment line {i} of a long dump\n" for i in range(20))
    assert 255 < len(text) < 4096  # too long for a file name: it is text, not a path
    assert load_yaml(Tree, text).limits.dims == [1]


def test_check_config_walks_the_tree_with_a_prefix_and_ensure_checked_checks_once():
    cfg = Tree()
    cfg.limits.band = (2.0, 1.0)  # direct assignment: only a check sees it
    with pytest.raises(ConfigError, match=r"^cfg\.limits\.band: lower bound 2\.0 > upper bound 1\.0"):
        check_config(cfg, "cfg")
    cfg.limits.band = (0.0, 1.0)
    cfg.limits.gain = 1.0
    with pytest.raises(ConfigError, match=r"^cfg\.limits\.share: must be <= gain / 10 "):  # cross-field, prefixed
        check_config(cfg, "cfg")
    cfg.limits.gain = 50.0
    Limits.calls = 0
    assert not is_checked(cfg)
    check_config(cfg)
    assert Limits.calls == 1 and is_checked(cfg) and is_checked(cfg.limits)
    ensure_checked(cfg)
    ensure_checked(cfg.limits, "limits")
    assert Limits.calls == 1  # already checked with these values
    cfg.limits.dims.append(0)  # any change of a value: checked again
    assert not is_checked(cfg) and not is_checked(cfg.limits)
    with pytest.raises(ConfigError, match=r"^limits\.dims\[2\]: 0 is not allowed"):
        ensure_checked(cfg.limits, "limits")


def test_update_and_overrides_run_the_cross_field_checks_once_at_the_end():
    Limits.calls = 0
    from_dict(Tree, {"steps": 3, "limits": {"gain": 30, "share": 0.2, "dims": [8]}})
    assert Limits.calls == 1
    cfg = apply_overrides(Tree(), ["limits.gain=30", "limits.share=0.2", "steps=5"])
    assert Limits.calls == 2 and cfg.limits.share == 0.2 and is_checked(cfg)
    # validate=False: each value set is still checked, the cross-field checks are left to the caller
    apply_overrides(Tree(), ["limits.gain=1", "limits.share=0.9"], validate=False)
    assert Limits.calls == 2
    with pytest.raises(ConfigError, match=r"^limits\.gain: -1\.0 is not allowed"):
        apply_overrides(Tree(), ["limits.gain=-1"], validate=False)
    update(cfg, {"limits": {"gain": 40}})
    assert Limits.calls == 3 and cfg.limits.gain == 40.0


# ---------------------------------------------------------------- the project's configs


def test_domain_rand_friction_range_must_be_ordered():
    with pytest.raises(ConfigError, match=r"^domain_rand\.friction_range: lower bound 2\.0 > upper bound 1\.0"):
        from_dict(EnvCfg, {"domain_rand": {"friction_range": [2, 1]}})
    cfg = EnvCfg()
    cfg.domain_rand.friction_range = (2.0, 1.0)
    with pytest.raises(ConfigError, match=r"^env\.domain_rand\.friction_range: lower bound 2\.0 > upper bound 1\.0"):
        check_config(cfg, "env")
    with pytest.raises(ConfigError, match=r"^domain_rand\.friction_range: lower bound 2\.0"):
        task_configs("go1_gaits", overrides=["env.domain_rand.friction_range=[2, 1]"])


@pytest.mark.parametrize(
    "override, message",
    [
        ("init.base_height=0", r"^init\.base_height: 0\.0 is not allowed; must be > 0$"),
        ("init.joint_pos_noise=-0.1", r"^init\.joint_pos_noise: -0\.1 is not allowed; must be >= 0$"),
        ("noise.level=-1", r"^noise\.level: -1\.0 is not allowed; must be >= 0$"),
        ("noise.dof_vel=-1.5", r"^noise\.dof_vel: -1\.5 is not allowed; must be >= 0$"),
        ("domain_rand.ext_force_prob=1.5", r"^domain_rand\.ext_force_prob: 1\.5 is not allowed; must be <= 1$"),
        ("domain_rand.motor_strength_range=[0, 1]", r"^domain_rand\.motor_strength_range\[0\]: 0\.0 .*must be > 0$"),
        ("domain_rand.added_mass_range=[1, -1]", r"^domain_rand\.added_mass_range: lower bound 1\.0 > upper bound"),
        ("termination.episode_length_s=0", r"^termination\.episode_length_s: 0\.0 is not allowed; must be > 0$"),
        ("termination.trunk_contact_force=-1", r"^termination\.trunk_contact_force: -1\.0 .*must be >= 0$"),
        ("control.action_scale=[0.6, 0, 1.4]", r"^control\.action_scale\[1\]: 0\.0 is not allowed; must be > 0$"),
        ("sim.nconmax=4", r"^sim\.nconmax: 4 is not allowed; must be >= 8$"),
        ("num_envs=1", r"^num_envs: 1 is not allowed; must be >= 2$"),
        ("common_fraction=1.0", r"^common_fraction: 1\.0 is not allowed; must be < 1$"),
        ("gait.dt=0.01", r"^gait\.dt: must equal sim\.physics_dt \* sim\.decimation = 0\.02, got 0\.01$"),
        ("gait.common_gaits=[jog]", r"^gait\.common_gaits\[0\]: 'jog' is not allowed; choose one of \['walk'"),
        ("gait.resample_time_s=0", r"^gait\.resample_time_s: 0\.0 is not allowed; must be > 0 \(or null\)$"),
        ("commands.weight_step=0", r"^commands\.weight_step: 0\.0 is not allowed; must be > 0$"),
        ("commands.vx_limits=[-2.0, 4.3]", r"^commands\.vx_limits: .*whole number of 0\.5 bins$"),
        (
            "terrain_curriculum.up_distance_frac=0.3",
            r"^terrain_curriculum\.down_distance_frac: 0\.5 must be <= up_distance_frac 0\.3$",
        ),
        ("terrain.slope=[0, 2]", r"^terrain\.slope\[1\]: 2\.0 is not allowed; must be < 1\.57"),
        ("terrain.hfield_resolution=0.3", r"^terrain\.hfield_resolution: tile_size 8\.0 must be a multiple of 0\.3$"),
        ("rewards.sigma_neg=0", r"^rewards\.sigma_neg: 0\.0 is not allowed; must be > 0$"),
        (
            "rewards.terms.gait_contact.force_sigma=0",
            r"^rewards\.terms\.gait_contact\.force_sigma: 0\.0 is not allowed",
        ),
        ("rewards.terms.jump.weight=1", r"^rewards\.terms\.jump: unknown key"),
    ],
)
def test_env_cfg_rejects_bad_values_naming_the_full_path(override, message):
    with pytest.raises(ConfigError, match=message):
        task_configs("go1_gaits", overrides=[f"env.{override}"])


@pytest.mark.parametrize(
    "override, message",
    [
        ("runner.save_interval=0", r"^runner\.save_interval: 0 is not allowed; must be >= 1$"),
        ("runner.obs_groups={actor: [], critic: [proprio]}", r"^runner\.obs_groups\.actor: \[\] .*must not be empty"),
        ("algorithm.gamma=1.5", r"^algorithm\.gamma: 1\.5 is not allowed; must be <= 1$"),
        ("algorithm.camp.batch_size=0", r"^algorithm\.camp\.batch_size: 0 is not allowed; must be >= 1$"),
        ("algorithm.camp.replay_buffer_size=10", r"^algorithm\.camp\.replay_buffer_size: 10 .*batch_size \(4096\)"),
        ("algorithm.camp.dataset_path=''", r"^algorithm\.camp\.dataset_path: '' is not allowed; must not be empty"),
        (
            "algorithm.camp.expert_weighting=uniform",
            r"^algorithm\.camp\.expert_weighting: 'uniform' is not allowed; choose one of \['policy', 'clips'\]$",
        ),
        ("critic.hidden_dims=[512, -1]", r"^critic\.hidden_dims\[1\]: -1 is not allowed; must be > 0$"),
        ("actor.latent_dim=0", r"^actor\.latent_dim: 0 is not allowed; must be >= 1$"),
    ],
)
def test_train_cfg_rejects_bad_values_naming_the_full_path(override, message):
    with pytest.raises(ConfigError, match=message):
        task_configs("go1_gaits", overrides=[override])


def test_script_and_solver_configs_are_checked():
    from legged_gait.analysis.camp_signal import SignalCfg
    from legged_gait.motion.trajopt import TOConfig

    with pytest.raises(ConfigError, match=r"^holdout_every: 1 is not allowed; must be >= 2$"):
        check_config(SignalCfg(holdout_every=1))
    with pytest.raises(ConfigError, match=r"^hidden_dims\[0\]: 0 is not allowed; must be > 0$"):
        check_config(SignalCfg(hidden_dims=(0, 8)))
    with pytest.raises(ConfigError, match=r"^node_dt: 0\.0 is not allowed; must be > 0$"):
        check_config(TOConfig(node_dt=0.0))
    assert is_checked(check_config(TOConfig()))  # frozen dataclasses too


def _config_classes(cfg) -> list[type]:
    """The dataclass types of a config tree (each once)."""
    out = [type(cfg)]
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        if dataclasses.is_dataclass(value):
            out += [c for c in _config_classes(value) if c not in out]
    return out


def _count_cross_field_checks(monkeypatch, *roots) -> tuple[collections.Counter[str], list[type]]:
    """Count the calls of every ``validate()`` of the config trees ``roots``, per class name."""
    calls: collections.Counter[str] = collections.Counter()
    checked = [c for root in roots for c in _config_classes(root) if hasattr(c, "validate")]
    for cls in checked:

        def counted(self, _original=cls.validate, _name=cls.__name__):
            calls[_name] += 1
            return _original(self)

        monkeypatch.setattr(cls, "validate", counted)
    return calls, checked


def test_building_a_task_config_runs_each_cross_field_check_exactly_once(monkeypatch):
    from legged_gait.envs.mdp.commands import CommandSampler
    from legged_gait.envs.mdp.curriculum import TerrainCurriculum
    from legged_gait.envs.mdp.gait import GaitClock

    calls, checked = _count_cross_field_checks(monkeypatch, EnvCfg(), TrainCfg())
    assert len(checked) >= 8  # EnvCfg, GaitCfg, CommandCfg, TerrainCfg, TerrainCurriculumCfg, RewardCfg, ...
    overrides = [
        "env.terrain.num_rows=4",
        "env.gait.standing_prob=0.2",
        "env.commands.lin_error_threshold=0.3",
        "seed=3",
    ]
    env_cfg, train_cfg = task_configs("go1_gaits", overrides=overrides, num_envs=8)
    assert calls == {cls.__name__: 1 for cls in checked}
    # components built from the checked config do not check it again ...
    GaitClock(8, env_cfg.gait)
    CommandSampler(8, env_cfg.commands)
    TerrainCurriculum(env_cfg.terrain.num_rows, 5, 8, env_cfg.terrain_curriculum)
    train_cfg.to_rsl_rl_dict()
    assert calls == {cls.__name__: 1 for cls in checked}
    # ... unless it changed since
    env_cfg.gait.standing_prob = 0.3
    GaitClock(8, env_cfg.gait)
    assert calls["GaitCfg"] == 2 and calls["CommandCfg"] == 1


def test_make_env_checks_the_config_once_and_the_env_does_not_check_it_again(monkeypatch):
    from legged_gait.envs.legged_env import GaitEnv

    calls, checked = _count_cross_field_checks(monkeypatch, EnvCfg())
    env = make_env("go1_gaits_flat", num_envs=2, device="cpu", overrides=["env.gait.standing_prob=0.2"])
    assert calls == {cls.__name__: 1 for cls in checked}
    GaitEnv(env.cfg, device="cpu")  # an explicit config that was checked: not checked again
    assert calls == {cls.__name__: 1 for cls in checked}


@pytest.mark.parametrize("task", list_tasks())
def test_default_configs_of_every_task_pass(task):
    env_cfg, train_cfg = task_configs(task)
    assert is_checked(env_cfg) and is_checked(train_cfg)
    defaults = get_task(task)
    default_env = defaults.env_cfg()
    if default_env.gait.condition_grid is None and default_env.gait.condition_sampling == "grid":
        # the one field task_configs fills: the conditions of the CAMP dataset the task trains with
        from legged_gait.motion.dataset import read_condition_grid

        camp = train_cfg.algorithm.camp
        assert env_cfg.gait.condition_grid == read_condition_grid(camp.resolved_dataset_path(), camp.dataset_subset)
        default_env.gait.condition_grid = env_cfg.gait.condition_grid
    assert to_dict(env_cfg) == to_dict(default_env) and to_dict(train_cfg) == to_dict(defaults.train_cfg())
    for cfg in (EnvCfg(), TrainCfg()):
        check_config(cfg)


SHIPPED_RUNS = sorted((REPO_ROOT / "resources" / "policies").glob("*/env.yaml"))


@pytest.mark.parametrize("run", SHIPPED_RUNS, ids=lambda p: p.parent.name)
def test_shipped_run_configs_load(run):
    env_cfg = load_yaml(EnvCfg, run)
    train_cfg = load_yaml(TrainCfg, run.parent / "train.yaml")
    assert is_checked(env_cfg) and is_checked(train_cfg)


def test_legacy_keys_are_one_declarative_table():
    """``LEGACY_KEYS``: old keys moved (to every target, per mapping item, per listed name) or dropped, with one
    DeprecationWarning naming them; a value under the new key wins over a moved one (issue 33)."""
    from legged_gait.utils.config import Dropped, Moved

    @dataclass
    class Term:
        weight: float = 0.0
        on: bool = False
        sigma: float = 1.0

    @dataclass
    class Terms:
        a: Term = field(default_factory=Term)
        b: Term = field(default_factory=lambda: Term(on=True))

    @dataclass
    class Toy:
        terms: Terms = field(default_factory=Terms)
        LEGACY_KEYS: ClassVar[dict] = {
            "scales": Moved(("terms.{}.weight",), each="item"),
            "only": Moved(("terms.{}.on",), each="listed"),
            "sigma": Moved(("terms.a.sigma", "terms.b.sigma")),
            "gate": Dropped("no gate any more"),
        }

    old = {"scales": {"a": 2.0, "b": 3.0}, "only": ["a"], "sigma": 0.5, "gate": 0.7, "terms": {"b": {"sigma": 0.25}}}
    with pytest.warns(DeprecationWarning, match=r"toy\.scales: deprecated; read as toy\.terms\.<name>\.weight") as w:
        cfg = from_dict(Toy, old, prefix="toy")
    assert len(w) == 1 and "toy.gate: no gate any more; dropped" in str(w[0].message)
    assert (cfg.terms.a.weight, cfg.terms.b.weight) == (2.0, 3.0)
    assert cfg.terms.a.on and not cfg.terms.b.on  # listed: True, every other field False
    assert (cfg.terms.a.sigma, cfg.terms.b.sigma) == (0.5, 0.25)  # the new key wins
