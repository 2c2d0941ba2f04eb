import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture(scope="session")
def small_demos(tmp_path_factory):
    """Ten synthetic-operator PickToss demos (robomimic HDF5), shared by the tests that need data."""
    import prism.demos as demos
    path = tmp_path_factory.mktemp("demos") / "demos.hdf5"
    demos.collect(operator="scripted", task="PickToss", n=10, out=str(path), seed=0, skill=0.9, num_envs=10)
    return str(path)
