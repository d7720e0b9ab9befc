"""Sim-to-sim check of an exported policy in native MuJoCo on the CPU with deploy-time observations only.

    python legged_gait/scripts/export_policy.py --checkpoint logs/go1_gaits/<run>/model_5000.pt
    python legged_gait/scripts/sim2sim.py --policy logs/go1_gaits/<run>/exported/policy.pt \\
        --gait trot --freq 2 --command 1,0,0 --duration 10 [--video sim2sim.mp4] [--out result.json]

Gaits: walk trot pace pronk bound standing adaptive (gait generator). The policy runs at 50 Hz, physics at 200 Hz, PD
in the model's position actuators; its inputs are the IMU orientation (-> projected gravity), gyro, joint encoders,
previous action and the controller's own gait clock (see ``legged_gait.analysis.sim2sim``). Prints (and with ``--out``
writes) whether the robot stayed up and the velocity-tracking RMSE (true base velocity, scoring only). ``--policy``
takes the TorchScript ``policy.pt``, the ``torch.export`` program ``policy.pt2`` or the deployable ``policy.onnx``
(run in onnxruntime: ``pip install 'legged_gait[onnx]'``) of ``export_policy.py``; the observations are built in
the layout its ``policy.json`` names (the trained run's table; an older export: the default). stdout holds the JSON
result (strict JSON: a number that could not be measured is null); bad input (numbers that are not finite or lie outside
the ranges the policy was trained on: the ``trained_ranges`` of its ``policy.json``, for an older export without them
the ``env.yaml`` beside it or one folder up, else the default task's defaults, said on stderr; a training checkpoint
instead of an export; outputs that cannot be written) is one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from legged_gait.utils.cli import (
    CLIError,
    check_extra,
    check_number,
    check_output_file,
    ended_with,
    fail,
    json_text,
    parse_numbers,
)
from legged_gait.utils.config import ConfigError

MAX_DURATION_S = 3600.0


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument(
        "--policy",
        required=True,
        help="exported policy: TorchScript policy.pt, torch.export policy.pt2 or policy.onnx (needs onnxruntime)",
    )
    p.add_argument("--gait", default="trot", help="walk trot pace pronk bound standing adaptive")
    p.add_argument("--freq", type=float, default=2.0, help="stepping frequency [Hz]")
    p.add_argument("--stance", type=float, default=None, help="phi_stance (default: the CAMP ratio of the gait)")
    p.add_argument("--height", type=float, default=0.3, help="h_b^cmd [m]")
    p.add_argument("--command", default="1,0,0", help="v_x [m/s], v_y [m/s], omega_z [rad/s] (base frame)")
    p.add_argument("--duration", type=float, default=10.0, help=f"[s], at most {MAX_DURATION_S:g}")
    p.add_argument("--transient", type=float, default=None, help="start skipped by the RMSE [s] (min(1, T/2))")
    p.add_argument("--video", default=None, help="MP4 output path")
    p.add_argument("--out", default=None, help="JSON output path")
    return p.parse_args(argv)


def training_checkpoint(path: str) -> bool:
    """True if ``path`` is a ``torch.save`` zip archive (a training checkpoint such as ``model_<it>.pt``), not a
    TorchScript one (which holds ``code/`` and ``constants.pkl``) nor another format."""
    import zipfile

    try:
        if not zipfile.is_zipfile(path):
            return False
        with zipfile.ZipFile(path) as z:
            names = z.namelist()
    except OSError:
        return False
    scripted = any("/code/" in n or n.endswith("constants.pkl") for n in names)
    return not scripted and any(n.endswith("/data.pkl") for n in names)


def load_any_policy(path: str):
    """TorchScript (``.pt``), ``torch.export`` program (``.pt2``) or ONNX (``.onnx``, in onnxruntime) of
    ``export_policy.py``, on the CPU. A training checkpoint is refused (:class:`CLIError`: export it first)."""
    from legged_gait.analysis.sim2sim import load_policy

    if not Path(path).is_file():
        raise FileNotFoundError(f"--policy: no file at {path}")
    if training_checkpoint(path):
        raise CLIError(
            f"--policy: {path} is a training checkpoint, not an exported policy; export it first: "
            f"python legged_gait/scripts/export_policy.py --checkpoint {path} (then pass its exported/policy.pt)"
        )
    if str(path).endswith(".onnx"):
        check_extra(f"--policy {Path(path).name}", "onnxruntime", extra="onnx")
    try:
        if str(path).endswith(".pt2"):
            from legged_gait.algo.export import load_program

            return load_program(path)
        if str(path).endswith(".onnx"):
            from legged_gait.algo.export import load_onnx

            return load_onnx(path)
        return load_policy(path)
    except Exception as e:
        first = (str(e).strip().splitlines() or [""])[0][:200]
        raise ValueError(f"--policy: {path} is not an exported policy ({type(e).__name__}: {first})") from e


def _policy_meta(policy_path: str) -> dict:
    """The ``policy.json`` exported next to the policy (same stem), {} without one or if it is not JSON."""
    meta = Path(policy_path).with_suffix(".json")
    if not meta.is_file():
        return {}
    try:
        data = json.loads(meta.read_text())
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _policy_action_scale(policy_path: str) -> list[float] | None:
    """``action_scale`` of the ``policy.json`` exported next to the policy (None without one: Go1's default)."""
    return _policy_meta(policy_path).get("action_scale")


def trained_ranges(policy_path: str, log=None):
    """The command and gait ranges the policy was trained on, as an object with ``commands.vx_limits / vy_range /
    wz_limits`` and ``gait.freq_range / stance_range / height_range``, and where they come from: first the
    ``trained_ranges`` of its ``policy.json`` (written by ``export_policy.py``: an export copied elsewhere keeps
    them), else (an older export) the ``env.yaml`` beside the policy or one folder up, else the ``go1_gaits`` task's
    defaults; a fallback is said through ``log`` (stderr). Returns (ranges, source)."""
    from types import SimpleNamespace

    meta_path = Path(policy_path).with_suffix(".json")
    ranges = _policy_meta(policy_path).get("trained_ranges")
    if isinstance(ranges, dict):
        try:
            cfg = SimpleNamespace(
                commands=SimpleNamespace(**{k: tuple(v) for k, v in ranges["commands"].items()}),
                gait=SimpleNamespace(**{k: tuple(v) for k, v in ranges["gait"].items()}),
            )
            for name in ("vx_limits", "vy_range", "wz_limits"):
                lo, hi = getattr(cfg.commands, name)
            for name in ("freq_range", "stance_range", "height_range"):
                lo, hi = getattr(cfg.gait, name)
            return cfg, str(meta_path)
        except (KeyError, TypeError, ValueError, AttributeError) as e:
            raise CLIError(f"{meta_path}: trained_ranges is malformed ({type(e).__name__}: {e})") from e
    cfg, source = trained_env_cfg(policy_path)
    if log is not None:
        why = f"{meta_path.name} has no trained_ranges (an older export)" if meta_path.is_file() else f"no {meta_path}"
        log(f"[sim2sim] {why}: checking the inputs against the ranges of {source}")
    return cfg, source


def trained_env_cfg(policy_path: str):
    """The env config the policy was trained in: ``env.yaml`` beside it (``resources/policies/<name>/``) or one
    folder up (``logs/<task>/<run>/exported/``), else the default task's defaults. Returns (cfg, source)."""
    from legged_gait.algo.run_files import env_yaml_near
    from legged_gait.envs.config import EnvCfg
    from legged_gait.tasks import DEFAULT_TASK, get_task
    from legged_gait.utils.config import load_yaml

    path = env_yaml_near(policy_path)
    if path is not None:
        return load_yaml(EnvCfg, path, validate=False), str(path)
    return get_task(DEFAULT_TASK).env_cfg(), f"the {DEFAULT_TASK} task's defaults"


def policy_layout(policy_path: str):
    """The observation layout the policy was trained on (`legged_gait.analysis.sim2sim.DeployLayout`): from its
    ``policy.json`` (``export_policy.py`` writes the run's table), else (none, an older export) the default."""
    from legged_gait.analysis.sim2sim import DeployLayout

    return DeployLayout.from_policy_json(_policy_meta(policy_path)) or DeployLayout.default()


def check_inputs(args: argparse.Namespace, cfg, source: str) -> tuple[float, float, float]:
    """The command if every number is finite and inside the trained ranges of ``cfg`` (commands.vx_limits /
    vy_range / wz_limits, gait.freq_range / stance_range / height_range), the duration in (0, 3600] s and the
    transient in [0, duration]; else :class:`CLIError`."""
    vx, vy, wz = parse_numbers(args.command, "--command", ("vx", "vy", "wz"))
    command = (vx, vy, wz)
    c, g = cfg.commands, cfg.gait
    why = f"commands.{{}} of {source}"
    limits = (("vx", c.vx_limits, "vx_limits", " m/s"), ("vy", c.vy_range, "vy_range", " m/s"))
    for (name, (lo, hi), key, unit), v in zip((*limits, ("wz", c.wz_limits, "wz_limits", " rad/s")), command):
        check_number(v, f"--command {name}", lo, hi, unit, why.format(key))
    check_number(args.freq, "--freq")
    if args.gait not in ("standing", "adaptive"):
        check_number(args.freq, "--freq", g.freq_range[0], g.freq_range[1], " Hz", f"gait.freq_range of {source}")
    if args.stance is not None:
        check_number(
            args.stance, "--stance", g.stance_range[0], g.stance_range[1], "", f"gait.stance_range of {source}"
        )
    check_number(args.height, "--height", g.height_range[0], g.height_range[1], " m", f"gait.height_range of {source}")
    check_number(args.duration, "--duration", 0.02, MAX_DURATION_S, " s", "one policy step to an hour")
    if args.transient is not None:
        check_number(args.transient, "--transient", 0.0, args.duration, " s", "0 to --duration")
    return command


def main(argv: list[str] | None = None) -> dict:
    args = parse_args(argv)
    from legged_gait.analysis.render import default_gl_backend

    default_gl_backend("cpu")  # before anything imports mujoco
    from legged_gait.analysis.sim2sim import run_sim2sim

    try:
        parse_numbers(args.command, "--command", ("vx", "vy", "wz"))  # its form, before any file is read
        if args.video:
            check_extra("--video", "imageio")
            check_output_file(args.video, "--video")
        if args.out:
            check_output_file(args.out, "--out")
        if not Path(args.policy).is_file():
            raise FileNotFoundError(f"--policy: no file at {args.policy}")
        if training_checkpoint(args.policy):
            load_any_policy(args.policy)  # refused: export it first
        cfg, source = trained_ranges(args.policy, log=lambda msg: print(msg, file=sys.stderr, flush=True))
        command = check_inputs(args, cfg, source)
        policy = load_any_policy(args.policy)
        res = run_sim2sim(
            policy,
            gait=args.gait,
            freq=args.freq,
            command=command,
            duration_s=args.duration,
            stance=args.stance,
            height=args.height,
            transient_s=args.transient,
            video_path=args.video,
            log=lambda msg: print(msg, file=sys.stderr),
            action_scale=_policy_action_scale(args.policy),
            layout=policy_layout(args.policy),
        )
    except (CLIError, ConfigError, ValueError, FileNotFoundError) as e:
        fail("sim2sim", e)
    out = res.to_dict()  # non-finite numbers (no steps to score) are null: strict JSON
    text = json_text(out)
    print(text, flush=True)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(text)
    ended_with("sim2sim", [args.out, out.get("video")])
    return out


if __name__ == "__main__":
    main()
