"""Fixtures shared by the tracking tests: the committed CAMP dataset and one simulated Go1."""

import pytest

from legged_gait.motion.dataset import load_camp_dataset
from legged_gait.motion.tracking import Go1Sim


@pytest.fixture(scope="module")
def data():
    return load_camp_dataset()


@pytest.fixture(scope="module")
def sim():
    return Go1Sim()
