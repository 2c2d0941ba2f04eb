"""`prism`: one entry point; the subcommands mirror the pipeline's stages.

  prism demos collect|info|replay|augment|filter|merge   demonstrations (robomimic HDF5)
  prism il train                                         BC-GMM-RNN imitation (Eq. 1)
  prism refine                                           PPO + BC regularizer (Eq. 2)
  prism personalize                                      instruction -> reward loop with feedback
  prism eval | export                                    evaluate / export a policy
  prism run | compare                                    the whole pipeline / the paper's comparison
  prism intent "INSTRUCTION"                             what success will mean (the intent)
  prism bench sim|ppo|demos|sandbox|personalize          benchmarks (JSON)
  prism env render | env state-api                       scene utilities
  prism ui RUNS                                          browse past runs in the browser
"""
from __future__ import annotations

import argparse
import json
import sys
import traceback
from pathlib import Path

import prism
from prism.errors import USER_ERRORS


def parse_steps(text: str) -> int:
    """'5M' -> 5_000_000, '200k' -> 200_000, '12345' -> 12345."""
    t = str(text).strip().lower().replace("_", "")
    mult = {"k": 1_000, "m": 1_000_000, "g": 1_000_000_000}
    try:
        if t and t[-1] in mult:
            return int(float(t[:-1]) * mult[t[-1]])
        return int(float(t))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a step count: {text!r} (examples: 5M, 200k, 100000)") from None


def parse_layer_sizes(text: str) -> tuple[int, ...]:
    """'64,64' -> (64, 64); every size a positive integer."""
    try:
        sizes = tuple(int(p) for p in str(text).split(","))
    except ValueError:
        sizes = ()
    if not sizes or min(sizes) < 1:
        raise argparse.ArgumentTypeError(f"not layer sizes: {text!r} (positive integers, e.g. 64 or 64,64)")
    return sizes


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"not a positive integer: {text!r}")
    return value


def _print_out(text: str) -> None:
    """Print ``text`` to stdout; if the reader of a pipe has gone (``prism ... | head -1``), exit
    quietly with status 141 (128 + SIGPIPE) as a command killed by SIGPIPE would."""
    try:
        print(text)
        sys.stdout.flush()
    except BrokenPipeError:
        import os
        try:  # the interpreter's final flush of what is left in the buffer must not fail again
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        raise SystemExit(141) from None


def _print_json(obj) -> None:
    _print_out(json.dumps(obj, indent=2, default=str))


# ------------------------------------------------------------------ env
RENDER_SUFFIXES = {".mp4": "the rollout as a video", ".png": "one frame: the scene at the episode's start"}


def cmd_env_render(a) -> int:
    import tempfile
    out = Path(a.out)
    accepted = ", ".join(f"{k} ({v})" for k, v in RENDER_SUFFIXES.items())
    if a.out.endswith(("/", "\\")) or out.is_dir():
        print(f"prism: error: --out {a.out} is a directory; give a file name ending in {accepted}", file=sys.stderr)
        return 2
    if out.suffix.lower() not in RENDER_SUFFIXES:
        print(f"prism: error: --out {a.out}: unsupported suffix {out.suffix or '(none)'!r}; accepted: {accepted}",
              file=sys.stderr)
        return 2
    if out.suffix.lower() == ".png":
        from prism.sim.render import write_png
        from prism.sim.vec_env import BatchedEnv
        env = BatchedEnv(a.task, 1, seed=a.seed, threads=1, autoreset=False)
        env.reset(seed=a.seed)
        write_png(env.render_frame(0, a.camera, a.width, a.height), out)
        print(f"wrote {out} ({a.task}, seed {a.seed}, the scene at the episode's start; .mp4 renders the rollout)")
        return 0
    from prism.report import record_policy_videos
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f".{out.name}.", dir=out.parent) as tmp:
        vids = record_policy_videos(a.policy, a.task, tmp, seed=a.seed, num_envs=1,
                                    camera=a.camera, width=a.width, height=a.height)
        Path(next(iter(vids.values()))).replace(out)
    print(f"wrote {out} ({'success' if 'success' in vids else 'failure'})")
    return 0


def cmd_env_state_api(a) -> int:
    from prism.tasks.state_api import state_api_markdown
    print(state_api_markdown())
    return 0


# ------------------------------------------------------------------ demos
def cmd_demos(a) -> int:
    import prism.demos as demos
    if a.demos_cmd == "collect":
        res = demos.collect(operator=a.operator, task=a.task, n=a.n, out=a.out, seed=a.seed, skill=a.skill,
                            num_envs=a.envs)
        _print_json(res)
    elif a.demos_cmd == "info":
        _print_out(demos.format_info(demos.info(a.file)) if not a.json else json.dumps(demos.info(a.file), indent=2))
    elif a.demos_cmd == "replay":
        _print_json(demos.replay(a.file, demo=a.demo, video=a.video))
    elif a.demos_cmd == "augment":
        _print_json(demos.augment(a.source, n=a.n, out_path=a.out, seed=a.seed))
    elif a.demos_cmd == "filter":
        _print_json(demos.filter_dataset(a.file, a.out, successful_only=not a.keep_failures, max_demos=a.max))
    elif a.demos_cmd == "merge":
        _print_json(demos.merge_datasets(a.files, a.out))
    return 0


# ------------------------------------------------------------------ il / eval / export
def cmd_il_train(a) -> int:
    from prism.pipeline import train_il_stage
    summary = train_il_stage(a.dataset, a.out, epochs=a.epochs, seed=a.seed, resume=a.resume,
                             eval_episodes=a.eval_episodes, extra_datasets=a.extra or (),
                             final_episodes=a.final_episodes, lr=a.lr, steps_per_epoch=a.steps_per_epoch,
                             min_std=a.min_std, obs_noise=a.obs_noise)
    print(f"IL success on {summary['task']}: {100 * summary['success_rate']:.1f} % "
          f"over {summary['evaluation']['episodes']} episodes; checkpoint {summary['policy']}")
    return 0


def cmd_eval(a) -> int:
    from prism.evaluate import evaluate_policy, format_summary, write_summary
    from prism.policies.gmm_rnn import load_checkpoint
    model, meta = load_checkpoint(a.policy)
    actor = getattr(model, "actor", model)
    s = evaluate_policy(actor, a.task, episodes=a.episodes, seed=a.seed, mode=a.mode)
    s["policy"] = str(a.policy)
    out = Path(a.out) if a.out else Path(a.policy).parent / f"eval_{a.task}"
    if a.video:
        from prism.report import record_policy_videos
        s["videos"] = record_policy_videos(actor, a.task, out / "videos", seed=a.seed)
    write_summary(s, out)
    print(format_summary(s))
    print(f"summary: {out / 'summary.json'}")
    return 0


def cmd_export(a) -> int:
    from prism.policies.export import check_export_parity, export_policy
    from prism.policies.gmm_rnn import load_checkpoint
    model, meta = load_checkpoint(a.policy)
    actor = getattr(model, "actor", model)
    paths = export_policy(actor, a.out, meta={"task": meta.get("task"), "obs_keys": meta.get("obs_keys")})
    diff = check_export_parity(actor, paths["torchscript"])
    if "onnx" not in paths:
        interface = json.loads(Path(paths["interface"]).read_text())
        if interface.get("onnx_skipped"):
            print(f"prism: note: {interface['onnx_skipped']}", file=sys.stderr)
        elif interface.get("onnx_error"):
            print(f"prism: note: ONNX export failed ({interface['onnx_error'].splitlines()[0]}); "
                  f"the TorchScript export is complete", file=sys.stderr)
    _print_json({"paths": paths, "max_abs_diff_vs_pytorch": diff})
    return 0


# ------------------------------------------------------------------ refine
def cmd_refine(a) -> int:
    from prism.rl.ppo import PPOConfig
    from prism.rl.refine import ablate, refine
    cfg = PPOConfig(task=a.task, num_envs=a.envs, total_steps=a.steps, bc_coef=a.bc_coef, bc_decay=a.bc_decay,
                    seed=a.seed, actor_lr=a.actor_lr, eval_every=a.eval_every, eval_episodes=a.eval_episodes)
    buffer = [a.dataset, *a.extra] if a.dataset and a.extra else a.dataset
    if a.ablate:
        _print_json(ablate(a.policy, buffer, a.out, cfg, seeds=a.seeds, eval_episodes=a.final_episodes))
        return 0
    s = refine(a.policy, a.out, cfg, dataset_path=buffer, fresh=a.fresh, resume=a.resume,
               eval_episodes=a.final_episodes)
    print(f"refined success on {a.task}: {100 * s['success_rate']:.1f} % over "
          f"{s['evaluation']['episodes']} episodes ({s['env_steps']:,} env steps, {s['wall_s'] / 60:.1f} min)")
    return 0


# ------------------------------------------------------------------ personalize
def cmd_personalize(a) -> int:
    from prism.pipeline import personalize_stage
    s = personalize_stage(a.policy, a.out, instruction=a.instruction, llm=a.llm, model=a.model,
                          feedback=a.feedback, feedback_file=a.feedback_file, mode=a.mode, task=a.task,
                          dataset=a.dataset, preset=a.preset, executor=a.executor, workers=a.workers,
                          feedback_timeout=a.feedback_timeout, seed=a.seed, intent=a.intent, confirm=not a.yes,
                          overrides={k: v for k, v in (("goal_input_gain", a.goal_input_gain),
                                                       ("gripper_mean_gain", a.gripper_mean_gain)) if v is not None})
    rates = ", ".join(f"{k.removesuffix('_success')} {100 * v:.1f} %" for k, v in (s.get("intent_metrics") or {}).items())
    print(f"personalized success: {100 * s['success_rate']:.1f} % ({rates})")
    for u in s.get("unmapped", []):
        print(f"  not understood (ignored): {u}")
    if s.get("policy"):
        print(f"  policy: {s['policy']}")
    return 0


def cmd_intent(a) -> int:
    from prism.intent import intent_conflicts, intent_notes
    from prism.pipeline import resolve_intent
    intent = resolve_intent(a.instruction, a.intent, llm=a.llm, model=a.model)
    conflicts = intent_conflicts(intent)
    if a.json:
        _print_json({"intent": intent.model_dump(), "success_predicate": intent.describe(),
                     "conflicts": conflicts, "notes": intent_notes(intent)})
    else:
        print(intent.describe())
        for n in intent_notes(intent):
            print(f"note: {n}")
        for c in conflicts:
            print(f"conflict: {c}")
    if conflicts:
        from prism.intent import IntentConflictError
        raise IntentConflictError("the intent cannot be met: " + "; ".join(conflicts))
    return 0


# ------------------------------------------------------------------ run / compare
def cmd_run(a) -> int:
    from prism.pipeline import run_pipeline
    s = run_pipeline(preset=a.preset, out=a.out, resume=a.resume, feedback=a.feedback, llm=a.llm,
                     model=a.model, seed=a.seed, force=a.force, augment=a.augment,
                     feedback_file=a.feedback_file, instruction=a.instruction,
                     feedback_timeout=a.feedback_timeout)
    print(json.dumps({k: s.get(k) for k in ("run_dir", "total_wall_s")}, indent=2))
    return 0


def cmd_compare(a) -> int:
    from prism.compare import run_compare
    _print_json(run_compare(preset=a.preset, out=a.out, seeds=a.seeds))
    return 0


# ------------------------------------------------------------------ bench / ui
def cmd_bench(a) -> int:
    if a.what == "sim":
        from prism.bench.sim import bench_sim
        res = bench_sim(num_envs=a.envs, threads=a.threads)
    elif a.what == "ppo":
        from prism.bench.ppo import bench_ppo
        res = bench_ppo(num_envs=a.envs, threads=a.threads, rnn_hidden=a.rnn_hidden, critic_hidden=a.critic_hidden)
    elif a.what == "sandbox":
        from prism.bench.sandbox import bench_sandbox
        res = bench_sandbox(num_envs=a.envs)
    elif a.what == "personalize":
        from prism.bench.personalize import PUBLIC_SUITE, bench_personalize, format_table
        if not a.policy:
            from prism.errors import ConfigError
            raise ConfigError("bench personalize needs --policy (a refined checkpoint, e.g. runs/X/refine/policy.pt)")
        res = bench_personalize(a.policy, suite=a.suite or PUBLIC_SUITE,
                                cases=[c for c in (a.cases or "").split(",") if c] or None, out=a.out,
                                dataset=a.dataset, modes=tuple(m for m in a.modes.split(",") if m),
                                preset=a.preset, progress=not a.json)
        if not a.json:
            print(format_table(res))
            return 0
    else:
        from prism.demos import bench_demos
        res = bench_demos()
    _print_out(json.dumps(res, indent=None if a.json else 2))
    return 0


def cmd_ui(a) -> int:
    from prism.web.server import main_ui
    return main_ui(a.runs_root, a.host, a.port)


# ------------------------------------------------------------------ parser
def build_parser() -> argparse.ArgumentParser:
    from prism import __version__
    p = argparse.ArgumentParser(prog="prism", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"prism {__version__}")
    sub = p.add_subparsers(dest="cmd", required=True)
    tasks = ["PickToss", "PickPlaceUpright"]

    env = sub.add_parser("env", help="scene utilities").add_subparsers(dest="env_cmd", required=True)
    r = env.add_parser("render", help="render a rollout to mp4, or the scene to png")
    r.add_argument("--task", choices=tasks, default="PickToss")
    r.add_argument("--policy", default="scripted", help="'scripted' or a checkpoint path")
    r.add_argument("--out", required=True,
                   help="FILE.mp4: the rollout as a video; FILE.png: one frame, the scene at the episode's start")
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--camera", default="front", choices=["front", "side", "top"])
    r.add_argument("--width", type=int, default=480)
    r.add_argument("--height", type=int, default=360)
    r.set_defaults(func=cmd_env_render)
    env.add_parser("state-api", help="print the documented reward state API").set_defaults(func=cmd_env_state_api)

    d = sub.add_parser("demos", help="demonstrations").add_subparsers(dest="demos_cmd", required=True)
    c = d.add_parser("collect", help="record demonstrations")
    c.add_argument("--operator", choices=["scripted", "keyboard", "spacemouse"], default="scripted")
    c.add_argument("--task", choices=tasks, default="PickToss")
    c.add_argument("--n", type=int, default=50)
    c.add_argument("--out", required=True)
    c.add_argument("--seed", type=int, default=0)
    c.add_argument("--skill", type=float, default=0.7, help="synthetic operator skill in [0, 1]")
    c.add_argument("--envs", type=int, default=25, help="parallel worlds for the synthetic operator")
    i = d.add_parser("info", help="counts, success rate, lengths, segments")
    i.add_argument("file")
    i.add_argument("--json", action="store_true")
    rp = d.add_parser("replay", help="replay stored states/actions, check they reproduce")
    rp.add_argument("file")
    rp.add_argument("--demo", type=lambda t: int(t) if t.isdigit() else t, default=0,
                    help="the demo: an index (3) or a name (demo_3)")
    rp.add_argument("--video")
    au = d.add_parser("augment", help="MimicGen-style generation from source demos")
    au.add_argument("--source", required=True)
    au.add_argument("--n", type=int, default=1000)
    au.add_argument("--out", required=True)
    au.add_argument("--seed", type=int, default=0)
    fl = d.add_parser("filter", help="keep successful demos / the first N")
    fl.add_argument("file")
    fl.add_argument("--out", required=True)
    fl.add_argument("--keep-failures", action="store_true")
    fl.add_argument("--max", type=int)
    mg = d.add_parser("merge", help="merge datasets recorded on the same scene")
    mg.add_argument("files", nargs="+")
    mg.add_argument("--out", required=True)
    for sp in (c, i, rp, au, fl, mg):
        sp.set_defaults(func=cmd_demos)

    il = sub.add_parser("il", help="imitation learning").add_subparsers(dest="il_cmd", required=True)
    t = il.add_parser("train", help="train the BC-GMM-RNN policy")
    t.add_argument("--dataset", required=True)
    t.add_argument("--extra", nargs="*", help="additional (e.g. augmented) datasets")
    t.add_argument("--out", required=True)
    t.add_argument("--epochs", type=int, default=120, help="epochs of --steps-per-epoch gradient steps")
    t.add_argument("--steps-per-epoch", type=int, default=100)
    t.add_argument("--lr", type=float, default=1e-3)
    t.add_argument("--min-std", type=float, default=1e-4,
                   help="floor of the GMM scales (robomimic: 1e-4; docs/results.md compares 0.01 on 50 demos)")
    t.add_argument("--obs-noise", type=float, default=0.0,
                   help="training-observation noise in dataset std units (docs/results.md compares 0.05 on 50 demos)")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--eval-episodes", type=int, default=50)
    t.add_argument("--final-episodes", type=int, default=500)
    t.add_argument("--resume", action="store_true")
    t.set_defaults(func=cmd_il_train)

    e = sub.add_parser("eval", help="evaluate a policy")
    e.add_argument("--policy", required=True)
    e.add_argument("--task", choices=tasks, default="PickToss")
    e.add_argument("--episodes", type=int, default=500)
    e.add_argument("--seed", type=int, default=10_000)
    e.add_argument("--mode", default="low_noise", choices=["low_noise", "mean_of_best", "stochastic"])
    e.add_argument("--video", action="store_true")
    e.add_argument("--out")
    e.set_defaults(func=cmd_eval)

    x = sub.add_parser("export", help="export a policy to TorchScript (and ONNX when available)")
    x.add_argument("--policy", required=True)
    x.add_argument("--out", required=True)
    x.set_defaults(func=cmd_export)

    rf = sub.add_parser("refine", help="PPO + BC refinement")
    rf.add_argument("--policy", help="imitation checkpoint")
    rf.add_argument("--dataset", help="demo dataset (the BC regularizer's buffer D*)")
    rf.add_argument("--extra", nargs="*", help="additional (e.g. augmented) datasets for the buffer, as `prism run` uses")
    rf.add_argument("--task", choices=tasks, default="PickToss")
    rf.add_argument("--envs", type=int, default=256)
    rf.add_argument("--steps", type=parse_steps, default=parse_steps("1.5M"))
    rf.add_argument("--bc-coef", type=float, default=0.1)
    rf.add_argument("--bc-decay", type=float, default=1.0)
    rf.add_argument("--actor-lr", type=float, default=1e-4)
    rf.add_argument("--eval-every", type=int, default=10)
    rf.add_argument("--eval-episodes", type=int, default=100)
    rf.add_argument("--final-episodes", type=int, default=500)
    rf.add_argument("--seed", type=int, default=0)
    rf.add_argument("--fresh", action="store_true", help="PPO from a fresh initialization")
    rf.add_argument("--ablate", action="store_true", help="PRISM vs gamma=0 vs fresh init, same budget")
    rf.add_argument("--seeds", type=int, default=1, help="with --ablate: seeds --seed .. --seed + K - 1")
    rf.add_argument("--resume", action="store_true")
    rf.add_argument("--out", required=True)
    rf.set_defaults(func=cmd_refine)

    pe = sub.add_parser("personalize", help="instruction-to-reward loop with human feedback")
    pe.add_argument("--policy", help="refined checkpoint (not needed for eureka-only)")
    pe.add_argument("--task", choices=tasks, default="PickPlaceUpright")
    pe.add_argument("--instruction")
    pe.add_argument("--llm", choices=["offline", "openai"], default="offline")
    pe.add_argument("--model", help="LLM model name (or PRISM_LLM_MODEL)")
    pe.add_argument("--feedback", choices=["cli", "file", "simulated", "web", "none"], default="simulated")
    pe.add_argument("--feedback-file")
    pe.add_argument("--feedback-timeout", type=float)
    pe.add_argument("--mode", choices=["hybrid", "auto", "eureka-only"], default="hybrid")
    pe.add_argument("--dataset", help="demo dataset (observation statistics for eureka-only)")
    pe.add_argument("--preset", choices=["quick", "default"], default="default")
    pe.add_argument("--executor", choices=["local", "ray"], default="local")
    pe.add_argument("--workers", type=_positive_int,
                    help="candidates trained at once (local executor; default: the preset's, else 1)")
    pe.add_argument("--goal-input-gain", type=float,
                    help="amplify the start policy's target-pad inputs this much, function-preserving "
                         "(default 8; 1 disables it)")
    pe.add_argument("--gripper-mean-gain", type=float,
                    help="scale the start policy's gripper pre-activation by this, keeping its sign, so "
                         "fine-tuning can learn to let go (default 0.25; 1 disables it)")
    pe.add_argument("--intent", help="an intent file (JSON/YAML, as `prism intent --json` prints under 'intent') "
                                     "instead of compiling the instruction")
    pe.add_argument("--yes", action="store_true",
                    help="do not ask before training (without a terminal it never asks)")
    pe.add_argument("--seed", type=int, default=0)
    pe.add_argument("--out", required=True)
    pe.set_defaults(func=cmd_personalize)

    it = sub.add_parser("intent", help="compile an instruction into an intent and print its success predicate")
    it.add_argument("instruction", nargs="?", default=None, help="what the person wants, in words")
    it.add_argument("--intent", help="check and print an intent file instead")
    it.add_argument("--llm", choices=["offline", "openai"], default="offline", help="who compiles it (default offline)")
    it.add_argument("--model", help="LLM model name (or PRISM_LLM_MODEL)")
    it.add_argument("--json", action="store_true", help="print JSON: the intent, the predicate in words, conflicts")
    it.set_defaults(func=cmd_intent)

    ru = sub.add_parser("run", help="the whole pipeline, offline, with a report")
    ru.add_argument("--preset", choices=["quick", "default"], default="default")
    ru.add_argument("--out", help="run directory (default runs/<preset>-<date>)")
    ru.add_argument("--resume", help="continue the run in this directory")
    ru.add_argument("--feedback", choices=["simulated", "cli", "web", "file", "none"], default="simulated",
                    help="who answers at the human checkpoints (none: no checkpoints)")
    ru.add_argument("--feedback-file")
    ru.add_argument("--feedback-timeout", type=float,
                    help="seconds to wait for a person at a checkpoint before going on in auto mode")
    ru.add_argument("--llm", choices=["offline", "openai"], default="offline")
    ru.add_argument("--model")
    ru.add_argument("--instruction")
    ru.add_argument("--no-augment", dest="augment", action="store_false",
                    help="skip the MimicGen-style augmentation of the demos (on by default, as in the paper)")
    ru.add_argument("--seed", type=int, default=0)
    ru.add_argument("--force", action="store_true", help="overwrite an existing run directory")
    ru.set_defaults(func=cmd_run)

    co = sub.add_parser("compare", help="hybrid vs auto vs eureka-only over seeds (paper Fig. 3)")
    co.add_argument("--preset", choices=["quick", "default"], default="default")
    co.add_argument("--seeds", type=int, default=3)
    co.add_argument("--out", default="runs/compare")
    co.set_defaults(func=cmd_compare)

    b = sub.add_parser("bench", help="benchmarks against a baseline measured in the same run")
    b.add_argument("what", choices=["sim", "ppo", "demos", "sandbox", "personalize"])
    b.add_argument("--suite", help="personalize: a suite file (default: the public suite)")
    b.add_argument("--cases", help="personalize: comma-separated case names (default: all)")
    b.add_argument("--policy", help="personalize: the refined checkpoint every case starts from")
    b.add_argument("--dataset", help="personalize: the demo dataset (deadline checks)")
    b.add_argument("--modes", default="hybrid,auto", help="personalize: modes to run (default hybrid,auto)")
    b.add_argument("--preset", choices=["quick", "default"], default="default", help="personalize: budget preset")
    b.add_argument("--out", default="runs/bench-personalize", help="personalize: output folder (resumable)")
    b.add_argument("--json", action="store_true", help="one-line JSON")
    b.add_argument("--envs", type=int, default=256)
    b.add_argument("--threads", type=int, default=2)
    b.add_argument("--rnn-hidden", type=_positive_int, default=None,
                   help="ppo: PRISM's LSTM and GMM-MLP width instead of the pipeline's (128)")
    b.add_argument("--critic-hidden", type=parse_layer_sizes, default=None,
                   help="ppo: PRISM's critic layer sizes, e.g. 64,64, instead of the pipeline's (256,256)")
    b.set_defaults(func=cmd_bench)

    u = sub.add_parser("ui", help="browse past runs in the browser")
    u.add_argument("runs_root", nargs="?", default="runs")
    u.add_argument("--host", default="127.0.0.1")
    u.add_argument("--port", type=int, default=0)
    u.set_defaults(func=cmd_ui)
    _show_defaults(p)
    return p


def _default_note(action: argparse.Action) -> str:
    if action.required:
        return "(required)"
    if action.default is None:
        return "(default: not set)"
    if isinstance(action, argparse._StoreTrueAction):
        return "(default: off)"
    if isinstance(action, argparse._StoreFalseAction):
        return "(default: on)"
    return f"(default: {action.default})".replace("%", "%%")


def _show_defaults(parser: argparse.ArgumentParser) -> None:
    """Every option of every subcommand ends its help with its default (or says required / unset)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                _show_defaults(sub)
        elif action.option_strings and action.help is not argparse.SUPPRESS and \
                not isinstance(action, (argparse._HelpAction, argparse._VersionAction)) and \
                "(default" not in (action.help or "") and "(required)" not in (action.help or ""):
            action.help = f"{action.help or ''} {_default_note(action)}".strip()


BUG_REPORT = ("prism: this is a bug in PRISM {version}, not a problem with your input; please report it to "
              "the PRISM maintainers with the command line and the traceback above")


def main(argv=None) -> int:
    """Run one command. Exit status: 0 done, 2 bad input (a PrismError or a path problem, printed
    as one line ``prism: error: <message>``; argparse uses 2 for bad options too), 130 interrupted,
    1 a bug (any other exception: its traceback and a line saying where to report it)."""
    args = build_parser().parse_args(argv)
    from prism.interrupt import install_sigint_handler
    install_sigint_handler()
    try:
        return args.func(args) or 0
    except KeyboardInterrupt:
        print("\ninterrupted: finished work is saved; rerun with --resume to continue", file=sys.stderr)
        return 130
    except USER_ERRORS as exc:  # expected failures carry a message naming what and where
        print(f"prism: error: {exc}", file=sys.stderr)
        return 2
    except Exception:
        traceback.print_exc()
        print(BUG_REPORT.format(version=prism.__version__), file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
