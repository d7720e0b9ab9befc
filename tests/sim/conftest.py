import pytest

from legged_gait.sim.scene import add_box, add_floor, load_robot_spec

STEP_CENTER = (1.19, 0.13, 0.04)  # a box under the FL foot of a robot spawned at x = 1
STEP_HALF = (0.1, 0.1, 0.04)


@pytest.fixture(scope="session")
def step_scene():
    """Go1 on a plane with one box step: shared by the sim tests (one warp compile for the session)."""
    spec = load_robot_spec()
    add_floor(spec)
    add_box(spec, STEP_CENTER, STEP_HALF, name="step")
    return spec.compile()
