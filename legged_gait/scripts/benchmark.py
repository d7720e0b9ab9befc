"""Throughput benchmarks; prints one JSON object (the only thing on stdout: progress and library messages go to
stderr, so ``benchmark.py ... > out.json`` gives a file ``json.load`` reads).

    python legged_gait/scripts/benchmark.py physics --device cuda:0            # BatchSim, Go1 on a plane
    python legged_gait/scripts/benchmark.py env --task go1_gaits --num_envs 4096 # env steps/s (obs + rewards)

`physics`: physics steps/s of `BatchSim` (torch ctrl write through the zero-copy view, the captured
4-substep graph, and a masked reset of 1 % of the worlds every step: the wrapper's whole hot path) at each
world count, graph on and off, plus native MuJoCo on one CPU thread in the same run as the baseline.
`env`: policy steps/s of a registered task with random actions (observations, rewards, terminations,
resets, curricula; no learning), and the number of worlds whose contact buffers overflowed.
Time is measured after a warm-up (kernel compilation and graph capture excluded) with the device
synchronised.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import mujoco
import numpy as np
import torch


def _sync(device: str) -> None:
    if device.startswith("cuda"):
        torch.cuda.synchronize()


def native_steps_per_s(mjm: mujoco.MjModel, seconds: float = 3.0) -> float:
    d = mujoco.MjData(mjm)
    mujoco.mj_resetDataKeyframe(mjm, d, 0)
    for _ in range(200):
        mujoco.mj_step(mjm, d)
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for _ in range(100):
            mujoco.mj_step(mjm, d)
        n += 100
    return n / (time.perf_counter() - t0)


def _wrapper_step(sim, q0: torch.Tensor, u0: torch.Tensor, n_reset: int, gen: torch.Generator):
    """One env-like step through the wrapper: ctrl write via the torch view, captured step, masked reset."""
    n, nu, nv, dev = sim.num_envs, sim.mjm.nu, sim.mjm.nv, sim.torch_device
    mask = torch.zeros(n, dtype=torch.bool, device=dev)
    qpos, qvel = q0.expand(n, -1), torch.zeros(n, nv, device=dev)

    def one_step() -> None:
        sim.ctrl.copy_(u0 + 0.05 * torch.randn(n, nu, device=dev, generator=gen))
        sim.step()
        mask.zero_()
        mask[torch.randint(0, n, (n_reset,), device=dev, generator=gen)] = True
        sim.reset_where(mask, qpos, qvel)

    return one_step


def physics_benchmark(nworlds: list[int], device: str, steps: int, graph_modes: list[bool], nconmax: int, njmax: int):
    from legged_gait.sim import BatchSim
    from legged_gait.sim.scene import go1_on_floor

    mjm = go1_on_floor()
    results = []
    for n in nworlds:
        for use_graph in graph_modes:
            sim = BatchSim(mjm, n, device=device, decimation=4, nconmax=nconmax, njmax=njmax, use_graph=use_graph)
            dev = sim.torch_device
            q0 = torch.tensor(mjm.key_qpos[0], dtype=torch.float32, device=dev)
            u0 = torch.tensor(mjm.key_ctrl[0], dtype=torch.float32, device=dev)
            zeros = torch.zeros(n, mjm.nv, device=dev)
            sim.reset(torch.arange(n, device=dev), q0.expand(n, -1), zeros, u0.expand(n, -1))
            n_reset = max(1, n // 100)
            gen = torch.Generator(device=dev).manual_seed(0)
            one_step = _wrapper_step(sim, q0, u0, n_reset, gen)
            for _ in range(10):
                one_step()
            _sync(device)
            t0 = time.perf_counter()
            for _ in range(steps):
                one_step()
            _sync(device)
            dt = time.perf_counter() - t0
            results.append(
                {
                    "nworld": n,
                    "graph": bool(use_graph and sim.is_cuda),
                    "physics_steps_per_s": n * 4 * steps / dt,
                    "overflowed_worlds": int(sim.overflowed().sum()),
                }
            )
            print(json.dumps(results[-1]), file=sys.stderr, flush=True)  # progress; stdout: one JSON object
            del sim
    return mjm, results


def env_benchmark(task: str, num_envs: int, device: str, steps: int, overrides: list[str]):
    from legged_gait.envs import make_env
    from legged_gait.envs.legged_env import terrain_summary

    t0 = time.perf_counter()
    env = make_env(task, num_envs=num_envs, device=device, overrides=overrides)
    build_s = time.perf_counter() - t0
    actions = torch.zeros(num_envs, env.num_actions, device=env.device)
    for _ in range(20):
        actions.normal_(0.0, 0.3)
        env.step(actions)
    _sync(device)
    overflow_total = torch.zeros((), device=env.device, dtype=torch.long)
    t0 = time.perf_counter()
    for _ in range(steps):
        actions.normal_(0.0, 0.3)
        _, _, _, extras = env.step(actions)
        overflow_total += extras["overflowed"].sum()
    _sync(device)
    dt = time.perf_counter() - t0
    return {
        "task": task,
        "num_envs": num_envs,
        "env_steps_per_s": num_envs * steps / dt,
        "physics_steps_per_s": num_envs * steps * env.cfg.sim.decimation / dt,
        "overflowed_world_steps": int(overflow_total),
        "steps": steps,
        "build_s_incl_compile": build_s,
        **terrain_summary(env),
    }


def profile_env(task: str, num_envs: int, device: str, steps: int, overrides: list[str], top: int) -> dict:
    """torch.profiler over ``steps`` env steps after a warm-up; the top ops by device (or CPU) time go to stderr.

    Also counts host<->device synchronisations of one env step with ``torch.cuda.set_sync_debug_mode("warn")``.
    """
    import sys
    import warnings

    from torch.profiler import ProfilerActivity, profile

    from legged_gait.envs import make_env

    env = make_env(task, num_envs=num_envs, device=device, overrides=overrides)
    actions = torch.zeros(num_envs, env.num_actions, device=env.device)
    for _ in range(20):
        actions.normal_(0.0, 0.3)
        env.step(actions)
    _sync(device)
    syncs = None
    if device.startswith("cuda"):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            torch.cuda.set_sync_debug_mode("warn")
            env.step(actions)
            torch.cuda.set_sync_debug_mode("default")
        syncs = [str(w.message).splitlines()[0] for w in caught if "synchroniz" in str(w.message)]
    acts = [ProfilerActivity.CPU] + ([ProfilerActivity.CUDA] if device.startswith("cuda") else [])
    with profile(activities=acts) as prof:
        for _ in range(steps):
            actions.normal_(0.0, 0.3)
            env.step(actions)
        _sync(device)
    key = "self_cuda_time_total" if device.startswith("cuda") else "self_cpu_time_total"
    print(prof.key_averages().table(sort_by=key, row_limit=top), file=sys.stderr)
    ev = prof.key_averages()
    n_kernels = sum(e.count for e in ev if getattr(e, "device_type", None) == torch.autograd.DeviceType.CUDA)
    return {"task": task, "num_envs": num_envs, "steps": steps, "syncs_per_step": syncs,
            "device_events_per_step": n_kernels / steps}


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="mode", required=True)
    ph = sub.add_parser("physics")
    ph.add_argument("--nworld", type=int, nargs="+", default=[1024, 4096, 8192, 16384])
    ph.add_argument("--device", default="cuda:0")
    ph.add_argument("--steps", type=int, default=200, help="timed BatchSim.step() calls (4 physics steps each)")
    ph.add_argument("--graph", choices=["on", "off", "both"], default="both")
    ph.add_argument("--nconmax", type=int, default=32)
    ph.add_argument("--njmax", type=int, default=160)
    ph.add_argument("--native_seconds", type=float, default=3.0)
    ev = sub.add_parser("env")
    ev.add_argument("--task", default="go1_gaits")
    ev.add_argument("--num_envs", type=int, nargs="+", default=[4096])
    ev.add_argument("--device", default="cuda:0")
    ev.add_argument("--steps", type=int, default=200)
    ev.add_argument("--set", dest="overrides", nargs="*", default=[])
    pr = sub.add_parser("profile", help="torch.profiler table of env steps (stderr) and host syncs per step")
    pr.add_argument("--task", default="go1_gaits_flat")
    pr.add_argument("--num_envs", type=int, default=4096)
    pr.add_argument("--device", default="cuda:0")
    pr.add_argument("--steps", type=int, default=20)
    pr.add_argument("--top", type=int, default=40)
    pr.add_argument("--set", dest="overrides", nargs="*", default=[])
    args = p.parse_args(argv)
    from legged_gait.utils.cli import CLIError, check_device, fail, quiet_warp, stdout_to_stderr

    try:
        check_device(args.device)
    except CLIError as e:
        fail("benchmark", e)
    quiet_warp()
    with stdout_to_stderr():
        out = _run(args)
    print(json.dumps(out, indent=1, default=lambda o: float(o) if isinstance(o, np.floating) else str(o)))


def _run(args: argparse.Namespace) -> dict:
    info = {"device": args.device, "torch": torch.__version__}
    if args.device.startswith("cuda"):
        info["gpu"] = torch.cuda.get_device_name(torch.device(args.device))
    if args.mode == "physics":
        modes = {"on": [True], "off": [False], "both": [True, False]}[args.graph]
        mjm, results = physics_benchmark(args.nworld, args.device, args.steps, modes, args.nconmax, args.njmax)
        native = native_steps_per_s(mjm, args.native_seconds)
        for r in results:
            r["x_native_1_thread"] = r["physics_steps_per_s"] / native
        out = {
            **info,
            "scene": "go1 on plane",
            "solver": {
                "iterations": int(mjm.opt.iterations),
                "ls_iterations": int(mjm.opt.ls_iterations),
                "cone": mujoco.mjtCone(mjm.opt.cone).name,
                "integrator": mujoco.mjtIntegrator(mjm.opt.integrator).name,
                "nconmax": args.nconmax,
                "njmax": args.njmax,
            },
            "native_mujoco_steps_per_s_1_thread": native,
            "results": results,
        }
    elif args.mode == "profile":
        out = {**info, "results": [profile_env(args.task, args.num_envs, args.device, args.steps, args.overrides, args.top)]}
    else:
        results = [env_benchmark(args.task, n, args.device, args.steps, args.overrides) for n in args.num_envs]
        out = {**info, "results": results}
    return out


if __name__ == "__main__":
    main()
