import pytest

from legged_gait.tasks import make_env


@pytest.fixture(scope="session")
def flat_env():
    """A small go1_gaits_flat env on the CPU, shared by the env tests (one build per session)."""
    return make_env("go1_gaits_flat", num_envs=8, device="cpu", overrides=["noise.enabled=false"])


@pytest.fixture(scope="session")
def terrain_env():
    """The full go1_gaits env (terrain grid) at 64 worlds, on a reduced 4-level grid to keep CPU tests fast."""
    return make_env("go1_gaits", num_envs=64, device="cpu", overrides=["terrain.num_rows=4"])
