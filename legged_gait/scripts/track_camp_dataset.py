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
``--offset-rounds R`` then gives the clips of each condition that holds fewer than ``--offset-target`` recordings
showing the gait pattern the per-clip offset search (``offset_search``: periodic PD-target offsets found by the
cross-entropy method), condition by condition over ``--workers``, at most ``--offset-clips`` clips each
(``--offset-only GAIT:PHI:F ...`` limits it to those conditions).
``--compose pattern-first`` (dataset 4 on) then keeps the clips that show their gait pattern, adds the left-right mirror
images of the turning and sideways pronk and bound ones, and keeps a clip that misses the pattern only where its
condition or its gait's command and height range would otherwise be lost (``compose_rows``).
Output: the dataset of the kept clips (``--out``, default the shipped ``resources/robots/go1/camp_dataset.npz``:
simulated CAMP states, trunk pose and foot forces, the source clip's condition, command and height), its summary
(``--docs``/summary.md, with the dropped clips and why) and ``grid_coverage.png`` (kept clips per condition).
Exit code 1 if a paper clip is dropped.

    python -m legged_gait.scripts.generate_camp_dataset --workers 2     # the source (27 min), build/camp_trajopt.npz
    python -m legged_gait.scripts.track_camp_dataset --select shortlist --compose pattern-first --phase-tries 18 \
        --workers 2                                                     # dataset 6 (42 min)
    # the shipped dataset 7 (71-74 min): the same, then --offset-rounds 20 --offset-clips 3 --offset-paper-clips 3
    # --offset-only with its 18 conditions (the whole command: the first lines of docs/motion/summary.md)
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

from legged_gait.gaits import CAMP_GAITS
from legged_gait.motion.camp_pipeline import TRAJOPT_DATASET
from legged_gait.motion.camp_report import display_path
from legged_gait.motion.dataset import load_camp_dataset, save_camp_dataset
from legged_gait.motion.tracking import ClipReference, TrackingCfg
from legged_gait.motion.tracking_dataset import (
    COMPOSITIONS,
    MIN_PER_CONDITION,
    OFFSET_POPULATION,
    RANDOM_TRIES,
    SELECTIONS,
    TRACKING_SHORTLIST,
    TRACKING_VARIANTS,
    TrackingRow,
    compose_rows,
    fidelity_score,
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
    parser.add_argument(
        "--offset-rounds",
        type=int,
        default=0,
        help="then the per-clip offset search (offset_search: periodic PD-target offsets, cross-entropy method) for up"
        " to this many rounds on the clips of each condition that holds fewer than --offset-target recordings"
        " showing the gait pattern, condition by condition until it holds that many (0: off)",
    )
    parser.add_argument(
        "--offset-target",
        type=int,
        default=MIN_PER_CONDITION,
        help="pattern recordings a condition should hold (the offset search's stop per condition)",
    )
    parser.add_argument(
        "--offset-clips",
        type=int,
        default=6,
        help="at most this many clips searched per condition (its paper clip first, then the ones that pass the"
        " checks, then the others, each group in the source's order)",
    )
    parser.add_argument(
        "--offset-paper-clips",
        type=int,
        default=10,
        help="--offset-clips for a condition of the paper's table (the agile test's and the style prior's)",
    )
    parser.add_argument(
        "--offset-only",
        type=str,
        nargs="+",
        default=None,
        metavar="GAIT:PHI:F",
        help="the offset search only for these conditions (e.g. pronking:0.5:2); default every condition short of"
        " --offset-target",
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
    if min(args.offset_rounds, args.offset_clips, args.offset_paper_clips) < 0 or args.offset_target < 1:
        parser.error(
            "--offset-rounds, --offset-clips and --offset-paper-clips must be >= 0 and --offset-target >= 1, got"
            f" {args.offset_rounds}, {args.offset_clips}, {args.offset_paper_clips}, {args.offset_target}"
        )
    if args.offset_rounds and args.select == "first":
        parser.error("--offset-rounds needs --select fidelity or shortlist ('first' does not score the gait)")
    if args.offset_only is not None:
        args.offset_only = [parse_condition(text, parser.error) for text in args.offset_only]
    if args.require_pattern and args.compose != "all":
        parser.error(f"--require-pattern drops every clip that misses the pattern: --compose {args.compose} has none")
    return args


def parse_condition(text: str, error=None) -> tuple[str, float, float]:
    """``"GAIT:PHI:F"`` (a dataset gait name, e.g. ``pronking:0.5:2``) -> (gait, phi_stance, f); a malformed one
    goes to ``error`` (a parser's ``error``), else raises ValueError."""
    parts = text.split(":")
    try:
        if len(parts) != 3 or parts[0] not in CAMP_GAITS:
            raise ValueError
        return parts[0], round(float(parts[1]), 4), round(float(parts[2]), 4)
    except ValueError:
        msg = f"--offset-only: {text!r} is not GAIT:PHI:F with GAIT one of {', '.join(CAMP_GAITS)}"
        if error is not None:
            error(msg)
        raise ValueError(msg) from None


def _condition(r: TrackingRow) -> tuple[str, float, float]:
    return r.name, round(float(r.gait_params[3]), 4), round(float(r.gait_params[4]), 4)


def _shows_pattern(row: TrackingRow, source: dict[str, np.ndarray]) -> bool:
    return not row.problems and row.tracked is not None and fidelity_score(row.tracked, _reference(source, row))[0]


def _reference(source: dict[str, np.ndarray], row: TrackingRow) -> ClipReference:
    return ClipReference.from_dataset(source, row.clip)


def offset_jobs(
    rows: list[TrackingRow],
    source: dict[str, np.ndarray],
    target: int,
    max_clips: int,
    only: list[tuple[str, float, float]] | None = None,
    paper_clips: int | None = None,
) -> list[tuple[int, list[tuple[int, int]]]]:
    """The offset search's work: per condition that holds fewer than ``target`` recordings showing the gait pattern
    (of those in ``only``, if given), (the pattern recordings it holds, [(index into ``rows``, source clip)] of at
    most ``max_clips`` of its clips without one (``paper_clips`` in a condition with a paper clip, if given), in the
    order they are searched: the paper clip, then those that pass the tracking checks, then the others, each in the
    source's order)."""
    jobs: dict[tuple, list] = {}
    for i, r in enumerate(rows):
        key = _condition(r)
        if only is None or key in only:
            entry = jobs.setdefault(key, [0, []])  # [pattern recordings, rows to search]
            if _shows_pattern(r, source):
                entry[0] += 1
            else:
                entry[1].append(i)
    paper = {_condition(r) for r in rows if r.paper}
    out = []
    for key, (have, todo) in jobs.items():
        if have < target and todo:
            todo.sort(key=lambda i: (not rows[i].paper, bool(rows[i].problems), rows[i].clip))
            n = paper_clips if paper_clips is not None and key in paper else max_clips
            out.append((have, [(i, rows[i].clip) for i in todo[:n]]))
    return out


def _offset_chunk(job: tuple) -> list[tuple[int, TrackingRow]]:
    """One condition's offset search (an ``offset_jobs`` item): its clips in turn until the condition holds
    ``target`` pattern recordings; (index into the rows, the clip's new row) of each clip searched."""
    source, (have, todo), variants, random_tries, cache, select, phase_tries, rounds, target = job
    out = []
    for i, clip in todo:
        if have >= target:
            break
        (row,) = track_dataset(
            source,
            TrackingCfg(),
            variants,
            np.array([clip]),
            _worker_log,
            random_tries,
            cache,
            select,
            phase_tries=phase_tries,
            offset_rounds=rounds,
        )
        out.append((i, row))
        have += _shows_pattern(row, source)
    return out


def offset_pass(
    source: dict[str, np.ndarray],
    rows: list[TrackingRow],
    args: argparse.Namespace,
    variants: tuple[dict, ...],
    pool_map=None,
) -> tuple[list[TrackingRow], dict[str, int]]:
    """The rows after the offset search of ``--offset-rounds`` (``offset_jobs``, the conditions spread over
    ``--workers`` processes; ``pool_map``: a ``map`` to use instead, tests) and its counts: conditions and clips
    searched, clips the search made pass the tracking checks, and show the gait pattern."""
    jobs = offset_jobs(rows, source, args.offset_target, args.offset_clips, args.offset_only, args.offset_paper_clips)
    print(
        f"offset search: {len(jobs)} conditions short of {args.offset_target} pattern recordings: "
        + ", ".join(f"{_condition(rows[todo[0][0]])} ({have}, {len(todo)} to search)" for have, todo in jobs),
        file=sys.stderr,
        flush=True,
    )
    work = [
        (
            source,
            job,
            variants,
            args.random_tries,
            args.cache,
            args.select,
            args.phase_tries,
            args.offset_rounds,
            args.offset_target,
        )
        for job in jobs
    ]
    if pool_map is None and args.workers > 1 and len(work) > 1:
        with multiprocessing.Pool(min(args.workers, len(work))) as pool:
            parts = pool.map(_offset_chunk, work, chunksize=1)
    else:
        parts = list((pool_map or map)(_offset_chunk, work))
    rows = list(rows)
    counts = {"conditions": len(jobs), "searched": 0, "passed": 0, "pattern": 0}
    for part in parts:
        for i, row in part:
            counts["searched"] += 1
            if "target_offsets" in row.setting and not row.problems:
                counts["passed"] += bool(rows[i].problems)
                counts["pattern"] += _shows_pattern(row, source)
            rows[i] = row
    return rows, counts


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
    offset = None
    if args.offset_rounds:
        rows, counts = offset_pass(source, rows, args, variants)
        offset = {
            "rounds": args.offset_rounds,
            "population": OFFSET_POPULATION,
            "target": args.offset_target,
            "clips": args.offset_clips,
            "paper_clips": args.offset_paper_clips,
            **counts,
        }
        log(
            f"offset search: {counts['searched']} clips of {counts['conditions']} conditions searched,"
            f" {counts['passed']} came to pass the tracking checks, {counts['pattern']} show the gait pattern"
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
        offset=offset,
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
