"""Measure the gap between the CAMP dataset and what the simulated robot does, before and after tracking (issue 24).

Same held-out classifier test for every pair (``legged_gait.analysis.separability``: a fresh MLP on (s_t, s_{t+1} |
g^p), clips paired by index, every 5th clip held out; balanced accuracy, 0.5 = indistinguishable), on the clips
kept in the tracked dataset (``--dataset``) and their trajectory-optimization sources (``--source``, paired by the
dataset's ``source_clip``):

* before, dataset vs the simulated robot tracking it: the optimization clips vs the tracked recordings (what the PD
  robot does when driven towards them, i.e. the tracked dataset itself);
* after, dataset vs the simulated robot tracking it: the tracked clips vs a second tracking run *of the tracked
  clips* (the same procedure, ``track_dataset``), from a perturbed start (joints +-0.05 rad, trunk velocity
  +-0.1 m/s, joint velocities +-1 rad/s): the dataset is reachable if a fresh attempt reproduces it (clips whose
  re-tracking fails the tracking checks are left out of both sets);
* the shipped policy (``--checkpoint``) run under each kept clip's condition, command and trunk height
  (``legged_gait.analysis.policy_clips``: its in-range transitions) vs the optimization clips (before) and vs the
  tracked clips (after).

Also the figures of issue 24 for the three sets (mean front thigh / rear calf in stance, roll-rate spread, mean
per-step joint-velocity change). Writes ``--json`` and the figure ``--figure`` (default docs/motion/motion_gap.png).

    python -m legged_gait.scripts.motion_gap --json docs/motion/motion_gap.json      # ~35 min on one CPU core
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from legged_gait.analysis.separability import ClassifierCfg, separability
from legged_gait.motion.camp_pipeline import TRAJOPT_DATASET
from legged_gait.motion.dataset import BASE_ANG_VEL, JOINT_VEL, load_camp_dataset
from legged_gait.motion.tracking import TrackingCfg
from legged_gait.motion.tracking_dataset import RANDOM_TRIES, TRACKING_VARIANTS, track_dataset
from legged_gait.motion.tracking_report import mean_stance_pose
from legged_gait.robots.go1 import CAMP_DATASET, POLICIES_DIR, REPO_ROOT
from legged_gait.utils.cli import json_text

DOCS_FIGURE = REPO_ROOT / "docs" / "motion" / "motion_gap.png"
#: the second tracking run of the "after" test: the same procedure as the dataset's (controller settings tried in
#: turn, the recording checked against the clip), from a perturbed start
RETRACK = TrackingCfg(init_joint_noise=0.05, init_velocity_noise=0.1)


def retrack(data: dict[str, np.ndarray], cfg: TrackingCfg = RETRACK, log=None) -> tuple[np.ndarray, np.ndarray]:
    """(states (C, F, 30), valid (C,)): the simulated robot tracking every clip of ``data`` once more with
    ``track_dataset`` (its variants and random settings, from ``cfg``'s perturbed start); valid where a recording
    passed the tracking checks against the clip."""
    rows = track_dataset(data, cfg, TRACKING_VARIANTS, log=log, random_tries=RANDOM_TRIES)
    states = np.zeros_like(data["states"], dtype=np.float32)
    valid = np.zeros(len(states), dtype=bool)
    for c, row in enumerate(rows):
        if row.tracked is not None:
            states[c], valid[c] = row.tracked.states, True
    return states, valid


def paired_source_states(
    data: dict[str, np.ndarray], source: dict[str, np.ndarray], data_path, source_path
) -> np.ndarray:
    """(C, F, 30) the optimization clips the dataset's clips were tracked from (``source_clip``), after checking that
    ``source`` is their file: every index inside it with the same gait name and parameters (an optimization file
    of another grid pairs other clips; SystemExit naming both files)."""
    idx = np.asarray(data["source_clip"], dtype=np.int64)
    n = len(source["gait_names"])
    ok = idx.size > 0 and idx.min() >= 0 and idx.max() < n
    if ok:
        ok = np.array_equal(
            np.asarray(source["gait_names"]).astype(str)[idx], np.asarray(data["gait_names"]).astype(str)
        )
        ok = ok and np.allclose(np.asarray(source["gait_params"])[idx], data["gait_params"], atol=1e-5)
    if not ok:
        raise SystemExit(
            f"{source_path}: not the optimization file {data_path} was tracked from (its source_clip indices"
            f" {idx.min() if idx.size else '-'}..{idx.max() if idx.size else '-'} do not name clips of the same gait"
            f" and parameters among its {n}); pass --source with that file"
        )
    return source["states"][idx]


def issue_figures(states: np.ndarray, params: np.ndarray, valid: np.ndarray | None = None) -> dict[str, float]:
    """The numbers issue 24 compared: mean front thigh and rear calf over stance, std of the roll rate, mean
    |per-step change of the joint velocities|."""
    sel = np.ones(len(states), dtype=bool) if valid is None else valid
    pose = mean_stance_pose(states[sel], params[sel])
    dqd = np.abs(np.diff(states[sel][:, :, JOINT_VEL], axis=1)).mean()
    return {
        "front_thigh": float(np.mean(pose[[1, 4]])),
        "rear_calf": float(np.mean(pose[[8, 11]])),
        "roll_rate_std": float(states[sel][:, :, BASE_ANG_VEL.start].std()),
        "joint_vel_step_change": float(dqd),
    }


def plot(results: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pairs = [k for k in results["pairs"]]
    parts = list(results["pairs"][pairs[0]]["accuracy"])
    fig, ax = plt.subplots(figsize=(10, 4))
    width = 0.8 / len(pairs)
    x = np.arange(len(parts))
    for i, name in enumerate(pairs):
        acc = [results["pairs"][name]["accuracy"][p] for p in parts]
        ax.bar(x + (i - (len(pairs) - 1) / 2) * width, acc, width, label=name)
    ax.axhline(0.65, color="k", ls=":", lw=1)
    ax.axhline(0.5, color="0.5", lw=0.5)
    ax.set_xticks(x, parts)
    ax.set_ylim(0.4, 1.02)
    ax.set_ylabel("held-out accuracy of a fresh classifier")
    ax.legend(fontsize=7, loc="lower left")
    ax.set_title("telling the dataset from the simulated robot (0.5: indistinguishable; dotted: goal 0.65)", fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80, metadata={"Software": None})
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--source", type=Path, default=TRAJOPT_DATASET)
    parser.add_argument("--dataset", type=Path, default=CAMP_DATASET)
    parser.add_argument("--checkpoint", type=Path, default=POLICIES_DIR / "go1_gaits" / "model.pt")
    parser.add_argument("--steps", type=int, default=ClassifierCfg.steps, help="classifier training steps")
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads (more is slower on a busy machine)")
    parser.add_argument(
        "--rollouts", type=Path, default=None, help="cache of the re-tracked and policy states (.npz; reused if there)"
    )
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--figure", type=Path, default=DOCS_FIGURE)
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)
    start = time.perf_counter()

    def log(msg: str) -> None:
        print(f"[{time.perf_counter() - start:6.0f} s] {msg}", file=sys.stderr, flush=True)

    data = load_camp_dataset(args.dataset)
    if "source_clip" not in data:
        raise SystemExit(f"{args.dataset}: no source_clip array (not a tracked dataset)")
    source = load_camp_dataset(args.source, check_speed=False)
    to_states = paired_source_states(data, source, args.dataset, args.source)
    params, names = data["gait_params"], data["gait_names"]
    cfg = ClassifierCfg(steps=args.steps)
    if args.rollouts is not None and args.rollouts.is_file():
        with np.load(args.rollouts) as f:
            keys = ("again", "again_valid", "policy", "policy_valid")
            again, again_valid, policy, policy_valid = (f[k] for k in keys)
    else:
        log("re-tracking the tracked clips")
        again, again_valid = retrack(data, log=log)
        log("policy rollouts")
        from legged_gait.analysis.policy_clips import policy_clips

        policy, policy_valid = policy_clips(args.checkpoint, data)
        if args.rollouts is not None:
            args.rollouts.parent.mkdir(parents=True, exist_ok=True)
            np.savez(args.rollouts, again=again, again_valid=again_valid, policy=policy, policy_valid=policy_valid)
    pairs = {
        "before: optimization clips vs the robot tracking them": (to_states, data["states"], None),
        "after: tracked clips vs the robot tracking them": (data["states"], again, again_valid),
        "before: optimization clips vs the shipped policy": (to_states, policy, policy_valid),
        "after: tracked clips vs the shipped policy": (data["states"], policy, policy_valid),
    }
    results: dict[str, Any] = {"clips": int(len(names)), "pairs": {}, "figures": {}}
    for name, (a, b, valid) in pairs.items():
        log(name)
        results["pairs"][name] = separability(a, b, params, names, cfg, valid)
        log(f"  {results['pairs'][name]}")
    results["re_tracked_valid"] = int(again_valid.sum())
    results["policy_valid"] = int(policy_valid.sum())
    for label, states, valid in (
        ("optimization clips", to_states, None),
        ("tracked clips", data["states"], None),
        ("shipped policy", policy, policy_valid),
    ):
        results["figures"][label] = issue_figures(states, params, valid)
    results["minutes"] = (time.perf_counter() - start) / 60
    print(json_text(results))
    if args.json is not None:
        args.json.write_text(json_text(results))
    plot(results, args.figure)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
