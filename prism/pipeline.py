"""`prism run`: demos -> (augmentation) -> IL -> refinement -> personalization -> evaluation -> report.

Stages communicate only through files in the run directory (``runs/<name>/<stage>/``); a stage is
complete when its ``stage.json`` exists, so ``--resume`` skips finished stages and continues the
unfinished one from its own checkpoints. ``run_config.json`` pins the preset and the PRISM version.
"""
from __future__ import annotations

import json
import time
from datetime import datetime
from pathlib import Path

import prism
from prism.errors import PipelineError
from prism.interrupt import raise_if_interrupted
from prism.io import write_json_atomic as _write_json

RUN_FORMAT = "prism-run-2"     # 2: run_config.json holds the whole resolved config

# the presets are typed configs (prism.config): one default per field, every field settable
from prism.config import PRESETS, RunConfig, preset_config, resolve_config  # noqa: E402,F401


def read_stage_json(path: Path, stage: str) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise PipelineError(f"stage '{stage}': cannot read {path}: {exc}. Remove the stage folder to redo it.") from exc


# ------------------------------------------------------------------ stages (also used by the CLI)
def train_il_stage(dataset: str | Path, out: str | Path, cfg=None, resume: bool = False, extra_datasets=(),
                   final_episodes: int = 500, progress: bool = True, **fields) -> dict:
    """BC-GMM-RNN training (robomimic's convention: an epoch is ``steps_per_epoch`` gradient steps).
    ``cfg``: an ILConfig (default: the default preset's); ``fields`` override its fields."""
    from dataclasses import replace as _replace

    from prism.evaluate import evaluate_policy
    from prism.il.dataset import read_env_args
    from prism.il.train import train_il
    from prism.policies.gmm_rnn import load_checkpoint

    t0 = time.perf_counter()
    out = Path(out)
    task = read_env_args(dataset).get("env_name", "PickToss")
    cfg = _replace(cfg if cfg is not None else RunConfig().il.train, **fields)
    cfg = _replace(cfg, eval_every_epochs=min(cfg.eval_every_epochs, cfg.epochs))
    eval_episodes, epochs = cfg.eval_episodes, cfg.epochs

    def evaluate_fn(policy):
        return evaluate_policy(policy, task, episodes=eval_episodes, seed=20_000)["success_rate"]

    train_summary = train_il(dataset, out, cfg, evaluate_fn=evaluate_fn, extra_datasets=extra_datasets,
                             progress=progress, resume=resume)
    policy, meta = load_checkpoint(out / "best.pt")
    ev = evaluate_policy(policy, task, episodes=final_episodes, seed=90_000)
    summary = {"stage": "il", "task": task, "success_rate": ev["success_rate"], "success_ci95": ev["success_ci95"],
               "evaluation": ev, "policy": str(out / "best.pt"), "epochs": epochs,
               "train_wall_s": train_summary.get("wall_s"), "wall_s": round(time.perf_counter() - t0, 2),
               "grad_steps_per_s": train_summary.get("grad_steps_per_s"),
               "train_time_split_s": train_summary.get("time_split_s"),
               "env_steps": 0, "dataset": str(dataset)}
    if progress and train_summary.get("time_split_s"):
        split = ", ".join(f"{k.replace('_', ' ')} {v:.0f} s" for k, v in train_summary["time_split_s"].items())
        print(f"[il] {train_summary['grad_steps_per_s']:.1f} gradient steps/s ({split})", flush=True)
    _write_json(out / "stage.json", summary)
    return summary


def make_author(llm: str, model: str | None = None, cache_dir: str | Path | None = None, seed: int = 0):
    if llm == "offline":
        from prism.personalize.offline_author import OfflineAuthor
        return OfflineAuthor()
    if llm == "openai":
        from prism.personalize.llm_author import LLMAuthor
        kwargs = {"cache_dir": cache_dir} if cache_dir else {}
        if model:
            kwargs["model"] = model
        return LLMAuthor.from_env(**kwargs)
    raise PipelineError(f"unknown --llm '{llm}' (offline or openai)")


def make_feedback(kind: str, run_dir: Path, feedback_file=None, timeout=None, seed: int = 0, intent=None):
    """The feedback channel by name. ``simulated`` is a simulated person whose hidden intent is
    ``intent`` (what the instruction says, unless a benchmark gives another)."""
    if kind == "none":
        return None
    from prism.personalize.feedback import make_feedback_channel
    if kind == "web":
        return make_feedback_channel("web", run_dir=run_dir, timeout_s=timeout)
    if kind == "file":
        if not feedback_file:
            raise PipelineError("--feedback file needs --feedback-file FILE.yaml")
        return make_feedback_channel("file", path=feedback_file)
    if kind == "simulated":
        if intent is not None:
            from prism.personalize.simulated_person import SimulatedPerson
            return make_feedback_channel("simulated", user=SimulatedPerson(intent, seed=seed))
        return make_feedback_channel("simulated", seed=seed)
    return make_feedback_channel(kind)


def resolve_personalize_config(preset: str = "default", task: str = "PickPlaceUpright", instruction=None,
                               mode: str = "hybrid", executor: str = "local", workers: int | None = None,
                               seed: int = 0, overrides: dict | None = None, base=None):
    """The loop's PersonalizeConfig: the preset's (or ``base``, a run's resolved one) < ``overrides``
    and ``workers`` (given on the command line; None: not given)."""
    from dataclasses import replace as _replace

    from prism.config import override
    from prism.personalize.loop import DEFAULT_INSTRUCTION
    cfg = override(base if base is not None else preset_config(preset).personalize, overrides or {},
                   where="personalize settings")
    changes = dict(task=task, instruction=instruction or DEFAULT_INSTRUCTION, mode=mode, executor=executor, seed=seed)
    if workers is not None:
        changes["workers"] = workers
    return _replace(cfg, **changes)


def personalize_stage(policy, out, instruction=None, llm="offline", model=None, feedback="simulated",
                      feedback_file=None, mode="hybrid", task="PickPlaceUpright", dataset=None, preset="default",
                      executor="local", workers: int | None = None, feedback_timeout=None, seed=0,
                      overrides: dict | None = None, progress: bool = True, share_prefix_from=None,
                      intent=None, feedback_channel=None, confirm: bool = False, config=None) -> dict:
    """``workers``: candidates trained at once (None: the preset's, else 1). ``share_prefix_from``: a
    hybrid run of the same loop whose iterations before its first human prompt an auto run takes over
    instead of training them again (prism compare). ``intent``: what success means (an Intent, its
    dict, or None: compiled from the instruction, by the LLM when ``llm`` is one, else offline).
    ``feedback_channel``: a ready channel (e.g. a simulated person) instead of ``feedback``.
    ``confirm``: show the intent and ask before training when a person is at a terminal.
    ``config``: a resolved PersonalizeConfig (a run's) in place of the preset's."""
    from prism.personalize.loop import PersonalizationLoop, load_start_checkpoint
    cfg = resolve_personalize_config(preset, task=task, instruction=instruction, mode=mode, executor=executor,
                                     workers=workers, seed=seed, overrides=overrides, base=config)
    if policy is not None and mode != "eureka-only":
        load_start_checkpoint(policy)      # a policy this scene cannot run: refused before the intent is shown
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    intent = resolve_intent(cfg.instruction, intent, llm, model, out)
    show_intent(intent, out, ask=confirm, progress=progress)
    author = make_author(llm, model, cache_dir=out / "llm_cache", seed=seed)
    channel = feedback_channel if feedback_channel is not None or mode != "hybrid" else \
        make_feedback(feedback, out, feedback_file, feedback_timeout, seed, intent=intent)
    from prism.rewards.terms import BUILTIN_TERMS
    base_doc = f"- task_success (weight 1): {BUILTIN_TERMS['task_success'][1]}"
    loop = PersonalizationLoop(cfg, out, policy, author, channel, dataset=dataset, base_terms_doc=base_doc,
                               progress=progress, share_prefix_from=share_prefix_from, intent=intent)
    try:
        summary = loop.run()
    finally:
        if channel is not None and hasattr(channel, "close"):
            channel.close()
    return summary


def resolve_intent(instruction: str, intent=None, llm: str = "offline", model: str | None = None,
                   out: Path | None = None):
    """The run's intent: the one given (an Intent, dict or JSON/YAML file path), the one stored in
    ``out`` by an earlier start of this run, or the instruction compiled (LLM or offline)."""
    from prism.intent import Intent, as_intent, compile_instruction
    if intent is not None:
        if isinstance(intent, (str, Path)) and Path(intent).suffix in (".json", ".yaml", ".yml"):
            return load_intent_file(intent)
        return as_intent(intent)
    stored = out / "intent_start.json" if out is not None else None
    if stored is not None and stored.exists():
        return Intent.model_validate_json(stored.read_text())
    if llm == "openai":
        from prism.intent.llm import LLMIntentCompiler
        kwargs = {"model": model} if model else {}
        return LLMIntentCompiler.from_env(**kwargs).compile(instruction).intent
    return compile_instruction(instruction)


def load_intent_file(path) -> "Intent":  # noqa: F821
    """An intent from a JSON or YAML file; errors name the file and the field."""
    import yaml
    from pydantic import ValidationError

    from prism.errors import ConfigError
    from prism.intent import Intent
    p = Path(path)
    try:
        data = yaml.safe_load(p.read_text()) if p.suffix in (".yaml", ".yml") else json.loads(p.read_text())
    except (OSError, ValueError, yaml.YAMLError) as exc:
        raise ConfigError(f"intent file {p}: cannot read it ({exc})") from exc
    try:
        return Intent.model_validate(data)
    except ValidationError as exc:
        errs = "; ".join(f"{'.'.join(str(x) for x in e['loc'])}: {e['msg']}" for e in exc.errors()[:6])
        raise ConfigError(f"intent file {p}: {errs}") from exc


def show_intent(intent, out: Path, ask: bool = False, progress: bool = True) -> None:
    """Print the intent and its success predicate; with ``ask`` and a terminal, ask to go on.
    What was shown is stored in the run directory (``intent_start.json``, ``intent_shown.txt``)."""
    import sys

    from prism.intent import intent_notes
    text = intent.describe()
    notes = intent_notes(intent)
    shown = "\n".join(["Success will be measured as:", *("  " + ln for ln in text.splitlines()),
                       *("  note: " + n for n in notes)])
    if progress or ask:
        print(shown, flush=True)
    first = not (out / "intent_start.json").exists()
    if ask and first and sys.stdin.isatty():
        answer = input("Train for this? [Y/n] ").strip().lower()
        if answer not in ("", "y", "yes"):
            raise PipelineError("stopped before training: edit the intent (prism intent INSTRUCTION --json > "
                                "intent.json, then --intent intent.json) or change the instruction")
    out.mkdir(parents=True, exist_ok=True)
    _write_json(out / "intent_start.json", intent.model_dump())
    (out / "intent_shown.txt").write_text(shown + "\n")


# ------------------------------------------------------------------ prism run
STAGES = ("demos", "augment", "il", "refine", "personalize")


def _run_dir(out: str | None, resume: str | None, preset: str) -> Path:
    if resume:
        return Path(resume)
    if out:
        return Path(out)
    return Path("runs") / f"{preset}-{datetime.now().strftime('%Y%m%d-%H%M%S')}"


def run_pipeline(preset: str = "default", out: str | None = None, resume: str | None = None,
                 feedback: str = "simulated", llm: str = "offline", model: str | None = None, seed: int | None = None,
                 force: bool = False, augment: bool | None = None, feedback_file=None, instruction=None,
                 feedback_timeout: float | None = None, progress: bool = True, config_file=None,
                 sets: list[str] | None = None, threads: int | None = None,
                 started_at: float | None = None) -> dict:
    """The whole job. Its settings: the preset < ``config_file`` < ``sets`` (``--set k=v``) <
    ``seed``, ``augment`` and ``threads`` (prism.config); the resolved config is written to
    run_config.json, and ``resume`` reads it back from there (``threads`` may change on resume).

    ``started_at`` (a ``time.perf_counter()`` reading) is when the user's command began; the CLI
    passes ``prism.IMPORT_STARTED``. The time from it to the first stage is the summary's
    ``startup`` (this invocation's), counted in ``total_wall_s`` with every stage's wait and the
    videos and report, so that ``total_wall_s`` is what the user waited."""
    from prism.config import from_dict, to_dict, with_threads
    run = _run_dir(out, resume, preset)
    cfg_path = run / "run_config.json"
    if resume:
        if not cfg_path.exists():
            raise PipelineError(f"--resume {run}: no run_config.json there (not a PRISM run directory)")
        rc = read_stage_json(cfg_path, "run")
        if rc.get("format") != RUN_FORMAT or "config" not in rc:
            raise PipelineError(f"{cfg_path}: written by another PRISM version (format {rc.get('format')!r}, "
                                f"this is {RUN_FORMAT}); start a new run")
        preset = rc["preset"]
        cfg = from_dict(rc["config"], where=str(cfg_path))
        cfg = with_threads(cfg, threads)
        feedback, llm, instruction = rc.get("feedback", feedback), rc.get("llm", llm), rc.get("instruction")
    else:
        cfg = resolve_config(preset, config_file, sets, seed=seed,
                             augment=None if augment is None else {"enabled": bool(augment)},
                             threads=threads)
        if run.exists() and any(run.iterdir()) and not force:
            raise PipelineError(f"{run} already exists: use --resume {run} to continue it, or --force to start over")
        if run.exists() and force:
            import shutil
            shutil.rmtree(run)
        rc = {"format": RUN_FORMAT, "prism_version": prism.__version__, "preset": preset, "seed": cfg.seed,
              "augment": cfg.augment.enabled, "feedback": feedback, "llm": llm, "instruction": instruction,
              "created": datetime.now().isoformat(timespec="seconds"), "config": to_dict(cfg)}
        _write_json(cfg_path, rc)
    seed, augment = cfg.seed, cfg.augment.enabled
    t_total = time.perf_counter()
    t_invocation = t_total if started_at is None else started_at
    # this invocation's start-up first; the stages' times come from their markers (whichever
    # invocation ran them), then the videos and the report
    stage_times: dict[str, float] = {} if started_at is None else {"startup": round(t_total - t_invocation, 2)}
    progress_line = StageProgress(STAGES if augment else tuple(s for s in STAGES if s != "augment"), progress)

    def stage(name: str, fn):
        raise_if_interrupted()
        marker = run / name / "stage.json"
        if marker.exists():
            res = read_stage_json(marker, name)
            progress_line.skip(name)
            return res
        progress_line.start(name)
        t0 = time.perf_counter()
        res = fn()
        res.setdefault("wall_s", round(time.perf_counter() - t0, 2))
        # the time the user waited for this stage (its own final evaluation included)
        res["stage_wall_s"] = round(time.perf_counter() - t0, 2)
        _write_json(marker, res)
        progress_line.done(name, res.get("wall_s", 0.0))
        raise_if_interrupted()
        return res

    import prism.demos as demos

    def do_demos():
        path = run / "demos" / "demos.hdf5"
        r = demos.collect(operator="scripted", task="PickToss", n=cfg.demos.n, out=str(path), seed=seed,
                          skill=cfg.demos.skill, num_envs=cfg.demos.num_envs)
        info = demos.info(str(path))
        return {"stage": "demos", "path": str(path), "collect": r, "info": _small_info(info), "env_steps": 0}

    d = stage("demos", do_demos)
    extra = []
    if augment:
        def do_aug():
            path = run / "augment" / "augmented.hdf5"
            r = demos.augment(d["path"], n=cfg.augment.n, out_path=str(path), seed=seed)
            return {"stage": "augment", "path": str(path), "result": r, "env_steps": 0}
        extra = [stage("augment", do_aug)["path"]]

    il = stage("il", lambda: train_il_stage(
        d["path"], run / "il", cfg.il.train, resume=True, extra_datasets=extra,
        final_episodes=cfg.il.final_episodes, progress=progress))

    def do_refine():
        from prism.rl.refine import refine
        return refine(il["policy"], run / "refine", cfg.refine.ppo, dataset_path=[d["path"], *extra], resume=True,
                      eval_episodes=cfg.refine.final_episodes, progress=progress)

    rf = stage("refine", do_refine)

    pz = stage("personalize", lambda: personalize_stage(
        rf["policy"], run / "personalize", instruction=instruction, llm=llm, model=model, feedback=feedback,
        feedback_file=feedback_file, mode="hybrid", dataset=d["path"], preset=preset, seed=seed,
        feedback_timeout=feedback_timeout, progress=progress, config=cfg.personalize))

    for name in ("demos", "augment", "il", "refine", "personalize"):
        m = run / name / "stage.json"
        if m.exists():
            rs = read_stage_json(m, name)
            stage_times[name] = rs.get("stage_wall_s", rs.get("wall_s", 0.0))
    summary = {
        "format": RUN_FORMAT, "run_dir": str(run), "preset": preset, "seed": seed,
        "demos": d.get("info"), "il": _stage_view(il), "refine": _stage_view(rf),
        "personalize": _stage_view(pz) | {k: pz.get(k) for k in (
            "place_success", "upright_success", "mode", "iterations", "instruction", "feedback",
            "intent", "intent_described", "intent_metrics", "intent_edits", "unmapped",
            "best_code_path", "llm_tokens", "metrics_per_iteration")},
        "stage_wall_s": stage_times, "total_wall_s": round(sum(stage_times.values()), 2),
        "this_invocation_wall_s": round(time.perf_counter() - t_invocation, 2),
        "versions": _versions(), "paper": {"il": 0.212, "refine": 0.98, "personalize": 0.968},
    }
    _write_json(run / "summary.json", summary)
    from prism.report import write_report
    t_post = time.perf_counter()
    if progress:
        print("[run] videos, plots and the report ...", flush=True)
    if cfg.videos:
        _videos_and_plots(run, il, rf, pz)
    write_report(run)
    # the post-stage work is part of what the user waits for: counted, and the report says so
    stage_times["videos_report"] = round(time.perf_counter() - t_post, 2)
    summary["total_wall_s"] = round(sum(stage_times.values()), 2)
    summary["this_invocation_wall_s"] = round(time.perf_counter() - t_invocation, 2)
    _write_json(run / "summary.json", summary)
    html_path, md_path = write_report(run)
    if progress:
        print(f"[run] IL {100 * il['success_rate']:.1f} % -> refined {100 * rf['success_rate']:.1f} % -> "
              f"personalized {100 * pz['success_rate']:.1f} % (place {100 * pz.get('place_success', 0):.1f} %, "
              f"upright {100 * pz.get('upright_success', 0):.1f} %); total {summary['total_wall_s'] / 60:.1f} min")
        print(f"[run] report: {html_path}")
    return summary


def _small_info(info: dict) -> dict:
    return {k: v for k, v in info.items() if not isinstance(v, (list, dict)) or k in ("segments", "lengths")}


def _stage_view(s: dict) -> dict:
    return {k: s.get(k) for k in ("success_rate", "success_ci95", "env_steps", "wall_s", "policy", "task")}


def _versions() -> dict:
    from prism.rl.refine import versions
    return versions()


def _videos_and_plots(run: Path, il: dict, rf: dict, pz: dict) -> None:
    from prism.report import REPORT_FRAME_SKIP, REPORT_VIDEO_SIZE, record_policy_videos
    vids = run / "videos"
    from prism.intent import task_from_intent
    personalized = task_from_intent(pz["intent"]) if pz.get("intent") else "PickPlaceUpright"
    from prism.sim.scene import CAMERAS, DEFAULT_ARM
    # the personalized policy is filmed on the task it was personalized to, and close up at the pad
    # where the scene has that camera
    pad = ("pad",) if "pad" in CAMERAS[DEFAULT_ARM] else ()
    jobs = [("il", il.get("policy"), "PickToss", ()), ("refine", rf.get("policy"), "PickToss", ()),
            ("personalize", pz.get("policy"), personalized, pad)]
    for name, policy, task, extra in jobs:
        if not policy:
            continue
        try:
            got = record_policy_videos(policy, task, vids / name, seed=31, num_envs=4,
                                       width=REPORT_VIDEO_SIZE[0], height=REPORT_VIDEO_SIZE[1],
                                       frame_skip=REPORT_FRAME_SKIP, extra_cameras=extra)
            for label, path in got.items():
                Path(path).replace(vids / f"{name}_{label}.mp4")
            (vids / name).rmdir()
        except Exception as exc:
            print(f"[run] could not record {name} videos: {exc}")
    _plots(run, rf, pz)


def _plots(run: Path, rf: dict, pz: dict) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plots = run / "plots"
    plots.mkdir(exist_ok=True)
    refine_summary = run / "refine" / "summary.json"
    if refine_summary.exists():
        curve = json.loads(refine_summary.read_text()).get("curve", [])
        if curve:
            fig, ax = plt.subplots(figsize=(5, 3.2))
            ax.plot([c["env_steps"] for c in curve], [c["train_success"] for c in curve], label="training episodes")
            ev = [(c["env_steps"], c["eval_success"]) for c in curve if c.get("eval_success") is not None]
            if ev:
                ax.plot(*zip(*ev), "o-", label="evaluation")
            ax.set(xlabel="env steps", ylabel="PickToss success", ylim=(-0.02, 1.02), title="RL refinement")
            ax.legend()
            fig.tight_layout()
            fig.savefig(plots / "refine.png", dpi=100)
            plt.close(fig)
    rows = pz.get("metrics_per_iteration") or []
    if rows:
        fig, ax = plt.subplots(figsize=(5, 3.2))
        it = [r["iteration"] for r in rows]
        for key in ("success", "place_success", "upright_success"):
            ax.plot(it, [r[key] for r in rows], "o-", label=key)
        ax.set(xlabel="personalization iteration", ylabel="rate", ylim=(-0.02, 1.02),
               title="Personalization (best candidate per iteration)")
        ax.legend()
        fig.tight_layout()
        fig.savefig(plots / "personalize.png", dpi=100)
        plt.close(fig)


class StageProgress:
    """One progress line across stages: stage k/n, elapsed, ETA from the preset's typical split."""

    def __init__(self, stages, enabled=True):
        self.stages, self.enabled = list(stages), enabled
        self.t0 = time.perf_counter()

    def _k(self, name):
        return self.stages.index(name) + 1 if name in self.stages else 0

    def start(self, name):
        if self.enabled:
            print(f"[run] stage {self._k(name)}/{len(self.stages)}: {name} "
                  f"(elapsed {(time.perf_counter() - self.t0) / 60:.1f} min)", flush=True)

    def skip(self, name):
        if self.enabled:
            print(f"[run] stage {self._k(name)}/{len(self.stages)}: {name} already complete, skipped", flush=True)

    def done(self, name, wall):
        if self.enabled:
            print(f"[run] stage {name} done in {wall / 60:.1f} min", flush=True)
