"""Issue 31: a minimum normal force during scheduled stance in the trajectory optimization
(``TOConfig.min_normal_force``), measured on a few source clips.

For every ``--forces`` value: re-optimize the ``--clips`` of the source file (their gait parameters, command and
trunk height; `camp_pipeline.solve_clip`'s steps and checks, cycles tiled as in the file), report IPOPT success,
solve time, the least normal force at the loaded nodes and the optimization clip's own pattern figures
(`dataset_fidelity.clip_fidelity` of its 50 Hz forces); then (``--track``) track the accepted clips with the
production search (`track_dataset(select="shortlist")`) and count the recordings meeting the pattern target,
against the same clips of the source file tracked the same way.

    PYTHONPATH=$PWD python tools/min_force_sample.py --forces 0 10 20 --track --cache build/min_force_cache \\
        --out build/min_force_sample.md
"""

from __future__ import annotations

import argparse
import hashlib
import pickle
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from legged_gait.motion.camp_pipeline import ClipSpec, clip_metrics, clip_problems, tile_cycles
from legged_gait.motion.dataset import FPS, clip_times, make_clip, stack_clips
from legged_gait.motion.dataset_fidelity import CONTACT_THRESHOLD, clip_fidelity
from legged_gait.motion.tracking_dataset import track_dataset, tracked_dataset
from legged_gait.motion.trajopt import TOConfig, cycle_nodes, force_nodes, solve_gait
from legged_gait.robots.go1 import REPO_ROOT

TRAJOPT = REPO_ROOT / "build" / "camp_trajopt.npz"
#: the failing conditions of the production search (fidelity_sample.md) and walking 2 / 4 Hz and trotting clips
CLIPS = (0, 77, 1, 163, 2, 226, 3, 48, 143, 366, 379, 439, 522, 686)


def source_spec(source: dict[str, np.ndarray], c: int) -> ClipSpec:
    """The ClipSpec of source clip ``c`` (its stored float32 command and height, read back as float64)."""
    cmd = np.asarray(source["command"][c], dtype=np.float64)
    params = tuple(float(v) for v in np.asarray(source["gait_params"][c], dtype=np.float64))
    return ClipSpec(
        str(source["gait_names"][c]),
        params,  # type: ignore[arg-type]
        vx=float(cmd[0]),
        vy=float(cmd[1]),
        wz=float(cmd[2]),
        height=float(source["base_height"][c]),
        paper=bool(source["paper"][c]),
    )


def solve(spec: ClipSpec, config: TOConfig, cache: Path | None) -> tuple[dict | None, dict]:
    """`camp_pipeline.solve_clip`'s optimization, sampling and checks, plus the least normal force (N) at the loaded
    nodes; cached in ``cache`` by (spec, config)."""
    cfg = replace(config, base_height=spec.height)
    key = hashlib.sha1(repr(("min_force_sample", spec, cfg)).encode()).hexdigest()[:16]
    path = cache / f"{key}.pkl" if cache is not None else None
    if path is not None and path.is_file():
        return pickle.loads(path.read_bytes())
    params = np.array(spec.params)
    solution = solve_gait(params, spec.vx, cfg, seed=0, lateral=spec.vy, yaw_rate=spec.wz)
    loaded = force_nodes(params, cycle_nodes(params, cfg.node_dt))
    row: dict = {"status": solution.status, "solve [s]": solution.solve_time, "iter": solution.iterations}
    row["min fz [N]"] = float(solution.forces[..., 2][loaded].min()) if loaded.any() else float("nan")
    try:
        clip = make_clip(
            spec.name,
            params,
            spec.vx,
            solution.sample(clip_times()),
            (spec.vx, spec.vy, spec.wz),
            spec.height,
            spec.paper,
        )
        row.update(clip_metrics(solution, clip))
        row["problems"] = clip_problems(row)
        clip = tile_cycles(clip, FPS)
    except (np.linalg.LinAlgError, ValueError, FloatingPointError) as err:
        clip, row["problems"] = None, [f"retargeting failed ({err})"]
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(pickle.dumps((clip, row)))
    return clip, row


def light_frames(data: dict[str, np.ndarray]) -> np.ndarray:
    """(C,) frames x feet of scheduled stance whose normal force is <= the contact threshold, touch-down and
    lift-off frames (next to a swing frame) left out."""
    from legged_gait.motion.dataset import stance_mask

    times = np.arange(data["grf"].shape[1]) / float(data["fps"])
    out = []
    for c in range(len(data["gait_names"])):
        params = np.asarray(data["gait_params"][c], dtype=np.float64)
        dt = 1.0 / float(data["fps"])
        inner = stance_mask(times, params) & stance_mask(times - dt, params) & stance_mask(times + dt, params)
        out.append(int(np.sum(inner & (data["grf"][c, :, :, 2] <= CONTACT_THRESHOLD))))
    return np.array(out)


def tracked_pattern(data: dict[str, np.ndarray], cache: Path | None, random_tries: int, log) -> tuple[dict, float]:
    """``{row index: (pattern met, settings tried)}`` of the production search on every clip of ``data`` (None:
    dropped) and the search's time (s)."""
    start = time.perf_counter()
    rows = track_dataset(data, select="shortlist", random_tries=random_tries, cache=cache, log=log)
    elapsed = time.perf_counter() - start
    kept = [r for r in rows if r.tracked is not None]
    out: dict = {r.clip: (None, r.tried) for r in rows}
    if kept:
        ok = clip_fidelity(tracked_dataset(rows, data)).pattern_ok
        for r, met in zip(kept, ok):
            out[r.clip] = (bool(met), r.tried)
    return out, elapsed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--source", type=Path, default=TRAJOPT)
    parser.add_argument("--clips", type=int, nargs="+", default=list(CLIPS))
    parser.add_argument("--forces", type=float, nargs="+", default=[0.0, 10.0, 20.0], help="min_normal_force, N")
    parser.add_argument("--max-iter", type=int, default=150, help="IPOPT iterations (the pipeline's default)")
    parser.add_argument("--track", action="store_true", help="track the clips (shortlist search)")
    parser.add_argument("--no-source-tracking", action="store_true", help="track only the re-optimized clips")
    parser.add_argument("--random-tries", type=int, default=12)
    parser.add_argument("--cache", type=Path, default=None, help="folder for solved and tracked clips")
    parser.add_argument("--out", type=Path, default=None, help="markdown report")
    args = parser.parse_args(argv)

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    with np.load(args.source) as f:
        source = {k: f[k] for k in f.files}
    idx = np.array(args.clips)
    sub = {k: (v[idx] if k not in ("fps", "joint_names") else v) for k, v in source.items()}
    track_cache = args.cache / "track" if args.cache is not None else None
    lines = [f"clips: {' '.join(map(str, idx))}", ""]
    per_clip: dict[str, dict] = {}
    summary = []
    src_fid = clip_fidelity(sub)
    src_light = light_frames(sub)
    per_clip["source"] = {
        int(c): {"opt": bool(src_fid.pattern_ok[j]), "light": int(src_light[j])} for j, c in enumerate(idx)
    }
    res, t = {}, 0.0
    if args.track and not args.no_source_tracking:
        res, t = tracked_pattern(sub, track_cache, args.random_tries, log)
        for j, c in enumerate(idx):
            per_clip["source"][int(c)]["tracked"] = res[j]
    summary.append(("source", len(idx), np.nan, np.nan, int(src_fid.pattern_ok.sum()), len(idx), res, t))
    for force in args.forces:
        config = replace(TOConfig(), max_iter=args.max_iter, min_normal_force=force)
        clips, accepted, rows = [], [], {}
        for c in idx:
            clip, row = solve(source_spec(source, int(c)), config, args.cache / "opt" if args.cache else None)
            rows[int(c)] = row
            log(
                f"F={force:g} clip {c}: {row['status']} {row['solve [s]']:.1f} s min fz {row['min fz [N]']:.1f} N"
                f" problems {row['problems'] or 'none'}"
            )
            if clip is not None and not row["problems"]:
                clips.append(clip)
                accepted.append(int(c))
        tag = f"{force:g} N"
        per_clip[tag] = {c: {"row": r} for c, r in rows.items()}
        if not clips:
            summary.append((tag, 0, np.nan, np.nan, 0, 0, {}, 0.0))
            continue
        data = stack_clips(clips)
        fid = clip_fidelity(data)
        light = light_frames(data)
        for j, c in enumerate(accepted):
            per_clip[tag][c].update(opt=bool(fid.pattern_ok[j]), light=int(light[j]))
        res, t = ({}, 0.0)
        if args.track:
            res, t = tracked_pattern(data, track_cache, args.random_tries, log)
            for j, c in enumerate(accepted):
                per_clip[tag][c]["tracked"] = res[j]
        succ = sum(r["status"] == "Solve_Succeeded" for r in rows.values())
        times = [r["solve [s]"] for r in rows.values()]
        summary.append(
            (tag, succ, float(np.mean(times)), float(np.max(times)), int(fid.pattern_ok.sum()), len(accepted), res, t)
        )
    lines += [
        "| optimization | IPOPT success | accepted (checks) | solve s mean / max | opt. clips meeting the pattern |"
        " tracked: kept | tracked: pattern met | settings tried mean | tracking s |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for tag, succ, tmean, tmax, opt_ok, n_acc, res, t in summary:
        kept = [v for v in res.values() if v[0] is not None]
        met = sum(v[0] for v in kept)
        tried = np.mean([v[1] for v in res.values()]) if res else np.nan
        lines.append(
            f"| {tag} | {succ} of {len(idx)} | {n_acc} | {tmean:.1f} / {tmax:.1f} | {opt_ok} of {n_acc} |"
            f" {len(kept)} | {met} of {len(kept)} | {tried:.1f} | {t:.0f} |"
        )
    lines += [
        "",
        "| clip | gait | f | stance | command | " + " | ".join(per_clip) + " |",
        "|---|---|---|---|---|" + "---|" * len(per_clip),
    ]
    for c in idx:
        c = int(c)
        gp, cmd = source["gait_params"][c], source["command"][c]
        cells = []
        for d in per_clip.values():
            e = d.get(c, {})
            row = e.get("row")
            if row is not None and row["problems"]:
                cells.append(f"rejected: {row['problems'][0]}")
                continue
            fz = f"min {row['min fz [N]']:.1f} N, " if row is not None else ""
            tr = e.get("tracked")
            trs = (
                ""
                if tr is None
                else (", tracked dropped" if tr[0] is None else f", tracked {'yes' if tr[0] else 'no'} ({tr[1]})")
            )
            cells.append(f"{fz}opt {'yes' if e.get('opt') else 'no'}, light {e.get('light')}{trs}")
        lines.append(
            f"| {c} | {source['gait_names'][c]} | {gp[4]:g} | {gp[3]:g} | "
            f"{cmd[0]:+.2f} {cmd[1]:+.2f} {cmd[2]:+.2f} | " + " | ".join(cells) + " |"
        )
    text = "\n".join(lines)
    print(text)
    if args.out is not None:
        args.out.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
