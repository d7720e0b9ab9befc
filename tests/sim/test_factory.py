"""`legged_gait.sim`: importing it loads no backend, and `make_sim` hands one set of options (`SimArgs`) to both."""

from __future__ import annotations

import subprocess
import sys

import pytest

from legged_gait.sim import SimArgs, make_sim
from legged_gait.sim.scene import go1_on_floor


def test_importing_the_package_loads_no_backend():
    code = (
        "import sys, legged_gait.sim as s\n"
        "loaded = [m for m in ('warp', 'mujoco_warp', 'legged_gait.sim.batch_sim', 'legged_gait.sim.native')"
        " if m in sys.modules]\n"
        "assert not loaded, loaded\n"
        "assert s.NativeBatchSim.backend == 'mujoco' and 'warp' not in sys.modules\n"
        "assert s.BatchSim.backend == 'warp' and 'mujoco_warp' in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_one_set_of_options_reaches_the_backend():
    sim = make_sim(go1_on_floor(), 2, device="cpu", decimation=2, randomized_fields=["body_mass"], nthread=1)
    assert (sim.decimation, sim.randomized_fields, sim.nthread) == (2, ("body_mass",), 1)
    assert SimArgs(randomized_fields=["body_mass"]).randomized_fields == ("body_mass",)
    with pytest.raises(TypeError, match="nworlds"):
        make_sim(go1_on_floor(), 2, device="cpu", nworlds=3)
    with pytest.raises(ValueError, match="^decimation"):
        SimArgs(decimation=0).check(1)
