"""`prism bench sandbox`: per-call cost of SandboxedReward against the same reward called in-process.

Also ``python -m prism.bench.sandbox [--envs 256] [--calls 2000]``.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Sequence

from prism.personalize.sandbox import SandboxedReward, compile_reward, make_sample_state

BENCH_CODE = '''
def compute_reward(state):
    d = np.linalg.norm(state["eef_to_cube"], axis=-1)
    reach = 1.0 - np.tanh(5.0 * d)
    lift = np.clip(state["cube_height"] - 0.025, 0.0, 0.2) * 5.0
    return reach + lift, {"reach": reach, "lift": lift}
'''


def bench_sandbox(num_envs: int = 256, calls: int = 2000, warmup: int = 50) -> dict:
    """Mean wall time per call, in-process (the baseline) and through the sandbox worker."""
    state = make_sample_state(num_envs, seed=0)
    fn = compile_reward(BENCH_CODE)
    for _ in range(warmup):
        fn(state)
    t0 = time.perf_counter()
    for _ in range(calls):
        fn(state)
    inproc = (time.perf_counter() - t0) / calls
    with SandboxedReward(BENCH_CODE) as sb:
        for _ in range(warmup):
            sb(state)
        t0 = time.perf_counter()
        for _ in range(calls):
            sb(state)
        isolated = (time.perf_counter() - t0) / calls
    return {"num_envs": num_envs, "fields": len(state), "calls": calls,
            "in_process_us": round(inproc * 1e6, 1), "sandboxed_us": round(isolated * 1e6, 1),
            "overhead_us": round((isolated - inproc) * 1e6, 1)}


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Measure the per-call overhead of SandboxedReward.")
    ap.add_argument("--envs", type=int, default=256)
    ap.add_argument("--calls", type=int, default=2000)
    args = ap.parse_args(argv)
    print(json.dumps(bench_sandbox(args.envs, args.calls), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
