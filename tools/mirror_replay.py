"""Replay a checkpoint and its left-right mirror image side by side (issue 21, item 11).

Per (gait, f) and run, two worlds of one evaluation env (flat test track, randomization and noise off, as the gait
fidelity test): one driven by the policy pi, one by its mirror image pi_M(o) = M_a pi(M_o o) (`envs/mirror.py`).
In a left-right symmetric MDP pi_M is pi run in the mirrored world, so its gait is pi's with the legs swapped and the
yaw rate negated, at the same return; whatever differs between the two rows comes from the env. Per world after the
transient: duty factor and touch-downs per second of each leg (raw contacts ||F|| > 1 N, no debouncing: chattering
shows as many touch-downs), measured phase offsets (gait fidelity's convention), mean yaw rate, mean v_x and v_y, mean
step reward. ``--model`` replays on another MJCF (e.g. the model before it was made symmetric).

    python tools/mirror_replay.py --checkpoint resources/policies/go1_trot_cpu/model.pt --gaits trot --freqs 2 3
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch

from legged_gait.algo.policy_io import load_actor
from legged_gait.analysis.metrics import circular_mean, gait_fidelity
from legged_gait.analysis.rollout import WorldSpec, eval_env
from legged_gait.envs.mirror import mirror_actions, mirror_observations
from legged_gait.envs.terrain import make_test_terrain

LEGS = ("FL", "FR", "RL", "RR")


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--checkpoint", required=True)
    p.add_argument("--gaits", nargs="+", default=["trot"])
    p.add_argument("--freqs", nargs="+", type=float, default=[2.0])
    p.add_argument("--command", default="0.5,0,0", help="v_x,v_y,omega_z")
    p.add_argument("--runs", type=int, default=4, help="worlds per (gait, f) and policy")
    p.add_argument("--duration", type=float, default=6.0, help="s")
    p.add_argument("--transient", type=float, default=1.0, help="s left out at the start")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--model", default=None, help="another MJCF for the robot (default: the shipped go1.xml)")
    p.add_argument("--out", default=None, help="write the per-row results as JSON here")
    return p.parse_args(argv)


def main(argv=None) -> list[dict]:
    args = parse_args(argv)
    if args.model:  # the env loads the robot through this name
        import legged_gait.envs.legged_env as legged_env
        from legged_gait.sim.scene import load_robot_spec

        legged_env.load_robot_spec = lambda: load_robot_spec(args.model)
    torch.set_num_threads(1)
    command = tuple(float(x) for x in args.command.split(","))
    specs = [
        WorldSpec(gait=g, freq=f, command=command, tags={"gait": g, "freq": f, "mirrored": m, "run": r})
        for g in args.gaits
        for f in args.freqs
        for m in (False, True)
        for r in range(args.runs)
    ]
    actor, _ = load_actor(args.checkpoint)
    actor.set_gait_source("group")
    t0 = time.time()
    env, specs = eval_env(args.checkpoint, specs, make_test_terrain("flat"), args.duration, args.seed, "cpu")
    n_real = len([s for s in specs if not s.tags.get("filler")])
    mirrored = torch.tensor([bool(s.tags.get("mirrored")) for s in specs])
    steps = int(round(args.duration / env.dt))
    obs = env.get_observations()
    alive = torch.ones(env.num_envs, dtype=torch.bool)
    contacts, alives, yaw, vel, rew = [], [], [], [], []
    with torch.inference_mode():
        for _ in range(steps):
            a = actor(obs)
            a_m = mirror_actions(actor(mirror_observations(obs)))
            obs, r, dones, _ = env.step(torch.where(mirrored.unsqueeze(-1), a_m, a))
            alive &= ~dones
            contacts.append(torch.linalg.norm(env.data.foot_force_w, dim=-1) > 1.0)
            alives.append(alive.clone())
            yaw.append(env.data.base_ang_vel_b[:, 2].clone())
            vel.append(env.data.base_lin_vel_b[:, :2].clone())
            rew.append(r.clone())
    c = torch.stack(contacts, 1)[:n_real].numpy()
    al = torch.stack(alives, 1)[:n_real].numpy()
    t = (np.arange(steps) + 1) * env.dt
    valid = al & (t[None, :] > args.transient)
    freq = np.array([s.freq for s in specs[:n_real]])
    fid = gait_fidelity(c, freq, env.dt, valid=valid, max_gap=0)
    w = valid.astype(np.float64)

    def mean(series: list[torch.Tensor]) -> np.ndarray:
        """Per world: the mean over its valid steps of a per-step (N, ...) series."""
        a = torch.stack(series, 1)[:n_real].numpy()
        ww = w.reshape(w.shape + (1,) * (a.ndim - 2))
        return (a * ww).sum(1) / ww.sum(1).clip(min=1)

    yaw_m, vel_m, rew_m = mean(yaw), mean(vel), mean(rew)
    rows = []
    for g in args.gaits:
        for f in args.freqs:
            for m in (False, True):
                sel = [i for i, s in enumerate(specs[:n_real]) if s.tags["gait"] == g and s.tags["freq"] == f]
                sel = [i for i in sel if specs[i].tags["mirrored"] == m]
                rows.append(
                    {
                        "gait": g,
                        "freq": f,
                        "policy": "mirror image" if m else "policy",
                        "worlds": len(sel),
                        "fell": int((~al[sel, -1]).sum()),
                        "duty": np.nanmean(fid.duty[sel], 0).round(3).tolist(),
                        "touchdowns_per_s": np.nanmean(fid.step_freq[sel], 0).round(2).tolist(),
                        "offsets": circular_mean(
                            np.nan_to_num(fid.offsets[sel]), axis=0, weights=np.isfinite(fid.offsets[sel])
                        )[0]
                        .round(3)
                        .tolist(),
                        "yaw_rate": round(float(yaw_m[sel].mean()), 3),
                        "v_x": round(float(vel_m[sel, 0].mean()), 3),
                        "v_y": round(float(vel_m[sel, 1].mean()), 3),
                        "reward": round(float(rew_m[sel].mean()), 5),
                    }
                )
    print(
        f"[mirror_replay] {args.checkpoint}, model {args.model or 'go1.xml'}, command {command}, {args.runs} runs, "
        f"{args.duration:g} s ({args.transient:g} s transient), {time.time() - t0:.0f} s",
        file=sys.stderr,
    )
    head = ("gait", "f", "policy", "duty FL/FR/RL/RR", "touch-downs/s FL/FR/RL/RR", "offsets", "yaw rate", "v_x", "v_y")
    print("| " + " | ".join((*head, "reward")) + " |")
    print("|" + " --- |" * (len(head) + 1))
    for r in rows:
        print(
            f"| {r['gait']} | {r['freq']:g} | {r['policy']} | {'/'.join(f'{d:.2f}' for d in r['duty'])} | "
            f"{'/'.join(f'{d:.1f}' for d in r['touchdowns_per_s'])} | {tuple(r['offsets'])} | {r['yaw_rate']:+.3f} | "
            f"{r['v_x']:.3f} | {r['v_y']:+.3f} | {r['reward']:.4f} |"
        )
    if args.out:
        Path(args.out).write_text(json.dumps(rows, indent=1))
    return rows


if __name__ == "__main__":
    main()
