"""Generate the CAMP motion dataset by trajectory optimization: the command line of `legged_gait.motion.camp_pipeline`
(what it makes, the subsets and examples: its docstring, shown by ``--help``)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from legged_gait.motion.camp_pipeline import SUBSETS, GenerateOptions, generate, parse_gait
from legged_gait.motion.camp_pipeline import __doc__ as PIPELINE_DOC

DEFAULTS = GenerateOptions()


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """Command-line options (see `legged_gait.motion.camp_pipeline`)."""
    parser = argparse.ArgumentParser(description=PIPELINE_DOC, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--subset", choices=SUBSETS, default=DEFAULTS.subset, help="which clips (default: full)")
    parser.add_argument(
        "--gaits",
        nargs="+",
        type=parse_gait,
        default=None,
        help="table names or NAME:phi_2,phi_3,phi_4,phi_stance (default: the paper's five gaits)",
    )
    parser.add_argument("--freqs", nargs="+", type=float, default=None, help="step frequencies, Hz (filter)")
    parser.add_argument("--stances", nargs="+", type=float, default=None, help="grid stance ratios (filter)")
    parser.add_argument("--speed", type=float, default=DEFAULTS.speed, help="forward speed of the paper clips, m/s")
    parser.add_argument("--swing-height", type=float, default=DEFAULTS.swing_height, help="swing apex, m")
    parser.add_argument(
        "--min-normal-force",
        type=float,
        default=DEFAULTS.min_normal_force,
        help="N, least normal force of a foot during its scheduled stance (0: no bound)",
    )
    parser.add_argument("--seed", type=int, default=DEFAULTS.seed, help="seed of the initial-guess perturbation")
    parser.add_argument("--max-iter", type=int, default=DEFAULTS.max_iter, help="IPOPT iterations per solve")
    parser.add_argument("--cache", type=Path, default=None, help="folder caching solved clips (resumable runs)")
    parser.add_argument(
        "--workers",
        type=int,
        default=DEFAULTS.workers,
        help="processes solving the grid conditions (one condition each at a time); the same output",
    )
    parser.add_argument("--out", type=Path, default=DEFAULTS.out, help="output .npz")
    parser.add_argument(
        "--plots", type=Path, default=DEFAULTS.plots, help="folder for gait diagrams and trajopt_summary.md"
    )
    args = parser.parse_args(argv)
    if args.workers < 1:
        parser.error(f"--workers must be >= 1, got {args.workers}")
    return args


def main(argv: list[str] | None = None) -> int:
    """Generate, check and write the dataset, the summary and the gait diagrams; returns the exit code (1 if a
    paper clip is rejected or no clip passed)."""
    args = parse_args(argv)
    argv_shown = list(argv or sys.argv[1:])
    if "--cache" in argv_shown:  # where the cache lives does not change the output
        i = argv_shown.index("--cache")
        del argv_shown[i : i + 2]
    command = " ".join(["python -m legged_gait.scripts.generate_camp_dataset", *argv_shown]).strip()
    return generate(GenerateOptions(**vars(args)), command)


if __name__ == "__main__":
    raise SystemExit(main())
