"""Candidate executors: the local process pool (timeouts, crashes, Ctrl-C, the fork server) and Ray
against a local ray.init()."""
import json
import multiprocessing as mp
import os
import signal
import sys
import threading
import time

import pytest

from prism.sim.vec_env import OBS_DIM
from prism.personalize.executors import LocalExecutor, read_result

GOOD = "def compute_reward(state):\n    r = -np.linalg.norm(state['eef_to_cube'], axis=-1)\n    return r, {'reach': r}\n"
PPO = {"task": "PickPlaceUpright", "num_envs": 8, "rollout_len": 16, "bptt_len": 16, "total_steps": 128,
       "eval_every": 0, "bc_coef": 0.0, "critic_warmup_iters": 0, "epochs": 1, "minibatches": 1,
       "threads": 1, "torch_threads": 1}


@pytest.fixture(scope="module")
def policy(tmp_path_factory):
    from prism.policies.gmm_rnn import GMMRNNConfig, GMMRNNPolicy, save_checkpoint
    path = tmp_path_factory.mktemp("pol") / "p.pt"
    save_checkpoint(path, GMMRNNPolicy(GMMRNNConfig(obs_dim=OBS_DIM, rnn_hidden=16, mlp_hidden=())), {"task": "PickToss"})
    return str(path)


def job(tmp_path, policy, name, code=GOOD, **kw):
    return {"code": code, "out_dir": str(tmp_path / name), "init_policy": policy, "ppo": dict(PPO, **kw),
            "fitness_episodes": 4, "memory_mb": 4000, "threads": 1}


def test_local_executor_runs_reuses_and_times_out(tmp_path, policy):
    ex = LocalExecutor(workers=2)
    res = ex.run([job(tmp_path, policy, "a"), job(tmp_path, policy, "b")])
    assert [r["status"] for r in res] == ["ok", "ok"]
    assert all(0.0 <= r["fitness"] <= 1.0 and r["env_steps"] == 128 for r in res)
    stamp = (tmp_path / "a" / "result.json").stat().st_mtime_ns
    again = ex.run([job(tmp_path, policy, "a")])      # finished candidates are not redone
    assert again[0]["status"] == "ok" and (tmp_path / "a" / "result.json").stat().st_mtime_ns == stamp
    slow = LocalExecutor(workers=1, timeout_s=0.5).run([job(tmp_path, policy, "slow", total_steps=10**7)])
    assert slow[0]["status"] == "failed" and "wall-clock limit" in slow[0]["error"]
    crash = LocalExecutor().run([job(tmp_path, policy, "crash", code="def compute_reward(state):\n    return 1/0\n")])
    assert crash[0]["status"] == "failed" and "ZeroDivisionError" in crash[0]["error"]
    assert json.loads((tmp_path / "crash" / "result.json").read_text())["status"] == "failed"


@pytest.mark.skipif(sys.platform != "linux", reason="the fork server is the Linux start method here")
def test_candidates_start_from_the_fork_server_with_pytorch_loaded(tmp_path, policy):
    ex = LocalExecutor()
    first, second = (ex.run([job(tmp_path, policy, name)])[0] for name in ("first", "second"))
    assert first["status"] == second["status"] == "ok"
    for r in (first, second):   # a spawned interpreter would import PyTorch itself
        assert r["worker"]["preloaded"] is True and 0 <= r["worker"]["start_s"] < 60


def test_ctrl_c_in_a_candidate_leaves_no_verdict_and_it_resumes(tmp_path, policy):
    """An interrupted candidate is not recorded as failed: its next run continues from last.pt."""
    out = tmp_path / "c"
    long_job = job(tmp_path, policy, "c", total_steps=128 * 400)
    results = []
    runner = threading.Thread(target=lambda: results.extend(LocalExecutor(poll_s=0.05).run([long_job])))
    runner.start()
    deadline = time.time() + 120
    while not (out / "last.pt").exists() and time.time() < deadline:
        time.sleep(0.05)
    assert (out / "last.pt").exists()
    (worker,) = [p for p in mp.active_children() if "Fork" in type(p).__name__ or "Spawn" in type(p).__name__]
    os.kill(worker.pid, signal.SIGINT)
    runner.join(120)
    assert results and results[0]["status"] == "failed" and "exit code 130" in results[0]["error"]
    assert read_result(out) is None                 # nothing on disk says the reward failed
    before = (out / "metrics.csv").read_text().splitlines()      # a header and one row per iteration
    total = 128 * (len(before) + 1)
    resumed = LocalExecutor().run([dict(long_job, ppo=dict(long_job["ppo"], total_steps=total))])
    assert resumed[0]["status"] == "ok" and resumed[0]["env_steps"] == total
    after = (out / "metrics.csv").read_text().splitlines()
    assert after[:len(before)] == before and len(after) == len(before) + 2   # continued, not restarted


def test_ray_executor_against_local_ray(tmp_path, policy):
    ray = pytest.importorskip("ray", reason="Ray is an optional extra: pip install 'prism-robot[ray]'")
    from prism.personalize.executors import RayExecutor
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, ignore_reinit_error=True)
    try:
        # the limit catches a hung task; two 128-step candidates take seconds idle, minutes on a loaded host
        res = RayExecutor(num_cpus_per_task=1, timeout_s=900).run([job(tmp_path, policy, "r1"),
                                                                   job(tmp_path, policy, "r2")])
        assert [r["status"] for r in res] == ["ok", "ok"]
        assert read_result(tmp_path / "r1")["env_steps"] == 128
    finally:
        ray.shutdown()
