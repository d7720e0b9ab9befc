"""Prototype of issue 31's tracker work on a small sample: track a few source clips of the paper's ten conditions
and measure the recordings' gait fidelity (`legged_gait.motion.dataset_fidelity`) before / after.

Sample: per paper condition (five gaits at 2 / 4 Hz, the gait's CAMP stance) the paper clip (0.5 m/s, trunk
0.30 m) and the fastest straight-ahead clip of the optimization file. "before" is the shipped dataset's recording
of those clips (the first controller setting that passes the tracking checks); "after" tracks them again with
``track_dataset(select=...)`` (``--select fidelity``: every setting of ``TRACKING_VARIANTS`` + ``--random-tries``
random ones, the passing one of least ``fidelity_cost`` kept), ``TrackingCfg`` overrides ``--set key=value`` and
(``--contact-aware``) the variants crossed with the contact-phase-aware settings of :data:`CONTACT_AWARE`;
``--select shortlist``: the production search (``TRACKING_SHORTLIST`` in order, stopping at the first setting that
passes and meets the pattern target). ``--cache``: a folder keeping every tracked (clip, setting), so reruns are
free (not for timings). ``--clips``: other source clips than the sample.

    PYTHONPATH=$PWD python tools/fidelity_sample.py --select fidelity --random-tries 12 --out /tmp/sample.md
    PYTHONPATH=$PWD python tools/fidelity_sample.py --select fidelity --random-tries 12 --contact-aware \\
        --extra-random 20 --cache build/track_cache --out /tmp/sample.md
    PYTHONPATH=$PWD python tools/fidelity_sample.py --select shortlist --random-tries 0 --out /tmp/sample.md
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import fields, replace
from pathlib import Path

import numpy as np

from legged_gait.gaits import GAIT_TABLE
from legged_gait.motion.dataset import CAMP_FREQS, PER_CLIP_KEYS, load_camp_dataset
from legged_gait.motion.dataset_fidelity import clip_fidelity, fidelity_report
from legged_gait.motion.tracking import TrackingCfg
from legged_gait.motion.tracking_dataset import (
    SELECTIONS,
    TRACKING_SHORTLIST,
    TRACKING_VARIANTS,
    random_variant,
    track_dataset,
    tracked_dataset,
)
from legged_gait.robots.go1 import CAMP_DATASET, REPO_ROOT

TRAJOPT = REPO_ROOT / "build" / "camp_trajopt.npz"
#: the contact-phase-aware settings of TrackingCfg crossed with the variants by --contact-aware: light stance feet
#: pressed (``min_stance_force``), swing feet at the reference's height above the ground and landed on time
#: (``swing_world_height``, ``landing_depth`` / ``landing_window``)
CONTACT_AWARE: tuple[dict, ...] = (
    {},
    {"min_stance_force": 15.0},
    {"swing_world_height": True, "landing_depth": 0.02, "landing_window": 0.5},
    {"min_stance_force": 15.0, "swing_world_height": True, "landing_depth": 0.02, "landing_window": 0.5},
)


def sample_clips(source: dict[str, np.ndarray]) -> np.ndarray:
    """Source clip indices: per paper condition, the paper clip and the fastest straight-ahead clip."""
    names = np.array([str(n) for n in source["gait_names"]])
    gp, cmd = np.asarray(source["gait_params"]), np.asarray(source["command"])
    out = []
    for g in GAIT_TABLE:
        for f in CAMP_FREQS:
            m = (names == g.dataset_name) & np.all(np.abs(gp - [*g.offsets, g.camp_stance, f]) < 1e-4, axis=1)
            paper = np.flatnonzero(m & source["paper"])
            straight = np.flatnonzero(m & (np.abs(cmd[:, 1]) < 1e-6) & (np.abs(cmd[:, 2]) < 1e-6) & (cmd[:, 0] > 0))
            out += paper[:1].tolist()
            if straight.size:
                fastest = int(straight[np.argmax(cmd[straight, 0])])
                if fastest not in out:
                    out.append(fastest)
    return np.array(out)


def subset(data: dict[str, np.ndarray], idx: np.ndarray) -> dict[str, np.ndarray]:
    return {k: (np.asarray(v)[idx] if k in PER_CLIP_KEYS else v) for k, v in data.items()}


def parse_set(items: list[str]) -> dict:
    names = {f.name: f.type for f in fields(TrackingCfg)}
    out: dict = {}
    for item in items:
        key, _, value = item.partition("=")
        if key not in names:
            raise SystemExit(f"--set: {key!r} is not a TrackingCfg field")
        out[key] = value.lower() in ("1", "true", "yes") if value.lower() in ("true", "false") else float(value)
    return out


def clip_lines(label: str, data: dict[str, np.ndarray]) -> list[str]:
    fid = clip_fidelity(data)
    lines = []
    for c in range(len(data["gait_names"])):
        lines.append(
            f"| {label} | {int(data['source_clip'][c])} | {data['gait_names'][c]}"
            f" | {float(data['gait_params'][c, 4]):g}"
            f" | {float(data['command'][c, 0]):+.2f} | {'yes' if fid.pattern_ok[c] else 'no'}"
            f" | {' '.join(f'{v:.2f}' for v in fid.touchdowns_per_cycle[c])}"
            f" | {np.nanmax(fid.offset_error[c]) if np.isfinite(fid.offset_error[c]).any() else np.nan:.2f}"
            f" | {np.abs(fid.duty_error[c]).max():.2f} | {fid.roll_rate_std[c]:.2f} | {fid.pitch_rate_std[c]:.2f} |"
        )
    return lines


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--select", default="fidelity", choices=SELECTIONS)
    p.add_argument("--random-tries", type=int, default=12)
    p.add_argument("--set", nargs="*", default=[], help="TrackingCfg overrides key=value of every setting tried")
    p.add_argument("--no-variants", action="store_true", help="only the base setting (plus random tries)")
    p.add_argument(
        "--contact-aware",
        action="store_true",
        help="every variant also with the settings of CONTACT_AWARE, plus --extra-random random settings that draw"
        " them too",
    )
    p.add_argument("--extra-random", type=int, default=0, help="with --contact-aware: random settings incl. them")
    p.add_argument("--out", type=Path, default=None)
    p.add_argument("--cache", type=Path, default=None, help="folder caching tracked clips (reruns are free)")
    p.add_argument("--clips", type=int, nargs="+", default=None, help="source clips instead of the sample")
    args = p.parse_args()
    start = time.perf_counter()
    source = load_camp_dataset(TRAJOPT, check_speed=False)
    shipped = load_camp_dataset(CAMP_DATASET)
    idx = sample_clips(source) if args.clips is None else np.array(args.clips)
    before = subset(shipped, np.flatnonzero(np.isin(shipped["source_clip"], idx)))
    cfg = replace(TrackingCfg(), **parse_set(args.set))
    variants: tuple[dict, ...] = ({},) if args.no_variants else TRACKING_VARIANTS
    if args.select == "shortlist" and not args.no_variants:
        variants = tuple(TRACKING_SHORTLIST.values())
    if args.contact_aware and args.select != "shortlist":
        variants = tuple({**v, **extra} for v in variants for extra in CONTACT_AWARE)
        rng = np.random.default_rng(0)
        variants += tuple(
            {
                **random_variant(rng, cfg),
                "min_stance_force": float(rng.uniform(0.0, 25.0)),
                "swing_world_height": bool(rng.random() < 0.5),
                "landing_depth": float(rng.uniform(0.0, 0.05)),
                "landing_window": float(rng.uniform(0.2, 0.6)),
            }
            for _ in range(args.extra_random)
        )
    t_track = time.perf_counter()
    rows = track_dataset(source, cfg, variants, idx, None, args.random_tries, args.cache, select=args.select)
    t_track = time.perf_counter() - t_track
    after = tracked_dataset(rows, source)
    seconds = time.perf_counter() - start
    if args.no_variants:
        described = "no variants"
    elif args.select == "shortlist":
        described = "TRACKING_SHORTLIST"
    else:
        described = "TRACKING_VARIANTS" + (
            f" x CONTACT_AWARE + {args.extra_random} random with them" if args.contact_aware else ""
        )
    minutes = seconds / 60
    reports = {"before": fidelity_report(before, source), "after": fidelity_report(after, source)}
    lines = [
        f"# Sample of {len(idx)} source clips: {' '.join(map(str, idx))}",
        "",
        f"after: select={args.select}, random tries {args.random_tries}, overrides {parse_set(args.set)},"
        f" {described}"
        f" ({len(variants)} settings + {args.random_tries} random); {minutes:.1f} min",
        "",
        f"settings tried per clip: mean {np.mean([r.tried for r in rows]):.1f}, median"
        f" {np.median([r.tried for r in rows]):g}, max {max(r.tried for r in rows)}; {t_track / len(idx):.2f} s per"
        f" clip tracking ({t_track / max(sum(r.tried for r in rows), 1):.2f} s per setting tried),"
        f" {seconds / len(idx):.2f} s per clip with loading",
        "",
        "| target | before (shipped) | after | goal |",
        "|---|---|---|---|",
    ]
    for b, a in zip(reports["before"]["targets"], reports["after"]["targets"]):
        lines.append(f"| {b['target']} | {b['figure']} | {a['figure']} | {b['goal']} |")
    lines += [
        "",
        "| set | source clip | gait | f | v_x | pattern | touch-downs / cycle | max offset err | max duty err"
        " | roll std | pitch std |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
        *clip_lines("before", before),
        *clip_lines("after", after),
        "",
        "after, setting kept per clip: "
        + ", ".join(f"{r.clip}: #{r.variant}" + (" (dropped)" if r.problems else "") for r in rows),
        "",
        "settings tried per clip: " + ", ".join(f"{r.clip}: {r.tried}" for r in rows),
    ]
    text = "\n".join(lines) + "\n"
    sys.stdout.write(text)
    if args.out is not None:
        args.out.write_text(text)


if __name__ == "__main__":
    main()
