"""Per-iteration figures of a ``train.py`` log (rsl-rl's console block) as one JSON line:
``python tools/gpu/iteration_times.py train.log NUM_ENVS [NAME] [SKIP]``.

Medians over the iterations after the first ``SKIP`` (default 2: kernel warm-up, graph capture) of steps/s,
collection and learning seconds (``--log_format full``), or of seconds per iteration (the compact log); the
env-step graph line of the log ("captured" / "capture ... failed")."""

from __future__ import annotations

import json
import re
import statistics
import sys


def parse(text: str) -> dict[str, list[float]]:
    text = re.sub(r"\x1b\[[0-9;]*m", "", text)
    keys = {"Steps per second:": "steps_per_s", "Collection time:": "collection_s", "Learning time:": "learning_s"}
    out: dict[str, list[float]] = {v: [] for v in keys.values()}
    out["s_per_it"] = []  # the compact one-line-per-iteration log (train.py's default since issue 34)
    for line in text.splitlines():
        compact = re.search(r"\|\s*([0-9.]+) s/it\b", line)
        if compact:
            out["s_per_it"].append(float(compact.group(1)))
        for label, key in keys.items():
            if label in line:
                m = re.search(r"([0-9.]+)s?\s*$", line.strip())
                if m:
                    out[key].append(float(m.group(1)))
    return out


def main() -> None:
    path, num_envs = sys.argv[1], int(sys.argv[2])
    name = sys.argv[3] if len(sys.argv) > 3 else str(num_envs)
    skip = int(sys.argv[4]) if len(sys.argv) > 4 else 2
    text = open(path, errors="replace").read()
    series = parse(text)
    iterations = max(len(series["steps_per_s"]), len(series["s_per_it"]))
    row: dict = {"figure": f"train_{name}", "num_envs": num_envs, "iterations": iterations}
    for key, values in series.items():
        kept = values[skip:] or values
        if kept:
            row[f"{key}_median"] = statistics.median(kept)
            row[f"{key}_all"] = values
    graph = [ln.strip() for ln in text.splitlines() if "[GaitEnv]" in ln and "graph" in ln]
    row["env_step_graph_log"] = graph[:2]
    errors = [
        ln.strip()
        for ln in text.splitlines()
        if ln.startswith("Traceback") or re.match(r"^[A-Za-z_.]*(Error|Exception|Interrupt)\b", ln.strip())
    ][-3:]
    if errors:
        row["errors"] = errors
    print(json.dumps(row))


if __name__ == "__main__":
    main()
