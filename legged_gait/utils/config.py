"""Typed configuration: dataclasses <-> plain dicts <-> YAML, with dotted command-line overrides.

Every config in the project is a (nested) dataclass whose defaults are the paper's values. This module
gives them one strict round trip:

    cfg = from_dict(EnvCfg, yaml.safe_load(text))   # unknown keys -> ConfigError naming the field
    apply_overrides(cfg, ["rewards.scales.torques=-2e-4", "terrain.num_rows=5"])
    dump_yaml(cfg, "run/env.yaml")

Fields typed ``Literal[...]`` are checked against their allowed values; numbers and booleans are
type-checked, so a typo fails before any GPU work starts.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from pathlib import Path
from typing import Any, Literal, TypeVar, get_args, get_origin, get_type_hints

import yaml

T = TypeVar("T")


class ConfigError(ValueError):
    """A configuration value or key is not valid; the message names the field and what is allowed."""


def to_dict(cfg: Any) -> Any:
    """Recursively turn a dataclass (or lists/dicts/tuples of them) into plain Python containers."""
    if dataclasses.is_dataclass(cfg) and not isinstance(cfg, type):
        return {f.name: to_dict(getattr(cfg, f.name)) for f in dataclasses.fields(cfg)}
    if isinstance(cfg, dict):
        return {k: to_dict(v) for k, v in cfg.items()}
    if isinstance(cfg, list | tuple):
        return [to_dict(v) for v in cfg]
    return cfg


def _check_value(path: str, tp: Any, value: Any) -> Any:
    """Coerce/check ``value`` against the annotation ``tp``; raise ConfigError naming ``path``."""
    origin = get_origin(tp)
    if tp is Any:
        return value
    if origin is Literal:
        allowed = get_args(tp)
        if value not in allowed:
            raise ConfigError(f"{path}: {value!r} is not allowed; choose one of {list(allowed)}")
        return value
    if origin in (typing.Union, types.UnionType):
        args = get_args(tp)
        if value is None and type(None) in args:
            return None
        errors = []
        for a in args:
            if a is type(None):
                continue
            try:
                return _check_value(path, a, value)
            except ConfigError as e:
                errors.append(str(e))
        raise ConfigError(f"{path}: {value!r} matches none of {args}: {'; '.join(errors)}")
    if dataclasses.is_dataclass(tp):
        if dataclasses.is_dataclass(value):
            return value
        if not isinstance(value, dict):
            raise ConfigError(f"{path}: expected a mapping for {tp.__name__}, got {value!r}")
        return from_dict(tp, value, _prefix=path + ".")
    if origin in (list, tuple):
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{path}: expected a list, got {value!r}")
        args = get_args(tp)
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(args) != len(value):
                raise ConfigError(f"{path}: expected {len(args)} items, got {len(value)}")
            return tuple(_check_value(f"{path}[{i}]", a, v) for i, (a, v) in enumerate(zip(args, value)))
        item_tp = args[0] if args else Any
        out = [_check_value(f"{path}[{i}]", item_tp, v) for i, v in enumerate(value)]
        return tuple(out) if origin is tuple else out
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{path}: expected a mapping, got {value!r}")
        args = get_args(tp)
        vt = args[1] if args else Any
        return {k: _check_value(f"{path}.{k}", vt, v) for k, v in value.items()}
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{path}: expected a number, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                return int(value)
            raise ConfigError(f"{path}: expected an integer, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path}: expected true/false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path}: expected a string, got {value!r}")
        return value
    return value


def _hints(cls: type) -> dict[str, Any]:
    return get_type_hints(cls, include_extras=False)


def from_dict(cls: type[T], data: dict[str, Any] | None, _prefix: str = "") -> T:
    """Build ``cls`` from a mapping, starting from the defaults; reject unknown keys."""
    data = data or {}
    if not isinstance(data, dict):
        raise ConfigError(f"{_prefix.rstrip('.') or cls.__name__}: expected a mapping, got {data!r}")
    cfg = cls()
    update(cfg, data, _prefix)
    return cfg


def update(cfg: Any, data: dict[str, Any], _prefix: str = "") -> Any:
    """Update a dataclass instance in place from a (possibly partial, nested) mapping."""
    hints = _hints(type(cfg))
    names = [f.name for f in dataclasses.fields(cfg)]
    for key, value in data.items():
        path = f"{_prefix}{key}"
        if key not in names:
            raise ConfigError(f"{path}: unknown key; {type(cfg).__name__} has {names}")
        current = getattr(cfg, key)
        tp = hints[key]
        if dataclasses.is_dataclass(current) and isinstance(value, dict):
            update(current, value, path + ".")
        else:
            setattr(cfg, key, _check_value(path, tp, value))
    validate = getattr(cfg, "validate", None)
    if callable(validate):
        validate()
    return cfg


def apply_overrides(cfg: Any, overrides: list[str] | None) -> Any:
    """Apply ``key.sub=value`` strings (values parsed as YAML) to a dataclass config in place."""
    for item in overrides or []:
        if "=" not in item:
            raise ConfigError(f"override {item!r}: expected key=value (e.g. env.num_envs=512)")
        key, raw = item.split("=", 1)
        value = _parse_scalar(raw)
        *parents, leaf = key.strip().split(".")
        nested: dict[str, Any] = {leaf: value}
        for p in reversed(parents):
            nested = {p: nested}
        update(cfg, nested)
    return cfg


def _parse_scalar(raw: str) -> Any:
    """YAML value of a command-line override; also numbers YAML 1.1 leaves as strings (``1e-4``)."""
    value = yaml.safe_load(raw)
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    return value


def dump_yaml(cfg: Any, path: str | Path | None = None) -> str:
    text = yaml.safe_dump(to_dict(cfg), sort_keys=False)
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(text)
    return text


def load_yaml(cls: type[T], path_or_text: str | Path) -> T:
    """``cls`` from a YAML file (or YAML text). A file that is empty, not YAML or not a mapping raises
    :class:`ConfigError` naming the file (an empty ``env.yaml`` must not silently mean the defaults); errors of
    its keys and values are prefixed with the file name."""
    p = Path(path_or_text)
    is_file = len(str(path_or_text)) < 4096 and p.is_file()
    if not is_file:
        return from_dict(cls, yaml.safe_load(str(path_or_text)))
    try:
        text = p.read_text()
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"{p}: cannot read ({type(e).__name__}: {e})") from e
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        where = getattr(e, "problem_mark", None)
        at = f" at line {where.line + 1}, column {where.column + 1}" if where is not None else ""
        problem = getattr(e, "problem", None) or type(e).__name__
        raise ConfigError(f"{p}: malformed YAML{at}: {problem}") from e
    if data is None:
        raise ConfigError(
            f"{p}: the file is empty; expected the {cls.__name__} mapping (an empty file does not mean the defaults)"
        )
    if not isinstance(data, dict):
        raise ConfigError(f"{p}: expected a mapping of {cls.__name__} keys, got {type(data).__name__}")
    try:
        return from_dict(cls, data)
    except ConfigError as e:
        raise ConfigError(f"{p}: {e}") from e
