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


@pytest.fixture
def ctrl_c_after_demos(monkeypatch):
    """``ctrl_c_after_demos(n)``: the n-th demo a DemoWriter writes is followed by a Ctrl-C (as if the
    user pressed it then); ``ctrl_c_after_demos(None)`` stops that."""
    from prism.demos.recorder import DemoWriter

    orig = DemoWriter.add

    def arm(n):
        if n is None:
            monkeypatch.setattr(DemoWriter, "add", orig)
            return
        calls = {"n": 0}

        def add(self, ep):
            name = orig(self, ep)
            calls["n"] += 1
            if calls["n"] == n:
                raise KeyboardInterrupt
            return name
        monkeypatch.setattr(DemoWriter, "add", add)
    return arm


@pytest.fixture(scope="session")
def tiny_policy(tmp_path_factory):
    """An untrained small policy checkpoint of this version's observation layout, for loops that are
    built to test their bookkeeping and never train it."""
    from prism.policies.gmm_rnn import GMMRNNConfig, GMMRNNPolicy, save_checkpoint
    from prism.sim.vec_env import OBS_DIM
    path = tmp_path_factory.mktemp("tiny_policy") / "start.pt"
    save_checkpoint(path, GMMRNNPolicy(GMMRNNConfig(obs_dim=OBS_DIM, rnn_hidden=16, mlp_hidden=(16,))),
                    {"task": "PickToss"})
    return str(path)
