"""export_policy: TorchScript and ONNX give the training actor's deterministic actions; the JSON describes them."""

from __future__ import annotations

import json

import numpy as np
import onnx
import pytest
import torch
from onnx.reference import ReferenceEvaluator
from tensordict import TensorDict

from legged_gait.algo.config import ACTOR_OBS_GROUPS
from legged_gait.algo.export import export_policy
from legged_gait.algo.models import GaitActor
from legged_gait.robots import go1
from tests.algo.dummy_env import DummyEnv

B = 32


def random_obs(n: int, seed: int, mode: torch.Tensor) -> TensorDict:
    g = torch.Generator().manual_seed(seed)
    history = 2.0 * torch.randn(n, 210, generator=g) + 0.5
    return TensorDict(
        {
            "proprio_history": history,
            "proprio": history[:, -42:].clone(),
            "command": torch.randn(n, 3, generator=g),
            "gait": torch.rand(n, 8, generator=g),
            "group": mode,
        },
        batch_size=[n],
    )


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    torch.manual_seed(0)
    obs = DummyEnv(num_envs=4).get_observations()
    actor = GaitActor(obs, {"actor": list(ACTOR_OBS_GROUPS)}, "actor", 12, obs_normalization=True)
    actor.train()
    for seed in range(3):  # non-trivial normalizer statistics
        actor.update_normalization(random_obs(256, 100 + seed, torch.zeros(256, 1)))
    actor.eval()
    paths = export_policy(actor, tmp_path_factory.mktemp("export"))
    return actor, paths


MODES = {
    "encoder": torch.zeros(B, 1),
    "generator": torch.ones(B, 1),
    "mixed": (torch.arange(B) % 2).float().unsqueeze(-1),
}


@pytest.mark.parametrize("mode_name", list(MODES))
def test_torchscript_matches_the_training_actor(exported, mode_name):
    actor, paths = exported
    policy = torch.jit.load(paths["jit"])
    mode = MODES[mode_name]
    obs = random_obs(B, 1, mode)
    with torch.no_grad():
        expected = actor(obs)
        got = policy(obs["proprio_history"], obs["command"], obs["gait"], mode)
    assert got.shape == (B, 12)
    torch.testing.assert_close(got, expected, rtol=1e-5, atol=1e-6)


def test_forced_generator_equals_mode_one(exported):
    actor, paths = exported
    policy = torch.jit.load(paths["jit"])
    obs = random_obs(B, 2, torch.zeros(B, 1))  # all "common" by group flag
    actor.set_gait_source("generator")
    try:
        with torch.no_grad():
            expected = actor(obs)
    finally:
        actor.set_gait_source("group")
    with torch.no_grad():
        got = policy(obs["proprio_history"], obs["command"], obs["gait"], torch.ones(B, 1))
    torch.testing.assert_close(got, expected, rtol=1e-5, atol=1e-6)


def test_onnx_matches_torchscript(exported):
    _, paths = exported
    assert paths["onnx"] is not None, paths.get("onnx_error")
    model = onnx.load(paths["onnx"])
    onnx.checker.check_model(model)
    assert model.opset_import[0].version == 18
    assert [i.name for i in model.graph.input] == ["proprio_history", "command", "gait", "mode"]
    policy = torch.jit.load(paths["jit"])
    evaluator = ReferenceEvaluator(model)
    for n in (1, 5):  # dynamic batch
        mode = (torch.arange(n) % 2).float().unsqueeze(-1)
        obs = random_obs(n, 3, mode)
        inputs = {k: obs[k].numpy() for k in ("proprio_history", "command", "gait")} | {"mode": mode.numpy()}
        (got,) = evaluator.run(None, inputs)
        with torch.no_grad():
            expected = policy(obs["proprio_history"], obs["command"], obs["gait"], mode).numpy()
        np.testing.assert_allclose(got, expected, rtol=1e-4, atol=1e-5)


def test_json_describes_inputs_normalization_and_robot(exported):
    actor, paths = exported
    meta = json.loads(open(paths["json"]).read())
    assert [i["name"] for i in meta["inputs"]] == ["proprio_history", "command", "gait", "mode"]
    assert [i["shape"][1] for i in meta["inputs"]] == [210, 3, 8, 1]
    assert meta["joint_names"] == list(go1.JOINT_NAMES)
    assert meta["nominal_joint_pos"] == pytest.approx(list(go1.NOMINAL_JOINT_POS))
    assert meta["action_scale"] == [float(x) for x in go1.ACTION_SCALE] and meta["pd_gains"] == {"kp": 20.0, "kd": 0.5}
    norm = meta["normalization"]["command"]
    assert norm["mean"] == pytest.approx(actor.input_normalizers["command"].mean.tolist())
    assert norm["std"] == pytest.approx(actor.input_normalizers["command"].std.tolist())
    assert meta["normalization"]["included_in_model"] is True
    assert meta["files"]["torchscript"] == "policy.pt" and meta["files"]["onnx"] == "policy.onnx"
