"""docs/config_reference.md is the output of ``python -m legged_gait.scripts.config_reference``: every field of the
env and train configs with its type, default, bound and meaning (issue 34). Regenerate it after a config change:

    python -m legged_gait.scripts.config_reference > docs/config_reference.md
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from legged_gait.algo.config import TrainCfg
from legged_gait.envs.config import EnvCfg
from legged_gait.scripts.config_reference import reference_markdown
from legged_gait.utils.config_doc import field_comments, sections

REPO = Path(__file__).resolve().parents[1]
PAGE = REPO / "docs" / "config_reference.md"


def test_the_committed_page_is_the_generated_one(capsys):
    from legged_gait.scripts import config_reference

    config_reference.main([])
    generated = capsys.readouterr().out
    assert generated == reference_markdown()
    assert PAGE.read_text() == generated, (
        "docs/config_reference.md is stale: python -m legged_gait.scripts.config_reference > docs/config_reference.md"
    )


def _leaves(cfg, prefix=""):
    for f in dataclasses.fields(cfg):
        value, path = getattr(cfg, f.name), f"{prefix}{f.name}"
        if dataclasses.is_dataclass(value):
            yield from _leaves(value, f"{path}.")
        elif isinstance(value, dict) and value and all(dataclasses.is_dataclass(v) for v in value.values()):
            for k, v in value.items():
                yield from _leaves(v, f"{path}.{k}.")
        else:
            yield path


def test_every_field_has_a_row_with_its_default_and_bound():
    for root in (EnvCfg(), TrainCfg()):
        rows = {r.path: r for s in sections(root) for r in s.rows}
        assert sorted(rows) == sorted(_leaves(root))
    from legged_gait.tasks import get_task

    tasks = {n: get_task(n).env_cfg() for n in ("go1_gaits", "go1_gaits_flat")}
    env = {r.path: r for s in sections(EnvCfg(), "", tasks) for r in s.rows}
    num_envs = env["num_envs"]
    assert (num_envs.default, num_envs.bounds, num_envs.meaning) == ("4096", ">= 2", "one env per group at least")
    start = env["rewards.terms.tracking_lin_vel.start_sigma"]
    assert start.default == "0.0" and start.tasks == {"go1_gaits": "0.25", "go1_gaits_flat": "0.25"}
    assert env["terrain.mesh_type"].tasks.get("go1_gaits_flat") == '"plane"'
    text = PAGE.read_text()
    assert "| `num_envs` | int | `4096` | >= 2 | one env per group at least |" in text


def test_comments_above_on_and_below_a_field_are_its_meaning():
    @dataclasses.dataclass
    class Toy:
        # the first line
        # and the second
        a: int = 1  # on its line
        b: float = 2.0
        """Below it."""
        c: str = "x"

    comments = field_comments(Toy)
    assert comments == {"a": "the first line and the second on its line", "b": "Below it."}
