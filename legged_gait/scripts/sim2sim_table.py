"""Markdown table of sim2sim results against issue 32's targets (``legged_gait.analysis.tables.sim2sim_gait_table``).

python -m legged_gait.scripts.sim2sim_table docs/results/cpu_gaits/sim2sim_*.json > docs/results/cpu_gaits/sim2sim.md
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from legged_gait.utils.cli import CLIError, fail


def main(argv: list[str] | None = None) -> str:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("results", nargs="+", help="sim2sim.py --out JSON files")
    args = p.parse_args(argv)
    from legged_gait.analysis.tables import sim2sim_gait_table

    rows = []
    try:
        for f in args.results:
            try:
                rows.append(json.loads(Path(f).read_text()))
            except (OSError, json.JSONDecodeError) as e:
                raise CLIError(f"{f}: not a sim2sim JSON file ({type(e).__name__})") from e
    except CLIError as e:
        fail("sim2sim_table", e)
    text = sim2sim_gait_table(rows)
    sys.stdout.write(text)
    return text


if __name__ == "__main__":
    main()
