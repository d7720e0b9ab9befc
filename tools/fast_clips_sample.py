"""Issue 31: how fast can the robot trot, pace and bound at 4 Hz in the dataset's sense? Optimize straight-ahead
clips faster than the grid's speed search starts (it starts at the kinematic guess, 1.67 m/s at 4 Hz / 0.5, and
only backs off), then track the accepted ones with the production search and report, per speed, whether the
optimization's checks pass, whether the tracked recording passes the tracking checks, its mean speed and whether
it meets the pattern target.

Per (gait, speed): `camp_pipeline.solve_clip` (the pipeline's optimization, sampling, retargeting and
`clip_problems` checks; trunk 0.30 m, seed 0, ``--min-normal-force``), then `track_dataset(select="shortlist",
random_tries=12)` on the accepted clips and `fidelity_score` of the kept recordings.

    PYTHONPATH=$PWD python tools/fast_clips_sample.py --speeds 1.67 2.0 2.5 3.0 3.5
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

from legged_gait.gaits import CAMP_GAITS
from legged_gait.motion.camp_pipeline import PAPER_HEIGHT, ClipSpec, solve_clip
from legged_gait.motion.dataset import stack_clips
from legged_gait.motion.tracking import ClipReference
from legged_gait.motion.tracking_dataset import fidelity_score, track_dataset
from legged_gait.motion.trajopt import TOConfig

GAITS = ("trotting", "pacing", "bounding")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--gaits", nargs="+", default=list(GAITS))
    p.add_argument("--freq", type=float, default=4.0)
    p.add_argument("--stance", type=float, default=0.5)
    p.add_argument("--speeds", type=float, nargs="+", default=[1.67, 2.0, 2.5, 3.0, 3.5])
    p.add_argument("--min-normal-force", type=float, default=10.0)
    p.add_argument("--random-tries", type=int, default=12)
    args = p.parse_args()
    config = replace(TOConfig(), min_normal_force=args.min_normal_force)
    print(
        "| gait | v_x command [m/s] | optimization | solve [s] | max qd / limit | max tau / limit |"
        " tracking | tracked v_x [m/s] | pattern met |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for gait in args.gaits:
        offsets = CAMP_GAITS[gait][:3]
        for v in args.speeds:
            spec = ClipSpec(gait, (*offsets, args.stance, args.freq), vx=v, height=PAPER_HEIGHT)
            t0 = time.perf_counter()
            clip, row = solve_clip(spec, config, seed=0)
            solve_s = time.perf_counter() - t0
            cells = f"| {gait} | {v:.2f} |"
            if clip is None or row["problems"]:
                print(cells + f" rejected: {row['problems'][0][:60]} | {solve_s:.1f} | - | - | - | - | - |", flush=True)
                continue
            cells += f" ok | {solve_s:.1f} | {row['max qd/limit']:.2f} | {row['max tau/limit']:.2f} |"
            data = stack_clips([clip])
            (tracked_row,) = track_dataset(data, select="shortlist", random_tries=args.random_tries)
            if tracked_row.problems:
                print(cells + f" dropped: {tracked_row.problems[0][:60]} | - | - |", flush=True)
                continue
            met, _ = fidelity_score(tracked_row.tracked, ClipReference.from_dataset(data, 0))
            vx = tracked_row.metrics["mean_vx"]
            print(
                cells + f" kept ({tracked_row.tried} settings tried) | {vx:.2f} | {'yes' if met else 'no'} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
