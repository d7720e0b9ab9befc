"""How ``tracking_dataset.TRACKING_SHORTLIST`` was chosen (issue 31): the part-B settings of
``tools/fidelity_sample.py`` (``--contact-aware --extra-random 20 --random-tries 12``) on its sample, every
(clip, setting) scored with ``fidelity_score`` (passes ``tracking_problems``? meets the pattern target? cost), and
an ordered shortlist built from them.

Candidates: the 48 fixed settings of part B (``TRACKING_VARIANTS`` x ``CONTACT_AWARE``, then the 20 random ones that
draw the contact-phase-aware fields) and the per-clip ``random_variant`` settings that part B kept for a clip, as
fixed dicts tried on every clip. Order: greedily, the setting that meets the pattern target on most sample clips
not yet met (ties: on most clips, then passing on most); then the other part-B winners by the clips they meet.
With ``--cache build/track_cache`` (the cache of the part-B rerun) only the new pairs are tracked.

    PYTHONPATH=$PWD python tools/shortlist_from_sample.py --cache build/track_cache --out build/runs/shortlist.json
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from legged_gait.motion.dataset import load_camp_dataset
from legged_gait.motion.tracking import ClipReference, Go1Sim, TrackingCfg
from legged_gait.motion.tracking_dataset import (
    TRACKING_VARIANTS,
    _clip_seed,
    _tracked,
    fidelity_score,
    random_variant,
    tracking_metrics,
    tracking_problems,
)
from tools.fidelity_sample import CONTACT_AWARE, TRAJOPT, sample_clips


def part_b_settings(cfg: TrackingCfg, extra_random: int = 20) -> list[dict]:
    """The 48 fixed settings of part B, in its order (#0-47)."""
    out = [{**v, **extra} for v in TRACKING_VARIANTS for extra in CONTACT_AWARE]
    rng = np.random.default_rng(0)
    out += [
        {
            **random_variant(rng, cfg),
            "min_stance_force": float(rng.uniform(0.0, 25.0)),
            "swing_world_height": bool(rng.random() < 0.5),
            "landing_depth": float(rng.uniform(0.0, 0.05)),
            "landing_window": float(rng.uniform(0.2, 0.6)),
        }
        for _ in range(extra_random)
    ]
    return out


def score(sim, ref, cfg, overrides, cache) -> tuple[bool, bool, float]:
    setting = replace(cfg, **overrides)
    tracked = _tracked(sim, ref, setting, cache)
    passes = not tracking_problems(tracking_metrics(tracked, ref), ref, setting)
    met, cost = fidelity_score(tracked, ref) if passes else (False, float("inf"))
    return passes, met, cost


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--cache", type=Path, default=None)
    p.add_argument("--random-tries", type=int, default=12)
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args()
    cfg = TrackingCfg()
    source = load_camp_dataset(TRAJOPT, check_speed=False)
    idx = [int(c) for c in sample_clips(source)]
    sim = Go1Sim(cfg.floor_friction)
    fixed = part_b_settings(cfg)
    refs = {c: ClipReference.from_dataset(source, c) for c in idx}
    # part B's choice per clip (select="fidelity" over fixed + the clip's own random_variant settings)
    per_clip_random: dict[int, list[dict]] = {}
    winners: dict[int, tuple[str, dict]] = {}
    table: dict[tuple[str, int], tuple[bool, bool, float]] = {}
    names = {f"B#{k}": s for k, s in enumerate(fixed)}
    for c in idx:
        rng = np.random.default_rng(_clip_seed(refs[c]))
        per_clip_random[c] = [random_variant(rng, cfg) for _ in range(args.random_tries)]
        best = (float("inf"), None)
        for k, s in enumerate(fixed + per_clip_random[c]):
            name = f"B#{k}" if k < len(fixed) else f"B#{k}@{c}"
            table[name, c] = r = score(sim, refs[c], cfg, s, args.cache)
            if r[2] < best[0]:
                best = (r[2], (name, s))
        if best[1] is not None:
            winners[c] = best[1]
    for name, s in winners.values():
        if "@" in name:
            names[name] = s
            for c in idx:
                if (name, c) not in table:
                    table[name, c] = score(sim, refs[c], cfg, s, args.cache)
    met = {n: {c for c in idx if table[n, c][1]} for n in names}
    passing = {n: {c for c in idx if table[n, c][0]} for n in names}
    order: list[str] = []
    covered: set[int] = set()
    while True:
        gain = {n: len(met[n] - covered) for n in names if n not in order}
        if not gain or max(gain.values()) == 0:
            break
        n = max(gain, key=lambda n: (gain[n], len(met[n]), len(passing[n])))
        order.append(n)
        covered |= met[n]
    rest = sorted({w[0] for w in winners.values()} - set(order), key=lambda n: (-len(met[n]), -len(passing[n])))
    order += rest
    report = {
        "sample": idx,
        "part_b_kept": {c: w[0] for c, w in winners.items()},
        "coverable": sorted({c for n in names for c in met[n]}),
        "passable": sorted({c for n in names for c in passing[n]}),
        "shortlist": [
            {"name": n, "setting": names[n], "meets": sorted(met[n]), "passes": sorted(passing[n])} for n in order
        ],
        "shortlist_meets": sorted({c for n in order for c in met[n]}),
        "shortlist_passes": sorted({c for n in order for c in passing[n]}),
        "met_count": {n: len(met[n]) for n in sorted(names, key=lambda n: -len(met[n]))},
    }
    text = json.dumps(report, indent=1)
    print(text)
    if args.out is not None:
        args.out.write_text(text)


if __name__ == "__main__":
    main()
