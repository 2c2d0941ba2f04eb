"""`prism compare`: the paper's Figure 3 and its table, PRISM hybrid vs auto vs eureka-only over seeds.

Each seed is a whole `prism run` (``OUT/seed<k>``, which already holds the hybrid personalization),
plus an auto and an eureka-only personalization from the same refined checkpoint with the same budget
and seed (``OUT/seed<k>/personalize_<mode>``). Every part resumes: finished parts are read back from
their ``summary.json``, so an interrupted compare continues where it stopped. ``--jobs N`` trains N
parts at once, each in its own process (``prism.compare_jobs``).

Outputs: ``compare.json`` (the table, per-seed numbers, learned markers), ``compare.md`` (the table for
people) and ``figure3.png`` (place and upright success versus personalization env steps), rewritten
after every finished seed over the seeds finished so far.
"""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from prism.io import write_json_atomic
from prism.pipeline import PipelineError, personalize_stage, preset_config, read_stage_json, run_pipeline

MODES = ("hybrid", "auto", "eureka-only")
# The paper: "Policies are deemed learned when the total episode reward remains stable for a sustained
# interval of training steps." Here: a rolling window of LEARNED_WINDOW_FRACTION of the budget in which
# the smoothed total episode reward stays within LEARNED_TOL of the window's mean magnitude.
LEARNED_WINDOW_FRACTION = 0.1
LEARNED_TOL = 0.15
SMOOTH = 5   # PPO iterations in the moving average before the stability test


# ------------------------------------------------------------------ training curves
def training_curve(personalize_dir: str | Path) -> dict[str, list[float]]:
    """The personalization's training history as one curve over its env steps.

    Iteration i's chosen candidate fine-tuned from the best policy so far, so its per-PPO-iteration rows
    (``iter_*/[retry_*/]cand_*/train/metrics.csv``) are concatenated in order, each offset by the env
    steps spent before it. ``reward`` is the total episode reward (the sum of the top-level reward
    terms); place and upright success are measured on the training rollouts. Each candidate's rows
    before one horizon of steps has passed are left out: the only episodes that can have finished by
    then are the short ones, so they read as spikes of success that no policy had.
    """
    from prism.sim import vec_env  # noqa: F401  (imports the task specs in their required order)
    from prism.tasks.specs import get_task
    pdir = Path(personalize_dir)
    summary = read_stage_json(pdir / "summary.json", pdir.name)
    curve: dict[str, list[float]] = {"env_steps": [], "reward": [], "place_success": [], "upright_success": []}
    offset = 0.0
    for row in summary.get("metrics_per_iteration") or []:
        it, cand = int(row["iteration"]) - 1, int(row.get("candidate", 0))
        found = sorted((pdir / f"iter_{it:03d}").glob(f"**/cand_{cand}/train/metrics.csv"))
        last_steps = 0.0
        if found:
            try:
                cfg = json.loads((found[-1].parent / "config.json").read_text())["ppo"]
                warmup = get_task(cfg["task"]).horizon * cfg["num_envs"]
                with open(found[-1], newline="") as fh:
                    rows = list(csv.DictReader(fh))
                if rows and "env_steps" not in rows[0]:
                    raise KeyError("env_steps")
            except (OSError, ValueError, KeyError, TypeError, csv.Error) as exc:
                raise PipelineError(f"{pdir.name}: cannot read the training log {found[-1]} or its config.json: "
                                    f"{type(exc).__name__}: {exc}") from exc
            for r in rows:
                if _num(r["env_steps"]) <= warmup:
                    continue
                terms = [_num(v) for k, v in r.items() if k.startswith("term/") and k.count("/") == 1]
                terms = [t for t in terms if not math.isnan(t)]
                if not terms:
                    continue   # no episode finished in this PPO iteration
                last_steps = _num(r["env_steps"])
                curve["env_steps"].append(offset + last_steps)
                curve["reward"].append(float(sum(terms)))
                curve["place_success"].append(_nan_to(_num(r.get("place_success")), 0.0))
                curve["upright_success"].append(_nan_to(_num(r.get("upright_success")), 0.0))
        offset = float(row.get("env_steps", offset + last_steps))
    return curve


def _num(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return float("nan")


def _nan_to(x: float, fill: float) -> float:
    return fill if math.isnan(x) else x


def learned_step(steps: list[float], reward: list[float], window_steps: float, tol: float = LEARNED_TOL,
                 smooth: int = SMOOTH) -> float | None:
    """First env step from which the smoothed total episode reward stays stable for ``window_steps``.

    Stable: over the window, max - min <= tol * max(|mean|, 1e-6). None when no such window exists
    (the policy never settled within the budget).
    """
    if len(reward) < 2:
        return None
    k = max(1, min(smooth, len(reward)))
    sm = _smooth(reward, k)[k - 1:]        # drop the padded start: sm[j] averages reward[j : j + k]
    st = np.asarray(steps, dtype=float)[k - 1:]
    for i in range(len(sm)):
        j = int(np.searchsorted(st, st[i] + window_steps, side="left"))
        if j >= len(sm):
            return None   # the rest of the curve is shorter than the window
        seg = sm[i:j + 1]
        if seg.max() - seg.min() <= tol * max(abs(seg.mean()), 1e-6):
            return float(st[i])
    return None


# ------------------------------------------------------------------ the table
def compare_table(per_seed: list[dict]) -> dict:
    """Mean +- std over seeds of each stage's success and wall time, and of the steps to "learned"."""
    def stats(vals):
        vals = [v for v in vals if v is not None]
        if not vals:
            return {"mean": None, "std": None, "values": [], "n": 0}
        return {"mean": float(np.mean(vals)), "std": float(np.std(vals)), "values": vals, "n": len(vals)}

    success = {k: stats([r["success"].get(k) for r in per_seed]) for k in ("il", "refine", *MODES)}
    keys = sorted({k for r in per_seed for k in r["wall_s"]}, key=_stage_order)
    wall = {k: stats([r["wall_s"].get(k) for r in per_seed]) for k in keys}
    for stage in ("il", "refine"):
        success[f"{stage}_on_personalization_task"] = stats([r.get("levels", {}).get(stage, {}).get("success")
                                                             for r in per_seed])
    learned = {m: stats([r["learned_step"].get(m) for r in per_seed]) for m in MODES}
    for m in MODES:
        learned[m]["seeds_learned"] = sum(r["learned_step"].get(m) is not None for r in per_seed)
    return {"success": success, "wall_s": wall, "learned_env_steps": learned}


def _stage_order(k: str) -> int:
    order = ["startup", "demos", "augment", "il", "refine", "hybrid", "auto", "eureka-only"]
    return order.index(k) if k in order else len(order)


def write_compare_md(summary: dict, path: Path) -> None:
    t = summary["table"]

    def pct(s):
        return "-" if s["mean"] is None else f"{100 * s['mean']:.1f} ± {100 * s['std']:.1f} %"

    done, asked = summary.get("seeds_finished", summary["seeds"]), summary["seeds"]
    seeds = f"{asked} seeds" if done == asked else f"{done} of {asked} seeds finished"
    lines = [f"# PRISM compare: preset `{summary['preset']}`, {seeds}", "",
             "| stage | success (mean ± std) | per seed | wall time (mean ± std) |", "|---|---|---|---|"]
    names = {"il": "IL only (PickToss)", "refine": "refined, PPO + BC (PickToss)",
             "il_on_personalization_task": "IL only on PickPlaceUpright",
             "refine_on_personalization_task": "refined on PickPlaceUpright (where personalization starts)",
             "hybrid": "personalized: PRISM hybrid",
             "auto": "personalized: auto (no human)", "eureka-only": "personalized: eureka-only (from scratch)"}
    for k, label in names.items():
        s, w = t["success"].get(k), t["wall_s"].get(k)
        if s is None or not s["values"]:
            continue
        per = ", ".join(f"{100 * v:.1f}" for v in s["values"])
        wt = "-" if not w or w["mean"] is None else f"{w['mean'] / 60:.1f} ± {w['std'] / 60:.1f} min"
        lines.append(f"| {label} | {pct(s)} | {per} | {wt} |")
    lines += ["", "Steps to \"learned\" (total episode reward stable for "
              f"{int(100 * LEARNED_WINDOW_FRACTION)} % of the personalization budget, within "
              f"{int(100 * LEARNED_TOL)} %):", "", "| mode | env steps (mean ± std) | seeds that settled |",
              "|---|---|---|"]
    modes = summary.get("modes", MODES)
    for m in modes:
        s = t["learned_env_steps"][m]
        v = "-" if s["mean"] is None else f"{s['mean'] / 1e6:.2f} M ± {s['std'] / 1e6:.2f} M"
        lines.append(f"| {m} | {v} | {s['seeds_learned']} of {done} |")
    verdicts = [f"Hybrid beats auto (mean): **{summary['hybrid_beats_auto']}**." if "auto" in modes else "",
                f"Eureka-only fails (mean < 10 %): **{summary['eureka_only_fails']}**." if "eureka-only" in modes
                else ""]
    left_out = [m for m in MODES if m not in modes]
    if left_out:
        verdicts.append(f"Not run: {', '.join(left_out)} (--modes).")
    lines += ["", " ".join(v for v in verdicts if v), "", "![Figure 3](figure3.png)", ""]
    path.write_text("\n".join(lines))


# ------------------------------------------------------------------ Figure 3
def plot_figure3(per_seed: list[dict], path: Path) -> None:
    """Place and upright success versus env steps, mean over seeds (band: std), learned markers."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    colors = {"hybrid": "tab:green", "auto": "tab:blue", "eureka-only": "tab:red"}
    for ax, key, title in ((axes[0], "place_success", "place goal"), (axes[1], "upright_success", "upright")):
        for mode, col in colors.items():
            curves = [r["curves"].get(mode) for r in per_seed]
            curves = [c for c in curves if c and c["env_steps"]]
            if not curves:
                continue
            grid = np.linspace(0, min(c["env_steps"][-1] for c in curves), 200)
            ys = np.array([np.interp(grid, c["env_steps"], _smooth(c[key])) for c in curves])
            mean, std = ys.mean(0), ys.std(0)
            ax.plot(grid, mean, "-", color=col, label=mode, zorder=3 if mode == "hybrid" else 2)
            ax.fill_between(grid, mean - std, mean + std, color=col, alpha=0.15)
            # evaluation after each iteration (deterministic policy, fitness episodes)
            ev = [r["evals"].get(mode) or [] for r in per_seed]
            n = min((len(e) for e in ev), default=0)
            if n:
                ex = np.mean([[row["env_steps"] for row in e[:n]] for e in ev], axis=0)
                ey = np.mean([[row[key] for row in e[:n]] for e in ev], axis=0)
                ax.plot(ex, ey, "x", color=col, alpha=0.7)
            marks = [r["learned_step"].get(mode) for r in per_seed]
            marks = [m for m in marks if m is not None]
            if marks:
                mx = float(np.mean(marks))
                ax.plot(mx, float(np.interp(mx, grid, mean)), "o", color=col, markersize=10,
                        markeredgecolor="black")
        for stage, style in (("il", ":"), ("refine", "--")):
            lv = [r.get("levels", {}).get(stage, {}).get(key) for r in per_seed]
            lv = [v for v in lv if v is not None]
            if lv:
                ax.axhline(float(np.mean(lv)), color="gray", linestyle=style, linewidth=1,
                           label={"il": "IL only", "refine": "refined (start)"}[stage])
        ax.set(xlabel="env steps (personalization)", ylabel=f"{title} success", ylim=(-0.02, 1.02),
               title=f"{title}: line = training rollouts, x = evaluation, dot = learned")
        ax.title.set_fontsize(9)
        ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _smooth(v: list[float], k: int = SMOOTH) -> np.ndarray:
    """Trailing moving average over ``k`` points, the same length as ``v`` (the start is padded)."""
    a = np.asarray(v, dtype=float)
    if len(a) < k:
        return a
    pad = np.concatenate([np.full(k - 1, a[0]), a])
    return np.convolve(pad, np.ones(k) / k, mode="valid")


# ------------------------------------------------------------------ the command
LEVELS_FILE = "levels_PickPlaceUpright.json"


def personalization_task_levels(base: Path, run_summary: dict, episodes: int, seed: int) -> dict:
    """The IL-only and refined policies on the personalization task: the levels the curves start from.

    Written once to ``base/levels_PickPlaceUpright.json`` (a compare that resumes reads it back).
    """
    path = base / LEVELS_FILE
    if path.exists():
        return read_stage_json(path, "compare levels")
    from prism.evaluate import evaluate_policy
    from prism.policies.gmm_rnn import load_checkpoint
    from prism.sim.vec_env import OBS_DIM
    levels = {}
    for stage in ("il", "refine"):
        model, _ = load_checkpoint(run_summary[stage]["policy"], expected_obs_dim=OBS_DIM)
        ev = evaluate_policy(getattr(model, "actor", model), "PickPlaceUpright", episodes=episodes,
                             seed=123_456 + seed)
        levels[stage] = {"success": ev["success_rate"], "place_success": ev["metrics"].get("place_success", 0.0),
                         "upright_success": ev["metrics"].get("upright_success", 0.0), "episodes": ev["episodes"]}
    write_json_atomic(path, levels)
    return levels


def seed_record(seed: int, run_summary: dict, mode_dirs: dict[str, Path], levels: dict | None = None) -> dict:
    """One seed's numbers from its run summary and its three personalization folders."""
    rec = {"seed": seed, "success": {"il": run_summary["il"]["success_rate"],
                                     "refine": run_summary["refine"]["success_rate"]},
           "wall_s": {k: v for k, v in run_summary.get("stage_wall_s", {}).items() if k != "personalize"},
           "curves": {}, "evals": {}, "learned_step": {}, "levels": levels or {}}
    for mode, mdir in mode_dirs.items():
        ms = read_stage_json(mdir / "summary.json", f"personalize ({mode})")
        rec["success"][mode] = ms["success_rate"]
        rec["wall_s"][mode] = ms.get("wall_s")
        rec["evals"][mode] = ms.get("metrics_per_iteration") or []
        curve = training_curve(mdir)
        rec["curves"][mode] = curve
        budget = curve["env_steps"][-1] if curve["env_steps"] else 0.0
        rec["learned_step"][mode] = learned_step(curve["env_steps"], curve["reward"],
                                                 LEARNED_WINDOW_FRACTION * budget)
    return rec


def run_compare(preset: str = "default", out: str = "runs/compare", seeds: int = 3, progress: bool = True,
                modes: tuple[str, ...] = MODES, jobs: int = 1) -> dict:
    """PRISM hybrid vs auto vs eureka-only (plus the IL-only level) over seeds, same budgets.
    ``modes`` picks the arms (hybrid always: it is each seed's ``prism run``); eureka-only is the
    dearest (a fresh policy through the whole budget, every episode to its time limit). ``jobs`` > 1
    trains that many parts at once, each in its own process with an equal share of the cores
    (prism.compare_jobs): the same parts in less wall time."""
    if seeds < 1:
        raise PipelineError(f"--seeds {seeds}: a comparison needs at least one seed (the paper's needs >= 3)")
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise PipelineError(f"--jobs {jobs!r}: the parts trained at once must be a whole number >= 1")
    modes = check_modes(modes)
    out_p = Path(out)
    for s in range(seeds):
        check_seed_dir(out_p, preset, s)
    if jobs > 1:
        from prism.compare_jobs import run_parts_in_parallel
        per_seed = []

        def seed_done(s: int, summ: dict) -> None:
            per_seed.append(finish_seed(out_p, preset, s, summ, modes))
            per_seed.sort(key=lambda r: r["seed"])
            write_outputs(per_seed, preset, seeds, out_p, modes)

        run_parts_in_parallel(out_p, preset, seeds, modes, jobs, seed_done, progress=progress)
        summary = write_outputs(per_seed, preset, seeds, out_p, modes)
    else:
        per_seed = []
        for s in range(seeds):
            summ = seed_run(out_p, preset, s, progress)
            for mode in modes[1:]:
                mode_arm(out_p, preset, s, mode, summ["refine"]["policy"], progress)
            per_seed.append(finish_seed(out_p, preset, s, summ, modes))
            # a comparison runs for hours: its table and figure are there after every seed, not only the last
            summary = write_outputs(per_seed, preset, seeds, out_p, modes)
    if progress:
        print((out_p / "compare.md").read_text())
    return {k: v for k, v in summary.items() if k != "per_seed"}


def check_seed_dir(out_p: Path, preset: str, s: int) -> None:
    """A seed folder that already holds a run must hold this comparison's (preset, seed)."""
    base = out_p / f"seed{s}"
    if (base / "run_config.json").exists():
        rc = read_stage_json(base / "run_config.json", f"seed{s}")
        if rc.get("preset") != preset or rc.get("seed") != s:
            raise PipelineError(f"{base} holds a run with preset {rc.get('preset')!r} and seed {rc.get('seed')!r}, "
                                f"not preset {preset!r} and seed {s}: use another --out, or move it away")


def seed_run(out_p: Path, preset: str, s: int, progress: bool = True, threads: int | None = None) -> dict:
    """Seed ``s``'s whole `prism run` (its hybrid arm), resumed where an earlier compare left it."""
    base = out_p / f"seed{s}"
    if (base / "run_config.json").exists():
        return run_pipeline(resume=str(base), progress=progress, threads=threads)
    return run_pipeline(out=str(base), preset=preset, seed=s, progress=progress, threads=threads)


def mode_arm(out_p: Path, preset: str, s: int, mode: str, policy: str, progress: bool = True,
             threads: int | None = None) -> None:
    """Seed ``s``'s personalization in ``mode`` from its refined ``policy`` (nothing if finished)."""
    base = out_p / f"seed{s}"
    mdir = base / f"personalize_{mode}"
    if (mdir / "summary.json").exists():
        return
    if progress:
        print(f"[compare] seed {s}: personalization, mode {mode}", flush=True)
    # auto is hybrid without the person: it takes over hybrid's iterations up to the first prompt
    personalize_stage(policy, mdir, mode=mode, preset=preset, seed=s, dataset=str(base / "demos" / "demos.hdf5"),
                      progress=progress, share_prefix_from=base / "personalize" if mode == "auto" else None,
                      overrides={"threads": threads} if threads else None)


def finish_seed(out_p: Path, preset: str, s: int, summ: dict, modes: tuple[str, ...]) -> dict:
    """Seed ``s``'s record once its run and arms are trained (the IL-only levels evaluated once)."""
    base = out_p / f"seed{s}"
    mode_dirs = {"hybrid": base / "personalize"} | {m: base / f"personalize_{m}" for m in modes[1:]}
    levels = personalization_task_levels(base, summ, preset_config(preset).personalize.final_episodes, s)
    return seed_record(s, summ, mode_dirs, levels)


def check_modes(modes) -> tuple[str, ...]:
    """The arms asked for, in MODES order; hybrid is always one (each seed's ``prism run``)."""
    modes = tuple(modes)
    bad = [m for m in modes if m not in MODES]
    if bad or not modes:
        raise PipelineError(f"--modes {','.join(modes)}: unknown mode(s) {bad}; choose from {','.join(MODES)}")
    if "hybrid" not in modes:
        raise PipelineError(f"--modes {','.join(modes)}: hybrid is always compared (each seed's prism run is "
                            "its hybrid arm); add it")
    return tuple(m for m in MODES if m in modes)


def write_outputs(per_seed: list[dict], preset: str, seeds: int, out: Path, modes: tuple[str, ...] = MODES) -> dict:
    """compare.json, compare.md and figure3.png over the seeds finished so far (``seeds_finished``
    of the ``seeds`` asked for). A verdict whose arm was not run is None."""
    table = compare_table(per_seed)
    mean = {m: table["success"][m]["mean"] for m in MODES}
    summary = {"preset": preset, "seeds": seeds, "seeds_finished": len(per_seed), "modes": list(modes),
               "table": table,
               "hybrid_beats_auto": None if mean["auto"] is None else mean["hybrid"] > mean["auto"],
               "eureka_only_fails": None if mean["eureka-only"] is None else mean["eureka-only"] < 0.1,
               "learned_definition": {"window_fraction_of_budget": LEARNED_WINDOW_FRACTION, "tol": LEARNED_TOL,
                                      "smooth_ppo_iterations": SMOOTH},
               "per_seed": [{k: v for k, v in r.items() if k != "curves"} for r in per_seed]}
    plot_figure3(per_seed, out / "figure3.png")
    write_json_atomic(out / "compare.json", summary)
    write_compare_md(summary, out / "compare.md")
    return summary
