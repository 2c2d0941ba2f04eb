"""Rollout videos of a policy and the run report (report.html, self-contained, and report.md)."""
from __future__ import annotations

import base64
import html
import json
from pathlib import Path

import numpy as np


# the report shows videos at this size (4:3, both multiples of the encoder's 8-pixel blocks); rendering
# larger only costs time
REPORT_VIDEO_SIZE = (416, 312)
# and films every second control step (10 frames/s of 20 Hz control, played at real speed): frames are
# rendered on the CPU (Mesa) at about 35 ms each, most of the report's cost (robomimic films every 5th)
REPORT_FRAME_SKIP = 2


def record_policy_videos(policy, task: str, out_dir: str | Path, seed: int = 0, num_envs: int = 6,
                         camera: str | None = None, width: int = 480, height: int = 360,
                         frame_skip: int = 1, extra_cameras: tuple[str, ...] = (),
                         arm: str | None = None) -> dict[str, str]:
    """Run ``num_envs`` seeded episodes; save one success and one failure (if any) as mp4, filming
    every ``frame_skip``-th control step (and the last) and playing at real speed; ``camera`` None is
    the scene's default. Each of ``extra_cameras`` films the same episodes again (``success_pad``...).
    ``arm``: the scene (None: the default scene).

    ``policy`` is a checkpoint path, a GMMRNNPolicy, or "scripted" (the task's scripted expert)."""
    from prism.evaluate import PolicyRunner
    from prism.sim.render import render_snapshot, snapshot, write_video
    from prism.sim.vec_env import BatchedEnv
    from prism.tasks.state_api import CONTROL_HZ

    from prism.sim.scene import DEFAULT_ARM
    env = BatchedEnv(task, num_envs, seed=seed, threads=2, autoreset=False, arm=arm or DEFAULT_ARM)
    obs, _ = env.reset(seed=seed)
    if isinstance(policy, str) and policy == "scripted":
        from prism.tasks.experts import ScriptedExpert
        ex = ScriptedExpert(task, num_envs)
        ex.reset()
        act = lambda o: ex.act(env.state)  # noqa: E731
    else:
        if isinstance(policy, (str, Path)):
            from prism.policies.gmm_rnn import load_checkpoint
            from prism.sim.vec_env import OBS_DIM
            model, _ = load_checkpoint(policy, expected_obs_dim=OBS_DIM)
            policy = getattr(model, "actor", model)
        runner = PolicyRunner(policy, num_envs, mode="low_noise", seed=seed)
        act = runner.act
    # physics snapshots per step, rendered afterwards for the (at most two) episodes kept
    snaps = [[snapshot(env, i)] for i in range(num_envs)]
    finished = np.zeros(num_envs, bool)
    success = np.zeros(num_envs, bool)
    for _ in range(env.horizon):
        obs, _, _, _, info = env.step(act(obs), active=~finished)   # a finished world stays as it ended
        for i in np.flatnonzero(~finished):
            snaps[i].append(snapshot(env, i))
        if "episode" in info:
            rows = info["final_rows"]
            new = ~finished[rows]
            success[rows[new]] = info["episode"]["success"][new]
            finished[rows] = True
        if finished.all():
            break
    out = Path(out_dir)
    vids = {}
    for label, mask in (("success", success), ("failure", ~success)):
        idx = np.flatnonzero(mask)
        if len(idx):
            kept = snaps[idx[0]]
            kept = kept[::frame_skip] + ([kept[-1]] if (len(kept) - 1) % frame_skip else [])
            fps = max(1, round(CONTROL_HZ / frame_skip))
            for cam, name in ((camera, label), *((c, f"{label}_{c}") for c in extra_cameras)):
                frames = [render_snapshot(env, sn, cam, width, height) for sn in kept]
                vids[name] = str(write_video(frames, out / f"{name}.mp4", fps=fps))
    return vids


def _img_tag(path: Path) -> str:
    if not path.exists():
        return ""
    data = base64.b64encode(path.read_bytes()).decode()
    return f'<img alt="{html.escape(path.name)}" src="data:image/png;base64,{data}" style="max-width:100%">'


def _video_tag(path: Path) -> str:
    if not path.exists():
        return ""
    data = base64.b64encode(path.read_bytes()).decode()
    return (f'<figure><video controls muted loop width="{REPORT_VIDEO_SIZE[0]}" src="data:video/mp4;base64,{data}"></video>'
            f"<figcaption>{html.escape(path.parent.name)}/{html.escape(path.name)}</figcaption></figure>")


def write_report(run_dir: str | Path) -> tuple[Path, Path]:
    """report.html (self-contained: plots and videos embedded) and report.md from summary.json."""
    run = Path(run_dir)
    s = json.loads((run / "summary.json").read_text())
    rows = [("Imitation (BC-GMM-RNN)", "il", "PickToss"), ("RL refinement (PPO + BC)", "refine", "PickToss"),
            ("Personalized (the intent below)", "personalize", "Personalized")]
    md = [f"# PRISM run `{run.name}`", "", f"Preset: `{s.get('preset')}` — total wall time "
          f"{s.get('total_wall_s', 0) / 60:.1f} min — seed {s.get('seed')}", "",
          "| stage | task | success | 95 % CI | env steps | wall time |", "|---|---|---|---|---|---|"]
    if s.get("preset") == "quick":
        md[2:2] = ["**The quick preset is a smoke test**: every stage runs with tiny budgets, so its success "
                   "rates say nothing about quality (the default preset is the paper's experiment).", ""]
    for label, key, task in rows:
        st = s.get(key) or {}
        if "success_rate" not in st:
            continue
        ci = st.get("success_ci95") or [float("nan")] * 2
        md.append(f"| {label} | {task} | {100 * st['success_rate']:.1f} % | {100 * ci[0]:.1f}-{100 * ci[1]:.1f} % "
                  f"| {st.get('env_steps', 0):,} | {st.get('wall_s', 0) / 60:.1f} min |")
    p = s.get("personalize") or {}
    if p:
        md += ["", f"Personalized: place {100 * p.get('place_success', 0):.1f} %, upright "
               f"{100 * p.get('upright_success', 0):.1f} % ({p.get('mode')} mode, {p.get('iterations')} iterations)"]
        md += ["", "## Instruction", "", f"> {p.get('instruction', '')}", ""]
        if p.get("intent_described"):
            md += ["## What success meant (the intent)", "", "```", p["intent_described"], "```", ""]
        if p.get("intent_metrics"):
            md += ["| goal / constraint | rate |", "|---|---|"] + [
                f"| {k.removesuffix('_success')} | {100 * v:.1f} % |" for k, v in p["intent_metrics"].items()] + [""]
        for e in p.get("intent_edits") or []:
            md.append(f"- intent edit: {e.get('item')} {e.get('change')} by \"{e.get('sentence')}\"")
        for u in p.get("unmapped") or []:
            md.append(f"- not understood (ignored): {u}")
        md += ["", "## Feedback history", ""]
        for fb in p.get("feedback", []):
            md.append(f"- cycle {fb['cycle']} ({fb['source']}): {fb['text'] or '(none)'}"
                      + (" — accepted" if fb.get("accept") else ""))
    code_path = Path(p["best_code_path"]) if p.get("best_code_path") else None
    code = code_path.read_text() if code_path and code_path.exists() else ""
    if code:
        md += ["", "## Final reward code", "", "```python", code.rstrip(), "```"]
    (run / "report.md").write_text("\n".join(md) + "\n")

    parts = ["<!doctype html><html><head><meta charset='utf-8'><title>PRISM report</title><style>",
             "body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}",
             "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:4px 10px;text-align:right}",
             "pre{background:#f6f6f6;padding:1em;overflow:auto}figure{display:inline-block;margin:0 1em 1em 0}",
             "</style></head><body>", f"<h1>PRISM run {html.escape(run.name)}</h1>"]
    if s.get("preset") == "quick":
        parts.append("<p><b>The quick preset is a smoke test</b>: every stage runs with tiny budgets, so its "
                     "success rates say nothing about quality.</p>")
    table = [l for l in md if l.startswith("|")]
    if table:
        parts.append("<table>")
        for i, line in enumerate(table):
            if i == 1:
                continue
            cells = [c.strip() for c in line.strip("|").split("|")]
            tag = "th" if i == 0 else "td"
            parts.append("<tr>" + "".join(f"<{tag}>{html.escape(c)}</{tag}>" for c in cells) + "</tr>")
        parts.append("</table>")
    for img in sorted(run.glob("plots/*.png")):
        parts.append(_img_tag(img))
    vids = sorted(run.glob("videos/*.mp4"))
    if vids:
        parts.append("<h2>Rollouts</h2>" + "".join(_video_tag(v) for v in vids))
    if p:
        parts.append(f"<h2>Instruction</h2><blockquote>{html.escape(p.get('instruction', ''))}</blockquote>")
        if p.get("intent_described"):
            parts.append(f"<h2>What success meant (the intent)</h2><pre>{html.escape(p['intent_described'])}</pre>")
            rates = "".join(f"<tr><td>{html.escape(k.removesuffix('_success'))}</td><td>{100 * v:.1f} %</td></tr>"
                            for k, v in (p.get("intent_metrics") or {}).items())
            if rates:
                parts.append(f"<table><tr><th>goal / constraint</th><th>rate</th></tr>{rates}</table>")
            notes = [f"intent edit: {e.get('item')} {e.get('change')} by \"{e.get('sentence')}\""
                     for e in p.get("intent_edits") or []] + [f"not understood (ignored): {u}" for u in p.get("unmapped") or []]
            if notes:
                parts.append("<ul>" + "".join(f"<li>{html.escape(n)}</li>" for n in notes) + "</ul>")
        parts.append("<h2>Feedback history</h2><ul>" + "".join(
            f"<li>cycle {fb['cycle']} ({html.escape(fb['source'])}): {html.escape(fb['text'] or '(none)')}</li>"
            for fb in p.get("feedback", [])) + "</ul>")
    if code:
        parts.append(f"<h2>Final reward code</h2><pre>{html.escape(code)}</pre>")
    parts.append(f"<h2>Summary</h2><pre>{html.escape(json.dumps(_strip(s), indent=2)[:20000])}</pre>")
    parts.append("</body></html>")
    (run / "report.html").write_text("\n".join(parts))
    return run / "report.html", run / "report.md"


def _strip(s):
    """The summary without bulky per-iteration curves (for display)."""
    if isinstance(s, dict):
        return {k: _strip(v) for k, v in s.items() if k not in ("curve", "history", "metrics_per_iteration")}
    return s
