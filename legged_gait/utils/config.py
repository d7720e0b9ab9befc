"""Typed configuration: dataclasses <-> plain dicts <-> YAML, dotted command-line overrides, declared bounds.

Every config in the project is a (nested) dataclass whose defaults are the paper's values. This module
gives them one strict round trip:

    cfg = from_dict(EnvCfg, yaml.safe_load(text))   # unknown keys -> ConfigError naming the field
    apply_overrides(cfg, ["rewards.terms.torques.weight=-2e-4", "terrain.num_rows=5"])
    dump_yaml(cfg, "run/env.yaml")

**What** is checked; every ConfigError names the full field path (``path: problem; allowed ...``):

* field values, from the annotation: numbers and booleans are type-checked, ``Literal[...]`` fields against their
  choices, and bounds are declared as ``typing.Annotated`` metadata (numeric bounds apply to every item of a list
  or tuple; no bound rejects None, so an Optional field stays optional)::

      num_envs: Annotated[int, Ge(2)] = 4096
      common_fraction: Annotated[float, Gt(0), Lt(1)] = 0.5
      friction_range: Annotated[tuple[float, float], Ordered(), Ge(0)] = (0.4, 1.25)
      hidden_dims: Annotated[list[int], NonEmpty(), Gt(0)] = ...
      resample_time_s: Annotated[float, Gt(0)] | None = None

* floats are finite everywhere: ``nan`` / ``inf`` (``--set algorithm.clip_param=inf``) is refused for every float
  field, also inside lists, tuples, dicts and Optionals, unless the field declares :class:`AllowInf` (then +-inf
  passes, nan never does)::

      max_force: Annotated[float, Gt(0), AllowInf()] = math.inf   # inf: no limit

* cross-field checks that no field bound can say (``gait.dt == sim.physics_dt * sim.decimation``, names that must
  be reward terms, ...): a short ``validate(self)`` method of the dataclass, raising ConfigError with the path
  *relative to that dataclass* (``"dt: ..."``); the walker prefixes where the dataclass sits (``"gait.dt: ..."``).
  They run after every field check of the tree, children before parents, so they may rely on the field bounds.

* a ``Callable`` field (a reward term's ``func``) holds a function; YAML holds its import path ``"module:name"``
  (:func:`to_dict` writes it, the check imports it back).
* keys of older layouts (a run's env.yaml of before a rename) are declared per class in a ``LEGACY_KEYS`` table
  (:class:`Moved`, :class:`Dropped`) and rewritten with a DeprecationWarning before they are set.

**When**: a config tree is checked once per build, where it is resolved.

* :func:`check_config` walks a tree once: every field, then every ``validate()``. The boundaries that resolve a
  config call it: ``tasks.task_configs``, ``tasks.make_env``, ``scripts/train.py``'s resolved configs and
  ``analysis.rollout.eval_env_cfg``.
* :func:`from_dict`, :func:`load_yaml`, :func:`update` and :func:`apply_overrides` check each value as they set it
  (type, bounds) and end with one :func:`check_config` of the tree, not one per nesting level or override. A
  boundary that goes on changing the config passes ``validate=False`` and checks once at its end.
* A tree remembers the values it passed :func:`check_config` with. :func:`ensure_checked` does nothing on a tree
  whose values have not changed since, and checks it otherwise. Components built from a config (GaitEnv,
  CommandSampler, GaitClock, TerrainCurriculum, generate_terrain, ...) call it on their ``cfg``: a config from a
  boundary is not checked again; one built or edited by hand (as in the tests) is.
"""

from __future__ import annotations

import collections.abc
import dataclasses
import functools
import importlib
import math
import numbers
import types
import typing
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal, TypeVar, get_args, get_origin, get_type_hints

import yaml

T = TypeVar("T")


class ConfigError(ValueError):
    """A configuration value or key is not valid; the message names the field and what is allowed."""


# ---------------------------------------------------------------- bounds: Annotated metadata of fields


class Bound:
    """A declared constraint on a field value; ``check`` raises ConfigError naming ``path``. None always passes."""

    def check(self, path: str, value: Any) -> None:
        raise NotImplementedError

    def __repr__(self) -> str:
        fields: tuple[dataclasses.Field[Any], ...] = dataclasses.fields(self) if dataclasses.is_dataclass(self) else ()
        args = ", ".join(repr(getattr(self, f.name)) for f in fields)
        return f"{type(self).__name__}({args})"


@dataclasses.dataclass(frozen=True, repr=False)
class _Compare(Bound):
    """``value <op> limit``, for every item of a list or tuple."""

    limit: float
    op: ClassVar[str] = ""

    def holds(self, x: Any) -> bool:
        raise NotImplementedError

    def check(self, path: str, value: Any) -> None:
        if value is None:
            return
        items = enumerate(value) if isinstance(value, list | tuple) else [(None, value)]
        for i, x in items:
            if not self.holds(x):
                where = path if i is None else f"{path}[{i}]"
                raise ConfigError(f"{where}: {x!r} is not allowed; must be {self.op} {self.limit!r}")


class Ge(_Compare):
    """``value >= limit``."""

    op = ">="

    def holds(self, x: Any) -> bool:
        return x >= self.limit


class Gt(_Compare):
    """``value > limit``."""

    op = ">"

    def holds(self, x: Any) -> bool:
        return x > self.limit


class Le(_Compare):
    """``value <= limit``."""

    op = "<="

    def holds(self, x: Any) -> bool:
        return x <= self.limit


class Lt(_Compare):
    """``value < limit``."""

    op = "<"

    def holds(self, x: Any) -> bool:
        return x < self.limit


@dataclasses.dataclass(frozen=True, repr=False)
class Ordered(Bound):
    """A ``(low, high)`` range: ``low <= high``."""

    def check(self, path: str, value: Any) -> None:
        if value is None:
            return
        if len(value) != 2:
            raise ConfigError(f"{path}: {value!r} is not allowed; expected a (low, high) pair")
        lo, hi = value
        if lo > hi:
            raise ConfigError(f"{path}: lower bound {lo!r} > upper bound {hi!r}; need (low, high) with low <= high")


@dataclasses.dataclass(frozen=True, repr=False)
class NonEmpty(Bound):
    """A list, tuple, dict or string with at least one item."""

    def check(self, path: str, value: Any) -> None:
        if value is not None and len(value) == 0:
            raise ConfigError(f"{path}: {value!r} is not allowed; must not be empty")


@dataclasses.dataclass(frozen=True, repr=False)
class AllowInf(Bound):
    """Marks a float field (or the floats of a list / tuple / dict field) that may be ``inf`` / ``-inf`` (e.g. "no
    limit"); every other float must be finite. ``nan`` is never allowed."""

    def check(self, path: str, value: Any) -> None:
        return None


# ---------------------------------------------------------------- the walker


def to_dict(cfg: Any) -> Any:
    """Recursively turn a dataclass (or lists/dicts/tuples of them) into plain Python containers; a function
    (a ``Callable`` field, e.g. a reward term's ``func``) becomes its import path ``"module:name"``."""
    if isinstance(cfg, types.FunctionType):
        return function_path(cfg)
    if dataclasses.is_dataclass(cfg) and not isinstance(cfg, type):
        return {f.name: to_dict(getattr(cfg, f.name)) for f in dataclasses.fields(cfg)}
    if isinstance(cfg, dict):
        return {k: to_dict(v) for k, v in cfg.items()}
    if isinstance(cfg, list | tuple):
        return [to_dict(v) for v in cfg]
    return cfg


def function_path(fn: Callable[..., Any]) -> str:
    """``"module:qualname"`` of a function (how a ``Callable`` field is written to YAML; :func:`resolve_function`
    reads it back)."""
    return f"{fn.__module__}:{fn.__qualname__}"


def resolve_function(path: str, value: Any) -> Callable[..., Any]:
    """A ``Callable`` field's value: a callable as it is, or the function named by an import path
    ``"module:name"`` (as :func:`to_dict` writes it); ConfigError naming ``path`` otherwise."""
    if callable(value):
        return value
    if not isinstance(value, str) or value.count(":") != 1:
        raise ConfigError(f"{path}: expected a function or its import path 'module:name', got {value!r}")
    module_name, qualname = value.split(":")
    try:
        obj: Any = importlib.import_module(module_name)
        for part in qualname.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError) as e:
        raise ConfigError(f"{path}: cannot import {value!r} ({type(e).__name__}: {e})") from None
    if not callable(obj):
        raise ConfigError(f"{path}: {value!r} is not a function")
    return obj


def _join(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


def _is_instance(value: Any) -> bool:
    return dataclasses.is_dataclass(value) and not isinstance(value, type)


def _check_value(path: str, tp: Any, value: Any, allow_inf: bool = False) -> Any:
    """Coerce/check ``value`` against the annotation ``tp`` (type, choices, bounds, finite floats; a dataclass value:
    all its fields); return the coerced value. Raise ConfigError naming ``path``. ``allow_inf``: an enclosing
    ``Annotated`` declared :class:`AllowInf`."""
    origin = get_origin(tp)
    if tp is Any:
        _check_finite(path, value, allow_inf)
        return value
    if origin is Annotated:
        base, *metadata = get_args(tp)
        allow_inf = allow_inf or any(isinstance(b, AllowInf) for b in metadata)
        value = _check_value(path, base, value, allow_inf)
        for bound in metadata:
            if isinstance(bound, Bound):
                bound.check(path, value)
        return value
    if origin is collections.abc.Callable:
        return resolve_function(path, value)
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
                return _check_value(path, a, value, allow_inf)
            except ConfigError as e:
                errors.append(str(e))
        if len(errors) == 1:  # Optional[X]: X's own message
            raise ConfigError(errors[0] + (" (or null)" if type(None) in args else ""))
        raise ConfigError(f"{path}: {value!r} matches none of {args}: {'; '.join(errors)}")
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        if _is_instance(value):
            _check_fields(value, path)
            return value
        if not isinstance(value, dict):
            raise ConfigError(f"{path}: expected a mapping for {tp.__name__}, got {value!r}")
        return _build(tp, value, path)
    if origin in (list, tuple):
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{path}: expected a list, got {value!r}")
        args = get_args(tp)
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(args) != len(value):
                raise ConfigError(f"{path}: expected {len(args)} items, got {len(value)}")
            return tuple(_check_value(f"{path}[{i}]", a, v, allow_inf) for i, (a, v) in enumerate(zip(args, value)))
        item_tp = args[0] if args else Any
        out = [_check_value(f"{path}[{i}]", item_tp, v, allow_inf) for i, v in enumerate(value)]
        return tuple(out) if origin is tuple else out
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{path}: expected a mapping, got {value!r}")
        args = get_args(tp)
        vt = args[1] if args else Any
        return {k: _check_value(f"{path}.{k}", vt, v, allow_inf) for k, v in value.items()}
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ConfigError(f"{path}: expected a number, got {value!r}")
        value = float(value)
        if math.isnan(value) or (math.isinf(value) and not allow_inf):
            need = "a number (inf allowed, not nan)" if allow_inf else "a finite number"
            raise ConfigError(f"{path}: {value!r} is not allowed; must be {need}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            if isinstance(value, float) and value.is_integer():
                return int(value)
            raise ConfigError(f"{path}: expected an integer, got {value!r}")
        return int(value)
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path}: expected true/false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path}: expected a string, got {value!r}")
        return value
    return value


def _check_finite(path: str, value: Any, allow_inf: bool) -> None:
    """The floats of an untyped (``Any``) value are finite too (nested lists / tuples / dicts)."""
    if isinstance(value, float):
        if math.isnan(value) or (math.isinf(value) and not allow_inf):
            raise ConfigError(f"{path}: {value!r} is not allowed; must be a finite number")
    elif isinstance(value, list | tuple):
        for i, v in enumerate(value):
            _check_finite(f"{path}[{i}]", v, allow_inf)
    elif isinstance(value, dict):
        for k, v in value.items():
            _check_finite(f"{path}.{k}", v, allow_inf)


def _hints(cls: type) -> dict[str, Any]:
    return _cached_hints(cls)


@functools.cache
def _cached_hints(cls: Any) -> dict[str, Any]:
    return get_type_hints(cls, include_extras=True)


def _check_fields(cfg: Any, prefix: str) -> None:
    """Type, choices and bounds of every field of ``cfg`` and of its nested dataclasses."""
    hints = _hints(type(cfg))
    for f in dataclasses.fields(cfg):
        _check_value(_join(prefix, f.name), hints[f.name], getattr(cfg, f.name))


def _cross_checks(cfg: Any, prefix: str) -> None:
    """The ``validate()`` methods of the tree, children first; their paths get ``prefix``."""
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        if _is_instance(value):
            _cross_checks(value, _join(prefix, f.name))
    validate = getattr(cfg, "validate", None)
    if callable(validate):
        try:
            validate()
        except ConfigError as e:
            if prefix:
                e.args = (f"{prefix}.{e.args[0]}", *e.args[1:])
            raise


_CHECKED = "_config_checked_values"  # instance attribute (not a field): the values the tree passed check_config with


def _remember(cfg: Any) -> dict[str, Any]:
    values = {}
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        values[f.name] = _remember(value) if _is_instance(value) else to_dict(value)
    object.__setattr__(cfg, _CHECKED, values)  # object.__setattr__: frozen dataclasses too
    return values


def check_config(cfg: T, prefix: str = "") -> T:
    """Check a whole config tree once: the type, choices and bounds of every field, then every cross-field
    ``validate()`` (children first). Raise ConfigError naming the full path (``prefix.field...``). Returns ``cfg``."""
    _check_fields(cfg, prefix)
    _cross_checks(cfg, prefix)
    _remember(cfg)
    return cfg


def is_checked(cfg: Any) -> bool:
    """True if ``cfg`` passed :func:`check_config` and none of its values changed since."""
    return getattr(cfg, _CHECKED, None) == to_dict(cfg)


def ensure_checked(cfg: T, prefix: str = "") -> T:
    """:func:`check_config` unless the tree was already checked with its current values (see the module docstring:
    components call this on their cfg, so that a config checked at its boundary is not checked again)."""
    if not is_checked(cfg):
        check_config(cfg, prefix)
    return cfg


# ---------------------------------------------------------------- building and changing configs


def _build(cls: type[T], data: dict[str, Any] | None, prefix: str) -> T:
    data = data or {}
    if not isinstance(data, dict):
        raise ConfigError(f"{prefix or cls.__name__}: expected a mapping, got {data!r}")
    cfg = cls()
    _set(cfg, data, prefix)
    return cfg


def _set(cfg: Any, data: dict[str, Any], prefix: str) -> None:
    """Set the values of ``data`` (nested mappings update nested dataclasses in place), checking each one.

    A config class may declare ``LEGACY_KEYS`` (see :class:`Dropped`, :class:`Moved`): keys of an older layout (a run's
    env.yaml, an old override) are rewritten into the current one before they are set."""
    legacy = getattr(type(cfg), "LEGACY_KEYS", None)
    if legacy:
        data = upgrade_legacy_keys(cfg, data, legacy, prefix)
    hints = _hints(type(cfg))
    names = [f.name for f in dataclasses.fields(cfg)]
    for key, value in data.items():
        path = _join(prefix, key)
        if key not in names:
            raise ConfigError(f"{path}: unknown key; {type(cfg).__name__} has {names}")
        current = getattr(cfg, key)
        if _is_instance(current) and isinstance(value, dict):
            _set(current, value, path)
        else:
            setattr(cfg, key, _check_value(path, hints[key], value))


# ---------------------------------------------------------------- keys of older layouts


@dataclasses.dataclass(frozen=True)
class Dropped:
    """A ``LEGACY_KEYS`` entry: the old key is no longer read; it is dropped with a DeprecationWarning saying
    ``why``."""

    why: str


@dataclasses.dataclass(frozen=True)
class Moved:
    """A ``LEGACY_KEYS`` entry: the old key's value now lives at ``targets`` (dotted paths below the config class).

    ``each``: ``"value"`` the value goes to every target; ``"item"`` the old value is a mapping and each item
    ``{name: v}`` goes to the targets with ``{}`` replaced by ``name``; ``"listed"`` the old value is a list of
    names and every field of the dataclass at the ``{}`` gets True if listed, False otherwise."""

    targets: tuple[str, ...]
    each: Literal["value", "item", "listed"] = "value"


Legacy = Dropped | Moved


def _deep_merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for k, v in over.items():
        out[k] = _deep_merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _put(tree: dict[str, Any], path: str, value: Any) -> None:
    *parents, leaf = path.split(".")
    for p in parents:
        tree = tree.setdefault(p, {})
    tree[leaf] = value


def upgrade_legacy_keys(cfg: Any, data: dict[str, Any], legacy: dict[str, Legacy], prefix: str) -> dict[str, Any]:
    """``data`` with the old keys of ``legacy`` (the class's ``LEGACY_KEYS``) rewritten (:class:`Moved`) or dropped
    (:class:`Dropped`), one DeprecationWarning naming them; values given under the new keys win over moved ones."""
    found = [k for k in legacy if k in data]
    if not found:
        return data
    data = dict(data)
    moved: dict[str, Any] = {}
    notes: list[str] = []
    where = f"{prefix}." if prefix else ""
    for key in found:
        rule, value = legacy[key], data.pop(key)
        if isinstance(rule, Dropped):
            notes.append(f"{where}{key}: {rule.why}; dropped")
            continue
        for target in rule.targets:
            if rule.each == "value":
                _put(moved, target, value)
            elif rule.each == "item":
                for name, v in (value or {}).items():
                    _put(moved, target.format(name), v)
            else:  # "listed": every field of the dataclass holding the "{}" entries
                holder: Any = cfg
                for part in target.split(".{}")[0].split("."):
                    holder = getattr(holder, part)
                listed = set(value or [])
                for f in dataclasses.fields(holder):
                    _put(moved, target.format(f.name), f.name in listed)
        shown = ", ".join(where + t.replace("{}", "<name>") for t in rule.targets)
        notes.append(f"{where}{key}: deprecated; read as {shown}")
    warnings.warn("; ".join(notes), DeprecationWarning, stacklevel=4)
    return _deep_merge(moved, data)


def from_dict(cls: type[T], data: dict[str, Any] | None, *, prefix: str = "", validate: bool = True) -> T:
    """Build ``cls`` from a mapping, starting from the defaults; reject unknown keys. Every value is checked as it is
    set; ``validate``: then :func:`check_config` the result (False: the caller checks it once later).
    ``prefix``: where ``cls`` sits in a larger config, for the error paths."""
    cfg = _build(cls, data, prefix)
    if validate:
        check_config(cfg, prefix)
    return cfg


def update(cfg: T, data: dict[str, Any], *, prefix: str = "", validate: bool = True) -> T:
    """Update a dataclass instance in place from a (possibly partial, nested) mapping; checks as :func:`from_dict`."""
    _set(cfg, data, prefix)
    if validate:
        check_config(cfg, prefix)
    return cfg


def apply_overrides(cfg: T, overrides: list[str] | None, *, validate: bool = True) -> T:
    """Apply ``key.sub=value`` strings (values parsed as YAML) to a dataclass config in place. Every value is checked
    as it is set; ``validate``: then one :func:`check_config` of ``cfg`` if anything was set."""
    for item in overrides or []:
        if "=" not in item:
            raise ConfigError(f"override {item!r}: expected key=value (e.g. env.num_envs=512)")
        key, raw = item.split("=", 1)
        value = _parse_scalar(raw)
        *parents, leaf = key.strip().split(".")
        nested: dict[str, Any] = {leaf: value}
        for p in reversed(parents):
            nested = {p: nested}
        _set(cfg, nested, "")
    if validate and overrides:
        check_config(cfg)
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


def load_yaml(cls: type[T], path_or_text: str | Path, *, validate: bool = True) -> T:
    """``cls`` from a YAML file (or YAML text), checked as :func:`from_dict`. A file that is empty, not YAML or not a
    mapping raises :class:`ConfigError` naming the file (an empty ``env.yaml`` must not silently mean the defaults);
    errors of its keys and values are prefixed with the file name."""
    p = Path(path_or_text)
    try:
        is_file = "\n" not in str(path_or_text) and p.is_file()
    except OSError:  # YAML text too long for a file name
        is_file = False
    if not is_file:
        return from_dict(cls, yaml.safe_load(str(path_or_text)), validate=validate)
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
        return from_dict(cls, data, validate=validate)
    except ConfigError as e:
        raise ConfigError(f"{p}: {e}") from e
