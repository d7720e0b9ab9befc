r"""Make the CAMP dataset reachable: track every trajectory-optimization clip with the simulated Go1 and keep what
the robot really does (``legged_gait.motion.tracking``).

Input: the trajectory-optimization file (``--source``, written by ``legged_gait.scripts.generate_camp_dataset``,
default ``build/camp_trajopt.npz``). Per clip the tracker drives the MuJoCo Go1 through PD targets at 50 Hz inside
the policy's action band, records 2 s after a lead-in and checks the recording against the clip
(``tracking_problems``); a rejected clip is tried again with each controller variant of ``TRACKING_VARIANTS`` and
dropped if none passes. ``--select shortlist`` (the production search of issue 31) tries the settings of
``TRACKING_SHORTLIST`` (then the ``--random-tries`` seeded random settings) in order instead and stops at the first
that passes and shows the clip's gait pattern (one touch-down per cycle per foot, phase offsets and duties within
0.1), else keeps the passing one of least ``fidelity_cost``; ``--workers`` splits the clips over processes.
``--phase-tries 18`` (dataset 6) adds 18 random settings that draw the contact-phase-aware settings too.
``--compose pattern-first`` (dataset 4 on) then keeps the clips that show their gait pattern, adds the left-right mirror
images of the turning and sideways pronk and bound ones, and keeps a clip that misses the pattern only where its
condition or its gait's command and height range would otherwise be lost (``compose_rows``).
Output: the dataset of the kept clips (``--out``, default the shipped ``resources/robots/go1/camp_dataset.npz``:
simulated CAMP states, trunk pose and foot forces, the source clip's condition, command and height), its summary
(``--docs``/summary.md, with the dropped clips and why) and ``grid_coverage.png`` (kept clips per condition).
Exit code 1 if a paper clip is dropped.

    python -m legged_gait.scripts.generate_camp_dataset                 # the source (103 min), build/camp_trajopt.npz
    python -m legged_gait.scripts.track_camp_dataset --select shortlist --compose pattern-first --phase-tries 18 \
        --workers 2                                                     # the shipped dataset 6
    python -m legged_gait.scripts.track_camp_dataset --clips 0 1 2 --out /tmp/three.npz --docs /tmp/three
    python -m legged_gait.scripts.track_camp_dataset --select shortlist --workers 2 --out build/camp_dataset3.npz \
        --docs build/camp_dataset3 --rows build/camp_dataset3/rows.json
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import sys
import time
import zipfile
from pathlib import Path

import numpy as np

from legged_gait.motion.camp_pipeline import TRAJOPT_DATASET
from legged_gait.motion.camp_report import display_path
from legged_gait.motion.dataset import load_camp_dataset, save_camp_dataset
from legged_gait.motion.tracking import TrackingCfg
from legged_gait.motion.tracking_dataset import (
    COMPOSITIONS,
    MIN_PER_CONDITION,
    RANDOM_TRIES,
    SELECTIONS,
    TRACKING_SHORTLIST,
    TRACKING_VARIANTS,
    TrackingRow,
    compose_rows,
    track_dataset,
    tracked_dataset,
)
from legged_gait.motion.tracking_report import (
    infeasible_conditions,
    plot_tracking_coverage,
    tracking_conditions,
    tracking_rows,
    tracking_summary,
)
from legged_gait.robots.go1 import CAMP_DATASET, REPO_ROOT
from legged_gait.utils.cli import json_text

DOCS_MOTION = REPO_ROOT / "docs" / "motion"


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--source", type=Path, default=TRAJOPT_DATASET, help="trajectory-optimization clips (.npz)")
    parser.add_argument("--out", type=Path, default=CAMP_DATASET, help="output dataset (.npz)")
    parser.add_argument("--docs", type=Path, default=DOCS_MOTION, help="folder for summary.md and grid_coverage.png")
    parser.add_argument("--clips", type=int, nargs="+", default=None, help="source clip indices (default: all)")
    parser.add_argument("--no-variants", action="store_true", help="one controller setting only (TrackingCfg)")
    parser.add_argument("--rows", type=Path, default=None, help="also write the per-clip outcomes here (.json)")
    parser.add_argument(
        "--random-tries", type=int, default=RANDOM_TRIES, help="seeded random settings tried after the variants"
    )
    parser.add_argument(
        "--phase-tries",
        type=int,
        default=0,
        help="then this many seeded random settings with the contact-phase-aware ones too (minimum stance force,"
        " landing, world-height swing: random_variant kind 'contact-phase')",
    )
    parser.add_argument(
        "--select",
        choices=SELECTIONS,
        default="first",
        help="which setting a clip keeps: 'first' the first that passes the tracking checks (TRACKING_VARIANTS, the"
        " shipped dataset's rule), 'fidelity' of all that pass the one that best shows its gait, 'shortlist' the"
        " production search: TRACKING_SHORTLIST in order, stopping at the first that passes and meets the pattern"
        " target, else the passing one that best shows its gait",
    )
    parser.add_argument(
        "--require-pattern",
        action="store_true",
        help="with --select fidelity / shortlist: drop a clip that no passing setting makes show its gait pattern"
        " (every kept clip then meets the pattern target; the summary lists what is dropped and why)",
    )
    parser.add_argument(
        "--compose",
        choices=COMPOSITIONS,
        default="all",
        help="which kept clips make the dataset: 'all' every clip that passes the tracking checks; 'pattern-first'"
        " those that show their gait pattern, plus left-right mirror images of the turning / sideways pronk and"
        " bound ones, and clips that miss the pattern only where a condition would hold fewer than"
        f" {MIN_PER_CONDITION} clips or a gait would lose its most extreme command or trunk height (compose_rows)",
    )
    parser.add_argument("--cache", type=Path, default=None, help="folder caching tracked clips (resumable runs)")
    parser.add_argument(
        "--workers", type=int, default=1, help="processes tracking the clips (every WORKERS-th clip each); same output"
    )
    args = parser.parse_args(argv)
    if args.random_tries < 0 or args.phase_tries < 0:
        parser.error(f"--random-tries and --phase-tries must be >= 0, got {args.random_tries}, {args.phase_tries}")
    if args.workers < 1:
        parser.error(f"--workers must be >= 1, got {args.workers}")
    if args.require_pattern and args.select == "first":
        parser.error("--require-pattern needs --select fidelity or shortlist ('first' does not score the gait)")
    if args.require_pattern and args.compose != "all":
        parser.error(f"--require-pattern drops every clip that misses the pattern: --compose {args.compose} has none")
    return args


def _worker_log(msg: str) -> None:
    print(f"[worker {os.getpid()}] {msg}", file=sys.stderr, flush=True)


def _track_chunk(job: tuple) -> list[TrackingRow]:
    """``track_dataset`` of one worker's clips: ``job`` = (source, clips, variants, random_tries, cache, select,
    require_pattern, phase_tries)."""
    source, clips, variants, random_tries, cache, select, require, phase = job
    return track_dataset(
        source, TrackingCfg(), variants, clips, _worker_log, random_tries, cache, select, require, phase
    )


def track_in_processes(
    source: dict[str, np.ndarray],
    clips: np.ndarray,
    variants: tuple[dict, ...],
    random_tries: int,
    cache: Path | None,
    select: str,
    workers: int,
    pool_map=None,
    require_pattern: bool = False,
    phase_tries: int = 0,
) -> list[TrackingRow]:
    """``track_dataset`` of ``clips`` split over ``workers`` processes (worker i tracks clips[i::workers], so gaits
    and frequencies spread evenly); the rows come back in the order of ``clips``, as one process gives them (each
    clip's search is independent and seeded by the clip). ``pool_map``: a ``map`` to use instead of a process
    pool's (tests)."""
    jobs = [
        (source, clips[i::workers], variants, random_tries, cache, select, require_pattern, phase_tries)
        for i in range(workers)
    ]
    jobs = [j for j in jobs if len(j[1])]
    if pool_map is None:
        with multiprocessing.Pool(len(jobs)) as pool:
            parts = pool.map(_track_chunk, jobs)
    else:
        parts = list(pool_map(_track_chunk, jobs))
    rows: list[TrackingRow | None] = [None] * len(clips)
    for i, part in enumerate(parts):
        rows[i :: len(jobs)] = part
    assert all(r is not None for r in rows)
    return [r for r in rows if r is not None]


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    start = time.perf_counter()

    def log(msg: str) -> None:
        print(f"[{time.perf_counter() - start:7.1f} s] {msg}", file=sys.stderr, flush=True)

    source = load_camp_dataset(args.source, check_speed=False)
    settings = TRACKING_SHORTLIST if args.select == "shortlist" else dict(enumerate(TRACKING_VARIANTS))
    variants = ({},) if args.no_variants else tuple(settings.values())
    clips = np.arange(len(source["gait_names"])) if args.clips is None else np.array(args.clips)
    if args.workers > 1:
        log(f"tracking {len(clips)} clips in {args.workers} processes")
        rows = track_in_processes(
            source,
            clips,
            variants,
            args.random_tries,
            args.cache,
            args.select,
            args.workers,
            require_pattern=args.require_pattern,
            phase_tries=args.phase_tries,
        )
    else:
        rows = track_dataset(
            source,
            TrackingCfg(),
            variants,
            clips,
            log,
            args.random_tries,
            args.cache,
            args.select,
            require_pattern=args.require_pattern,
            phase_tries=args.phase_tries,
        )
    if not any(not r.problems for r in rows):
        print("no clip was kept", file=sys.stderr)
        return 1
    if args.compose == "pattern-first":
        rows, mirrors = compose_rows(rows)
        rows = rows + mirrors
        log(
            f"composition pattern-first: {sum(not r.problems for r in rows)} clips, {len(mirrors)} of them mirror"
            " images"
        )
    data = tracked_dataset(rows, source)
    save_camp_dataset(args.out, data, compression=zipfile.ZIP_LZMA)
    argv_shown = list(argv if argv is not None else sys.argv[1:])
    if "--cache" in argv_shown:  # where the cache lives does not change the output
        i = argv_shown.index("--cache")
        del argv_shown[i : i + 2]
    command = " ".join(["python -m legged_gait.scripts.track_camp_dataset", *argv_shown]).strip()
    minutes = (time.perf_counter() - start) / 60
    args.docs.mkdir(parents=True, exist_ok=True)
    summary = tracking_summary(
        rows,
        source,
        data,
        (args.source, args.out),
        args.random_tries,
        command,
        minutes,
        args.select,
        len(variants),
        args.phase_tries,
        cached=args.cache is not None,
    )
    (args.docs / "summary.md").write_text(summary)
    plot_tracking_coverage(tracking_conditions(rows), args.docs / "grid_coverage.png")
    if args.rows is not None:
        args.rows.parent.mkdir(parents=True, exist_ok=True)
        args.rows.write_text(json_text(tracking_rows(rows), indent=1))
    kept = sum(not r.problems for r in rows if not r.mirrored)
    log(
        f"wrote {display_path(args.out)}: {kept}/{sum(not r.mirrored for r in rows)} clips kept; infeasible"
        " conditions: "
        f"{infeasible_conditions(rows)}"
    )
    lost = [r for r in rows if r.paper and r.problems]
    if lost:
        print(
            "paper clips dropped: " + ", ".join(f"{r.clip} {r.name} {r.gait_params[4]:g} Hz" for r in lost),
            file=sys.stderr,
        )
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
