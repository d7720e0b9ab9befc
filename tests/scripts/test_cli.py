"""Command-line behaviour shared by the scripts: console-script exit status, one-line errors with exit code 2 before
anything is written, the run's env.yaml for play, path names, stdout hygiene."""

from __future__ import annotations

import ast
import importlib
import json
import shutil
import sys
from pathlib import Path

import pytest
import torch
import yaml

from legged_gait.analysis.smoke import write_random_checkpoint
from legged_gait.scripts import analyze_latent, benchmark, evaluate, export_policy, export_scalars, play, sim2sim

REPO = Path(__file__).resolve().parents[2]
NO_CUDA = not torch.cuda.is_available()


@pytest.fixture(scope="session")
def random_checkpoint(tmp_path_factory):
    return write_random_checkpoint(tmp_path_factory.getbasetemp() / "random_checkpoint")


def console_scripts() -> list[str]:
    tree = ast.parse((REPO / "setup.py").read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for k, v in zip(node.keys, node.values):
                if isinstance(k, ast.Constant) and k.value == "console_scripts":
                    return [ast.literal_eval(e) for e in v.elts]
    raise AssertionError("setup.py has no console_scripts")


@pytest.mark.parametrize("entry", console_scripts())
def test_console_scripts_exit_0_on_success(entry, monkeypatch):
    """The generated wrapper does ``sys.exit(func())``: ``func`` must return 0 / None, not the run's result."""
    name, target = (x.strip() for x in entry.split("="))
    module_name, func_name = target.split(":")
    module = importlib.import_module(module_name)
    monkeypatch.setattr(module, "main", lambda argv=None: {"a result": Path("logs")})
    monkeypatch.setattr(sys, "argv", [name])
    with pytest.raises(SystemExit) as e:
        sys.exit(getattr(module, func_name)())
    assert e.value.code in (0, None), f"{name} would exit with {e.value.code!r}"


def _exit_2(fn, argv, message, capsys, nothing_in=None):
    before = sorted(nothing_in.rglob("*")) if nothing_in is not None else None
    with pytest.raises(SystemExit) as e:
        fn(argv)
    assert e.value.code == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert err and message in err[-1], captured.err
    assert sum("error" in line for line in err) == 1, captured.err
    if nothing_in is not None:
        assert sorted(nothing_in.rglob("*")) == before
    return err[-1]


@pytest.mark.skipif(not NO_CUDA, reason="checks the message on a machine without CUDA")
@pytest.mark.parametrize(
    "fn, argv",
    [
        (play.main, ["--device", "cuda"]),
        (evaluate.main, ["--device", "cuda:0", "--quick"]),
        (analyze_latent.main, ["--device", "cuda"]),
    ],
)
def test_cuda_on_a_machine_without_cuda_is_one_line(fn, argv, random_checkpoint, capsys, tmp_path):
    line = _exit_2(fn, ["--checkpoint", str(random_checkpoint), *argv], "CUDA is not available", capsys, tmp_path)
    assert "--device" in line


@pytest.mark.skipif(not NO_CUDA, reason="checks the message on a machine without CUDA")
def test_benchmark_cuda_without_cuda(capsys):
    _exit_2(benchmark.main, ["env", "--device", "cuda:0", "--num_envs", "4"], "CUDA is not available", capsys)


def _truncated(random_checkpoint, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(random_checkpoint.parent, run)
    data = (run / "model_0.pt").read_bytes()
    (run / "model_0.pt").write_bytes(data[: len(data) // 3])
    return run / "model_0.pt"


@pytest.mark.parametrize("fn", [play.main, evaluate.main, analyze_latent.main, export_policy.main])
def test_truncated_foreign_and_missing_checkpoints(fn, random_checkpoint, capsys, tmp_path):
    truncated = _truncated(random_checkpoint, tmp_path)
    extra = ["--device", "cpu"] if fn is not export_policy.main else []
    _exit_2(fn, ["--checkpoint", str(truncated), *extra], "is not a readable checkpoint", capsys)
    foreign = tmp_path / "foreign.pt"
    torch.save({"state_dict": {}}, foreign)
    _exit_2(fn, ["--checkpoint", str(foreign), *extra], "is not a legged_gait checkpoint", capsys)
    _exit_2(fn, ["--checkpoint", str(tmp_path / "none.pt"), *extra], "no checkpoint file", capsys)


@pytest.mark.parametrize("fn", [play.main, evaluate.main, analyze_latent.main])
def test_malformed_run_yaml_names_the_file(fn, random_checkpoint, capsys, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(random_checkpoint.parent, run)
    (run / "env.yaml").write_text("")
    line = _exit_2(fn, ["--checkpoint", str(run / "model_0.pt"), "--device", "cpu"], "env.yaml", capsys)
    assert "empty" in line
    (run / "env.yaml").write_text((random_checkpoint.parent / "env.yaml").read_text())
    (run / "train.yaml").write_text("runner: {num_steps_per_env: [\n")
    _exit_2(fn, ["--checkpoint", str(run / "model_0.pt"), "--device", "cpu"], "train.yaml: malformed YAML", capsys)


def test_play_bad_schedule_command_terrain_exit_2(random_checkpoint, capsys):
    base = ["--checkpoint", str(random_checkpoint), "--device", "cpu"]
    _exit_2(play.main, [*base, "--schedule", "gallop:2"], "gallop", capsys)
    _exit_2(play.main, [*base, "--command", "1,0"], "--command", capsys)
    _exit_2(play.main, [*base, "--terrain", "lava:3"], "--terrain", capsys)


def test_play_uses_the_runs_env_yaml(random_checkpoint, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(random_checkpoint.parent, run)
    env = yaml.safe_load((run / "env.yaml").read_text())
    assert env["terrain"]["mesh_type"] == "plane"  # go1_gaits_flat; play's default --task go1_gaits has a grid
    env["rewards"]["terms"]["torques"]["weight"] = -0.123  # trained with --set env.rewards.terms.torques.weight=-0.123
    (run / "env.yaml").write_text(yaml.safe_dump(env, sort_keys=False))
    args = play.parse_args(["--checkpoint", str(run / "model_0.pt")])
    cfg = play.resolve_env_cfg(args, duration_s=1.0, test_track=False)
    assert cfg.terrain.mesh_type == "plane" and cfg.rewards.terms.torques.weight == -0.123
    (run / "env.yaml").unlink()  # without env.yaml: the --task defaults
    cfg = play.resolve_env_cfg(play.parse_args(["--checkpoint", str(run / "model_0.pt")]), 1.0, False)
    assert cfg.terrain.mesh_type != "plane"


@pytest.mark.parametrize("name", ["../../x", "a/b", "..", "/tmp/x"])
def test_export_name_cannot_leave_the_output_folder(name, random_checkpoint, capsys, tmp_path):
    out = tmp_path / "out"
    argv = ["--checkpoint", str(random_checkpoint), "--out", str(out), "--name", name]
    _exit_2(export_policy.main, argv, "--name", capsys, nothing_in=tmp_path)
    assert not out.exists()


def test_export_scalars_without_events_writes_nothing(tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    out = tmp_path / "out"
    line = _exit_2(export_scalars.main, [str(run), "--out", str(out)], "no TensorBoard event files", capsys)
    assert str(run) in line and not out.exists()
    _exit_2(export_scalars.main, [str(tmp_path / "nope"), "--out", str(out)], "not a directory", capsys)


def test_sim2sim_bad_policy_file(tmp_path, capsys):
    bad = tmp_path / "policy.pt"
    bad.write_text("not a policy")
    _exit_2(sim2sim.main, ["--policy", str(bad), "--duration", "0.1"], "is not an exported policy", capsys)
    _exit_2(sim2sim.main, ["--policy", str(tmp_path / "none.pt")], "no file", capsys)


def test_sim2sim_runs_the_torch_export_program(random_checkpoint, tmp_path, capsys):
    paths = export_policy.main(["--checkpoint", str(random_checkpoint), "--out", str(tmp_path)])
    assert json.loads(capsys.readouterr().out) == paths  # stdout: the JSON only
    res = sim2sim.main(["--policy", paths["pt2"], "--gait", "trot", "--duration", "0.2"])
    assert json.loads(capsys.readouterr().out) == json.loads(json.dumps(res))
    assert res["steps"] > 0


def test_quiet_warp_keeps_warnings_only():
    import warp

    from legged_gait.utils.cli import quiet_warp

    quiet_warp()
    assert warp.config.log_level >= warp.LOG_WARNING


def test_video_and_plots_without_the_viz_extra_are_one_line(monkeypatch, random_checkpoint, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "imageio", None)  # import raises ImportError, as when not installed
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    base = ["--checkpoint", str(random_checkpoint), "--device", "cpu"]
    _exit_2(play.main, [*base, "--video", str(tmp_path / "v.mp4")], "--video needs", capsys, tmp_path)
    _exit_2(play.main, [*base, "--plots", str(tmp_path / "p")], "--plots needs", capsys, tmp_path)
    _exit_2(sim2sim.main, ["--policy", "p.pt", "--video", str(tmp_path / "v.mp4")], "--video needs", capsys)


def test_help_and_docstrings_state_the_per_joint_action_scale(capsys):
    """The joint target is nominal + action_scale * action with the run's per-joint scale (0.6 / 1.2 / 1.4 rad by
    default, `ControlCfg.joint_scale`), not the 0.25 of an older model."""
    from legged_gait.analysis import sim2sim as analysis_sim2sim
    from legged_gait.envs.config import ControlCfg
    from legged_gait.robots import go1

    with pytest.raises(SystemExit):
        export_policy.main(["--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    doc = " ".join((analysis_sim2sim.__doc__ or "").split())
    hip, thigh, calf = ControlCfg().action_scale
    assert ControlCfg().joint_scale() == list(go1.ACTION_SCALE) == [hip, thigh, calf] * 4
    for text in (help_text, doc):
        assert "0.25 * action" not in text
        assert "action_scale * action" in text and f"{hip:g} hip, {thigh:g} thigh, {calf:g} calf" in text


def test_export_and_sim2sim_end_with_the_paths_they_wrote(random_checkpoint, tmp_path, capsys):
    paths = export_policy.main(["--checkpoint", str(random_checkpoint), "--out", str(tmp_path / "exp")])
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert last.startswith("[export_policy] wrote ")
    assert all(paths[k] in last for k in ("onnx", "pt2", "jit", "json") if paths[k]), last
    out = tmp_path / "r.json"
    sim2sim.main(["--policy", str(paths["jit"]), "--duration", "0.1", "--out", str(out)])
    assert capsys.readouterr().err.strip().splitlines()[-1] == f"[sim2sim] wrote {out}"
    sim2sim.main(["--policy", str(paths["jit"]), "--duration", "0.1"])
    assert capsys.readouterr().err.strip().splitlines()[-1] == "[sim2sim] wrote no files"
