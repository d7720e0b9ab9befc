"""Export the deployable actor: TorchScript, a ``torch.export`` program, ONNX (opset 18) and a JSON of its interface.

Files of :func:`export_policy` (``out_dir/<name>.*``), all the same function with a dynamic batch size:

* ``<name>.onnx`` — **deploy this one on the robot**: runtime-independent (onnxruntime, TensorRT, ...), made by the
  ``torch.export``-based ONNX exporter (``dynamo=True``), checked against the actor in the tests;
* ``<name>.pt2`` — the ``torch.export`` ExportedProgram (``torch.export.load(path).module()``), the PyTorch-side
  format that replaces TorchScript (AOTInductor / ExecuTorch start from it);
* ``<name>.pt`` — TorchScript (``torch.jit.load``), kept for existing deployments and ``sim2sim.py``;
  ``torch.jit.script`` / ``torch.jit.load`` are deprecated as of torch 2.13, so a failure here is recorded (like an
  ONNX failure) instead of stopping the export of the other two formats.

The deployable module (:class:`~legged_gait.algo.models.DeployableGaitPolicy`) takes
``(proprio_history (B, 210), command (B, 3), gait (B, 8), mode (B, 1))`` with mode 0 = gait encoder (commanded gait),
1 = gait generator (adaptive gait) and returns the deterministic actions (B, 12) (the Gaussian mean); observation
normalization is inside. Joint targets are ``nominal_joint_pos + action_scale * action`` for PD control.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any, cast

import torch
import torch.nn as nn
from torch import Tensor

from legged_gait.algo.models import DeployableGaitPolicy, GaitActor
from legged_gait.envs.mdp.observations import OBSERVATION_GROUPS, ObsGroup
from legged_gait.robots import go1
from legged_gait.utils.cli import json_text

ONNX_OPSET = 18


def _normalizer_stats(module: nn.Module) -> dict[str, Any] | None:
    """Mean/std/eps of an EmpiricalNormalization, None for Identity."""
    if not hasattr(module, "_mean"):
        return None
    return {
        "mean": cast(Tensor, module._mean).squeeze(0).tolist(),
        "std": cast(Tensor, module._std).squeeze(0).tolist(),
        "eps": float(module.eps),  # type: ignore[arg-type]
        "formula": "(x - mean) / (std + eps)",
    }


def _group(name: str, groups: dict[str, Any] | None = None) -> ObsGroup:
    """An observation group of the run's layout table ``groups`` (None: the default; the export lists its columns)."""
    g = (OBSERVATION_GROUPS if groups is None else groups)[name]
    assert isinstance(g, ObsGroup)
    return g


#: The ranges of the trained env that an exported policy's inputs must stay in (``EnvCfg`` field paths).
TRAINED_RANGE_FIELDS = {
    "commands": ("vx_limits", "vy_range", "wz_limits"),
    "gait": ("freq_range", "stance_range", "height_range"),
}


def trained_ranges(env_cfg: Any, source: str) -> dict[str, Any]:
    """The command and gait ranges a policy was trained on (``commands.vx_limits / vy_range / wz_limits``,
    ``gait.freq_range / stance_range / height_range`` of its env config), as written into ``policy.json``:
    ``{"commands": {...}, "gait": {...}, "source": source}`` (lists of two floats). ``sim2sim.py`` checks its
    inputs against them, so an export copied to another folder keeps them."""
    out: dict[str, Any] = {
        group: {name: [float(x) for x in getattr(getattr(env_cfg, group), name)] for name in names}
        for group, names in TRAINED_RANGE_FIELDS.items()
    }
    out["source"] = source
    return out


def policy_metadata(
    policy: DeployableGaitPolicy,
    action_scale: Sequence[float] | None = None,
    ranges: dict[str, Any] | None = None,
    groups: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Input layout, normalization, joint order, nominal pose, action scale, PD gains and (``ranges``, see
    :func:`trained_ranges`) the trained command and gait ranges of an exported policy; the layout is that of the
    observation table ``groups`` the policy was trained on (the run's: ``tasks.Run.observation_groups``; None: the
    default table)."""
    proprio = _group("proprio", groups)
    if proprio.dim != policy.proprio_dim:
        raise ValueError(
            f"the policy's proprio input has {policy.proprio_dim} columns, the observation table's proprio group "
            f"{proprio.dim}: export with the run's table (tasks.Run.observation_groups)"
        )
    inputs = [
        {
            "name": "proprio_history",
            "shape": ["B", policy.history_dim],
            "layout": f"{policy.history_dim // policy.proprio_dim} x proprio, oldest first (last block = current)",
            "proprio_layout": [f"{name} ({t.dim})" for name, t in proprio.terms.items()],
            "proprio_columns": proprio.columns(),
        },
        {"name": "command", "shape": ["B", policy.command_dim], "layout": _group("command", groups).columns()},
        {"name": "gait", "shape": ["B", policy.gait_dim], "layout": _group("gait", groups).columns()},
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
        "action_scale": [float(x) for x in (go1.ACTION_SCALE if action_scale is None else action_scale)],
        "joint_target": "nominal_joint_pos + action_scale * action",
        "pd_gains": {"kp": go1.KP, "kd": go1.KD},
        "control_dt": go1.POLICY_DT,
        **({"trained_ranges": ranges} if ranges is not None else {}),
    }


def _export_onnx(policy: DeployableGaitPolicy, path: Path) -> None:
    dynamic = _dynamic_batch(policy)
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


def _dynamic_batch(policy: DeployableGaitPolicy) -> dict[str, dict[int, Any]]:
    batch = torch.export.Dim("batch", min=1)
    return {name: {0: batch} for name in policy.input_names}


def export_program(policy: DeployableGaitPolicy) -> torch.export.ExportedProgram:
    """``torch.export`` of the deployable policy with a dynamic batch dimension."""
    example = tuple(torch.zeros(2, *x.shape[1:], dtype=x.dtype) for x in policy.get_dummy_inputs())  # batch 1
    return torch.export.export(policy, example, dynamic_shapes=_dynamic_batch(policy))  # would specialize to 1


def load_program(path: str | os.PathLike) -> nn.Module:
    """The callable module of a ``.pt2`` written by :func:`export_policy` (``(history, command, gait, mode)``)."""
    return torch.export.load(os.fspath(path)).module()


class OnnxPolicy:
    """The ``.onnx`` of :func:`export_policy` in onnxruntime (CPU), called like the other exports:
    ``(history, command, gait, mode)`` float32 tensors (B, ...) -> actions (B, 12) tensor.

    Needs the optional package ``onnxruntime`` (``pip install 'legged_gait[onnx]'``); ImportError without it."""

    def __init__(self, path: str | os.PathLike):
        import onnxruntime as ort

        options = ort.SessionOptions()
        options.intra_op_num_threads = 1  # one robot, one small MLP per step: threads cost more than they give
        options.inter_op_num_threads = 1
        self.session = ort.InferenceSession(os.fspath(path), options, providers=["CPUExecutionProvider"])
        self.input_names = [i.name for i in self.session.get_inputs()]
        self.output_name = self.session.get_outputs()[0].name

    def __call__(self, *inputs: torch.Tensor) -> torch.Tensor:
        if len(inputs) != len(self.input_names):
            raise ValueError(f"the ONNX policy takes {self.input_names}, got {len(inputs)} inputs")
        feed = {n: x.detach().cpu().numpy().astype("float32") for n, x in zip(self.input_names, inputs)}
        return torch.from_numpy(self.session.run([self.output_name], feed)[0])


def load_onnx(path: str | os.PathLike) -> OnnxPolicy:
    """The exported ``.onnx`` policy as a callable (see :class:`OnnxPolicy`)."""
    return OnnxPolicy(path)


def _export_torchscript(policy: DeployableGaitPolicy, path: Path) -> None:
    with warnings.catch_warnings():  # torch 2.13 deprecates TorchScript; the file is kept for existing users
        warnings.simplefilter("ignore", (DeprecationWarning, FutureWarning))
        scripted = torch.jit.script(policy)
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
    scripted.save(str(tmp))
    os.replace(tmp, path)


def _export_pt2(policy: DeployableGaitPolicy, path: Path) -> None:
    program = export_program(policy)
    tmp = path.with_name(f"{path.stem}.{os.getpid()}.tmp{path.suffix}")  # torch.export.save wants a .pt2 name
    torch.export.save(program, str(tmp))
    os.replace(tmp, path)


def export_policy(
    actor: GaitActor,
    out_dir: str | os.PathLike,
    name: str = "policy",
    action_scale: Sequence[float] | None = None,
    ranges: dict[str, Any] | None = None,
    groups: dict[str, Any] | None = None,
) -> dict[str, str | None]:
    """Write ``<name>.pt`` (TorchScript), ``<name>.pt2`` (``torch.export``), ``<name>.onnx`` and ``<name>.json``
    (interface, normalization, which file to deploy) to ``out_dir``. ``action_scale`` (12 values, the trained
    env's ``control.joint_scale()``; default ``go1.ACTION_SCALE``) goes into the JSON's joint-target contract,
    ``ranges`` (:func:`trained_ranges`) into its ``trained_ranges``, the columns of the observation table ``groups``
    (the run's; None: the default) into its input layout.

    Returns the written paths (keys ``jit``, ``pt2``, ``onnx``, ``json``; a format whose exporter failed is None
    with the reason under ``<key>_error``, also recorded in the JSON). At least one of the three must succeed.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    policy = actor.as_jit().to("cpu").eval()
    assert isinstance(policy, DeployableGaitPolicy)

    paths: dict[str, str | None] = {"jit": None, "pt2": None, "onnx": None, "json": str(out / f"{name}.json")}
    meta = policy_metadata(policy, action_scale, ranges, groups)
    meta["files"] = {
        "deploy": f"{name}.onnx",
        "onnx": None,
        "onnx_opset": ONNX_OPSET,
        "exported_program": None,
        "torchscript": None,
        "note": "deploy the ONNX file; the .pt2 (torch.export.load(path).module()) is the PyTorch-side program; "
        "the TorchScript .pt is kept for existing deployments (TorchScript is deprecated in torch >= 2.13)",
    }
    exporters = (
        ("onnx", "onnx", f"{name}.onnx", _export_onnx),
        ("pt2", "exported_program", f"{name}.pt2", _export_pt2),
        ("jit", "torchscript", f"{name}.pt", _export_torchscript),
    )
    for key, meta_key, filename, exporter in exporters:
        path = out / filename
        try:
            exporter(policy, path)
            paths[key] = str(path)
            meta["files"][meta_key] = filename
        except Exception as e:  # record why a format failed; the others may still be deployed
            paths[f"{key}_error"] = f"{type(e).__name__}: {e}"
            meta["files"][f"{meta_key}_error"] = paths[f"{key}_error"]
            warnings.warn(f"{meta_key} export failed: {paths[f'{key}_error']}", stacklevel=2)
    if paths["onnx"] is None:
        meta["files"]["deploy"] = Path(paths["pt2"] or paths["jit"] or "").name or None
    if not any(paths[k] for k in ("jit", "pt2", "onnx")):
        raise RuntimeError(f"export failed in every format: {paths}")
    Path(str(paths["json"])).write_text(json_text(meta, indent=2))
    return paths
