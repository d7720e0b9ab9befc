"""Issue 31: is the tracker mirror-symmetric? Track turning source clips of bounding and pronking (the first eight
of each with |omega_z| > 0.05 in ``build/camp_trajopt.npz``) and their exact mirror images (legs swapped left /
right, hip angles, lateral velocity and position, roll and yaw negated; both gaits are their own mirror images, so
the gait parameters stay) with the default ``TrackingCfg``, and print each pair's joint RMS error, measured yaw
rate and verdict (``docs/motion/fidelity.md``, "Left / right asymmetry").

    PYTHONPATH=$PWD python tools/mirror_sample.py
"""

import numpy as np

from legged_gait.motion.dataset import BASE_ANG_VEL, BASE_LIN_VEL, JOINT_POS, JOINT_VEL, load_camp_dataset
from legged_gait.motion.tracking import ClipReference, Go1Sim, TrackingCfg, track_clip
from legged_gait.motion.tracking_dataset import tracking_metrics, tracking_problems

src = load_camp_dataset("build/camp_trajopt.npz", check_speed=False)
PERM = np.array([3, 4, 5, 0, 1, 2, 9, 10, 11, 6, 7, 8])
SIGN = np.array([-1, 1, 1] * 4, dtype=float)


def mirror(c):
    d = {}
    st = np.asarray(src["states"][c], float).copy()
    m = st.copy()
    m[:, JOINT_POS] = st[:, JOINT_POS][:, PERM] * SIGN
    m[:, JOINT_VEL] = st[:, JOINT_VEL][:, PERM] * SIGN
    lv = st[:, BASE_LIN_VEL]
    av = st[:, BASE_ANG_VEL]
    m[:, BASE_LIN_VEL] = lv * [1, -1, 1]
    m[:, BASE_ANG_VEL] = av * [-1, 1, -1]
    pos = np.asarray(src["base_pos"][c], float) * [1, -1, 1]
    q = np.asarray(src["base_quat"][c], float) * [1, -1, 1, -1]
    grf = np.asarray(src["grf"][c], float)[:, [1, 0, 3, 2]] * [1, -1, 1]
    cmd = np.asarray(src["command"][c], float) * [1, -1, -1]
    one = lambda a: np.asarray(a)[None]
    return {
        "states": one(m),
        "base_pos": one(pos),
        "base_quat": one(q),
        "grf": one(grf),
        "gait_params": one(src["gait_params"][c]),
        "gait_names": one(src["gait_names"][c]),
        "command": one(cmd),
        "base_height": one(src["base_height"][c]),
        "speed": one(src["speed"][c]),
        "fps": src["fps"],
    }


def orig(c):
    return {
        k: (np.asarray(src[k][c])[None] if k not in ("fps",) else src[k])
        for k in (
            "states",
            "base_pos",
            "base_quat",
            "grf",
            "gait_params",
            "gait_names",
            "command",
            "base_height",
            "speed",
            "fps",
        )
    }


sim = Go1Sim()
cfg = TrackingCfg()
names = src["gait_names"].astype(str)
cmd = src["command"]
for gait in ("bounding", "pronking"):
    sel = np.flatnonzero((names == gait) & (np.abs(cmd[:, 2]) > 0.05))[:8]
    for c in sel:
        out = []
        for lab, data in (("orig", orig(c)), ("mirror", mirror(c))):
            ref = ClipReference.from_dataset(data, 0)
            tr = track_clip(sim, ref, cfg)
            met = tracking_metrics(tr, ref)
            pr = tracking_problems(met, ref, cfg)
            out.append(
                f"{lab}: wz {data['command'][0][2]:+.2f} rms {met['joint_rms']:.3f} wz_meas {met['mean_wz']:+.2f} {'ok' if not pr else pr[0][:30]}"
            )
        print(c, gait, src["gait_params"][c][3:], " | ".join(out), flush=True)
