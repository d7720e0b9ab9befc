"""Issue 31 experiment: refine a tracked clip by predictive sampling over its 50 Hz PD targets (a receding-horizon
search with ``mujoco.rollout``), and measure whether the refined recording shows its gait better.

Per source clip: the production search (``TRACKING_SHORTLIST`` in order, stopping at the first setting that passes
``tracking_problems`` and meets the pattern target; else the passing one of least ``fidelity_cost``) gives the
tracker's recording and the actions it sent. The refinement replays those actions up to one gait cycle before the
recorded window, then at every policy step samples ``--samples`` open-loop action sequences over ``--horizon``
policy steps (the previous best shifted, the tracker's own sequence, and the previous best plus Gaussian noise of
``--sigma`` action units on knots every 3 steps, linearly interpolated), rolls them out in native MuJoCo from the
current state, and sends the first action of the cheapest. Cost per predicted policy step: trunk height, planar
position (from the offset at the refinement's start), roll / pitch, world velocity, body angular velocity and joint
positions against the reference; a stance foot pressing less than 10 N or a swing foot carrying weight (every
physics step); the 50 Hz contact flags against the schedule (``--frame``, what the pattern is measured from); the
joint range and 0.9 x the motor speed limit; the action change. The refined recording is judged like the tracker's
(``tracking_problems``, ``fidelity_score``).

The robot is driven only through PD targets inside the policy's action band, as in ``track_clip``: what it records
is what the PD robot does. Results: ``docs/motion/fidelity_sample.md`` ("Predictive-sampling refinement").

    PYTHONPATH=$PWD python tools/refine_sample.py --clips 39 48 60 143 --samples 24 --horizon 10 --sigma 0.08
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import mujoco
import numpy as np
from mujoco import rollout

from legged_gait.motion.dataset import (
    BASE_ANG_VEL,
    FPS,
    load_camp_dataset,
    stance_mask,
)
from legged_gait.motion.tracking import (
    DECIMATION,
    VELOCITY_LIMITS,
    ClipReference,
    Go1Sim,
    TrackedClip,
    TrackingCfg,
    empty_recording,
    policy_step,
    record_frame,
    track_clip,
)
from legged_gait.motion.tracking_dataset import (
    TRACKING_SHORTLIST,
    _roll_pitch,
    fidelity_score,
    tracking_metrics,
    tracking_problems,
)
from legged_gait.robots import go1
from legged_gait.robots.go1 import REPO_ROOT

STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS  # time, qpos, qvel (the model has no actuator state)
#: the held-out clips of fidelity_sample.md ("Production search"): np.random.default_rng(31).choice of 757
HELD_OUT = (39, 48, 60, 68, 143, 149, 241, 277, 366, 379, 419, 439, 472, 515, 522, 538, 591, 686, 689, 758)
WEIGHTS = {
    "height": 400.0,
    "position": 40.0,
    "attitude": 100.0,
    "velocity": 20.0,
    "angular_velocity": 5.0,
    "joints": 1.0,
    "stance": 2.0,
    "swing": 2.0,
    "frame": 5.0,
    "limits": 1e4,
    "speed": 100.0,
    "action_change": 0.5,
}


def roll_pitch(quat: np.ndarray) -> np.ndarray:
    """(..., 2) roll and pitch of (possibly unnormalized) quaternions (..., 4), as the tracking metrics take them."""
    return _roll_pitch(quat / np.linalg.norm(quat, axis=-1, keepdims=True))


class Refiner:
    """Predictive sampling over the PD targets of one clip (see the module docstring)."""

    def __init__(
        self, sim: Go1Sim, ref: ClipReference, cfg: TrackingCfg, samples: int, horizon: int, sigma: float, seed: int
    ) -> None:
        self.sim, self.ref, self.cfg = sim, ref, cfg
        self.samples, self.horizon, self.sigma = samples, horizon, sigma
        self.rng = np.random.default_rng(seed)
        band = cfg.action_bound
        margin = cfg.target_limit_margin
        self.low = np.maximum(-band, (sim.ctrl_low + margin - go1.NOMINAL_JOINT_POS) / go1.ACTION_SCALE)
        self.high = np.minimum(band, (sim.ctrl_high - margin - go1.NOMINAL_JOINT_POS) / go1.ACTION_SCALE)
        self.q_low, self.q_high = sim.model.jnt_range[1:, 0] + 0.01, sim.model.jnt_range[1:, 1] - 0.01
        nq, nv = sim.model.nq, sim.model.nv
        self.qpos, self.qvel = slice(1, 1 + nq), slice(1 + nq, 1 + nq + nv)
        self.datas = [mujoco.MjData(sim.model)]
        self.offset = np.zeros(2)

    def cost(self, states: np.ndarray, sensors: np.ndarray, step: int, plans: np.ndarray, last: np.ndarray):
        """(samples,) cost of rollouts ``states`` (samples, horizon * 4, nstate) from policy step ``step``."""
        w, n, h, d = WEIGHTS, self.samples, self.horizon, DECIMATION
        steps = np.arange(step + 1, step + 1 + h)
        ref_q = np.stack([self.ref.at(s)[0] for s in steps])
        ref_v = np.stack([self.ref.at(s)[1] for s in steps])
        after = states[:, d - 1 :: d]  # the state at the end of each policy step
        qpos, qvel = after[..., self.qpos], after[..., self.qvel]
        c = w["height"] * (qpos[..., 2] - ref_q[:, 2]) ** 2
        c += w["position"] * np.sum((qpos[..., :2] - ref_q[:, :2] - self.offset) ** 2, -1)
        c += w["attitude"] * np.sum((roll_pitch(qpos[..., 3:7]) - roll_pitch(ref_q[:, 3:7])) ** 2, -1)
        c += w["velocity"] * np.sum((qvel[..., :3] - ref_v[:, :3]) ** 2, -1)
        c += w["angular_velocity"] * np.sum((qvel[..., 3:6] - ref_v[:, 3:6]) ** 2, -1)
        c += w["joints"] * np.sum((qpos[..., 7:] - ref_q[:, 7:]) ** 2, -1)
        q = qpos[..., 7:]
        c += w["limits"] * np.sum(np.clip(self.q_low - q, 0, None) ** 2 + np.clip(q - self.q_high, 0, None) ** 2, -1)
        c += w["speed"] * np.sum(np.clip(np.abs(qvel[..., 6:]) / VELOCITY_LIMITS - 0.9, 0, None) ** 2, -1)
        fz = np.stack([-sensors[..., a + 2] for a in self.sim.foot_force], -1)  # (samples, horizon * 4, 4)
        schedule = stance_mask((step + (np.arange(h * d) + 1) / d) / FPS, self.ref.gait_params)
        feet = w["stance"] * np.clip(10.0 - fz, 0, 10.0) / 10.0 * schedule
        feet += w["swing"] * np.clip(fz - 1.0, 0, 20.0) / 20.0 * ~schedule
        c += feet.sum(-1).reshape(n, h, d).sum(-1)
        frames = stance_mask(steps / FPS, self.ref.gait_params)
        c += w["frame"] * np.sum((fz[:, d - 1 :: d] > 1.0) != frames, -1)
        change = np.diff(np.concatenate([np.broadcast_to(last, (n, 1, 12)), plans], 1), axis=1)
        c += w["action_change"] * np.sum(change**2, -1)
        return c.sum(-1)

    def noise(self) -> np.ndarray:
        knot = 3
        knots = self.rng.normal(0.0, self.sigma, (self.samples, self.horizon // knot + 2, 12))
        x = np.arange(self.horizon) / knot
        i = np.floor(x).astype(int)
        frac = (x - i)[None, :, None]
        return knots[:, i] * (1 - frac) + knots[:, i + 1] * frac

    def run(self, tracked: TrackedClip) -> TrackedClip:
        """The refined recording of the clip whose tracker recording (and actions) is ``tracked``."""
        sim, ref, cfg = self.sim, self.ref, self.cfg
        model = sim.model
        data = mujoco.MjData(model)
        data.qpos[:], data.qvel[:] = ref.qpos[0], ref.qvel[0]
        mujoco.mj_forward(model, data)
        nominal, start = tracked.actions, tracked.start
        total = nominal.shape[0]
        cycle = int(round(FPS / ref.gait_params[4]))
        first = max(start - cycle, 0)
        frames = int(round(cfg.record_s * FPS)) + 1
        out = empty_recording(frames)
        actions = np.zeros((total, 12))
        clearance, body_contact = np.inf, False
        state = np.zeros(mujoco.mj_stateSize(model, STATE_SPEC))
        plan = None
        last = nominal[0]
        for step in range(total):
            if step >= start:
                record_frame(sim, data, out, step - start)
            if step < first:
                action = nominal[step]
            else:
                idx = np.arange(step, step + self.horizon)
                idx = np.where(idx >= total, idx - cycle * np.ceil((idx - total + 1) / cycle).astype(int), idx)
                own = nominal[idx]
                plan = own.copy() if plan is None else np.concatenate([plan[1:], own[-1:]])
                plans = np.concatenate([plan[None], own[None], plan[None] + self.noise()[2:]])
                plans = np.clip(plans, self.low, self.high)
                mujoco.mj_getState(model, data, state, STATE_SPEC)
                if step == first:
                    self.offset = data.qpos[:2] - ref.at(step)[0][:2]
                ctrl = np.repeat(go1.NOMINAL_JOINT_POS + go1.ACTION_SCALE * plans, DECIMATION, axis=1)
                states, sensors = rollout.rollout(model, self.datas, state, ctrl)
                plan = plans[int(np.argmin(self.cost(states, sensors, step, plans, last)))]
                action = plan[0]
            last = actions[step] = action
            data.ctrl[:] = go1.NOMINAL_JOINT_POS + go1.ACTION_SCALE * action
            low, touched = policy_step(sim, data, watch=step >= start)
            clearance, body_contact = min(clearance, low), body_contact | touched
        record_frame(sim, data, out, frames - 1)
        return TrackedClip(
            **out,
            trunk_clearance=float(clearance),
            body_contact=body_contact,
            saturation=0.0,
            actions=actions,
            start=start,
        )


def judge(tracked: TrackedClip, ref: ClipReference, cfg: TrackingCfg) -> dict:
    problems = tracking_problems(tracking_metrics(tracked, ref), ref, cfg)
    met, cost = fidelity_score(tracked, ref)
    rates = tracked.states[:, BASE_ANG_VEL]
    return {
        "passes": not problems,
        "pattern": met and not problems,
        "cost": cost,
        "roll": float(rates[:, 0].std()),
        "pitch": float(rates[:, 1].std()),
        "problem": problems[0] if problems else "",
    }


def shortlist_search(sim: Go1Sim, ref: ClipReference, base: TrackingCfg):
    """(recording, setting) of the production search, None if no setting passes."""
    best = None
    for overrides in TRACKING_SHORTLIST.values():
        cfg = replace(base, **overrides)
        tracked = track_clip(sim, ref, cfg)
        j = judge(tracked, ref, cfg)
        if j["passes"] and (best is None or j["cost"] < best[2]):
            best = (tracked, cfg, j["cost"])
        if j["pattern"]:
            break
    return None if best is None else best[:2]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--source", default=str(REPO_ROOT / "build" / "camp_trajopt.npz"))
    p.add_argument("--clips", type=int, nargs="+", default=list(HELD_OUT))
    p.add_argument("--samples", type=int, default=24)
    p.add_argument("--horizon", type=int, default=10, help="policy steps")
    p.add_argument("--sigma", type=float, default=0.08, help="noise std, action units")
    p.add_argument("--seeds", type=int, default=1, help="refinements per clip (the best is kept)")
    args = p.parse_args()
    source = load_camp_dataset(args.source, check_speed=False)
    sim, base = Go1Sim(), TrackingCfg()
    print("| clip | gait | f [Hz] | v_x [m/s] | tracker: pattern / roll-rate std | refined: pattern / roll-rate std |")
    print("|---|---|---|---|---|---|")
    counts = np.zeros(4, dtype=int)  # kept, pattern before, pattern after (best of both), fixed
    seconds = []
    for c in args.clips:
        ref = ClipReference.from_dataset(source, c)
        row = f"| {c} | {ref.name} | {ref.gait_params[4]:g} | {ref.command[0]:+.2f} |"
        found = shortlist_search(sim, ref, base)
        if found is None:
            print(row + " dropped (no setting passes) | - |")
            continue
        tracked, cfg = found
        before = judge(tracked, ref, cfg)
        t0 = time.perf_counter()
        tries = []
        for seed in range(args.seeds):
            refined = Refiner(sim, ref, cfg, args.samples, args.horizon, args.sigma, seed).run(tracked)
            tries.append(judge(refined, ref, cfg))
        seconds.append(time.perf_counter() - t0)
        after = min(tries, key=lambda j: (not j["passes"], j["cost"]))
        met_after = after["pattern"]
        counts += [1, before["pattern"], before["pattern"] or met_after, met_after and not before["pattern"]]
        shown = "fails: " + after["problem"][:40] if not after["passes"] else ("met" if after["pattern"] else "missed")
        print(
            row + f" {'met' if before['pattern'] else 'missed'} / {before['roll']:.2f} |"
            f" {shown} / {after['roll']:.2f} |",
            flush=True,
        )
    print(
        f"\nkept {counts[0]}: pattern met by the tracker {counts[1]}, by the better of tracker and refinement"
        f" {counts[2]} (fixed {counts[3]}); refinement {np.mean(seconds):.1f} s per clip"
    )


if __name__ == "__main__":
    main()
