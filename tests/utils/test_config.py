"""Typed configs: strict keys, Literal choices, type checks, dotted overrides, YAML round trip."""

from dataclasses import dataclass, field
from typing import Literal

import pytest

from legged_gait.utils.config import ConfigError, apply_overrides, dump_yaml, from_dict, load_yaml, to_dict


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
