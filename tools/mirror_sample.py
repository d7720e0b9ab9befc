"""Issue 31: is the tracker mirror-symmetric? Track turning source clips of bounding and pronking (the first eight
of each with |omega_z| > 0.05 in ``build/camp_trajopt.npz``) and their exact mirror images
(``legged_gait.motion.dataset.mirror_clips``: legs swapped left / right, hip angles, lateral velocity and position,
roll and yaw negated; both gaits are their own mirror images, so the gait parameters stay) with the default
``TrackingCfg``, and print each pair's joint RMS error, measured yaw rate and verdict (``docs/motion/fidelity.md``,
"Left / right asymmetry").

    PYTHONPATH=$PWD python tools/mirror_sample.py
"""

from __future__ import annotations

import numpy as np

from legged_gait.motion.dataset import load_camp_dataset, mirror_clips
from legged_gait.motion.tracking import ClipReference, Go1Sim, TrackingCfg, track_clip
from legged_gait.motion.tracking_dataset import tracking_metrics, tracking_problems
from legged_gait.robots.go1 import REPO_ROOT

KEYS = ("states", "base_pos", "base_quat", "grf", "gait_params", "gait_names", "command", "base_height", "speed")


def one_clip(source: dict[str, np.ndarray], c: int) -> dict[str, np.ndarray]:
    """Clip ``c`` of ``source`` as a one-clip dataset dict."""
    return {**{k: np.asarray(source[k][c])[None] for k in KEYS}, "fps": source["fps"]}


def main() -> None:
    source = load_camp_dataset(REPO_ROOT / "build" / "camp_trajopt.npz", check_speed=False)
    sim, cfg = Go1Sim(), TrackingCfg()
    names, commands = source["gait_names"].astype(str), source["command"]
    for gait in ("bounding", "pronking"):
        for c in np.flatnonzero((names == gait) & (np.abs(commands[:, 2]) > 0.05))[:8]:
            cells = []
            for label, data in (("clip", one_clip(source, c)), ("mirror", mirror_clips(one_clip(source, c)))):
                ref = ClipReference.from_dataset(data, 0)
                metrics = tracking_metrics(track_clip(sim, ref, cfg), ref)
                problems = tracking_problems(metrics, ref, cfg)
                verdict = "kept" if not problems else problems[0][:30]
                cells.append(
                    f"{label}: omega_z {data['command'][0][2]:+.2f} joint RMS {metrics['joint_rms']:.3f}"
                    f" measured omega_z {metrics['mean_wz']:+.2f} {verdict}"
                )
            print(c, gait, source["gait_params"][c][3:], " | ".join(cells), flush=True)


if __name__ == "__main__":
    main()
