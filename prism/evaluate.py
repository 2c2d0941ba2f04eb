"""Seeded policy evaluation on the batched env: every env runs exactly one episode.

Running each evaluation episode to its end in its own world (no auto-reset) avoids the bias of
counting the first N finished episodes, which favours short (often successful) episodes.
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import torch

from prism.sim.vec_env import BatchedEnv
from prism.tasks.state_api import STATE_NAMES


def wilson_interval(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a binomial proportion."""
    if n == 0:
        return (0.0, 0.0)
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


class PolicyRunner:
    """Steps a recurrent policy over a batch of envs, resetting hidden state at episode starts."""

    def __init__(self, policy, num_envs: int, mode: str = "low_noise", seed: int = 0, reset_every: int | None = None):
        self.policy = policy
        self.mode = mode
        self.state = policy.initial_state(num_envs)
        self.gen = torch.Generator().manual_seed(seed)
        # robomimic's rnn_horizon: restart the memory every k steps, as in training windows of length k
        self.reset_every = reset_every if reset_every is not None else getattr(policy, "rnn_horizon", 0)
        self.t = 0

    @torch.no_grad()
    def act(self, obs: np.ndarray) -> np.ndarray:
        if self.reset_every and self.t > 0 and self.t % self.reset_every == 0:
            self.state = self.policy.initial_state(obs.shape[0])
        self.t += 1
        a, _, self.state = self.policy.step(torch.as_tensor(obs), self.state, mode=self.mode, generator=self.gen)
        return a.numpy().astype(np.float64)

    def reset(self, done: np.ndarray) -> None:
        self.state = self.policy.reset_state(self.state, torch.as_tensor(done))


def evaluate_policy(policy, task, episodes: int = 500, seed: int = 10_000, max_envs: int = 256,
                    mode: str = "low_noise", threads: int | None = None, extra_terms=None,
                    reset_every: int | None = None, final_states_path: str | Path | None = None) -> dict:
    """Success rate (+ 95 % CI), per-metric rates, failure modes and episode lengths.

    ``task``: a task name or a TaskSpec (a personalized task). ``extra_terms``: list of (name, fn,
    weight, has_components) reward terms to add (for reporting personalized reward components).
    ``reset_every``: restart the policy's memory every k steps (robomimic's rnn_horizon); None uses
    the policy's own setting. ``final_states_path``: also write every episode's last state (the
    state API's fields, episode aggregates included) to this ``.npz``: what a person watching the
    rollouts saw, which any intent's predicate can be evaluated on later (:func:`load_final_states`)."""
    from prism.tasks.specs import get_task
    task = get_task(task)
    policy.eval()
    t0 = time.perf_counter()
    per_episode: dict[str, list] = {}
    final_states: dict[str, list] = {}
    done_eps = 0
    batch_seed = seed
    while done_eps < episodes:
        n = min(max_envs, episodes - done_eps)
        env = BatchedEnv(task, n, seed=batch_seed, threads=threads, autoreset=False)
        obs, _ = env.reset(seed=batch_seed)
        for name, fn, w, comp in (extra_terms or []):
            env.reward_manager.add_term(name, fn, w, has_components=comp)
        runner = PolicyRunner(policy, n, mode=mode, seed=batch_seed, reset_every=reset_every)
        finished = np.zeros(n, bool)
        for _ in range(env.horizon):
            a = runner.act(obs)
            # a finished world is not stepped again: its episode is counted, so it would only cost
            obs, _, _, _, info = env.step(a, active=~finished)
            if "episode" in info:
                rows = info["final_rows"]
                new = ~finished[rows]
                if final_states_path is not None:
                    for k in STATE_NAMES:
                        final_states.setdefault(k, []).extend(np.asarray(env.state[k])[rows][new])
                ep = info["episode"]
                for k, v in ep.items():
                    if isinstance(v, dict):
                        for kk, vv in v.items():
                            per_episode.setdefault(f"{k}/{kk}", []).extend(np.asarray(vv)[new].tolist())
                    else:
                        per_episode.setdefault(k, []).extend(np.asarray(v)[new].tolist())
                finished[rows] = True
            if finished.all():
                break
        done_eps += n
        batch_seed += 7919
    if final_states_path is not None:
        from prism.io import write_npz_atomic
        write_npz_atomic(final_states_path, {k: np.asarray(v) for k, v in final_states.items()})
    return summarize_episodes(per_episode, task.name, episodes, time.perf_counter() - t0, seed, mode)


def load_final_states(path: str | Path) -> dict[str, np.ndarray]:
    """The episodes' last states written by :func:`evaluate_policy` (``final_states_path``)."""
    with np.load(path) as f:
        return {k: f[k] for k in f.files}


def summarize_episodes(per_episode: dict, task: str, episodes: int, wall_s: float, seed: int, mode: str) -> dict:
    succ = np.asarray(per_episode.get("success", []), dtype=bool)
    lo, hi = wilson_interval(int(succ.sum()), len(succ))
    out = {
        "task": task, "episodes": int(len(succ)), "seed": seed, "mode": mode,
        "success_rate": float(succ.mean()) if len(succ) else 0.0,
        "success_ci95": [round(lo, 4), round(hi, 4)],
        "metrics": {}, "failure_modes": {}, "reward_terms": {},
        "episode_length": {}, "wall_s": round(wall_s, 2),
    }
    for k, v in per_episode.items():
        arr = np.asarray(v, dtype=np.float64)
        if k.startswith("failure_modes/"):
            out["failure_modes"][k.split("/", 1)[1]] = float(arr.mean())
        elif k.startswith("reward_terms/"):
            out["reward_terms"][k.split("/", 1)[1]] = float(arr.mean())
        elif k == "length":
            out["episode_length"] = {"mean": float(arr.mean()), "min": int(arr.min()), "max": int(arr.max())}
        elif k == "max_tilt":
            out["metrics"]["max_tilt_deg_mean"] = float(np.degrees(arr).mean())
        else:
            out["metrics"][k] = float(arr.mean())
    return out


def write_summary(summary: dict, out_dir: str | Path) -> Path:
    from prism.io import write_json_atomic
    return write_json_atomic(Path(out_dir) / "summary.json", summary)


def format_summary(s: dict) -> str:
    lo, hi = s["success_ci95"]
    lines = [f"{s['task']}: success {100 * s['success_rate']:.1f} % "
             f"(95 % CI {100 * lo:.1f}-{100 * hi:.1f}) over {s['episodes']} episodes"]
    for k, v in s["metrics"].items():
        if k != "success":
            lines.append(f"  {k}: {v:.3f}")
    if s["failure_modes"]:
        lines.append("  failure modes: " + ", ".join(f"{k} {100 * v:.0f} %" for k, v in s["failure_modes"].items()))
    if s["episode_length"]:
        lines.append(f"  episode length: mean {s['episode_length']['mean']:.1f} steps")
    return "\n".join(lines)
