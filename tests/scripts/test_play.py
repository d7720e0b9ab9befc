"""play.py end to end on the CPU: a gait schedule with a video (frames checked with imageio) and the two plots; as
a new user runs it (no MUJOCO_GL, default output folders, stdout parsed as JSON)."""

import io
import json
import os
import subprocess
import sys
from pathlib import Path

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
    assert frames[0][:6, -60:, 2].mean() > 150  # the top-right corner shows the sky, not a black band
    for key in ("gait_diagram", "velocity_tracking"):
        assert imageio.imread(out[key]).ndim == 3
    # per stepping segment (not adaptive), after the transition: the gait measured against the commanded one
    assert [r["segment"] for r in out["fidelity"]] == ["walk 2Hz", "trot 3Hz", "adaptive"]
    for row in out["fidelity"]:
        assert row["window_s"][1] - row["window_s"][0] == pytest.approx(0.1) and row["mean_vx"] is not None
    for row in out["fidelity"][:2]:
        assert 0.0 <= row["c_des_agreement"] <= 1.0 and len(row["offsets_cmd"]) == len(row["offsets_meas"]) == 3
    assert out["fidelity"][2]["c_des_agreement"] is None  # adaptive: no commanded schedule


def test_play_interactive_reads_gaits_from_stdin(random_checkpoint, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr("sys.stdin", io.StringIO("pronk@4:0.1\nbogus\ntrot@40:0.1\nstanding:0.1\n\n"))
    out = play.main(
        ["--checkpoint", str(random_checkpoint), "--plots", str(tmp_path)]
        + "--task go1_gaits_flat --device cpu --schedule bound:0.1 --interactive".split()
    )
    assert [s[2] for s in out["segments"]] == ["bound 2Hz", "pronk 4Hz", "standing"]
    captured = capsys.readouterr()
    assert "bogus" in captured.err and "next gait" in captured.err  # the prompt and the complaints: stderr
    assert "trot@: 40 Hz is outside [1, 4] Hz" in captured.err  # skipped, not run at an untrained frequency
    assert json.loads(captured.out) == json.loads(json.dumps(out))  # stdout: the JSON result only
    assert out["fell_steps"] >= 0


REPO = Path(__file__).resolve().parents[2]


def test_play_as_a_new_user_runs_it(random_checkpoint, tmp_path):
    """The README's command shape in a fresh process: no MUJOCO_GL in the environment (play must pick the GL
    backend before mujoco is imported), ``--video`` / ``--plots`` without values (outputs in a new folder of the run
    under ./logs/play, not the working directory; a second run overwrites nothing), stdout that parses as JSON
    (progress on stderr) and a last stderr line that lists the files written."""
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), *filter(None, [env.get("PYTHONPATH")])])
    env["OMP_NUM_THREADS"] = "1"
    cmd = [sys.executable, str(REPO / "legged_gait/scripts/play.py"), "--checkpoint", str(random_checkpoint)]
    cmd += "--task go1_gaits_flat --device cpu --schedule trot:0.2,bound:0.2 --command 0.5,0,0 --video --plots".split()
    cmd += "--video_fps 25 --width 160 --video_height 128".split()
    runs = []
    for _ in range(2):
        proc = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, proc.stderr[-3000:]
        out = json.loads(proc.stdout)  # nothing else on stdout
        assert "[play] t =" in proc.stderr and "[play]" not in proc.stdout
        video = Path(out["video"])
        assert video.parent.parent == Path("logs/play") and video.name == "play.mp4" and out["video_frames"] == 10
        assert (tmp_path / video).stat().st_size > 1000
        assert Path(out["gait_diagram"]).parent == video.parent and (tmp_path / out["gait_diagram"]).is_file()
        last = proc.stderr.strip().splitlines()[-1]
        assert last.startswith("[play] wrote ") and all(out[k] in last for k in ("video", "gait_diagram", "trace"))
        runs.append(video.parent)
    assert runs[0] != runs[1] and sorted(p.name for p in (tmp_path / "logs/play").iterdir()) == sorted(
        p.name for p in runs
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["logs"]  # nothing in the working directory itself


@pytest.mark.parametrize("tool", ["play", "sim2sim"])
def test_rendering_tools_import_no_mujoco_before_choosing_gl(tool):
    """The GL backend is chosen in main(): importing a rendering tool must not import mujoco already (a module-level
    import of the policy or env code would fix the backend before MUJOCO_GL is set)."""
    code = f"import sys, legged_gait.scripts.{tool}; print('mujoco' in sys.modules)"
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), *filter(None, [env.get("PYTHONPATH")])])
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip() == "False"
