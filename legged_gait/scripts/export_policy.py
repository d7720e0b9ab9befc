"""Export a trained actor for deployment: TorchScript (+ ONNX) and a JSON of its interface.

    python legged_gait/scripts/export_policy.py --checkpoint logs/go1_gaits/<run>/model_1000.pt [--out DIR]

The module takes (proprio_history (B, 210), command (B, 3), gait (B, 8), mode (B, 1): 0 gait encoder,
1 gait generator) and returns deterministic actions (B, 12); joint targets = nominal + 0.25 * action.
Default output: ``<run dir>/exported/``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def main(argv: list[str] | None = None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--checkpoint", required=True)
    p.add_argument("--out", default=None)
    p.add_argument("--name", default="policy")
    args = p.parse_args(argv)

    from legged_gait.algo.export import export_policy
    from legged_gait.algo.policy_io import load_actor

    actor, it = load_actor(args.checkpoint, "cpu")
    out = Path(args.out) if args.out else Path(args.checkpoint).parent / "exported"
    paths = export_policy(actor, out, name=args.name)
    meta = json.loads(Path(paths["json"]).read_text())
    meta["source_checkpoint"] = {"path": str(args.checkpoint), "iteration": it}
    Path(paths["json"]).write_text(json.dumps(meta, indent=2))
    print(json.dumps(paths, indent=1))
    return paths


if __name__ == "__main__":
    main()
