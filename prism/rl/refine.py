"""The refinement stage: PPO + BC regularizer from the imitation checkpoint (paper §3.3, Eq. 2).

Inputs: an IL checkpoint and (for gamma > 0) the demonstration dataset as the demo buffer D*.
Outputs in ``out_dir``: ``last.pt`` (resumable trainer state, written every iteration), ``policy.pt``
(the refined actor-critic), ``metrics.csv``, ``tb/``, ``config.json`` and ``summary.json``.
"""
from __future__ import annotations

import csv
import json
import time
from contextlib import contextmanager
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import torch

from prism.evaluate import evaluate_policy
from prism.io import write_json_atomic as _write_json
from prism.policies.gmm_rnn import ActorCritic, GMMRNNConfig, GMMRNNPolicy, load_checkpoint, save_checkpoint
from prism.rl.ppo import PPOConfig, PPOTrainer, RefineError
from prism.sim.vec_env import OBS_DIM, OBS_KEYS
from prism.tasks.specs import get_task


def load_actor_critic(policy_path: str | Path, task: str | None = None) -> tuple[ActorCritic, dict]:
    """An IL checkpoint (actor only: a fresh critic is attached) or a refined one (actor-critic)."""
    from prism.policies.gmm_rnn import CheckpointError
    try:
        model, meta = load_checkpoint(policy_path, expected_obs_dim=OBS_DIM)
    except CheckpointError as exc:
        raise RefineError(str(exc)) from exc
    if isinstance(model, ActorCritic):
        return model, meta
    return ActorCritic.from_policy(model), meta


def fresh_actor_critic(obs_dim: int, demo_dataset=None, policy_cfg: dict | None = None) -> ActorCritic:
    """PPO from scratch (ablation / eureka-only): same architecture, random weights, demo obs stats."""
    cfg = GMMRNNConfig.from_dict({"obs_dim": obs_dim, **(policy_cfg or {})})
    actor = GMMRNNPolicy(cfg)
    if demo_dataset is not None:
        actor.set_normalization(*demo_dataset.obs_stats())
    return ActorCritic.from_policy(actor, copy_actor=False)


def load_demo_buffer(dataset_path, seq_length: int = 10, segments=()):
    """The demo buffer D*: one dataset path, or a list (the first is the main file, e.g. the source
    demos, the others are appended, e.g. augmented demos)."""
    if dataset_path is None:
        return None
    from prism.il.dataset import DatasetError, SequenceDataset
    paths = [dataset_path] if isinstance(dataset_path, (str, Path)) else list(dataset_path)
    try:
        return SequenceDataset(paths[0], seq_length=seq_length, filter_key="train", successful_only=True,
                               extra_paths=paths[1:], segments=tuple(segments) or None)
    except DatasetError as exc:
        raise RefineError(f"demo buffer: {exc}") from exc


def refine(policy_path: str | Path | None, out_dir: str | Path, cfg: PPOConfig, dataset_path=None,
           fresh: bool = False, resume: bool = True, eval_episodes: int = 500, progress: bool = True,
           extra_terms: list | None = None, log_name: str = "refine", policy_cfg: dict | None = None) -> dict:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    demos = load_demo_buffer(dataset_path, segments=cfg.bc_segments) if (cfg.bc_coef > 0 or fresh) else None
    if fresh:
        stats = load_demo_buffer(dataset_path) if cfg.bc_segments else demos
        if policy_cfg is None and policy_path is not None:  # the ablation: that policy's architecture, random weights
            policy_cfg = {k: v for k, v in load_actor_critic(policy_path)[0].config.to_dict().items() if k != "obs_dim"}
        model, meta = fresh_actor_critic(OBS_DIM, stats, policy_cfg), {"source": "fresh"}
        if cfg.bc_coef == 0:
            demos = None
    else:
        if policy_path is None:
            raise RefineError("refine needs --policy (an imitation checkpoint) unless fresh=True")
        model, meta = load_actor_critic(policy_path)
    _write_json(out / "config.json", {"ppo": asdict(cfg), "policy": str(policy_path), "dataset": str(dataset_path),
                                      "fresh": fresh, "policy_config": model.config.to_dict()})

    def eval_fn(actor, episodes=cfg.eval_episodes):
        with all_cores(cfg):
            return evaluate_policy(actor, cfg.task_spec(), episodes=episodes, seed=50_000, threads=cfg.cores)

    trainer = PPOTrainer(model, cfg, out, demo_dataset=demos, extra_terms=extra_terms, eval_fn=eval_fn,
                         progress=progress, log_name=log_name)
    last = out / "last.pt"
    if last.exists():
        if not resume:
            raise RefineError(f"{last} exists: pass resume=True (--resume) to continue or use a new --out")
        trainer.load(last)
        if progress:
            print(f"[{log_name}] resumed at iteration {trainer.iteration} ({trainer.env_steps:,} env steps)")
    result = trainer.train()
    model.actor.set_std_bounds(cfg.std_min, cfg.std_max)
    # the observation layout: the start checkpoint's (IL: the dataset's keys), else the env's
    obs_keys = list(meta.get("obs_keys") or OBS_KEYS)
    task = cfg.task_spec()
    save_checkpoint(out / "policy.pt", model, {"task": task.name, "stage": log_name, "obs_keys": obs_keys,
                                                "env_steps": trainer.env_steps, "source": str(policy_path),
                                                **({"intent": cfg.intent} if cfg.intent else {})})
    with all_cores(cfg):
        final = evaluate_policy(model.actor, task, episodes=eval_episodes, seed=90_000, threads=cfg.cores,
                                final_states_path=out / "episodes.npz")
    summary = {
        "stage": log_name, "task": task.name, "success_rate": final["success_rate"],
        "success_ci95": final["success_ci95"], "evaluation": final,
        "env_steps": trainer.env_steps, "iterations": trainer.iteration,
        "train_wall_s": result["wall_s"], "wall_s": round(time.perf_counter() - t0 + 0.0, 2),
        "curve": [{k: r.get(k) for k in ("iteration", "env_steps", "train_success", "eval_success", "wall_s")}
                  for r in trainer.history],
        "bc_coef": cfg.bc_coef, "fresh": fresh, "seed": cfg.seed,
        "policy": str(out / "policy.pt"), "versions": versions(),
    }
    _write_json(out / "summary.json", summary)
    return summary


@contextmanager
def all_cores(cfg: PPOConfig):
    """PyTorch on every core the training holds (its ranks' together), as evaluations run in rank 0
    alone while the other ranks wait."""
    before = torch.get_num_threads()
    torch.set_num_threads(cfg.torch_threads * cfg.processes)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def versions() -> dict:
    import mujoco

    import prism
    return {"prism": prism.__version__, "torch": torch.__version__, "mujoco": mujoco.__version__,
            "numpy": np.__version__}


ABLATION_VARIANTS = ("prism", "no_bc", "scratch")
ABLATION_REACH = 0.95   # "fast" = env steps until the periodic evaluation first reaches this success


def ablate(policy_path, dataset_path, out_dir, cfg: PPOConfig, seeds: int = 1, eval_episodes: int = 200,
           progress=True) -> dict:
    """(a) PRISM refinement, (b) gamma = 0, (c) PPO from a fresh init: same budget, for seeds
    ``cfg.seed`` .. ``cfg.seed + seeds - 1``. Each run lives in ``out/<variant>/seed<k>`` and resumes
    (a finished one is read back, not re-evaluated). Writes ``ablation.csv`` (every iteration of every
    run), ``ablation.png`` (mean over seeds) and ``ablation.json`` (per variant: final success mean,
    std and per seed, env steps to the first periodic evaluation >= ABLATION_REACH)."""
    if seeds < 1:
        raise RefineError(f"--seeds must be >= 1, got {seeds}")
    out = Path(out_dir)
    variants = {
        "prism": dict(cfg=cfg, fresh=False),
        "no_bc": dict(cfg=replace(cfg, bc_coef=0.0), fresh=False),
        "scratch": dict(cfg=replace(cfg, bc_coef=0.0, critic_warmup_iters=0), fresh=True),
    }
    results: dict[str, list[dict]] = {name: [] for name in variants}
    for seed in range(cfg.seed, cfg.seed + seeds):
        for name, v in variants.items():
            run_cfg = replace(v["cfg"], seed=seed)
            run_dir = out / name / f"seed{seed}"
            s = _finished_summary(run_dir, run_cfg)
            if s is None:
                s = refine(policy_path, run_dir, run_cfg, dataset_path, fresh=v["fresh"],
                           eval_episodes=eval_episodes, progress=progress, log_name=f"ablate-{name}-s{seed}")
            results[name].append(s)
    with open(out / "ablation.csv", "w", newline="") as f:
        w = csv.DictWriter(f, ["variant", "seed", "iteration", "env_steps", "train_success", "eval_success", "wall_s"])
        w.writeheader()
        for name, runs in results.items():
            for s in runs:
                w.writerows({"variant": name, "seed": s["seed"], **p} for p in s["curve"])
    _plot_ablation(results, out / "ablation.png", warmup_steps=get_task(cfg.task).horizon * cfg.num_envs)
    summary = {name: _ablation_row(runs) for name, runs in results.items()}
    summary["reach"] = ABLATION_REACH
    _write_json(out / "ablation.json", summary)
    return summary


def _finished_summary(run_dir: Path, cfg: PPOConfig) -> dict | None:
    """A finished run's summary.json when it matches this variant's budget and seed, else None."""
    path = run_dir / "summary.json"
    if not path.exists():
        return None
    try:
        s = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise RefineError(f"ablation: cannot read {path}: {exc}. Remove {run_dir} to redo that run.") from exc
    steps = -(-cfg.total_steps // cfg.steps_per_iter) * cfg.steps_per_iter
    if (s.get("seed"), s.get("env_steps"), s.get("bc_coef")) != (cfg.seed, steps, cfg.bc_coef):
        raise RefineError(f"ablation: {run_dir} holds another run (seed {s.get('seed')}, {s.get('env_steps')} "
                          f"steps, bc_coef {s.get('bc_coef')}; expected {cfg.seed}, {steps}, {cfg.bc_coef}): "
                          f"use another --out")
    return s


def _steps_to_reach(curve: list[dict], level: float) -> int | None:
    return next((p["env_steps"] for p in curve if p.get("eval_success") is not None
                 and p["eval_success"] >= level), None)


def _ablation_row(runs: list[dict]) -> dict:
    succ = np.array([s["success_rate"] for s in runs])
    reach = [_steps_to_reach(s["curve"], ABLATION_REACH) for s in runs]
    got = [r for r in reach if r is not None]
    return {"success_mean": float(succ.mean()), "success_std": float(succ.std()),
            "success_per_seed": succ.tolist(), "seeds": [s["seed"] for s in runs],
            "env_steps": runs[0]["env_steps"], "wall_s_mean": float(np.mean([s["wall_s"] for s in runs])),
            "steps_to_reach_per_seed": reach,
            "steps_to_reach_mean": float(np.mean(got)) if got else None, "seeds_reached": len(got)}


def _plot_ablation(results: dict[str, list[dict]], path: Path, warmup_steps: int = 0) -> None:
    """Training-episode success, mean over seeds (band: min-max), and the periodic evaluations.
    Iterations before one horizon of steps are left out: only short episodes can have ended by then
    (a success spike no policy had), and iterations in which no episode ended (NaN) are skipped."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for name, runs in results.items():
        n = min(len(s["curve"]) for s in runs)
        xs = np.array([p["env_steps"] for p in runs[0]["curve"][:n]])
        ys = np.array([[p["train_success"] for p in s["curve"][:n]] for s in runs], dtype=float)
        keep = (xs >= warmup_steps) & np.isfinite(ys).all(0)
        xs, ys = xs[keep], ys[:, keep]
        final = np.mean([s["success_rate"] for s in runs])
        line, = ax.plot(xs, ys.mean(0), label=f"{name} (final eval {100 * final:.1f} %, {len(runs)} seed(s))")
        if len(runs) > 1:
            ax.fill_between(xs, ys.min(0), ys.max(0), color=line.get_color(), alpha=0.2)
        ev = [(p["env_steps"], p["eval_success"]) for s in runs for p in s["curve"] if p.get("eval_success") is not None]
        if ev:
            ex, ey = zip(*ev)
            ax.scatter(ex, ey, s=10, marker="x", color=line.get_color())
    ax.set_xlabel("env steps")
    ax.set_ylabel("success (line: training episodes, x: evaluation)")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(fontsize=8)
    ax.set_title("Refinement ablation (PickToss)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
