"""Every float of every config is finite (issue 26, item 6): ``nan`` / ``inf`` is refused naming the field, unless the
field declares ``AllowInf``."""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from typing import Annotated, Any, get_args, get_origin

import pytest

from legged_gait.algo.config import TrainCfg
from legged_gait.analysis.calibration import CalibrationCfg
from legged_gait.analysis.camp_signal import SignalCfg
from legged_gait.analysis.conditions import EvalSettings
from legged_gait.analysis.separability import ClassifierCfg
from legged_gait.envs.config import EnvCfg
from legged_gait.envs.worlds import WorldCfg
from legged_gait.motion.tracking import TrackingCfg
from legged_gait.motion.trajopt import TOConfig
from legged_gait.tasks import task_configs
from legged_gait.utils.config import AllowInf, ConfigError, _hints, apply_overrides, check_config, load_yaml

ROOTS = [EnvCfg, TrainCfg, CalibrationCfg, EvalSettings, WorldCfg, ClassifierCfg, TrackingCfg, TOConfig, SignalCfg]


def _mentions_float(tp: Any) -> bool:
    return tp is float or any(_mentions_float(a) for a in get_args(tp))


def _allows_inf(tp: Any) -> bool:
    if get_origin(tp) is Annotated:
        return any(isinstance(m, AllowInf) for m in get_args(tp)[1:]) or _allows_inf(get_args(tp)[0])
    if get_origin(tp) in (typing.Union, types.UnionType):
        return any(_allows_inf(a) for a in get_args(tp))
    return False


def _float_fields(cfg: Any, prefix: str = "") -> list[tuple[str, Any, str, Any]]:
    """(path, owner instance, field name, annotation) of every float-typed field of a config tree, also inside
    dicts of dataclasses (the reward terms)."""
    out = []
    hints = _hints(type(cfg))
    for f in dataclasses.fields(cfg):
        value, path = getattr(cfg, f.name), f"{prefix}{f.name}"
        if dataclasses.is_dataclass(value):
            out += _float_fields(value, f"{path}.")
        elif isinstance(value, dict) and value and all(dataclasses.is_dataclass(v) for v in value.values()):
            for k, v in value.items():
                out += _float_fields(v, f"{path}.{k}.")
        elif _mentions_float(hints[f.name]):
            out.append((path, cfg, f.name, hints[f.name]))
    return out


def _with(value: Any, bad: float) -> Any:
    """``value`` with its first float leaf (or itself) replaced by ``bad`` (nested lists, tuples, dicts)."""
    if isinstance(value, dict) and value:
        key = next(iter(value))
        return {**value, key: _with(value[key], bad)}
    if isinstance(value, list | tuple) and value:
        items = list(value)
        i = next((i for i, x in enumerate(items) if not isinstance(x, int | bool | str)), 0)
        items[i] = _with(items[i], bad)
        return type(value)(items)
    return bad


def _bad_value(tp: Any, bad: float) -> Any:
    """A value of the annotation ``tp`` whose first float is ``bad`` (for fields that default to None)."""
    origin, args = get_origin(tp), get_args(tp)
    if origin is Annotated:
        return _bad_value(args[0], bad)
    if origin in (typing.Union, types.UnionType):
        return _bad_value(next(a for a in args if a is not type(None) and _mentions_float(a)), bad)
    if origin is tuple:
        fixed = [a for a in args if a is not Ellipsis]
        return tuple(_bad_value(a, bad) if i == 0 else _bad_value(a, 0.0) for i, a in enumerate(fixed))
    if origin is list:
        return [_bad_value(args[0], bad)]
    if origin is dict:
        return {"key": _bad_value(args[1], bad)}
    return bad if tp is float else 0


def _all_float_fields():
    for root in ROOTS:
        cfg = root()
        for path, *_ in _float_fields(cfg):
            yield pytest.param(root, path, id=f"{root.__name__}.{path}")


def _owner(cfg: Any, path: str) -> tuple[Any, str]:
    *parents, leaf = path.split(".")
    for p in parents:
        cfg = cfg[p] if isinstance(cfg, dict) else getattr(cfg, p)
    return cfg, leaf


def test_the_walk_sees_the_configs_floats():
    paths = {f"{r.__name__}.{p}" for r in ROOTS for p, *_ in _float_fields(r())}
    assert len(paths) > 150
    for expected in (
        "TrainCfg.algorithm.clip_param",
        "EnvCfg.rewards.terms.torques.weight",
        "EnvCfg.domain_rand.friction_range",
        "EvalSettings.robust_duration_s",
    ):
        assert expected in paths


@pytest.mark.parametrize("root, path", list(_all_float_fields()))
def test_every_float_field_refuses_nan_and_inf(root, path):
    for bad in (math.nan, math.inf, -math.inf):
        cfg = root()
        owner, leaf = _owner(cfg, path)
        tp = _hints(type(owner))[leaf]
        value = getattr(owner, leaf)
        empty = isinstance(value, list | tuple | dict) and not value  # e.g. TrackingCfg.target_offsets = ()
        value = _bad_value(tp, bad) if value is None or empty else _with(value, bad)
        object.__setattr__(owner, leaf, value)  # frozen dataclasses too
        if math.isinf(bad) and _allows_inf(tp):
            check_config(cfg)
            continue
        with pytest.raises(ConfigError, match=rf"^{path}(\.\w+)?(\[\d+\])*: -?(nan|inf) is not allowed"):
            check_config(cfg)


@pytest.mark.parametrize("raw", ["inf", "-inf", ".inf", "nan", ".nan", "1e999"])
def test_overrides_and_yaml_refuse_non_finite_floats(raw, tmp_path):
    with pytest.raises(ConfigError, match=r"^algorithm\.clip_param: -?(nan|inf) is not allowed; must be a finite"):
        apply_overrides(TrainCfg(), [f"algorithm.clip_param={raw}"])
    with pytest.raises(ConfigError, match="clip_param"):
        task_configs("go1_gaits_flat", [f"algorithm.clip_param={raw}"])
    with pytest.raises(ConfigError, match="sigma"):
        task_configs("go1_gaits_flat", [f"env.rewards.terms.tracking_lin_vel.sigma={raw}"])
    (tmp_path / "train.yaml").write_text(f"algorithm:\n  clip_param: {raw}\n")
    with pytest.raises(ConfigError, match=r"train\.yaml: algorithm\.clip_param: "):  # YAML's 'inf' is a string
        load_yaml(TrainCfg, tmp_path / "train.yaml")


def test_a_field_may_allow_inf_but_never_nan():
    @dataclasses.dataclass
    class Limits:
        max_force: Annotated[float, AllowInf()] = math.inf
        pair: Annotated[tuple[float, float], AllowInf()] = (0.0, math.inf)
        plain: float = 1.0

    check_config(Limits())
    with pytest.raises(ConfigError, match=r"^max_force: nan is not allowed; must be a number \(inf allowed, not nan"):
        check_config(Limits(max_force=math.nan))
    with pytest.raises(ConfigError, match=r"^plain: inf is not allowed; must be a finite number"):
        check_config(Limits(plain=math.inf))
