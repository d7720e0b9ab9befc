"""Tag benchmark output as JSON lines: ``python tools/gpu/jsonl.py TAG < out.json >> bench.jsonl``.

Reads either one ``benchmark.py`` JSON object (its ``results`` rows, with the object's ``gpu`` / ``device``) or JSON
lines (``bare_physics.py``); writes one line per row with ``"figure": TAG`` first. Unparsable input is reported on
stderr and skipped (a stage that failed or timed out leaves a partial file)."""

from __future__ import annotations

import json
import sys


def rows(text: str) -> list[dict]:
    try:
        d = json.loads(text)
    except ValueError:
        out = []
        for line in text.splitlines():
            try:
                out.append(json.loads(line))
            except ValueError:
                if line.strip():
                    print(f"jsonl: skipped {line[:80]!r}", file=sys.stderr)
        return out
    if isinstance(d, dict) and "results" in d:
        common = {k: d[k] for k in ("gpu", "device", "torch") if k in d}
        return [{**common, **r} for r in d["results"]]
    return [d] if isinstance(d, dict) else []


def main() -> None:
    tag = sys.argv[1]
    for r in rows(sys.stdin.read()):
        print(json.dumps({"figure": tag, **r}))


if __name__ == "__main__":
    main()
