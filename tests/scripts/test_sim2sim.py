"""sim2sim.py end to end: a freshly exported random policy runs 1 s in native MuJoCo with finite results."""

import json
import math

import pytest

from legged_gait.analysis.smoke import write_random_checkpoint
from legged_gait.scripts import export_policy, sim2sim

try:  # video needs the viz extra
    import imageio  # noqa: F401

    HAVE_IMAGEIO = True
except ImportError:
    HAVE_IMAGEIO = False


@pytest.fixture(scope="session")
def random_checkpoint(tmp_path_factory):
    return write_random_checkpoint(tmp_path_factory.getbasetemp() / "random_checkpoint")


@pytest.fixture(scope="module")
def exported(random_checkpoint, tmp_path_factory):
    return export_policy.main(["--checkpoint", str(random_checkpoint), "--out", str(tmp_path_factory.mktemp("exp"))])


@pytest.mark.parametrize("gait,extra", [("trot", ["--freq", "2"]), ("adaptive", []), ("standing", [])])
def test_sim2sim_runs_and_reports_finite_numbers(exported, tmp_path, gait, extra):
    out_json = tmp_path / "res.json"
    args = ["--policy", exported["jit"], "--gait", gait, *extra, "--out", str(out_json), "--duration", "1"]
    if gait == "trot" and HAVE_IMAGEIO:
        args += ["--video", str(tmp_path / "s2s.mp4")]
    res = sim2sim.main(args)
    assert json.loads(out_json.read_text()) == json.loads(json.dumps(res))
    assert isinstance(res["stayed_up"], bool) and res["gait"] == gait
    if res["stayed_up"]:
        assert res["steps"] == 50 and res["fall_time_s"] is None
    for key in ("rmse_vx", "rmse_vy", "rmse_wz", "mean_vx", "mean_base_height"):
        assert res[key] is not None and math.isfinite(res[key])
    if gait == "standing":
        assert list(res["command"]) == [0.0, 0.0, 0.0]
    if gait == "trot" and HAVE_IMAGEIO:
        assert (tmp_path / "s2s.mp4").stat().st_size > 2000


def test_sim2sim_rejects_unknown_gait(exported):
    with pytest.raises(SystemExit):
        sim2sim.main(["--policy", exported["jit"], "--gait", "gallop", "--duration", "0.1"])
