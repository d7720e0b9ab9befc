"""Export the deployable actor: TorchScript, ONNX (opset 18) and a JSON of its interface.

The deployable module (:class:`~legged_gait.algo.models.DeployableGaitPolicy`) takes
``(proprio_history (B, 210), command (B, 3), gait (B, 8), mode (B, 1))`` with mode 0 = gait encoder (commanded gait),
1 = gait generator (adaptive gait) and returns the deterministic actions (B, 12) (the Gaussian mean); observation
normalization is inside. Joint targets are ``nominal_joint_pos + action_scale * action`` for PD control.
"""

from __future__ import annotations

import json
import os
import warnings
from pathlib import Path
from typing import Any

import torch
import torch.nn as nn

from legged_gait.algo.models import DeployableGaitPolicy, GaitActor
from legged_gait.robots import go1

ONNX_OPSET = 18


def _normalizer_stats(module: nn.Module) -> dict[str, Any] | None:
    """Mean/std/eps of an EmpiricalNormalization, None for Identity."""
    if not hasattr(module, "_mean"):
        return None
    return {
        "mean": module._mean.squeeze(0).tolist(),  # type: ignore[union-attr]
        "std": module._std.squeeze(0).tolist(),  # type: ignore[union-attr]
        "eps": float(module.eps),  # type: ignore[arg-type]
        "formula": "(x - mean) / (std + eps)",
    }


def policy_metadata(policy: DeployableGaitPolicy) -> dict[str, Any]:
    """Input layout, normalization, joint order, nominal pose, action scale and PD gains of an exported policy."""
    inputs = [
        {
            "name": "proprio_history",
            "shape": ["B", policy.history_dim],
            "layout": f"{policy.history_dim // policy.proprio_dim} x proprio, oldest first (last block = current)",
            "proprio_layout": [
                "projected_gravity (3)",
                "base_ang_vel, base frame (3)",
                "joint_pos - nominal (12)",
                "joint_vel (12)",
                "previous_action (12)",
            ],
        },
        {"name": "command", "shape": ["B", policy.command_dim], "layout": ["v_x_cmd", "v_y_cmd", "omega_z_cmd"]},
        {
            "name": "gait",
            "shape": ["B", policy.gait_dim],
            "layout": ["sin(2 pi phi_1)", "cos(2 pi phi_1)", "phi_2", "phi_3", "phi_4", "f", "phi_stance", "h_b_cmd"],
        },
        {
            "name": "mode",
            "shape": ["B", 1],
            "layout": "0 = gait encoder (commanded gait), 1 = gait generator (adaptive)",
        },
    ]
    return {
        "inputs": inputs,
        "outputs": [{"name": "actions", "shape": ["B", len(go1.JOINT_NAMES)], "layout": "joint order below"}],
        "normalization": {
            "included_in_model": True,
            "proprio_history": _normalizer_stats(policy.history_normalizer),
            "command": _normalizer_stats(policy.command_normalizer),
            "gait": _normalizer_stats(policy.gait_normalizer),
            "proprio (last block of proprio_history, gait generator input)": _normalizer_stats(
                policy.proprio_normalizer
            ),
        },
        "joint_names": list(go1.JOINT_NAMES),
        "nominal_joint_pos": [float(x) for x in go1.NOMINAL_JOINT_POS],
        "action_scale": [float(x) for x in go1.ACTION_SCALE],
        "joint_target": "nominal_joint_pos + action_scale * action",
        "pd_gains": {"kp": go1.KP, "kd": go1.KD},
        "control_dt": go1.POLICY_DT,
    }


def _export_onnx(policy: DeployableGaitPolicy, path: Path) -> None:
    batch = torch.export.Dim("batch", min=1)
    dynamic = {name: {0: batch} for name in policy.input_names}
    torch.onnx.export(
        policy,
        policy.get_dummy_inputs(),
        str(path),
        input_names=policy.input_names,
        output_names=policy.output_names,
        opset_version=ONNX_OPSET,
        dynamo=True,
        external_data=False,
        verbose=False,
        dynamic_shapes=dynamic,
    )


def export_policy(actor: GaitActor, out_dir: str | os.PathLike, name: str = "policy") -> dict[str, str | None]:
    """Write ``<name>.pt`` (TorchScript), ``<name>.onnx`` and ``<name>.json`` to ``out_dir``.

    Returns the written paths (``"onnx": None`` and ``"onnx_error"`` if the ONNX exporter failed; the reason is
    also recorded in the JSON).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    policy = actor.as_jit().to("cpu").eval()
    assert isinstance(policy, DeployableGaitPolicy)

    jit_path = out / f"{name}.pt"
    scripted = torch.jit.script(policy)
    tmp = jit_path.with_name(jit_path.name + ".tmp")
    scripted.save(str(tmp))
    os.replace(tmp, jit_path)

    paths: dict[str, str | None] = {"jit": str(jit_path), "onnx": None, "json": str(out / f"{name}.json")}
    meta = policy_metadata(policy)
    meta["files"] = {"torchscript": jit_path.name, "onnx": None, "onnx_opset": ONNX_OPSET}
    onnx_path = out / f"{name}.onnx"
    try:
        _export_onnx(policy, onnx_path)
        paths["onnx"] = str(onnx_path)
        meta["files"]["onnx"] = onnx_path.name
    except Exception as e:  # the exporter is optional for deployment; record why it failed
        paths["onnx_error"] = f"{type(e).__name__}: {e}"
        meta["files"]["onnx_error"] = paths["onnx_error"]
        warnings.warn(f"ONNX export failed: {paths['onnx_error']}", stacklevel=2)
    Path(paths["json"]).write_text(json.dumps(meta, indent=2))  # type: ignore[arg-type]
    return paths
