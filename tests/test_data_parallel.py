"""Data-parallel PPO (``PPOConfig.processes`` > 1): real subprocesses over gloo on 127.0.0.1."""
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import prism  # noqa: F401  (before torch: the OpenMP spin)
import numpy as np
import pytest
import torch

from prism.errors import RefineError
from prism.rl.ppo import PPOTrainer

from test_ppo import _model, _small_cfg

TESTS = str(Path(__file__).parent)


def _cfg(**kw):
    return _small_cfg(processes=2, **kw)


REWARD = ("def compute_reward(state):\n"
          "    d = np.linalg.norm(state['cube_pos'] - state['eef_pos'], axis=-1)\n"
          "    return -d, {'reach': -d}\n")


def _trainer(out, iterations, processes=2, seed=0):
    from prism.personalize.sandbox import compile_reward
    # a generated reward: it pickles as its source, and rank 1 validates and compiles it again
    return PPOTrainer(_model(seed), _small_cfg(processes=processes, total_steps=8 * 16 * iterations), out,
                      progress=False, extra_terms=[("pers", compile_reward(REWARD), 1.0, True)])


def test_two_ranks_stay_in_lockstep_and_resume_exactly(tmp_path):
    # the rank-0 trainer checks every iteration that rank 1's weights equal its own
    full = _trainer(tmp_path / "full", 2)
    full.train()
    rows = full.history
    assert [r["env_steps"] for r in rows] == [128, 256]
    # both ranks' counts: 2 epochs x every step (critic) or segment step (actor) of 8 envs in all
    assert all(r["critic_samples_trained"] == 2 * 128 for r in rows)
    assert all(r["actor_steps_trained"] >= 2 * 128 for r in rows)
    assert all(np.isfinite(r["value_loss"]) and r["value_loss"] > 0 for r in rows)
    ck = torch.load(tmp_path / "full" / "last.pt", weights_only=False)
    assert len(ck["ranks"]) == 1 and ck["env_states"].shape[0] == ck["ranks"][0]["env_states"].shape[0] == 4
    # the ranks step different worlds
    assert not np.array_equal(ck["env_states"], ck["ranks"][0]["env_states"])

    _trainer(tmp_path / "part", 1).train()
    shutil.copytree(tmp_path / "part", tmp_path / "one")
    resumed = _trainer(tmp_path / "part", 2, seed=99)
    resumed.load(tmp_path / "part" / "last.pt")
    resumed.train()
    a, b = full.history[-1], resumed.history[-1]
    for k in ("train_success", "value_loss", "pg_loss", "approx_kl", "actor_steps_trained"):
        assert a[k] == pytest.approx(b[k], rel=1e-6, abs=1e-9, nan_ok=True), k
    for (n, p), (_, q) in zip(full.model.state_dict().items(), resumed.model.state_dict().items()):
        assert torch.equal(p, q), n

    # the same checkpoint resumed in one process: rank 1's four worlds follow rank 0's in its eight
    one = _trainer(tmp_path / "one", 2, processes=1)
    one.load(tmp_path / "one" / "last.pt")
    ck = torch.load(tmp_path / "one" / "last.pt", weights_only=False)
    state = np.stack([one.env.get_env_state(i) for i in range(8)])
    assert np.array_equal(state, np.concatenate([ck["env_states"], ck["ranks"][0]["env_states"]]))
    one.train()
    assert one.env_steps == 256 and len(one.history) == 2
    assert torch.load(tmp_path / "one" / "last.pt", weights_only=False)["ranks"] == []


class FailsInAnotherProcess:
    """A reward term that works in the process that made it and raises in any other (rank 1)."""

    def __init__(self):
        self.pid = os.getpid()

    def __call__(self, state):
        if os.getpid() != self.pid:
            raise ValueError("this term fails outside rank 0")
        return np.zeros(len(state["cube_pos"]))


def test_a_rank_that_fails_is_reported_with_its_log(tmp_path, monkeypatch):
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([TESTS, os.environ.get("PYTHONPATH", "")]))
    trainer = PPOTrainer(_model(), _cfg(total_steps=8 * 16 * 2), tmp_path, progress=False,
                         extra_terms=[("boom", FailsInAnotherProcess(), 1.0, False)])
    with pytest.raises(RefineError,
                       match=r"rank 1 of 2 exited with code 1: ValueError: this term fails outside rank 0; "):
        trainer.train()
    assert not (tmp_path / "last.pt").exists()


class NeedsProbe:
    """A reward term that raises unless the environment variable ``PRISM_RANK_PROBE`` is "after"."""

    def __call__(self, state):
        if os.environ.get("PRISM_RANK_PROBE") != "after":
            raise ValueError(f"PRISM_RANK_PROBE is {os.environ.get('PRISM_RANK_PROBE')!r} in pid {os.getpid()}")
        return np.zeros(len(state["cube_pos"]))


def test_ranks_fork_from_the_preloaded_server_with_rank_0s_environment_now(tmp_path, monkeypatch):
    from prism.worker_processes import start_server, worker_context
    monkeypatch.setenv("PRISM_RANK_PROBE", "before")
    start_server(worker_context())      # the server keeps the environment it started with
    monkeypatch.setenv("PRISM_RANK_PROBE", "after")
    trainer = PPOTrainer(_model(), _cfg(total_steps=8 * 16), tmp_path, progress=False,
                         extra_terms=[("probe", NeedsProbe(), 1.0, False)])
    assert trainer.train()["iterations"] == 1
    first = (tmp_path / "rank1.log").read_text().splitlines()[0]
    assert first.startswith("data-parallel rank 1 of 2, pid ") and first.endswith("(PyTorch preloaded)"), first


class LoadsOnlyHere:
    """A reward term that cannot be unpickled in another process: rank 1 fails while starting."""

    def __init__(self):
        self.pid = os.getpid()

    def __setstate__(self, state):
        if state["pid"] != os.getpid():
            raise ValueError("this term cannot be loaded outside rank 0")
        self.__dict__.update(state)

    def __call__(self, state):
        return np.zeros(len(state["cube_pos"]))


def test_a_rank_that_fails_while_starting_is_reported_at_once(tmp_path, monkeypatch):
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([TESTS, os.environ.get("PYTHONPATH", "")]))
    trainer = PPOTrainer(_model(), _cfg(total_steps=8 * 16), tmp_path, progress=False,
                         extra_terms=[("boom", LoadsOnlyHere(), 1.0, False)])
    t0 = time.monotonic()
    with pytest.raises(RefineError, match=r"rank 1 of 2 exited with code 1: ValueError: this term cannot be loaded"):
        trainer.train()
    assert time.monotonic() - t0 < 60     # not the process group's rendezvous timeout


def test_bad_layouts_fail_clearly(tmp_path):
    with pytest.raises(RefineError, match="num_envs=8 must split evenly over processes=3"):
        PPOTrainer(_model(), _small_cfg(processes=3), tmp_path)
    with pytest.raises(RefineError, match="at least minibatches=4"):
        PPOTrainer(_model(), _small_cfg(processes=4, minibatches=4), tmp_path)
    with pytest.raises(RefineError, match="processes must be a whole number"):
        PPOTrainer(_model(), _small_cfg(processes=0), tmp_path)


SCRIPT = """
import sys
sys.path.insert(0, {tests!r})
from test_ppo import _model, _small_cfg
from prism.rl.ppo import PPOTrainer
PPOTrainer(_model(), _small_cfg(processes=2, total_steps=8 * 16 * 10_000), {out!r}).train()
"""


def test_killing_rank_0_ends_the_other_ranks(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-c", SCRIPT.format(tests=TESTS, out=str(out))],
                            stdout=subprocess.PIPE, text=True)
    try:
        assert "iter 1/" in proc.stdout.readline()
        pid = int(re.search(r"pid (\d+)", (out / "rank1.log").read_text()).group(1))
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        # rank 1 is not this process's child: once it exits it is gone, or a zombie of its new parent
        def state():
            try:
                return Path(f"/proc/{pid}/stat").read_text().split()[2]
            except FileNotFoundError:
                return "gone"
        deadline = time.time() + 60
        while state() not in ("gone", "Z") and time.time() < deadline:
            time.sleep(0.2)
        assert state() in ("gone", "Z"), f"rank 1 (pid {pid}) still running after rank 0 was killed"
    finally:
        proc.kill()
