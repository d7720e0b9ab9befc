"""The headline figures of ``bench.jsonl`` (``tools/gpu/throughput.sh``), one short JSON line each, plus the ratios
the issue asks for (wrapper / bare, env / bare, learning before / after):
``python tools/gpu/summary.py bench.jsonl``."""

from __future__ import annotations

import json
import sys

KEEP = (
    "figure",
    "gpu",
    "nworld",
    "num_envs",
    "task",
    "variant",
    "bare_physics_steps_per_s",
    "physics_steps_per_s",
    "env_steps_per_s",
    "env_step_graph",
    "s_per_update_median",
    "cuda_kernels",
    "host_syncs",
    "steps_per_s_median",
    "collection_s_median",
    "learning_s_median",
    "iterations",
    "errors",
)


def main() -> None:
    rows = []
    for line in open(sys.argv[1]):
        try:
            rows.append(json.loads(line))
        except ValueError:
            continue
    for r in rows:
        print(json.dumps({k: r[k] for k in KEEP if k in r}))
    bare = {r["nworld"]: r["bare_physics_steps_per_s"] for r in rows if r.get("figure") == "bare"}
    for r in rows:
        n = r.get("nworld", r.get("num_envs"))
        if r.get("figure", "").startswith("wrapper") and n in bare:
            print(json.dumps({"ratio": f"{r['figure']} / bare", "nworld": n, "x": r["physics_steps_per_s"] / bare[n]}))
        if r.get("figure", "").startswith("env_") and n in bare:
            graph = r.get("env_step_graph")
            print(
                json.dumps(
                    {"ratio": f"{r['figure']} (graph {graph}) physics / bare", "x": r["physics_steps_per_s"] / bare[n]}
                )
            )
    learn = {r["variant"]: r["s_per_update_median"] for r in rows if r.get("figure") == "learn"}
    if {"rsl", "fast"} <= set(learn):
        print(json.dumps({"ratio": "learn rsl / fast", "x": learn["rsl"] / learn["fast"]}))


if __name__ == "__main__":
    main()
