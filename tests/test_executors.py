"""Candidate executors: the local process pool (timeouts, crashes, Ctrl-C, the fork server) and Ray
against a local ray.init()."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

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


@pytest.mark.skipif(sys.platform != "linux", reason="the fork server is the Linux start method here")
def test_a_candidate_trains_data_parallel_with_its_ranks_forked_inside_it(tmp_path, policy):
    # the candidate is itself a fork of the server; its rank 1 comes from a server the candidate starts
    res = LocalExecutor().run([job(tmp_path, policy, "dp", processes=2, total_steps=256)])[0]
    assert res["status"] == "ok" and res["env_steps"] == 256, res.get("error")
    assert (tmp_path / "dp" / "rank1.log").read_text().startswith("data-parallel rank 1 of 2, pid ")


# Runs one long candidate through a LocalExecutor and sends its worker a SIGINT once it has saved
# its first iteration. In a process of its own: SIGINT must not be ignored there (it is in a shell's
# background job, and the workers inherit that), as under a terminal's Ctrl-C.
INTERRUPT_ONE_CANDIDATE = """
import json, os, signal, sys, threading, time
import multiprocessing as mp
from pathlib import Path
from prism.personalize.executors import LocalExecutor
job = json.loads(sys.argv[1])
others = set(mp.active_children())
results = []
runner = threading.Thread(target=lambda: results.extend(LocalExecutor(poll_s=0.05).run([job])))
runner.start()
while not (Path(job["out_dir"]) / "last.pt").exists() and runner.is_alive():
    time.sleep(0.05)
for p in set(mp.active_children()) - others:
    os.kill(p.pid, signal.SIGINT)
runner.join()
print(json.dumps(results))
"""


def test_ctrl_c_in_a_candidate_leaves_no_verdict_and_it_resumes(tmp_path, policy):
    """An interrupted candidate is not recorded as failed: its next run continues from last.pt."""
    out = tmp_path / "c"
    long_job = job(tmp_path, policy, "c", total_steps=128 * 400)
    proc = subprocess.run([sys.executable, "-c", INTERRUPT_ONE_CANDIDATE, json.dumps(long_job)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=600,
                          preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert proc.returncode == 0, proc.stderr[-3000:]
    results = json.loads(proc.stdout.strip().splitlines()[-1])
    assert results and results[0]["status"] == "failed" and "exit code 130" in results[0]["error"]
    assert read_result(out) is None                 # nothing on disk says the reward failed
    before = (out / "metrics.csv").read_text().splitlines()      # a header and one row per iteration
    total = 128 * (len(before) + 1)
    resumed = LocalExecutor().run([dict(long_job, ppo=dict(long_job["ppo"], total_steps=total))])
    assert resumed[0]["status"] == "ok" and resumed[0]["env_steps"] == total
    after = (out / "metrics.csv").read_text().splitlines()
    assert after[:len(before)] == before and len(after) == len(before) + 2   # continued, not restarted


# A long candidate through a LocalExecutor in the main thread of a process that installed PRISM's
# interrupt handler, as the CLI does; a watcher thread writes the worker's pid once it has saved.
TERMINATE_DURING_A_CANDIDATE = """
import json, sys, threading, time
import multiprocessing as mp
from pathlib import Path
from prism.interrupt import install_interrupt_handler
from prism.personalize.executors import LocalExecutor
job = json.loads(sys.argv[1])
install_interrupt_handler()
def watch():
    while not (Path(job["out_dir"]) / "last.pt").exists():
        time.sleep(0.05)
    Path(sys.argv[2]).write_text(" ".join(str(p.pid) for p in mp.active_children()))
threading.Thread(target=watch, daemon=True).start()
try:
    LocalExecutor(poll_s=0.05).run([job])
except KeyboardInterrupt:
    print("interrupted", flush=True)
    raise SystemExit(130)
"""


def _running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/status").read_text().split("State:")[1].split()[0]
    except (FileNotFoundError, IndexError):
        return False
    return state not in ("Z", "X")


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads process states from /proc")
def test_sigterm_stops_the_candidates_it_started(tmp_path, policy):
    """``kill`` (SIGTERM) is an interrupt like Ctrl-C: the workers are stopped, not left training
    orphaned into the run folder, and what finished is kept."""
    long_job = job(tmp_path, policy, "c", total_steps=128 * 2000)
    pids_file = tmp_path / "pids"
    workers: list[int] = []
    proc = subprocess.Popen([sys.executable, "-c", TERMINATE_DURING_A_CANDIDATE, json.dumps(long_job),
                             str(pids_file)], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 300
        while not pids_file.exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert pids_file.exists(), proc.communicate(timeout=60)
        workers = [int(x) for x in pids_file.read_text().split()]
        assert workers and all(_running(w) for w in workers)
        proc.terminate()                                    # SIGTERM
        out, err = proc.communicate(timeout=120)
        time.sleep(1.0)
        left = [w for w in workers if _running(w)]
    finally:
        if proc.poll() is None:
            proc.kill()
        for w in workers:       # on a failure, leave no orphan training on behind the test
            if _running(w):
                os.kill(w, signal.SIGKILL)
    assert proc.returncode == 130 and "interrupted" in out, err[-3000:]
    assert not left, left
    assert read_result(tmp_path / "c") is None              # not recorded as a failed reward
    assert (tmp_path / "c" / "last.pt").exists()            # its saved progress is kept for a resume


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
