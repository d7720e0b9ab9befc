"""Measure the signal of the CAMP style reward: train the conditional discriminator on the dataset against
policy-like negatives, then score held-out expert transitions and the negatives.

Setup (all with :mod:`legged_gait.algo.camp`'s real classes: ``ConditionalDiscriminator``,
``DiscriminatorTrainer`` with its input-gradient penalty, ``style_reward``):

* expert: the dataset's transitions (s_t, s_{t+1} | g^p of its clip); every ``holdout_every``-th clip (in file
  order) is held out of training and only scored;
* negatives ("policy-like", one third each): (a) *noisy* expert transitions, s_t and s_{t+1} each perturbed by
  Gaussian noise of ``noise`` x the per-dimension std of the expert states; (b) *time-shifted*: s_{t+1} replaced
  by s_{t+k}, k in {-2, -1, 0, 2, 3, 4} (wrong dynamics, same poses); (c) *other gait*: an expert transition of
  one gait under the condition g^p of a clip of another gait;
* conditions: every training transition carries its clip's g^p, i.e. the dataset's grid, which is what the
  common group is sampled from with ``GaitCfg.condition_sampling = "grid"`` (docs/training.md "CAMP
  conditions"); the held-out score is weighted as the env samples (gait uniform, then its (phi_stance, f)
  pairs uniform, then clips of the pair uniform).

Reported (printed, and ``docs/motion/camp_signal.png``): mean r^s of the held-out expert transitions under the
training condition distribution and of each negative kind; held-out r^s against the command (v_x, |v_y|,
|omega_z|, trunk height); and the same for a *baseline* discriminator trained on the paper's ten clips only
(``--subset paper``), also scored on expert transitions under conditions drawn uniformly from the common
group's ranges (f in [1, 4] Hz, phi_stance in [0.25, 0.75]; what issue 13 measured as 0.26).

    python -m legged_gait.scripts.camp_signal                  # ~5 min on one CPU core (two discriminators)
    python -m legged_gait.scripts.camp_signal --steps 300 --hidden 128 64 --no-baseline --no-figure
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import torch

from legged_gait.analysis.camp_signal import SignalCfg, plot_signal, run, speed_bins
from legged_gait.motion.dataset import load_camp_dataset
from legged_gait.robots.go1 import CAMP_DATASET, REPO_ROOT
from legged_gait.utils.cli import json_text

DOCS_FIGURE = REPO_ROOT / "docs" / "motion" / "camp_signal.png"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dataset", type=Path, default=CAMP_DATASET)
    parser.add_argument("--steps", type=int, default=SignalCfg.steps)
    parser.add_argument("--batch-size", type=int, default=SignalCfg.batch_size)
    parser.add_argument("--hidden", type=int, nargs="+", default=list(SignalCfg.hidden_dims))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=2, help="torch CPU threads")
    parser.add_argument("--no-baseline", action="store_true", help="skip the paper-only discriminator")
    parser.add_argument("--figure", type=Path, default=DOCS_FIGURE)
    parser.add_argument("--no-figure", action="store_true")
    parser.add_argument("--json", type=Path, default=None, help="also write the numbers here")
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)
    cfg = SignalCfg(steps=args.steps, batch_size=args.batch_size, hidden_dims=tuple(args.hidden), seed=args.seed)
    start = time.perf_counter()

    def log(msg: str) -> None:
        print(f"[{time.perf_counter() - start:6.0f} s] {msg}", file=sys.stderr, flush=True)

    data = load_camp_dataset(args.dataset)
    result, base = run(data, cfg, baseline=not args.no_baseline, log=log)
    print(f"held-out expert r^s under the training condition distribution: {result['held_out_expert']:.3f}")
    print("negatives r^s: " + ", ".join(f"{k} {v:.3f}" for k, v in result["negatives"].items()))
    print(
        f"held-out expert r^s under uniform (f, stance) (not what the env samples): "
        f"{result['held_out_uniform_conditions']:.3f}"
    )
    edges = np.array([-2.5, -1.0, -0.25, 0.25, 0.75, 1.5, 3.0])
    for centre, rs, n in speed_bins(result, edges):
        print(f"  v_x bin ~{centre:+.2f} m/s: held-out expert r^s {rs:.3f} ({n} clips)")
    if base is not None:
        print(
            f"baseline (paper's 10 clips): own clips {base['held_out_expert']:.3f}, under uniform (f, stance) "
            f"{base['uniform_on_full']:.3f}, negatives "
            + ", ".join(f"{k} {v:.3f}" for k, v in base["negatives"].items())
        )
        bp = base["full_clips_at_paper_conditions"]
        if bp["vx"]:
            for v, r, rn in sorted(zip(bp["vx"], bp["r_s"], result.get("paper_conditions_r_s", []))):
                print(f"  table-condition clip at v_x {v:+.2f} m/s: paper-only D r^s {r:.3f}, full D {rn:.3f}")
    if not args.no_figure:
        plot_signal(result, base, args.figure)
        print(f"figure: {args.figure}")
    if args.json is not None:
        args.json.write_text(json_text({"result": result, "baseline": base}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
