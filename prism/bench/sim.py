"""`prism bench sim`: batched env throughput against raw MuJoCo stepping of the same model."""
from __future__ import annotations

import resource
import time

import numpy as np

from prism.sim import scene
from prism.sim.scene import DEFAULT_ARM
from prism.sim.vec_env import BatchedEnv


def _raw_rollout_time(env: BatchedEnv, steps: int) -> float:
    """The physical limit: the same rollout call (model, threads, states, controls), nothing else."""
    phys = env._phys.copy()
    ctrl_seq = env._ctrl_seq.copy()
    out_state = np.zeros_like(env._state_out)
    out_sens = np.zeros_like(env._sens_out)
    t0 = time.perf_counter()
    for _ in range(steps):
        env._rollout.rollout(env._models, env._datas, phys, ctrl_seq, control_spec=env.ctrl_spec,
                             nstep=scene.SUBSTEPS, skip_checks=True, state=out_state, sensordata=out_sens)
        phys[:] = out_state[:, -1]
    return time.perf_counter() - t0


def bench_sim(num_envs: int = 256, threads: int = 2, steps: int = 200, task: str = "PickToss",
              seed: int = 0, rounds: int = 3, arm: str = DEFAULT_ARM) -> dict:
    env = BatchedEnv(task, num_envs, seed=seed, threads=threads, arm=arm)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    for _ in range(10):  # warm up: diverse, moving states
        env.step(rng.uniform(-1, 1, (num_envs, 7)))
    actions = rng.uniform(-1, 1, (steps, num_envs, 7))
    env_time, raw_time = np.inf, np.inf
    # interleaved rounds, best of each: a shared machine's noise hits both measurements alike
    for _ in range(rounds):
        t0 = time.perf_counter()
        for a in actions:
            env.step(a)
        env_time = min(env_time, time.perf_counter() - t0)
        raw_time = min(raw_time, _raw_rollout_time(env, steps))
    env_sps = steps * num_envs / env_time
    limit_sps = steps * num_envs / raw_time
    return {
        "env_steps_per_s": round(env_sps, 1),
        "limit_env_steps_per_s": round(limit_sps, 1),
        "physics_steps_per_s": round(limit_sps * scene.SUBSTEPS, 1),
        "ratio_to_limit": round(env_sps / limit_sps, 3),
        "num_envs": num_envs,
        "arm": arm,
        "threads": threads,
        "substeps": scene.SUBSTEPS,
        "steps": steps,
        "rounds": rounds,
        "max_rss_mib": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
        "targets": {"env_steps_per_s": 8000, "ratio_to_limit": 0.7},
    }
