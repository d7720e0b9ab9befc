"""Dataset 4's composition (issue 31): the left-right mirror of dataset clips (`dataset.mirror_clips`,
`tracking_dataset.mirror_tracked`) and ``compose_rows``'s pattern-first rule, on clips of the shipped dataset."""

import numpy as np
import pytest

from legged_gait.motion.dataset import (
    MIRROR_FEET,
    PER_CLIP_KEYS,
    mirror_clips,
    mirrors_onto_itself,
    validate_camp_dataset,
)
from legged_gait.motion.dataset_fidelity import clip_fidelity
from legged_gait.motion.tracking import ClipReference, TrackedClip, TrackingCfg, track_clip
from legged_gait.motion.tracking_dataset import (
    COMPOSED_DROP,
    MIN_PER_CONDITION,
    TrackingRow,
    compose_rows,
    mirror_metrics,
    mirror_tracked,
    pattern_scores,
    tracking_metrics,
)
from legged_gait.scripts.track_camp_dataset import parse_args

SHORT = TrackingCfg(lead_in_s=0.5, record_s=1.0)


def subset(data, idx):
    return {k: (v[idx] if k in PER_CLIP_KEYS else v) for k, v in data.items()}


def turning(data, gait, n):
    names = data["gait_names"].astype(str)
    mine = (names == gait) & (np.abs(data["command"][:, 2]) > 0.3) & ~data.get("mirrored", np.zeros(len(names), bool))
    return np.nonzero(mine)[0][:n]


def test_only_pronk_and_bound_mirror_onto_themselves():
    table = {"walk": (0.5, 0.25, 0.75), "trot": (0.5, 0.5, 0.0), "pace": (0.5, 0.0, 0.5), "pronk": (0, 0, 0)}
    table["bound"] = (0.0, 0.5, 0.5)
    ok = mirrors_onto_itself(np.array([[*o, 0.5, 2.0] for o in table.values()]))
    assert dict(zip(table, ok.tolist())) == {"walk": False, "trot": False, "pace": False, "pronk": True, "bound": True}


def test_mirror_of_clips_is_an_involution_that_keeps_their_gait(data):
    """Bounding and pronking clips that turn: the image turns the other way, passes the file's checks (speed check
    included: its mean velocity follows its mirrored command), shows the same pattern with the feet swapped, and its
    image is the clip again; a trotting clip is refused by name."""
    idx = np.concatenate([turning(data, "bounding", 3), turning(data, "pronking", 3)])
    assert len(idx) == 6
    clips = subset(data, idx)
    image = mirror_clips(clips)
    np.testing.assert_allclose(image["command"], clips["command"] * [1, -1, -1])
    assert image["mirrored"].all() and not image["paper"].any()
    validate_camp_dataset(image)
    before, after = clip_fidelity(clips), clip_fidelity(image)
    np.testing.assert_array_equal(before.pattern_ok, after.pattern_ok)
    np.testing.assert_allclose(after.duty, before.duty[:, list(MIRROR_FEET)], atol=1e-12)
    np.testing.assert_allclose(after.roll_rate_std, before.roll_rate_std, rtol=1e-6)
    twice = mirror_clips(image)
    for key in ("states", "base_pos", "base_quat", "grf", "command"):
        np.testing.assert_array_equal(twice[key], clips[key], err_msg=key)
    assert not twice["mirrored"].any()
    trot = np.nonzero(data["gait_names"].astype(str) == "trotting")[0][:1]
    with pytest.raises(ValueError, match="trotting"):
        mirror_clips(subset(data, trot))


def test_image_of_a_recording_is_the_recording_of_the_mirrored_clip(data, sim):
    """The tracker on the symmetric Go1: tracking a pronking turn and mirroring the recording gives what tracking
    the mirrored clip records (joint RMS difference < 1e-3 rad, trunk velocities within 0.05), the contacts of the
    swapped feet."""
    c = int(turning(data, "pronking", 1)[0])
    one = subset(data, np.array([c]))
    image = mirror_clips(one)
    recorded = track_clip(sim, ClipReference.from_dataset(one, 0), SHORT)
    expected = track_clip(sim, ClipReference.from_dataset(image, 0), SHORT)
    mirrored = mirror_tracked(recorded, one["gait_params"][0])
    assert np.sqrt(np.mean((mirrored.states[:, :12] - expected.states[:, :12]) ** 2)) < 1e-3
    assert np.abs(mirrored.states[:, 24:] - expected.states[:, 24:]).max() < 0.05  # rad/s, m/s (rates of 1-4)
    assert (mirrored.contact != expected.contact).mean() < 0.02
    ref = ClipReference.from_dataset(one, 0)
    metrics = mirror_metrics(tracking_metrics(recorded, ref))
    assert metrics["mean_wz"] == pytest.approx(-tracking_metrics(recorded, ref)["mean_wz"])
    assert metrics["mean_wz"] == pytest.approx(
        tracking_metrics(expected, ClipReference.from_dataset(image, 0))["mean_wz"], abs=1e-3
    )


def rows_of(data, idx):
    """TrackingRows whose recordings are the dataset clips ``idx`` (the shipped clips are tracked recordings)."""
    rows = []
    for c in idx:
        tracked = TrackedClip(
            states=data["states"][c],
            base_pos=data["base_pos"][c],
            base_quat=data["base_quat"][c],
            grf=data["grf"][c],
            contact=data["grf"][c][..., 2] > 1.0,
            trunk_clearance=0.2,
            body_contact=False,
            saturation=0.0,
            actions=np.zeros((10, 12)),
            start=0,
            metrics={"mean_vy": float(data["command"][c, 1]), "mean_wz": float(data["command"][c, 2])},
        )
        rows.append(
            TrackingRow(
                int(c),
                str(data["gait_names"][c]),
                data["gait_params"][c],
                data["command"][c],
                float(data["base_height"][c]),
                bool(data["paper"][c]),
                0,
                {},
                dict(tracked.metrics),
                [],
                tracked,
                1,
                bool(data["mirrored"][c]) if "mirrored" in data else False,
            )
        )
    return rows


def condition(r):
    return r.name, round(float(r.gait_params[3]), 4), round(float(r.gait_params[4]), 4)


def test_pattern_first_keeps_the_pattern_clips_and_only_what_coverage_needs(data):
    """Every recorded clip of the shipped file as a kept row, composed with one clip per condition: every pattern
    clip and paper clip stays; a dropped clip misses the pattern, says why, and leaves its condition with a clip;
    each gait keeps (at least) its command and height range and each condition its fastest forward clip; the mirror
    rows are turning / sideways pronk and bound pattern clips, with the command mirrored."""
    recorded = ~data.get("mirrored", np.zeros(len(data["gait_names"]), bool))
    rows = rows_of(data, np.nonzero(recorded)[0])
    met, _ = pattern_scores(subset(data, np.nonzero(recorded)[0]))
    out, mirrors = compose_rows(rows, min_per_condition=1)
    stays = [r for r in out if not r.problems]
    dropped = [r for r in out if r.problems]
    assert dropped and len(stays) + len(dropped) == len(rows)
    for r, m in zip(out, met):
        assert (not r.problems) or (not m and not r.paper and r.tracked is None)
    assert all(r.problems[0].startswith(COMPOSED_DROP) for r in dropped)
    left = {condition(r) for r in stays} | {condition(m) for m in mirrors}
    assert {condition(r) for r in rows} == left
    for gait in {r.name for r in rows}:
        for k in range(3):
            for sign in (1.0, -1.0):  # as far in each direction (a mirror image may reach further)
                want = max(sign * float(r.command[k]) for r in rows if r.name == gait)
                have = max(sign * float(r.command[k]) for r in stays + mirrors if r.name == gait)
                assert have >= want - 1e-6, (gait, k, sign)
        heights = [r.base_height for r in rows if r.name == gait]
        kept_heights = [r.base_height for r in stays if r.name == gait]
        assert (min(kept_heights), max(kept_heights)) == (min(heights), max(heights))
    for key in {condition(r) for r in rows}:
        fastest = max(float(r.command[0]) for r in rows if condition(r) == key)
        assert max(float(r.command[0]) for r in stays + mirrors if condition(r) == key) >= fastest - 1e-6
    assert mirrors and all(m.mirrored and m.name in ("pronking", "bounding") for m in mirrors)
    sources = {r.clip: r for r in rows}
    for m in mirrors:
        src = sources[m.clip]
        np.testing.assert_allclose(m.command, np.asarray(src.command) * [1, -1, -1])
        assert max(abs(src.command[1]), abs(src.command[2])) > 0.05 and not src.problems
    assert pattern_scores(
        {
            "grf": np.stack([m.tracked.grf for m in mirrors]),
            "states": np.stack([m.tracked.states for m in mirrors]),
            "gait_params": np.stack([m.gait_params for m in mirrors]),
            "fps": data["fps"],
        }
    )[0].all()


def test_the_shipped_file_is_its_own_pattern_first_composition(data):
    """Composing the shipped file's clips again (mirror images included, no new ones) drops nothing: every clip
    that misses the pattern is there because its condition needs it or it holds an extreme."""
    assert data["mirrored"].sum() == 39
    out, mirrors = compose_rows(rows_of(data, np.arange(len(data["gait_names"]))), MIN_PER_CONDITION, mirror=False)
    assert not mirrors and not [r for r in out if r.problems]


def test_command_line_composition():
    assert parse_args([]).compose == "all"
    assert parse_args(["--select", "shortlist", "--compose", "pattern-first"]).compose == "pattern-first"
    with pytest.raises(SystemExit):
        parse_args(["--compose", "mirror"])
    with pytest.raises(SystemExit):
        parse_args(["--select", "shortlist", "--require-pattern", "--compose", "pattern-first"])
