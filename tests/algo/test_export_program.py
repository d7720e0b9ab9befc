"""The torch.export path of export_policy: the .pt2 program matches the actor at any batch size, and the export
survives a torch without TorchScript (ONNX + .pt2 are still written, the JSON says what to deploy)."""

from __future__ import annotations

import json

import pytest
import torch

from legged_gait.algo.config import ACTOR_OBS_GROUPS
from legged_gait.algo.export import export_policy, load_program
from legged_gait.algo.models import GaitActor
from tests.algo.dummy_env import DummyEnv


@pytest.fixture(scope="module")
def actor():
    torch.manual_seed(0)
    obs = DummyEnv(num_envs=4).get_observations()
    a = GaitActor(obs, {"actor": list(ACTOR_OBS_GROUPS)}, "actor", 12, obs_normalization=True)
    a.train()
    a.update_normalization(DummyEnv(num_envs=64, seed=3).get_observations())
    return a.eval()


def _inputs(b: int, mode: float):
    g = torch.Generator().manual_seed(b)
    return (
        torch.randn(b, 210, generator=g),
        torch.randn(b, 3, generator=g),
        torch.rand(b, 8, generator=g),
        torch.full((b, 1), mode),
    )


def test_exported_program_matches_the_deployable_module(actor, tmp_path):
    paths = export_policy(actor, tmp_path)
    program = load_program(paths["pt2"])
    reference = actor.as_jit().eval()
    for b in (1, 3, 64):
        for mode in (0.0, 1.0):
            x = _inputs(b, mode)
            torch.testing.assert_close(program(*x), reference(*x), atol=1e-5, rtol=1e-5)
    meta = json.loads((tmp_path / "policy.json").read_text())
    assert meta["files"]["deploy"] == "policy.onnx" and meta["files"]["exported_program"] == "policy.pt2"


def test_export_survives_a_torch_without_torchscript(actor, tmp_path, monkeypatch):
    def gone(*args, **kwargs):
        raise RuntimeError("torch.jit.script was removed")

    monkeypatch.setattr(torch.jit, "script", gone)
    with pytest.warns(UserWarning, match="torchscript export failed"):
        paths = export_policy(actor, tmp_path)
    assert paths["jit"] is None and "removed" in paths["jit_error"]
    assert paths["onnx"] and paths["pt2"]
    meta = json.loads((tmp_path / "policy.json").read_text())
    assert meta["files"]["torchscript"] is None and meta["files"]["deploy"] == "policy.onnx"
    x = _inputs(5, 1.0)
    torch.testing.assert_close(load_program(paths["pt2"])(*x), actor.as_jit().eval()(*x), atol=1e-5, rtol=1e-5)
