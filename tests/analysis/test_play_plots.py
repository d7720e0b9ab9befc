"""Play schedules (parsing, stdin items, a short rollout with latent transitions) and the figure writers."""

import numpy as np
import pytest

imageio = pytest.importorskip("imageio.v2")  # the viz extra (.[viz] / .[dev]); skipped on a core install
pytest.importorskip("matplotlib")
pytest.importorskip("sklearn")

from legged_gait.algo.policy_io import load_actor  # noqa: E402
from legged_gait.analysis.latent_space import tsne_embedding  # noqa: E402
from legged_gait.analysis.play import Segment, interactive_segments, parse_schedule, run_play, write_plots  # noqa: E402
from legged_gait.analysis.plots import plot_embedding, plot_heatmap  # noqa: E402


def test_parse_schedule_items_and_errors():
    segs = parse_schedule("walk:2, trot@3:1.5,adaptive:2,standing:1")
    assert [(s.gait, s.duration_s, s.freq) for s in segs] == [
        ("walk", 2.0, None),
        ("trot", 1.5, 3.0),
        ("adaptive", 2.0, None),
        ("standing", 1.0, None),
    ]
    assert segs[1].label(2.0) == "trot 3Hz" and segs[0].label(2.0) == "walk 2Hz"
    for bad in ("gallop:2", "trot", "trot:-1", "adaptive@3:1", "", "trot@0:1"):
        with pytest.raises(ValueError):
            parse_schedule(bad)


def test_interactive_items_follow_the_schedule_until_stop():
    lines = iter(["pace@3:0.5", "nonsense", "bound", "q", "walk:1"])
    said = []
    segs = list(interactive_segments([Segment("trot", 1.0)], 2.0, read=lambda _: next(lines), write=said.append))
    got = [(s.gait, s.freq, s.duration_s) for s in segs]
    assert got == [("trot", None, 1.0), ("pace", 3.0, 0.5), ("bound", None, 2.0)]
    assert len(said) == 1 and "nonsense" in said[0]

    def eof(_):
        raise EOFError

    assert len(list(interactive_segments([Segment("walk", 1.0)], 2.0, read=eof))) == 1


def test_run_play_traces_segments_and_writes_plots(eval_env, random_checkpoint, tmp_path):
    actor, _ = load_actor(random_checkpoint)
    segs = parse_schedule("walk:0.16,adaptive:0.16,trot@3:0.16,standing:0.1")
    trace = run_play(eval_env, actor, segs, command=(0.8, 0.0, 0.3), transition_s=0.1, log=lambda _: None)
    t = len(trace.time)
    assert t == 8 + 8 + 8 + 5
    assert trace.contacts.shape == (t, 4) and trace.contact_des.shape == (t, 4) and trace.velocity.shape == (t, 3)
    assert [s[2] for s in trace.segments] == ["walk 2Hz", "adaptive", "trot 3Hz", "standing"]
    assert np.isnan(trace.contact_des[8:16]).all() and np.isfinite(trace.contact_des[:8]).all()
    assert np.allclose(trace.contact_des[-5:], 1.0)  # standing: all feet down
    np.testing.assert_allclose(np.linalg.norm(trace.latent, axis=1), 1.0, atol=1e-5)
    np.testing.assert_allclose(trace.command[0], [0.8, 0.0, 0.3], atol=1e-6)
    np.testing.assert_allclose(trace.command[-1], 0.0)
    # the transition starts next to the previous latent: the first step after a switch moves z less than the
    # full jump between the two segments' settled latents
    jump = np.linalg.norm(trace.latent[7] - trace.latent[13])
    assert np.linalg.norm(trace.latent[8] - trace.latent[7]) < jump
    files = write_plots(trace, tmp_path)
    for key in ("gait_diagram", "velocity_tracking"):
        img = imageio.imread(files[key])
        assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100
    assert np.load(files["trace"])["latent"].shape == trace.latent.shape


def test_embedding_and_heatmap_pngs(tmp_path):
    rng = np.random.default_rng(0)
    lat = {f"skill {i}": rng.normal(loc=3 * i, size=(15, 16)) for i in range(4)}
    emb = tsne_embedding(lat)
    assert emb.shape == (60, 2) and np.isfinite(emb).all()
    labels = np.repeat(list(lat), 15)
    p1 = plot_embedding(emb, labels, np.where(labels == "skill 3", "B", "A"), tmp_path / "tsne.png")
    p2 = plot_heatmap(rng.uniform(size=(4, 4)), list(lat), tmp_path / "heat.png")
    for p in (p1, p2):
        assert p.stat().st_size > 1000 and imageio.imread(p).ndim == 3
