"""Export a trained actor for deployment: ONNX, a torch.export program, TorchScript and a JSON of its interface.

    python legged_gait/scripts/export_policy.py --checkpoint logs/go1_gaits/<run>/model_1000.pt [--out DIR]

Writes ``<name>.onnx`` (deploy this one: onnxruntime / TensorRT), ``<name>.pt2`` (``torch.export`` program,
``torch.export.load(path).module()``), ``<name>.pt`` (TorchScript, kept for existing deployments and
``sim2sim.py``; deprecated by torch) and ``<name>.json`` to ``--out`` (default ``<run dir>/exported/``). The module
takes (proprio_history (B, 210), command (B, 3), gait (B, 8), mode (B, 1): 0 gait encoder, 1 gait generator) and
returns deterministic actions (B, 12); joint targets = nominal + action_scale * action, ``action_scale`` per joint
(the run's ``control.action_scale``: 0.6 hip, 1.2 thigh, 1.4 calf [rad] by default; in the JSON). The JSON also holds
the command and gait ranges the policy was trained on (``trained_ranges``, from the run's ``env.yaml``) and the
input layout of the run's observation table (its task's: ``tasks.Run``), which
``sim2sim.py`` checks its inputs against wherever the export is copied. stdout holds the JSON of the written paths;
bad input (checkpoint, ``--name``, an ``--out`` that cannot be written) is one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from legged_gait.algo.policy_io import check_actor_weights
from legged_gait.utils.cli import (
    CLIError,
    check_checkpoint,
    check_output_dir,
    check_plain_name,
    ended_with,
    fail,
    json_text,
    stdout_to_stderr,
)
from legged_gait.utils.config import ConfigError


def _run_env(run) -> tuple:
    """(env config, source) of the env the policy was trained in (``run``: the checkpoint's `tasks.Run`): the run's
    ``env.yaml`` beside the checkpoint, else the configs saved in the checkpoint, else its task's defaults."""
    from legged_gait.utils.config import check_config

    checkpoint = run.checkpoint
    if run.source in ("run_dir", "checkpoint"):
        check_config(run.env_cfg)
        where = "the run's env.yaml" if run.source == "run_dir" else "the configs saved in the checkpoint"
        return run.env_cfg, f"{where} ({checkpoint})"
    return run.env_cfg, f"the {run.task} task's defaults (no env.yaml beside the checkpoint, none saved in it)"


def main(argv: list[str] | None = None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--checkpoint", required=True)
    p.add_argument("--out", default=None, help="output directory (default <run dir>/exported)")
    p.add_argument("--name", default="policy", help="file name stem (a plain name, no '/')")
    args = p.parse_args(argv)

    try:
        from legged_gait.tasks.run import Run
        from legged_gait.utils.config import check_config

        check_plain_name(args.name, "--name")
        ckpt = check_checkpoint(args.checkpoint)
        run = Run.from_checkpoint(args.checkpoint, state=ckpt)
        train_cfg = check_config(run.train_cfg)
        groups = run.observation_groups
        check_actor_weights(ckpt, train_cfg, args.checkpoint, "--checkpoint", groups)
        out = Path(args.out) if args.out else Path(args.checkpoint).parent / "exported"
        check_output_dir(out, "--out" if args.out else "--out (default <checkpoint dir>/exported)")
        env_cfg, env_source = _run_env(run)
    except (CLIError, ConfigError, ValueError) as e:
        fail("export_policy", e)
    del ckpt
    from legged_gait.algo.export import export_policy, trained_ranges
    from legged_gait.algo.policy_io import load_actor

    with stdout_to_stderr():
        actor, it = load_actor(args.checkpoint, "cpu", train_cfg=train_cfg, groups=groups)
        paths = export_policy(
            actor,
            out,
            name=args.name,
            action_scale=env_cfg.control.joint_scale(),
            ranges=trained_ranges(env_cfg, env_source),
            groups=groups,
        )
    json_path = Path(str(paths["json"]))
    meta = json.loads(json_path.read_text())
    meta["source_checkpoint"] = {"path": str(args.checkpoint), "iteration": it}
    json_path.write_text(json_text(meta, indent=2))
    print(json_text(paths))
    print(f"[export_policy] deploy {meta['files']['deploy']} (see {json_path.name})", file=sys.stderr)
    ended_with("export_policy", [paths[k] for k in ("onnx", "pt2", "jit", "json")])
    return paths


if __name__ == "__main__":
    main()
