"""`prism bench personalize`: a suite of instructions with hidden intents, hybrid and auto.

Each case is (name, instruction, hidden intent, seed). The loop sees only the instruction; the
simulated person (:class:`~prism.personalize.simulated_person.SimulatedPerson`) holds the hidden
intent and gives feedback at the human checkpoints (hybrid). The final policy's 500 evaluation
episodes are scored against the hidden intent (what the person wanted) and against the stated one
(what the instruction said). Cases are resumable: a finished (case, mode) is read back, an
unfinished one continues from its own checkpoints.
"""
from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from prism.errors import ConfigError
from prism.io import write_json_atomic

PUBLIC_SUITE = Path(__file__).parent / "suites" / "public.yaml"
MODES = ("hybrid", "auto")


def load_suite(path: str | Path = PUBLIC_SUITE) -> list[dict]:
    """The cases of a suite file (YAML or JSON): ``cases: [{name, instruction, hidden_intent, seed, omits}]``."""
    import yaml
    from pydantic import ValidationError

    from prism.intent import Intent
    p = Path(path)
    try:
        data = yaml.safe_load(p.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f"suite {p}: cannot read it ({exc})") from exc
    cases = data.get("cases") if isinstance(data, dict) else None
    if not isinstance(cases, list) or not cases:
        raise ConfigError(f"suite {p}: expected a mapping with a non-empty list 'cases'")
    out, names = [], set()
    for i, c in enumerate(cases):
        where = f"suite {p}, case {i}"
        if not isinstance(c, dict):
            raise ConfigError(f"{where}: expected a mapping")
        unknown = set(c) - {"name", "instruction", "hidden_intent", "seed", "omits", "note"}
        if unknown:
            raise ConfigError(f"{where}: unknown keys {sorted(unknown)}")
        for k in ("name", "instruction", "hidden_intent"):
            if k not in c:
                raise ConfigError(f"{where}: missing '{k}'")
        if c["name"] in names:
            raise ConfigError(f"{where}: duplicate name {c['name']!r}")
        names.add(c["name"])
        try:
            hidden = Intent.model_validate(c["hidden_intent"])
        except ValidationError as exc:
            raise ConfigError(f"{where} ({c['name']}), hidden_intent: {exc.errors()[0]['loc']}: "
                              f"{exc.errors()[0]['msg']}") from exc
        out.append({"name": str(c["name"]), "instruction": str(c["instruction"]), "hidden_intent": hidden,
                    "seed": int(c.get("seed", 0)), "omits": bool(c.get("omits", False)), "note": c.get("note", "")})
    return out


def _rates(intent, states: dict) -> dict[str, float]:
    m = intent.evaluate(states)
    return {k: round(float(np.mean(v)), 4) for k, v in m.items()}


def score_final_policy(summary: dict, hidden, stated) -> dict:
    """Success and per-item rates of the final policy against the hidden and the stated intent, on
    the loop's own final evaluation episodes (re-run under the hidden task when its goal differs)."""
    from prism.evaluate import load_final_states
    if not summary.get("final_episodes") or not Path(summary["final_episodes"]).exists():
        return {"hidden": {"success": 0.0}, "stated": {"success": 0.0}, "episodes": 0}
    states = load_final_states(summary["final_episodes"])
    loop_goal = summary["intent"]["goal"]
    hidden_states = states
    if hidden.goal.model_dump() != loop_goal:
        from prism.evaluate import evaluate_policy
        from prism.intent import task_from_intent
        from prism.policies.gmm_rnn import load_checkpoint
        model, _ = load_checkpoint(summary["policy"])
        path = Path(summary["final_episodes"]).with_name("hidden_episodes.npz")
        evaluate_policy(getattr(model, "actor", model), task_from_intent(hidden),
                        episodes=len(next(iter(states.values()))), seed=123_456, final_states_path=path)
        hidden_states = load_final_states(path)
    return {"hidden": _rates(hidden, hidden_states), "stated": _rates(stated, states),
            "episodes": int(len(next(iter(states.values()))))}


def run_case(case: dict, policy: str, dataset: str | None, out: Path, mode: str, preset: str = "default",
             progress: bool = True, overrides: dict | None = None) -> dict:
    from prism.intent import Intent
    from prism.personalize.simulated_person import SimulatedPerson
    from prism.pipeline import personalize_stage
    d = out / case["name"] / mode
    done = d / "bench_result.json"
    if done.exists():
        return json.loads(done.read_text())
    t0 = time.perf_counter()
    from prism.personalize.feedback import SimulatedFeedback
    person = SimulatedFeedback(SimulatedPerson(case["hidden_intent"], seed=case["seed"])) if mode == "hybrid" else None
    summary = personalize_stage(policy, d, instruction=case["instruction"], mode=mode, dataset=dataset,
                                preset=preset, seed=case["seed"], feedback_channel=person, progress=progress,
                                overrides=overrides,
                                share_prefix_from=(out / case["name"] / "hybrid") if mode == "auto" else None)
    wall = time.perf_counter() - t0
    stated = Intent.model_validate(summary["start_intent"])
    scores = score_final_policy(summary, case["hidden_intent"], stated)
    result = {"case": case["name"], "mode": mode, "instruction": case["instruction"],
              "hidden_intent": case["hidden_intent"].model_dump(), "stated_intent": stated.model_dump(),
              "final_intent": summary["intent"], "intent_edits": summary.get("intent_edits", []),
              "success_hidden": scores["hidden"]["success"], "success_stated": scores["stated"]["success"],
              "rates_hidden": scores["hidden"], "rates_stated": scores["stated"], "episodes": scores["episodes"],
              "loop_success": summary.get("success_rate", 0.0), "env_steps": summary.get("env_steps", 0),
              "shared_iterations": summary.get("shared_iterations", 0),
              "wall_s": round(wall, 1), "loop_wall_s": summary.get("wall_s"), "feedback": summary.get("feedback", [])}
    write_json_atomic(done, result)
    return result


def bench_personalize(policy: str, suite: str | Path = PUBLIC_SUITE, cases: list[str] | None = None,
                      out: str | Path = "runs/bench-personalize", dataset: str | None = None,
                      modes: tuple[str, ...] = MODES, preset: str = "default", progress: bool = True,
                      overrides: dict | None = None) -> dict:
    """Run the suite (or the named cases) and return the per-case table (see the module docstring)."""
    from prism.bench.ppo import matmul_peak_gflop_s
    all_cases = load_suite(suite)
    if cases:
        known = {c["name"] for c in all_cases}
        missing = [c for c in cases if c not in known]
        if missing:
            raise ConfigError(f"unknown case(s) {missing}; the suite has {sorted(known)}")
        all_cases = [c for c in all_cases if c["name"] in cases]
    bad = [m for m in modes if m not in MODES]
    if bad:
        raise ConfigError(f"unknown mode(s) {bad}; choose from {list(MODES)}")
    if not Path(policy).exists():
        raise ConfigError(f"--policy {policy}: no such file (a refined checkpoint, e.g. runs/X/refine/policy.pt)")
    out = Path(out)
    gflops = round(matmul_peak_gflop_s(2), 1)
    t0 = time.perf_counter()
    rows = []
    for case in all_cases:
        row = {"case": case["name"], "omits": case["omits"]}
        for mode in modes:      # hybrid first: auto takes over its iterations before the first prompt
            if progress:
                print(f"[bench personalize] case {case['name']} ({mode})", flush=True)
            row[mode] = run_case(case, policy, dataset, out, mode, preset=preset, progress=progress,
                                 overrides=overrides)
        rows.append(row)
    summary = {"suite": str(suite), "preset": preset, "modes": list(modes), "cases": rows,
               "matmul_gflop_s_2_threads": gflops, "wall_s": round(time.perf_counter() - t0, 1)}
    for mode in modes:
        vals = [r[mode]["success_hidden"] for r in rows]
        summary[f"mean_success_hidden_{mode}"] = round(float(np.mean(vals)), 4) if vals else None
        om = [r[mode]["success_hidden"] for r in rows if r["omits"]]
        summary[f"mean_success_hidden_{mode}_omitting_cases"] = round(float(np.mean(om)), 4) if om else None
    write_json_atomic(out / "bench_personalize.json", summary)
    return summary


def format_table(summary: dict) -> str:
    modes = summary["modes"]
    head = "| case | " + " | ".join(f"{m}: hidden / stated" for m in modes) + " | what fails (hidden intent, " + \
           modes[0] + ") | env steps | wall |"
    lines = [head, "|" + "---|" * (len(modes) + 4)]
    for r in summary["cases"]:
        first = r[modes[0]]
        fails = ", ".join(f"{k.removesuffix('_success')} {100 * v:.0f}%" for k, v in first["rates_hidden"].items()
                          if k != "success" and v < 0.95) or "-"
        cells = " | ".join(f"{100 * r[m]['success_hidden']:.1f} / {100 * r[m]['success_stated']:.1f} %" for m in modes)
        lines.append(f"| {r['case']} | {cells} | {fails} | {first['env_steps']:,} | {first['wall_s'] / 60:.1f} min |")
    lines.append(f"\nhost: 2048x2048 fp32 matmul {summary['matmul_gflop_s_2_threads']} GFLOP/s on 2 threads "
                 "(measured at the start of this run; wall times scale with it)")
    return "\n".join(lines)
