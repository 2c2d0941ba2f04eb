"""The refinement stage: PPO + BC regularizer from the imitation checkpoint (paper §3.3, Eq. 2).

Inputs: an IL checkpoint and (for gamma > 0) the demonstration dataset as the demo buffer D*.
Outputs in ``out_dir``: ``last.pt`` (resumable trainer state, written every iteration), ``policy.pt``
(the refined actor-critic), ``metrics.csv``, ``tb/``, ``config.json`` and ``summary.json``.
"""
from __future__ import annotations

import time
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import torch

from prism.evaluate import evaluate_policy
from prism.io import write_json_atomic as _write_json
from prism.policies.gmm_rnn import ActorCritic, GMMRNNConfig, GMMRNNPolicy, load_checkpoint, save_checkpoint
from prism.rl.ppo import PPOConfig, PPOTrainer, RefineError
from prism.sim.vec_env import OBS_DIM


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
        return evaluate_policy(actor, cfg.task, episodes=episodes, seed=50_000, threads=cfg.threads)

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
    save_checkpoint(out / "policy.pt", model, {"task": cfg.task, "stage": log_name,
                                                "env_steps": trainer.env_steps, "source": str(policy_path)})
    final = evaluate_policy(model.actor, cfg.task, episodes=eval_episodes, seed=90_000, threads=cfg.threads)
    summary = {
        "stage": log_name, "task": cfg.task, "success_rate": final["success_rate"],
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


def versions() -> dict:
    import mujoco

    import prism
    return {"prism": prism.__version__, "torch": torch.__version__, "mujoco": mujoco.__version__,
            "numpy": np.__version__}


def ablate(policy_path, dataset_path, out_dir, cfg: PPOConfig, eval_episodes: int = 200, progress=True) -> dict:
    """(a) PRISM refinement, (b) gamma = 0, (c) PPO from a fresh init: same budget and seeds."""
    out = Path(out_dir)
    runs = {
        "prism": dict(cfg=cfg, fresh=False),
        "no_bc": dict(cfg=replace(cfg, bc_coef=0.0), fresh=False),
        "scratch": dict(cfg=replace(cfg, bc_coef=0.0, critic_warmup_iters=0), fresh=True),
    }
    results = {}
    for name, r in runs.items():
        results[name] = refine(policy_path, out / name, r["cfg"], dataset_path, fresh=r["fresh"],
                               eval_episodes=eval_episodes, progress=progress, log_name=f"ablate-{name}")
    rows = []
    for name, s in results.items():
        for p in s["curve"]:
            rows.append({"variant": name, **p})
    import csv
    with open(out / "ablation.csv", "w", newline="") as f:
        w = csv.DictWriter(f, ["variant", "iteration", "env_steps", "train_success", "eval_success", "wall_s"])
        w.writeheader()
        w.writerows(rows)
    _plot_ablation(results, out / "ablation.png")
    summary = {name: {"success_rate": s["success_rate"], "env_steps": s["env_steps"], "wall_s": s["wall_s"]}
               for name, s in results.items()}
    _write_json(out / "ablation.json", summary)
    return summary


def _plot_ablation(results: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    for name, s in results.items():
        xs = [p["env_steps"] for p in s["curve"]]
        ys = [p["train_success"] for p in s["curve"]]
        ax.plot(xs, ys, label=f"{name} (final eval {100 * s['success_rate']:.0f} %)")
    ax.set_xlabel("env steps")
    ax.set_ylabel("training-episode success")
    ax.set_ylim(-0.02, 1.02)
    ax.legend()
    ax.set_title("Refinement ablation (PickToss)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
