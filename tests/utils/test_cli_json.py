"""Strict JSON of the tools' results: non-finite numbers are null, never a bare NaN / Infinity."""

import json
import math

import numpy as np
import pytest
import torch

from legged_gait.utils.cli import CLIError, check_number, json_text, parse_numbers


def test_json_text_is_strict_json():
    data = {
        "a": np.array([1.0, np.nan]),
        "b": torch.tensor([[1.0, math.inf]]),
        "c": np.float32(2.5),
        "d": (1, -math.inf),
    }
    text = json_text(data)

    def refuse(name):
        raise ValueError(name)

    assert json.loads(text, parse_constant=refuse) == {"a": [1.0, None], "b": [[1.0, None]], "c": 2.5, "d": [1, None]}


def test_numbers_must_be_finite_and_in_range():
    assert parse_numbers("1, 0,-0.5", "--command", ("vx", "vy", "wz")) == (1.0, 0.0, -0.5)
    for text in ("nan,0,0", "1,inf,0", "1,0", "a,b,c"):
        with pytest.raises(CLIError, match="--command"):
            parse_numbers(text, "--command", ("vx", "vy", "wz"))
    assert check_number(2.0, "--freq", 1.0, 4.0) == 2.0
    with pytest.raises(CLIError, match=r"--freq: 0 Hz is outside \[1, 4\] Hz \(trained\)"):
        check_number(0.0, "--freq", 1.0, 4.0, " Hz", "trained")
    with pytest.raises(CLIError, match="not a finite number"):
        check_number(float("nan"), "--height")
