"""Automated feedback (Eureka's "reward reflection") built from a trained candidate's statistics.

The text has two parts: a readable report (success and constraint rates, failure modes seen in the
evaluation rollouts, each reward component's max / mean / min over ~10 training checkpoints, as
Eureka reports them) and a block of machine-readable lines that the offline author parses
(format in docs/offline_author.md).
"""
from __future__ import annotations

import numpy as np


def subsample(v: list[float], n: int = 10) -> list[float]:
    if len(v) <= n:
        return list(v)
    idx = np.linspace(0, len(v) - 1, n).round().astype(int)
    return [v[i] for i in idx]


def build_reflection(result: dict, code: str, episodes: int, iteration: int, intent=None) -> str:
    """``intent``: the prism.intent.Intent success was measured against; its goal's and each
    constraint's rate are reported (without one, PickPlaceUpright's place and upright rates)."""
    m = result.get("metrics", {})
    fm = result.get("failure_modes", {})
    success = float(result.get("fitness", 0.0))
    lines = [
        f"Iteration {iteration}: we trained a policy with the reward function below for "
        f"{result.get('env_steps', 0):,} env steps and evaluated it on {episodes} seeded episodes.",
    ]
    if intent is None:
        lines.append(f"Task success rate: {success:.3f}; place success: {m.get('place_success', 0.0):.3f}; "
                     f"upright (tilt <= 15 deg at every step): {m.get('upright_success', 0.0):.3f}.")
    else:
        lines.append(f"Task success rate (the goal and every constraint): {success:.3f}.")
        lines.append(f"Goal, {intent.goal.describe()}: {m.get(intent.goal.metric, 0.0):.3f}.")
        for c in intent.constraints:
            lines.append(f"Constraint, {c.describe()}: {m.get(c.metric, 0.0):.3f}.")
    if "max_tilt_deg_mean" in m:
        lines.append(f"Mean of the largest cube tilt per episode: {m['max_tilt_deg_mean']:.1f} deg.")
    if fm:
        lines.append("Failure modes seen in the evaluation rollouts (fraction of episodes): "
                     + ", ".join(f"{k} {v:.2f}" for k, v in sorted(fm.items(), key=lambda kv: -kv[1])))
    curves = result.get("term_curves", {})
    if curves:
        lines.append("Reward components during training (per-episode sums at ~10 checkpoints):")
        for name, vals in curves.items():
            vals = subsample([float(x) for x in vals])
            if not vals:
                continue
            lines.append(f"  {name}: {['%.3g' % x for x in vals]}  max {max(vals):.3g}  "
                         f"mean {float(np.mean(vals)):.3g}  min {min(vals):.3g}")
    lines += [
        "Please analyse this feedback and write an improved reward function. If the success rate is near "
        "zero, rewrite the reward; if a component's values barely change, rescale it or drop it; if a "
        "component dominates the others, shrink its weight.",
        "",
        "# machine-readable",
        f"success {success:.4f}",
        f"place_success {m.get('place_success', 0.0):.4f}",
        f"upright_success {m.get('upright_success', 0.0):.4f}",
    ]
    for c in (intent.constraints if intent is not None else []):
        lines.append(f"constraint {c.name} {m.get(c.metric, 0.0):.4f}")
    for k, v in fm.items():
        lines.append(f"failure_mode {k} {float(v):.4f}")
    for name, vals in curves.items():
        if vals:
            short = name.split("/", 1)[-1]
            lines.append(f"component {short} mean {float(np.mean(subsample(vals))):.4f}")
    return "\n".join(lines)
