"""sim2sim.py end to end: a freshly exported random policy runs 1 s in native MuJoCo with finite results."""

import json
import math

import pytest

from legged_gait.analysis.smoke import write_random_checkpoint
from legged_gait.scripts import export_policy, sim2sim

try:  # video needs the viz extra
    import imageio  # noqa: F401

    HAVE_IMAGEIO = True
except ImportError:
    HAVE_IMAGEIO = False


@pytest.fixture(scope="session")
def random_checkpoint(tmp_path_factory):
    return write_random_checkpoint(tmp_path_factory.getbasetemp() / "random_checkpoint")


@pytest.fixture(scope="module")
def exported(random_checkpoint, tmp_path_factory):
    return export_policy.main(["--checkpoint", str(random_checkpoint), "--out", str(tmp_path_factory.mktemp("exp"))])


@pytest.mark.parametrize("gait,extra", [("trot", ["--freq", "2"]), ("adaptive", []), ("standing", [])])
def test_sim2sim_runs_and_reports_finite_numbers(exported, tmp_path, gait, extra):
    out_json = tmp_path / "res.json"
    args = ["--policy", exported["jit"], "--gait", gait, *extra, "--out", str(out_json), "--duration", "1"]
    if gait == "trot" and HAVE_IMAGEIO:
        args += ["--video", str(tmp_path / "s2s.mp4")]
    res = sim2sim.main(args)
    assert json.loads(out_json.read_text()) == json.loads(json.dumps(res))
    assert isinstance(res["stayed_up"], bool) and res["gait"] == gait
    if res["stayed_up"]:
        assert res["steps"] == 50 and res["fall_time_s"] is None
    for key in ("rmse_vx", "rmse_vy", "rmse_wz", "mean_vx", "mean_base_height"):
        assert res[key] is not None and math.isfinite(res[key])
    if gait == "standing":
        assert list(res["command"]) == [0.0, 0.0, 0.0]
    if gait == "trot" and HAVE_IMAGEIO:
        assert (tmp_path / "s2s.mp4").stat().st_size > 2000


def test_sim2sim_rejects_unknown_gait(exported):
    with pytest.raises(SystemExit):
        sim2sim.main(["--policy", exported["jit"], "--gait", "gallop", "--duration", "0.1"])


def _strict(text: str):
    """json.loads that refuses NaN / Infinity (not JSON)."""

    def refuse(name):
        raise ValueError(f"not JSON: {name}")

    return json.loads(text, parse_constant=refuse)


def test_sim2sim_writes_strict_json_when_nothing_is_scored(exported, tmp_path, capsys):
    """A transient as long as the run leaves nothing to score: the RMSEs are null, never a bare NaN."""
    out_json = tmp_path / "res.json"
    res = sim2sim.main(["--policy", exported["jit"], "--duration", "0.1", "--transient", "0.1", "--out", str(out_json)])
    assert res["rmse_vx"] is None and res["mean_vx"] is None
    assert _strict(capsys.readouterr().out) == _strict(out_json.read_text()) == res


def test_sim2sim_runs_the_onnx_export(exported, tmp_path, capsys):
    """The deployable ``policy.onnx`` in onnxruntime: the same actions as the TorchScript export, and a sim2sim run."""
    pytest.importorskip("onnxruntime", reason="the onnx extra: pip install 'legged_gait[onnx]'")
    import torch

    from legged_gait.algo.export import load_onnx
    from legged_gait.analysis.sim2sim import load_policy

    assert exported["onnx"], "export_policy wrote no policy.onnx"
    onnx_policy, jit_policy = load_onnx(exported["onnx"]), load_policy(exported["jit"])
    g = torch.Generator().manual_seed(0)
    inputs = (torch.randn(3, 210, generator=g), torch.randn(3, 3, generator=g), torch.randn(3, 8, generator=g))
    mode = torch.tensor([[0.0], [1.0], [0.0]])
    with torch.inference_mode():
        expected = jit_policy(*inputs, mode)
    torch.testing.assert_close(onnx_policy(*inputs, mode), expected, atol=1e-4, rtol=1e-4)
    res = sim2sim.main(["--policy", exported["onnx"], "--gait", "trot", "--duration", "0.3"])
    assert _strict(capsys.readouterr().out) == res
    assert res["steps"] > 0 and res["mean_base_height"] is not None


def test_sim2sim_onnx_without_onnxruntime_is_one_line(exported, monkeypatch, capsys):
    import sys

    monkeypatch.setitem(sys.modules, "onnxruntime", None)  # import raises ImportError, as when not installed
    assert exported["onnx"]
    with pytest.raises(SystemExit) as e:
        sim2sim.main(["--policy", exported["onnx"], "--duration", "0.1"])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "needs the Python package 'onnxruntime'" in err[0] and "legged_gait[onnx]" in err[0]


def test_export_writes_the_trained_ranges_and_per_joint_scale(exported, random_checkpoint):
    from legged_gait.envs.config import EnvCfg
    from legged_gait.utils.config import load_yaml

    env_cfg = load_yaml(EnvCfg, random_checkpoint.parent / "env.yaml")
    meta = json.loads(open(exported["json"]).read())
    ranges = meta["trained_ranges"]
    assert ranges["commands"]["vx_limits"] == list(env_cfg.commands.vx_limits)
    assert ranges["gait"]["freq_range"] == list(env_cfg.gait.freq_range)
    assert "env.yaml" in ranges["source"]
    assert meta["action_scale"] == env_cfg.control.joint_scale() == [0.6, 1.2, 1.4] * 4


def _copy_export(exported, dest, edit=None):
    """The TorchScript export and its policy.json in a bare folder (no env.yaml near it), the JSON edited."""
    import shutil

    dest.mkdir()
    shutil.copy(exported["jit"], dest / "policy.pt")
    meta = json.loads(open(exported["json"]).read())
    if edit is not None:
        edit(meta)
    (dest / "policy.json").write_text(json.dumps(meta))
    return str(dest / "policy.pt")


def test_sim2sim_checks_against_the_ranges_in_policy_json_wherever_it_is_copied(exported, tmp_path, capsys):
    """Issue 34, item 4: an export copied to another folder has no env.yaml beside it; its policy.json's trained
    ranges are used (here narrowed to 1-1.5 Hz), not the go1_gaits defaults (1-4 Hz)."""

    def narrow(meta):
        meta["trained_ranges"]["gait"]["freq_range"] = [1.0, 1.5]

    policy = _copy_export(exported, tmp_path / "copied", narrow)
    with pytest.raises(SystemExit) as e:
        sim2sim.main(["--policy", policy, "--freq", "2", "--duration", "0.1"])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--freq: 2 Hz is outside [1, 1.5] Hz" in err[0] and "policy.json" in err[0], err
    res = sim2sim.main(["--policy", policy, "--freq", "1.2", "--duration", "0.1"])
    assert res["freq"] == 1.2 and "no trained_ranges" not in capsys.readouterr().err


def test_sim2sim_of_an_older_export_falls_back_and_says_so(exported, tmp_path, capsys):
    policy = _copy_export(exported, tmp_path / "old", lambda meta: meta.pop("trained_ranges"))
    sim2sim.main(["--policy", policy, "--duration", "0.1"])
    err = capsys.readouterr().err
    assert "policy.json has no trained_ranges (an older export)" in err and "go1_gaits task's defaults" in err


def test_sim2sim_of_a_training_checkpoint_says_export_first(random_checkpoint, tmp_path, capsys):
    out = tmp_path / "r.json"
    with pytest.raises(SystemExit) as e:
        sim2sim.main(["--policy", str(random_checkpoint), "--duration", "0.1", "--out", str(out)])
    assert e.value.code == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and "is a training checkpoint, not an exported policy; export it first" in err[0], err
    assert "export_policy.py --checkpoint" in err[0] and "Traceback" not in captured.err and not out.exists()


@pytest.mark.parametrize("name", ["go1_gaits", "go1_trot_cpu"])
def test_shipped_exports_carry_the_ranges_of_their_env_yaml(name):
    from legged_gait.algo.export import trained_ranges
    from legged_gait.envs.config import EnvCfg
    from legged_gait.robots.go1 import resource_path
    from legged_gait.utils.config import load_yaml

    folder = resource_path("policies", name)
    meta = json.loads((folder / "policy.json").read_text())
    expected = trained_ranges(load_yaml(EnvCfg, folder / "env.yaml", validate=False), "")
    assert {k: meta["trained_ranges"][k] for k in ("commands", "gait")} == {
        k: expected[k] for k in ("commands", "gait")
    }
    cfg, source = sim2sim.trained_ranges(str(folder / "policy.pt"))
    assert source.endswith("policy.json") and cfg.gait.freq_range == tuple(expected["gait"]["freq_range"])
