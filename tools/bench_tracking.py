"""Benchmark (issue 31): the tracking controller's cost per recording, the unit of the dataset's generation time.

Tracks the first ``--clips`` clips of a CAMP dataset file (default: the shipped one, whose recordings serve as
references) with each of the first ``--settings`` settings of ``TRACKING_SHORTLIST`` (the production search's
order), ``--repeat`` times, and prints the process CPU time and the wall time per recording; with
``--offset-rounds R`` it runs the offset search (``tracking_dataset.offset_search``, R rounds from ``TrackingCfg()``)
on each clip instead, the unit of the offset pass. A benchmark prints figures; it asserts nothing. To compare two
versions of the code, run one from each checkout at the same time, one per core, on an otherwise idle machine (a
shared VM's figures drift by tens of per cent between sittings: dataset 7 took 71.1 min from the optimization clips
with the code before the speed-up in one sitting, 74.3 min with the code after it, 1.4-1.7 x faster side by side, in
another; docs/motion/fidelity.md):

    git worktree add /tmp/old <commit>
    python tools/bench_tracking.py & \
    (cd /tmp/old && PYTHONPATH=$PWD python /path/to/tools/bench_tracking.py --dataset /path/to/camp_dataset.npz) & wait
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

import legged_gait
from legged_gait.motion.dataset import load_camp_dataset
from legged_gait.motion.tracking import ClipReference, Go1Sim, TrackingCfg, track_clip
from legged_gait.motion.tracking_dataset import TRACKING_SHORTLIST, offset_search

DEFAULT_DATASET = Path(__file__).resolve().parents[1] / "resources/robots/go1/camp_dataset.npz"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--dataset", type=Path, default=DEFAULT_DATASET)
    p.add_argument("--clips", type=int, default=24, help="the file's first N clips (its clip order mixes gaits)")
    p.add_argument("--settings", type=int, default=3, help="the first N settings of TRACKING_SHORTLIST per clip")
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--offset-rounds", type=int, default=0, help="R > 0: time the offset search of R rounds per clip")
    args = p.parse_args(argv)
    if min(args.clips, args.settings, args.repeat) < 1 or args.offset_rounds < 0:
        p.error(
            f"--clips, --settings and --repeat must be >= 1 and --offset-rounds >= 0, got {args.clips},"
            f" {args.settings}, {args.repeat}, {args.offset_rounds}"
        )
    data = load_camp_dataset(args.dataset)
    clips = np.arange(min(args.clips, len(data["gait_names"])))
    settings = [replace(TrackingCfg(), **s) for s in list(TRACKING_SHORTLIST.values())[: args.settings]]
    sim = Go1Sim(TrackingCfg().floor_friction)
    print(f"code: {Path(legged_gait.__file__).parent}; {len(clips)} clips x {args.repeat}")
    for r in range(args.repeat):
        cpu, wall, n = time.process_time(), time.perf_counter(), 0
        for c in clips:
            ref = ClipReference.from_dataset(data, int(c))  # new each repeat: as the search, one per clip
            if args.offset_rounds:
                n += offset_search(sim, ref, TrackingCfg(), args.offset_rounds).tried
                continue
            for setting in settings:
                track_clip(sim, ref, setting)
                n += 1
        cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
        print(f"repeat {r + 1}: {n} recordings, {1e3 * cpu / n:.1f} ms CPU, {1e3 * wall / n:.1f} ms wall per recording")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
