"""Throughput benchmarks; prints one JSON object (the only thing on stdout: progress and library messages go to
stderr, so ``benchmark.py ... > out.json`` gives a file ``json.load`` reads).

    python legged_gait/scripts/benchmark.py physics --device cuda:0            # BatchSim, Go1 on a plane
    python legged_gait/scripts/benchmark.py env --task go1_gaits --num_envs 4096 # env steps/s (obs + rewards)
    python legged_gait/scripts/benchmark.py physics --device cpu --nworld 1024    # native MuJoCo vs Warp CPU

`physics`: physics steps/s of `BatchSim` (torch ctrl write through the zero-copy view, the captured
4-substep graph, and a masked reset of 1 % of the worlds every step: the wrapper's whole hot path) at each
world count, graph on and off, plus native MuJoCo on one CPU thread in the same run as the baseline.
``--backend`` lists the `BatchSim` backends to compare side by side (default: ``warp`` on CUDA, ``mujoco warp``
on the CPU); ``x_native_threads`` is a native-backend result over ``threads x`` the single-thread baseline,
``cpu_util`` the cores the process kept busy and ``x_native_per_cpu_s`` the same ratio per CPU second (robust
when other processes share the cores).
`env`: policy steps/s of a registered task with random actions (observations, rewards, terminations,
resets, curricula; no learning), and the number of worlds whose contact buffers overflowed.
Time is measured after a warm-up (kernel compilation and graph capture excluded) with the device
synchronised.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import mujoco
import numpy as np
import torch


def _sync(device: str) -> None:
    if device.startswith("cuda"):
        torch.cuda.synchronize()


def native_steps_per_s(mjm: mujoco.MjModel, seconds: float = 3.0, per_cpu_s: bool = False) -> float:
    """mj_step rate of one MjData on the calling thread: per wall-clock second, or per CPU second of this
    process (``per_cpu_s``: insensitive to other processes sharing the cores)."""
    d = mujoco.MjData(mjm)
    mujoco.mj_resetDataKeyframe(mjm, d, 0)
    for _ in range(200):
        mujoco.mj_step(mjm, d)
    n, t0, c0 = 0, time.perf_counter(), time.process_time()
    while time.perf_counter() - t0 < seconds:
        for _ in range(100):
            mujoco.mj_step(mjm, d)
        n += 100
    return n / ((time.process_time() - c0) if per_cpu_s else (time.perf_counter() - t0))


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


def physics_benchmark(
    nworlds: list[int],
    device: str,
    steps: int,
    graph_modes: list[bool],
    nconmax: int,
    njmax: int,
    backends: tuple[str, ...] = ("warp",),
):
    from legged_gait.sim import BatchSim
    from legged_gait.sim.scene import go1_on_floor

    mjm = go1_on_floor()
    results = []
    cuda = device.startswith("cuda")
    runs = [(b, g) for b in backends for g in (graph_modes if b == "warp" and cuda else [False])]
    for n in nworlds:
        for backend, use_graph in runs:
            sim = BatchSim(
                mjm, n, device=device, decimation=4, nconmax=nconmax, njmax=njmax, use_graph=use_graph, backend=backend
            )
            dev = sim.torch_device
            q0 = torch.tensor(mjm.key_qpos[0], dtype=torch.float32, device=dev)
            u0 = torch.tensor(mjm.key_ctrl[0], dtype=torch.float32, device=dev)
            zeros = torch.zeros(n, mjm.nv, device=dev)
            sim.reset_where(torch.ones(n, dtype=torch.bool, device=dev), q0.expand(n, -1), zeros, u0.expand(n, -1))
            n_reset = max(1, n // 100)
            gen = torch.Generator(device=dev).manual_seed(0)
            one_step = _wrapper_step(sim, q0, u0, n_reset, gen)
            for _ in range(10):
                one_step()
            _sync(device)
            t0, c0 = time.perf_counter(), time.process_time()
            for _ in range(steps):
                one_step()
            _sync(device)
            dt = time.perf_counter() - t0
            cpu_util = (time.process_time() - c0) / dt  # cores this process kept busy (all threads)
            results.append(
                {
                    "backend": backend,
                    "nworld": n,
                    "threads": getattr(sim, "nthread", 1),
                    "graph": bool(use_graph and sim.is_cuda),
                    "physics_steps_per_s": n * 4 * steps / dt,
                    "overflowed_worlds": int(sim.overflowed().sum()),
                    "cpu_util": cpu_util,
                    "physics_steps_per_cpu_s": n * 4 * steps / (cpu_util * dt),
                }
            )
            print(json.dumps(results[-1]), file=sys.stderr, flush=True)  # progress; stdout: one JSON object
            del sim
    return mjm, results


def env_benchmark(task: str, num_envs: int, device: str, steps: int, overrides: list[str], backend: str = "auto"):
    from legged_gait.envs import make_env
    from legged_gait.envs.legged_env import terrain_summary

    t0 = time.perf_counter()
    env = make_env(task, num_envs=num_envs, device=device, overrides=[f"sim.backend={backend}", *overrides])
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
        "backend": getattr(env.sim, "backend", "warp"),
        "num_envs": num_envs,
        "env_steps_per_s": num_envs * steps / dt,
        "physics_steps_per_s": num_envs * steps * env.cfg.sim.decimation / dt,
        "overflowed_world_steps": int(overflow_total),
        "steps": steps,
        "build_s_incl_compile": build_s,
        **terrain_summary(env),
    }


def profile_env(
    task: str, num_envs: int, device: str, steps: int, overrides: list[str], top: int, backend: str = "auto"
) -> dict:
    """torch.profiler over ``steps`` env steps after a warm-up; the top ops by device (or CPU) time go to stderr.

    Also counts host<->device synchronisations of one env step with ``torch.cuda.set_sync_debug_mode("warn")``.
    """
    import sys
    import warnings

    from torch.profiler import ProfilerActivity, profile

    from legged_gait.envs import make_env

    env = make_env(task, num_envs=num_envs, device=device, overrides=[f"sim.backend={backend}", *overrides])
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
    return {
        "task": task,
        "backend": getattr(env.sim, "backend", "warp"),
        "num_envs": num_envs,
        "steps": steps,
        "syncs_per_step": syncs,
        "device_events_per_step": n_kernels / steps,
    }


BACKEND_HELP = "BatchSim backends to run side by side (default: warp on CUDA, mujoco and warp on the CPU)"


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
    ph.add_argument("--backend", nargs="+", choices=["mujoco", "warp"], default=None, help=BACKEND_HELP)
    ev = sub.add_parser("env")
    ev.add_argument("--task", default="go1_gaits")
    ev.add_argument("--num_envs", type=int, nargs="+", default=[4096])
    ev.add_argument("--device", default="cuda:0")
    ev.add_argument("--steps", type=int, default=200)
    ev.add_argument("--set", dest="overrides", nargs="*", default=[])
    ev.add_argument("--backend", nargs="+", choices=["mujoco", "warp"], default=None, help=BACKEND_HELP)
    pr = sub.add_parser("profile", help="torch.profiler table of env steps (stderr) and host syncs per step")
    pr.add_argument("--task", default="go1_gaits_flat")
    pr.add_argument("--num_envs", type=int, default=4096)
    pr.add_argument("--device", default="cuda:0")
    pr.add_argument("--steps", type=int, default=20)
    pr.add_argument("--top", type=int, default=40)
    pr.add_argument("--set", dest="overrides", nargs="*", default=[])
    pr.add_argument("--backend", choices=["auto", "mujoco", "warp"], default="auto")
    for sp in (ph, ev, pr):
        sp.add_argument("--torch_threads", type=int, default=None, help="torch.set_num_threads (default: torch's)")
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
    if args.torch_threads is not None:
        torch.set_num_threads(args.torch_threads)
    if args.mode != "profile" and args.backend is None:
        args.backend = ["warp"] if args.device.startswith("cuda") else ["mujoco", "warp"]

    info = {"device": args.device, "torch": torch.__version__, "torch_threads": torch.get_num_threads()}
    if not args.device.startswith("cuda"):
        info["cpu_cores"], info["load_avg_1min"] = os.cpu_count(), os.getloadavg()[0]
    if args.device.startswith("cuda"):
        info["gpu"] = torch.cuda.get_device_name(torch.device(args.device))
    if args.mode == "physics":
        modes = {"on": [True], "off": [False], "both": [True, False]}[args.graph]
        mjm, results = physics_benchmark(
            args.nworld, args.device, args.steps, modes, args.nconmax, args.njmax, tuple(args.backend)
        )
        native = native_steps_per_s(mjm, args.native_seconds)
        native_cpu = native_steps_per_s(mjm, args.native_seconds, per_cpu_s=True)
        for r in results:
            r["x_native_1_thread"] = r["physics_steps_per_s"] / native
            if r["backend"] == "mujoco":
                r["x_native_threads"] = r["physics_steps_per_s"] / (native * r["threads"])
                # the same ratio per CPU second (what the pool does with the cores it gets; = x_native_threads
                # on an otherwise idle machine, where cpu_util reaches the thread count)
                r["x_native_per_cpu_s"] = r["physics_steps_per_cpu_s"] / native_cpu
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
            "native_mujoco_steps_per_cpu_s_1_thread": native_cpu,
            "results": results,
        }
    elif args.mode == "profile":
        res = profile_env(args.task, args.num_envs, args.device, args.steps, args.overrides, args.top, args.backend)
        out = {**info, "results": [res]}
    else:
        results = [
            env_benchmark(args.task, n, args.device, args.steps, args.overrides, b)
            for n in args.num_envs
            for b in args.backend
        ]
        out = {**info, "results": results}
    return out


if __name__ == "__main__":
    main()
