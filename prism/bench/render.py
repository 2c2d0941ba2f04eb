"""`prism bench render`: the cost of one report frame, the Panda scene against the capsule scene.

Both scenes film the same moments (the scripted expert's episode, snapshots every few steps) at the
report's frame size through their default cameras, in interleaved rounds (best of each), so a shared
machine's noise hits both alike. ``ratio_to_capsules`` above 1 means the Panda's frames cost more.
"""
from __future__ import annotations

import time

from prism.sim.scene import CAMERAS


def _snapshots(arm: str, task: str, seed: int, every: int):
    from prism.sim.render import snapshot
    from prism.sim.vec_env import BatchedEnv
    from prism.tasks.experts import ScriptedExpert

    env = BatchedEnv(task, 1, seed=seed, threads=1, autoreset=False, arm=arm)
    env.reset(seed=seed)
    expert = ScriptedExpert(task, 1)
    expert.reset()
    snaps = []
    for t in range(env.horizon):
        if t % every == 0:
            snaps.append(snapshot(env, 0))
        _, _, term, trunc, _ = env.step(expert.act(env.state))
        if term[0] or trunc[0]:
            break
    return env, snaps


def bench_render(width: int = 480, height: int = 360, task: str = "PickToss", seed: int = 0,
                 every: int = 3, rounds: int = 10) -> dict:
    # 13 moments x 10 interleaved rounds (about 12 s): fewer let one run's ratio swing by +-10 %
    # on the same host (docs/results.md, the render rows of "Benchmarks")
    from prism.sim.render import render_snapshot

    scenes = {arm: _snapshots(arm, task, seed, every) for arm in ("panda", "capsules")}
    best = dict.fromkeys(scenes, float("inf"))
    for _ in range(rounds):
        for arm, (env, snaps) in scenes.items():
            render_snapshot(env, snaps[0], None, width, height)   # the renderer exists before timing
            t0 = time.perf_counter()
            for sn in snaps:
                render_snapshot(env, sn, None, width, height)
            best[arm] = min(best[arm], (time.perf_counter() - t0) / len(snaps))
    return {"panda_ms_per_frame": round(best["panda"] * 1000, 2),
            "capsules_ms_per_frame": round(best["capsules"] * 1000, 2),
            "ratio_to_capsules": round(best["panda"] / best["capsules"], 3),
            "cameras": {arm: CAMERAS[arm][0] for arm in scenes},
            "frames": len(scenes["panda"][1]), "width": width, "height": height, "rounds": rounds,
            "targets": {"ratio_to_capsules": 1.0}}
