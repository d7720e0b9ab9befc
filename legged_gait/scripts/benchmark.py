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
import traceback
from typing import Any, cast

import mujoco
import torch
from torch.utils._python_dispatch import TorchDispatchMode

from legged_gait.tasks import DEFAULT_TASK
from legged_gait.utils.cli import json_text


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


def _wrapper_step(sim, q0: torch.Tensor, u0: torch.Tensor, reset_fraction: float, ctrl_noise: float, gen):
    """One env-like step through the wrapper: ctrl write via the torch view (``u0`` + ``ctrl_noise`` x N(0, 1); none
    when 0), captured step, masked reset of a random ``reset_fraction`` of the worlds (none when 0). Each torch part is
    the fewest kernels that do it (in-place ``out=`` writes), so what remains is the wrapper's own cost."""
    n, nu, nv, dev = sim.num_envs, sim.mjm.nu, sim.mjm.nv, sim.torch_device
    mask = torch.zeros(n, dtype=torch.bool, device=dev)
    draw = torch.zeros(n, device=dev)
    noise = torch.zeros(n, nu, device=dev)
    qpos, qvel = q0.expand(n, -1), torch.zeros(n, nv, device=dev)

    def one_step() -> None:
        if ctrl_noise > 0:
            torch.randn(n, nu, device=dev, generator=gen, out=noise)
            torch.add(u0, noise, alpha=ctrl_noise, out=sim.ctrl)
        sim.step()
        if reset_fraction > 0:
            torch.rand(n, device=dev, generator=gen, out=draw)
            torch.lt(draw, reset_fraction, out=mask)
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
    reset_fraction: float = 0.01,
    ctrl_noise: float = 0.05,
):
    from legged_gait.sim import make_sim
    from legged_gait.sim.scene import go1_on_floor

    mjm = go1_on_floor()
    results = []
    cuda = device.startswith("cuda")
    runs = [(b, g) for b in backends for g in (graph_modes if b == "warp" and cuda else [False])]
    for n in nworlds:
        for backend, use_graph in runs:
            sim = make_sim(
                mjm, n, device=device, decimation=4, nconmax=nconmax, njmax=njmax, use_graph=use_graph, backend=backend
            )
            dev = sim.torch_device
            q0 = torch.tensor(mjm.key_qpos[0], dtype=torch.float32, device=dev)
            u0 = torch.tensor(mjm.key_ctrl[0], dtype=torch.float32, device=dev)
            zeros = torch.zeros(n, mjm.nv, device=dev)
            sim.reset_where(torch.ones(n, dtype=torch.bool, device=dev), q0.expand(n, -1), zeros, u0.expand(n, -1))
            gen = torch.Generator(device=dev).manual_seed(0)
            one_step = _wrapper_step(sim, q0, u0, reset_fraction, ctrl_noise, gen)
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
                    "reset_fraction": reset_fraction,
                    "ctrl_noise": ctrl_noise,
                    "physics_steps_per_s": n * 4 * steps / dt,
                    "overflowed_worlds": int(sim.overflowed().sum()),
                    "cpu_util": cpu_util,
                    "physics_steps_per_cpu_s": n * 4 * steps / (cpu_util * dt),
                }
            )
            print(json.dumps(results[-1]), file=sys.stderr, flush=True)  # progress; stdout: one JSON object
            del sim
    return mjm, results


def _time_env_steps(env, actions: torch.Tensor, device: str, warmup: int, steps: int) -> tuple[float, int]:
    for _ in range(warmup):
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
    return time.perf_counter() - t0, int(overflow_total)


def env_benchmark(
    task: str,
    num_envs: int,
    device: str,
    steps: int,
    overrides: list[str],
    backend: str = "auto",
    graph_ab: bool = False,
) -> list[dict]:
    """Env steps/s with random actions; ``graph_ab`` (CUDA): the same env timed eagerly, then with the captured
    post-physics graph (two rows: a clean A/B without a second build)."""
    from legged_gait.envs.legged_env import terrain_summary
    from legged_gait.tasks import make_env

    t0 = time.perf_counter()
    env = make_env(task, num_envs=num_envs, device=device, overrides=[f"sim.backend={backend}", *overrides])
    build_s = time.perf_counter() - t0
    actions = torch.zeros(num_envs, env.num_actions, device=env.device)
    modes: list[bool | None] = [None]
    if graph_ab and device.startswith("cuda"):
        modes = [False, True]
    rows = []
    for graph in modes:
        if graph is not None:
            env.use_env_graph, env._eager_steps = graph, 0
        dt, overflows = _time_env_steps(env, actions, device, 20, steps)
        rows.append(
            {
                "task": task,
                "backend": getattr(env.sim, "backend", "warp"),
                "num_envs": num_envs,
                "env_steps_per_s": num_envs * steps / dt,
                "physics_steps_per_s": num_envs * steps * env.cfg.sim.decimation / dt,
                "overflowed_world_steps": overflows,
                "env_step_graph": getattr(env, "_post_graphs", None) is not None,  # the captured step ran
                "steps": steps,
                "build_s_incl_compile": build_s,
                **terrain_summary(env),
            }
        )
        print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    return rows


def profile_env(
    task: str, num_envs: int, device: str, steps: int, overrides: list[str], top: int, backend: str = "auto"
) -> dict:
    """torch.profiler over ``steps`` env steps after a warm-up; the top ops by device (or CPU) time go to stderr.

    Also counts host<->device synchronisations of one env step with ``torch.cuda.set_sync_debug_mode("warn")``.
    """
    import sys
    import warnings

    from torch.profiler import ProfilerActivity, profile

    from legged_gait.tasks import make_env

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
        "env_step_graph": getattr(env, "_post_graphs", None) is not None,
    }


def _synthetic_obs(num_envs: int, device: str, gen: torch.Generator):
    """Random observations with every group of the env (``envs.spec.OBSERVATION_DIMS``): the first half of the envs
    in the common group, 1 in 6 of those standing (f = 0), the rest stepping at 1-4 Hz."""
    from tensordict import TensorDict

    from legged_gait.envs.spec import OBSERVATION_DIMS, column_index

    obs = {k: torch.randn(num_envs, d, generator=gen).to(device) for k, d in OBSERVATION_DIMS.items()}
    ids = torch.arange(num_envs, device=device)
    obs["group"] = (ids >= num_envs // 2).float().unsqueeze(-1)
    f = 1.0 + 3.0 * torch.rand(num_envs, generator=gen).to(device)
    obs["camp_cond"][:, column_index("camp_cond", "f")] = torch.where(ids % 6 == 0, torch.zeros_like(f), f)
    return TensorDict(obs, batch_size=[num_envs], device=device)


class _ShapeEnv:
    """What rsl-rl's algorithm construction reads from an env."""

    def __init__(self, num_envs: int, device: str) -> None:
        self.num_envs, self.num_actions, self.device = num_envs, 12, device


def build_filled_algorithm(num_envs: int, steps_per_env: int, device: str, overrides: list[str], seed: int = 0):
    """CAMPPPO of the default task's train config (paper networks, CAMP on) with ``overrides`` (``algorithm.*`` keys of
    `TrainCfg`), its storage filled by ``steps_per_env`` rollout steps of random observations (through ``act`` and
    ``process_env_step``: style rewards, replay inserts) and the returns computed: ready for ``update()``."""
    from legged_gait.algo.camp_ppo import CAMPPPO
    from legged_gait.tasks import task_configs

    _, train_cfg = task_configs(DEFAULT_TASK, overrides=overrides)
    train_cfg.runner.num_steps_per_env = steps_per_env
    cfg = train_cfg.to_rsl_rl_dict()
    cfg["multi_gpu"] = None
    torch.manual_seed(seed)
    gen = torch.Generator().manual_seed(seed)
    alg = CAMPPPO.construct_algorithm(
        _synthetic_obs(num_envs, device, gen), cast(Any, _ShapeEnv(num_envs, device)), cfg, device
    )
    alg.train_mode()
    with torch.inference_mode():
        obs = _synthetic_obs(num_envs, device, gen)
        for _ in range(steps_per_env):
            alg.act(obs)
            obs = _synthetic_obs(num_envs, device, gen)
            rewards = torch.randn(num_envs, generator=gen).to(device)
            dones = torch.rand(num_envs, generator=gen).to(device) < 0.02
            extras = {"camp_terminal_state": obs["camp_state"].clone(), "time_outs": dones.float()}
            alg.process_env_step(obs, rewards, dones, extras)
        alg.compute_returns(obs)
    return alg


class _DeviceSyncCounter(TorchDispatchMode):
    """Counts, at the dispatcher, the host reads of tensor values that would wait for a GPU: ``.item()`` /
    ``float()`` / ``bool()`` of a tensor (``_local_scalar_dense``) and data-dependent shapes (``nonzero``), except
    those of torch's optimizers (their step counters live on the CPU unless fused or capturable)."""

    def __init__(self) -> None:
        super().__init__()
        self.count = 0

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        name = func._schema.name.split("::")[-1]
        if name in ("_local_scalar_dense", "is_nonzero", "item", "nonzero"):  # is_nonzero: bool() in inference mode
            if not any("torch/optim" in f.filename for f in traceback.extract_stack()):
                self.count += 1
        return func(*args, **(kwargs or {}))


def _profile_counts(prof, cuda: bool) -> dict:
    """Leaf torch ops (~ kernel launches on a GPU), host syncs and, on CUDA, device kernels of one profile."""
    events = prof.events()
    leaf = sum(
        1
        for e in events
        if e.name.startswith("aten::") and not any(c.name.startswith("aten::") for c in e.cpu_children)
    )
    out = {"leaf_ops": leaf}
    if cuda:
        out["cuda_kernels"] = sum(
            1 for e in events if getattr(e, "device_type", None) == torch.autograd.DeviceType.CUDA
        )
    return out


def learn_benchmark(
    num_envs: int, steps_per_env: int, device: str, variants: dict[str, list[str]], repeats: int, top: int
) -> list[dict]:
    """Seconds per ``CAMPPPO.update()`` (PPO epochs x mini-batches, one discriminator step each) on a filled storage,
    per variant (a list of config overrides), alternating the variants ``repeats`` times (noisy machines); then one
    torch.profiler pass per variant: leaf ops, host syncs (and CUDA kernels) per update, top ops to stderr."""
    from torch.profiler import ProfilerActivity, profile

    cuda = device.startswith("cuda")
    algs = {name: build_filled_algorithm(num_envs, steps_per_env, device, ov) for name, ov in variants.items()}
    times: dict[str, list[float]] = {name: [] for name in variants}
    for alg in algs.values():  # warm-up (allocator, lazily made optimizer state, kernels)
        alg.update()
    for _ in range(repeats):
        for name, alg in algs.items():
            _sync(device)
            t0 = time.perf_counter()
            alg.update()
            _sync(device)
            times[name].append(time.perf_counter() - t0)
    acts = [ProfilerActivity.CPU] + ([ProfilerActivity.CUDA] if cuda else [])
    results = []
    for name, alg in algs.items():
        with profile(activities=acts) as prof:
            losses = alg.update()
            _sync(device)
        with _DeviceSyncCounter() as counter:
            alg.update()
            _sync(device)
        key = "self_cuda_time_total" if cuda else "self_cpu_time_total"
        print(f"--- learn variant {name}", file=sys.stderr)
        print(prof.key_averages().table(sort_by=key, row_limit=top), file=sys.stderr)
        t = sorted(times[name])
        results.append(
            {
                "variant": name,
                "overrides": variants[name],
                "num_envs": num_envs,
                "steps_per_env": steps_per_env,
                "mini_batches_per_update": alg.num_learning_epochs * alg.num_mini_batches,
                "s_per_update_median": t[len(t) // 2],
                "s_per_update_all": t,
                **_profile_counts(prof, cuda),
                "host_syncs": counter.count,
                "losses": {k: float(v) for k, v in losses.items()},
            }
        )
        print(json.dumps(results[-1]), file=sys.stderr, flush=True)
    return results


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
    ph.add_argument("--reset_fraction", type=float, default=0.01, help="worlds reset per step (0: none)")
    ph.add_argument("--ctrl_noise", type=float, default=0.05, help="ctrl = key ctrl + this x N(0,1) (0: constant)")
    ph.add_argument("--backend", nargs="+", choices=["mujoco", "warp"], default=None, help=BACKEND_HELP)
    ev = sub.add_parser("env")
    ev.add_argument("--task", default=DEFAULT_TASK)
    ev.add_argument("--num_envs", type=int, nargs="+", default=[4096])
    ev.add_argument("--device", default="cuda:0")
    ev.add_argument("--steps", type=int, default=200)
    ev.add_argument("--set", dest="overrides", nargs="*", default=[])
    ev.add_argument("--backend", nargs="+", choices=["mujoco", "warp"], default=None, help=BACKEND_HELP)
    ev.add_argument("--graph_ab", action="store_true", help="CUDA: time the same env eagerly, then graph-captured")
    pr = sub.add_parser("profile", help="torch.profiler table of env steps (stderr) and host syncs per step")
    pr.add_argument("--task", default="go1_gaits_flat")
    pr.add_argument("--num_envs", type=int, default=4096)
    pr.add_argument("--device", default="cuda:0")
    pr.add_argument("--steps", type=int, default=20)
    pr.add_argument("--top", type=int, default=40)
    pr.add_argument("--set", dest="overrides", nargs="*", default=[])
    pr.add_argument("--backend", choices=["auto", "mujoco", "warp"], default="auto")
    le = sub.add_parser("learn", help="seconds per CAMPPPO.update() on a filled storage, variants side by side")
    le.add_argument("--num_envs", type=int, default=4096)
    le.add_argument("--steps_per_env", type=int, default=24)
    le.add_argument("--device", default="cuda:0")
    le.add_argument("--repeats", type=int, default=5, help="timed updates per variant (alternating)")
    le.add_argument("--top", type=int, default=25)
    le.add_argument(
        "--variant",
        dest="variants",
        action="append",
        default=None,
        help="NAME or NAME:override,override (train-config keys, e.g. 'rsl:algorithm.fused_optimizer=false'); "
        "repeatable; default one variant 'default' with the task's config",
    )
    for sp in (ph, ev, pr, le):
        sp.add_argument("--torch_threads", type=int, default=None, help="torch.set_num_threads (default: torch's)")
    args = p.parse_args(argv)
    from legged_gait.utils.cli import CLIError, check_device, fail, quiet_warp, stdout_to_stderr

    try:
        check_device(args.device)
        check_args(args)
    except CLIError as e:
        fail("benchmark", e)
    quiet_warp()
    with stdout_to_stderr():
        out = _run(args)
    print(json_text(out, default=str))


def check_args(args: argparse.Namespace) -> None:
    """Sizes, rates, the task and the overrides of a benchmark, before anything is built; a problem raises
    ``CLIError`` naming the flag (one line, exit code 2)."""
    import math

    from legged_gait.utils.cli import CLIError
    from legged_gait.utils.config import ConfigError

    for flag in ("nworld", "num_envs", "steps", "steps_per_env", "repeats", "top", "nconmax", "njmax"):
        values = getattr(args, flag, None)
        for v in values if isinstance(values, list) else [values]:
            if v is not None and v < 1:
                raise CLIError(f"--{flag}: {v} is not allowed; must be >= 1")
    if args.torch_threads is not None and args.torch_threads < 1:
        raise CLIError(f"--torch_threads: {args.torch_threads} is not allowed; must be >= 1")
    for flag, low, high, open_low in (
        ("native_seconds", 0.0, math.inf, True),
        ("reset_fraction", 0.0, 1.0, False),
        ("ctrl_noise", 0.0, math.inf, False),
    ):
        v = getattr(args, flag, None)
        if v is None:
            continue
        if not math.isfinite(v) or v < low or v > high or (open_low and v == low):
            bounded = f"in [{low:g}, {high:g}]" if math.isfinite(high) else f">= {low:g}"
            allowed = f"> {low:g}" if open_low else bounded
            raise CLIError(f"--{flag}: {v} is not allowed; must be a finite number {allowed}")
    from legged_gait.tasks import task_configs

    try:
        if args.mode in ("env", "profile"):
            task_configs(args.task, getattr(args, "overrides", []))
        elif args.mode == "learn":
            for v in args.variants or []:
                task_configs(DEFAULT_TASK, [o for o in v.partition(":")[2].split(",") if o])
    except ConfigError as e:
        text = str(e)
        if text.startswith("task:"):  # "task: 'nope' is not registered; ..."
            raise CLIError(f"--task{text[len('task') :]}") from e
        raise CLIError(f"{'--variant' if args.mode == 'learn' else '--set'}: {text}") from e


def _run(args: argparse.Namespace) -> dict:
    if args.torch_threads is not None:
        torch.set_num_threads(args.torch_threads)
    if args.mode not in ("profile", "learn") and args.backend is None:
        args.backend = ["warp"] if args.device.startswith("cuda") else ["mujoco", "warp"]

    info = {"device": args.device, "torch": torch.__version__, "torch_threads": torch.get_num_threads()}
    if not args.device.startswith("cuda"):
        info["cpu_cores"], info["load_avg_1min"] = os.cpu_count(), os.getloadavg()[0]
    if args.device.startswith("cuda"):
        info["gpu"] = torch.cuda.get_device_name(torch.device(args.device))
    if args.mode == "physics":
        modes = {"on": [True], "off": [False], "both": [True, False]}[args.graph]
        mjm, results = physics_benchmark(
            args.nworld,
            args.device,
            args.steps,
            modes,
            args.nconmax,
            args.njmax,
            tuple(args.backend),
            args.reset_fraction,
            args.ctrl_noise,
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
    elif args.mode == "learn":
        variants = {}
        for v in args.variants or ["default"]:
            name, _, rest = v.partition(":")
            variants[name] = [o for o in rest.split(",") if o]
        res: Any = learn_benchmark(args.num_envs, args.steps_per_env, args.device, variants, args.repeats, args.top)
        out = {**info, "results": res}
    elif args.mode == "profile":
        res = profile_env(args.task, args.num_envs, args.device, args.steps, args.overrides, args.top, args.backend)
        out = {**info, "results": [res]}
    else:
        results = [
            row
            for n in args.num_envs
            for b in args.backend
            for row in env_benchmark(args.task, n, args.device, args.steps, args.overrides, b, args.graph_ab)
        ]
        out = {**info, "results": results}
    return out


if __name__ == "__main__":
    main()
