"""play.py end to end on the CPU: a gait schedule with a video (frames checked with imageio) and the two plots."""

import io
import json

import pytest

from legged_gait.analysis.smoke import write_random_checkpoint
from legged_gait.scripts import play

imageio = pytest.importorskip("imageio.v2")  # the viz extra (.[viz] / .[dev]); skipped on a core install
pytest.importorskip("matplotlib")


@pytest.fixture(scope="session")
def random_checkpoint(tmp_path_factory):
    return write_random_checkpoint(tmp_path_factory.getbasetemp() / "random_checkpoint")


def test_play_writes_video_and_plots(random_checkpoint, tmp_path):
    out = play.main(
        ["--checkpoint", str(random_checkpoint), "--video", str(tmp_path / "play.mp4"), "--plots", str(tmp_path / "p")]
        + "--task go1_gaits_flat --device cpu --schedule walk:0.2,trot@3:0.2,adaptive:0.2 --command 0.5,0,0".split()
        + "--transition_s 0.1 --video_fps 25 --width 320 --video_height 240".split()
    )
    assert [s[2] for s in out["segments"]] == ["walk 2Hz", "trot 3Hz", "adaptive"]
    video = tmp_path / "play.mp4"
    assert video.stat().st_size > 2000
    reader = imageio.get_reader(str(video))
    frames = [f for f in reader]
    reader.close()
    assert len(frames) == out["video_frames"] == 15  # 30 policy steps, every 2nd rendered at 25 fps
    assert frames[0].shape == (240, 320, 3) and frames[-1].std() > 5  # not a blank image
    for key in ("gait_diagram", "velocity_tracking"):
        assert imageio.imread(out[key]).ndim == 3


def test_play_interactive_reads_gaits_from_stdin(random_checkpoint, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr("sys.stdin", io.StringIO("pronk@4:0.1\nbogus\nstanding:0.1\n\n"))
    out = play.main(
        ["--checkpoint", str(random_checkpoint), "--plots", str(tmp_path)]
        + "--task go1_gaits_flat --device cpu --schedule bound:0.1 --interactive".split()
    )
    assert [s[2] for s in out["segments"]] == ["bound 2Hz", "pronk 4Hz", "standing"]
    assert "bogus" in capsys.readouterr().out
    assert json.loads(json.dumps(out))["fell_steps"] >= 0
