"""`prism`: one entry point; the subcommands mirror the pipeline's stages.

  prism demos collect|info|replay|augment|filter|merge   demonstrations (robomimic HDF5)
  prism il train                                         BC-GMM-RNN imitation (Eq. 1)
  prism refine                                           PPO + BC regularizer (Eq. 2)
  prism personalize                                      instruction -> reward loop with feedback
  prism eval | export                                    evaluate / export a policy
  prism run | compare                                    the whole pipeline / the paper's comparison
  prism intent --instruction TEXT                        what success will mean (the intent)
  prism bench sim|ppo|render|demos|sandbox|personalize   benchmarks (JSON)
  prism env render | env state-api                       scene utilities
  prism ui --runs DIR                                    browse past runs in the browser

Names, the same in every subcommand:
  --policy FILE       the checkpoint a command reads (e.g. runs/X/refine/policy.pt)
  --dataset FILE      the demonstrations (robomimic HDF5) it reads; --extra FILE... adds more
  --instruction TEXT  what the person wants, in words
  --runs DIR          a folder of runs it reads (prism ui)
  --out PATH          what it writes: a file or a run/stage directory
  --resume            continue the work already in --out from its checkpoints;
                      --resume DIR is short for --out DIR --resume
Older spellings still work: a dataset or runs folder given as the first argument, `augment
--source FILE`, `intent "TEXT"`, `run --resume DIR`. Every subcommand's --help ends with an example.
"""
from __future__ import annotations

import argparse
import json
import sys
import traceback
from pathlib import Path

import prism
from prism.cli_args import (  # noqa: F401  (parse_steps and friends are imported from here too)
    METAVARS, PrismParser, RESUME_HELP, _ResumeAction, _command,
    _config_options, _config_value, _default_note, _every_setting, _input,
    _out, _positive_int, _print_json, _print_out, _resolved,
    _setting, _setting_leaves, _settings, _show_defaults, parse_layer_sizes,
    parse_steps,
)
from prism.errors import USER_ERRORS
from prism.sim.scene import ARMS, CAMERAS, DEFAULT_ARM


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
        env = BatchedEnv(a.task, 1, seed=a.seed, threads=1, autoreset=False, arm=a.arm)
        env.reset(seed=a.seed)
        write_png(env.render_frame(0, a.camera, a.width, a.height), out)
        print(f"wrote {out} ({a.task}, seed {a.seed}, arm {a.arm}, the scene at the episode's start; "
              ".mp4 renders the rollout)")
        return 0
    if a.arm != DEFAULT_ARM:
        print(f"prism: error: --arm {a.arm} renders .png only (policy rollouts run on the default scene, "
              f"{DEFAULT_ARM})", file=sys.stderr)
        return 2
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
        info = demos.info(a.dataset)
        _print_out(json.dumps(info, indent=2) if a.json else demos.format_info(info))
    elif a.demos_cmd == "replay":
        _print_json(demos.replay(a.dataset, demo=a.demo, video=a.video))
    elif a.demos_cmd == "augment":
        _print_json(demos.augment(a.dataset, n=a.n, out_path=a.out, seed=a.seed))
    elif a.demos_cmd == "filter":
        _print_json(demos.filter_dataset(a.dataset, a.out, successful_only=not a.keep_failures, max_demos=a.max))
    elif a.demos_cmd == "merge":
        _print_json(demos.merge_datasets(a.dataset, a.out))
    return 0


# ------------------------------------------------------------------ il / eval / export
def cmd_il_train(a) -> int:
    from prism.pipeline import train_il_stage
    cfg = _resolved(a).il
    final = _settings(a, "il").get("final_episodes", cfg.final_episodes)
    summary = train_il_stage(a.dataset, a.out, cfg.train, resume=a.resume, extra_datasets=a.extra or (),
                             final_episodes=final, **_settings(a, "il.train"))
    print(f"IL success on {summary['task']}: {100 * summary['success_rate']:.1f} % "
          f"over {summary['evaluation']['episodes']} episodes; checkpoint {summary['policy']}")
    return 0


def cmd_eval(a) -> int:
    from prism.evaluate import evaluate_policy, format_summary, write_summary
    from prism.policies.gmm_rnn import load_checkpoint
    from prism.sim.vec_env import OBS_DIM
    model, meta = load_checkpoint(a.policy, expected_obs_dim=OBS_DIM)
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
    from dataclasses import replace

    from prism.rl.refine import ablate, refine
    stage = _resolved(a).refine
    cfg = replace(stage.ppo, **_settings(a, "refine.ppo"))
    final = _settings(a, "refine").get("final_episodes", stage.final_episodes)
    buffer = [a.dataset, *a.extra] if a.dataset and a.extra else a.dataset
    if a.ablate:
        _print_json(ablate(a.policy, buffer, a.out, cfg, seeds=a.seeds, eval_episodes=final))
        return 0
    s = refine(a.policy, a.out, cfg, dataset_path=buffer, fresh=a.fresh, resume=a.resume, eval_episodes=final)
    print(f"refined success on {cfg.task}: {100 * s['success_rate']:.1f} % over "
          f"{s['evaluation']['episodes']} episodes ({s['env_steps']:,} env steps, {s['wall_s'] / 60:.1f} min)")
    return 0


# ------------------------------------------------------------------ personalize
def cmd_personalize(a) -> int:
    from prism.pipeline import personalize_stage
    s = personalize_stage(a.policy, a.out, instruction=a.instruction, llm=a.llm, model=a.model,
                          feedback=a.feedback, feedback_file=a.feedback_file, mode=a.mode, task=a.task,
                          dataset=a.dataset, preset=a.preset, executor=a.executor, workers=a.workers,
                          feedback_timeout=a.feedback_timeout, seed=a.seed, intent=a.intent, confirm=not a.yes,
                          config=_resolved(a, a.preset).personalize,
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
    s = run_pipeline(preset=a.preset, out=a.out, resume=a.out if a.resume else None, feedback=a.feedback, llm=a.llm,
                     model=a.model, seed=a.seed, force=a.force, augment=a.augment,
                     feedback_file=a.feedback_file, instruction=a.instruction,
                     feedback_timeout=a.feedback_timeout, config_file=a.config, sets=a.sets,
                     threads=a.threads, started_at=prism.IMPORT_STARTED)
    print(json.dumps({k: s.get(k) for k in ("run_dir", "total_wall_s")}, indent=2))
    return 0


def cmd_config(a) -> int:
    from prism.config import describe, to_dict
    cfg = _resolved(a, a.preset)
    if a.json:
        _print_json(to_dict(cfg))
    else:
        sys.stdout.write(describe(cfg))
    return 0


def cmd_compare(a) -> int:
    from prism.compare import run_compare
    _print_json(run_compare(preset=a.preset, out=a.out, seeds=a.seeds,
                            modes=tuple(m for m in a.modes.split(",") if m), jobs=a.jobs))
    return 0


# ------------------------------------------------------------------ bench / ui
def cmd_bench(a) -> int:
    if a.what == "sim":
        from prism.bench.sim import bench_sim
        res = bench_sim(num_envs=a.envs, threads=a.threads, arm=a.arm)
    elif a.what == "ppo":
        from prism.bench.ppo import bench_ppo
        res = bench_ppo(num_envs=a.envs, threads=a.threads, rnn_hidden=a.rnn_hidden, critic_hidden=a.critic_hidden,
                        processes=a.processes)
    elif a.what == "render":
        from prism.bench.render import bench_render
        res = bench_render()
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
    return main_ui(a.runs, a.host, a.port)


# ------------------------------------------------------------------ parser
def build_parser() -> argparse.ArgumentParser:
    from prism import __version__
    p = PrismParser(prog="prism", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"prism {__version__}")
    sub = p.add_subparsers(dest="cmd", required=True)
    tasks = ["PickToss", "PickPlaceUpright"]

    env = _command(sub, "env", "scene utilities",
                   "prism env render --task PickToss --out scene.png").add_subparsers(dest="env_cmd", required=True)
    r = _command(env, "render", "render a rollout to mp4, or the scene to png",
                 "prism env render --task PickToss --policy runs/q/refine/policy.pt --out rollout.mp4")
    r.add_argument("--task", choices=tasks, default="PickToss")
    r.add_argument("--policy", default="scripted", help="'scripted' or a checkpoint path")
    r.add_argument("--out", required=True,
                   help="FILE.mp4: the rollout as a video; FILE.png: one frame, the scene at the episode's start")
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--camera", default=None, choices=sorted({c for cams in CAMERAS.values() for c in cams}),
                   help="default: the scene's first (panda: front34, a three-quarter view; capsules: "
                        "front); pad: the target pad close up (front34 and pad: the panda scene only)")
    r.add_argument("--arm", default=DEFAULT_ARM, choices=ARMS,
                   help="panda: the Franka Panda's meshes (gymnasium-robotics) and arm-furniture collisions "
                        "(the default); capsules: grey capsules on the Panda's chain; .mp4 renders the "
                        "default scene (PRISM_ARM=capsules makes capsules the default)")
    r.add_argument("--width", type=int, default=480)
    r.add_argument("--height", type=int, default=360)
    r.set_defaults(func=cmd_env_render)
    _command(env, "state-api", "print the documented reward state API",
             "prism env state-api").set_defaults(func=cmd_env_state_api)

    d = _command(sub, "demos", "demonstrations",
                 "prism demos info --dataset runs/q/demos/demos.hdf5").add_subparsers(dest="demos_cmd", required=True)
    c = _command(d, "collect", "record demonstrations",
                 "prism demos collect --operator scripted --task PickToss --n 50 --out demos.hdf5")
    c.add_argument("--operator", choices=["scripted", "keyboard", "spacemouse"], default="scripted")
    c.add_argument("--task", choices=tasks, default="PickToss")
    c.add_argument("--n", type=int, default=50)
    c.add_argument("--out", required=True, help="the HDF5 file to write")
    c.add_argument("--seed", type=int, default=0)
    c.add_argument("--skill", type=float, default=0.7, help="synthetic operator skill in [0, 1]")
    c.add_argument("--envs", type=int, default=25, help="parallel worlds for the synthetic operator")
    i = _command(d, "info", "counts, success rate, lengths, segments", "prism demos info --dataset demos.hdf5 --json")
    _input(i, "--dataset", "the demo file (HDF5)", positional=True, required=True, metavar="FILE")
    i.add_argument("--json", action="store_true")
    rp = _command(d, "replay", "replay stored states/actions, check they reproduce",
                  "prism demos replay --dataset demos.hdf5 --demo demo_3 --video demo_3.mp4")
    _input(rp, "--dataset", "the demo file (HDF5)", positional=True, required=True, metavar="FILE")
    rp.add_argument("--demo", type=lambda t: int(t) if t.isdigit() else t, default=0,
                    help="the demo: an index (3) or a name (demo_3)")
    rp.add_argument("--video", help="an mp4 file rendered from the replay")
    au = _command(d, "augment", "MimicGen-style generation from source demos",
                  "prism demos augment --dataset demos.hdf5 --n 1000 --out augmented.hdf5")
    _input(au, "--dataset", "the source demos (HDF5)", old=("--source",), positional=True, required=True,
           metavar="FILE")
    au.add_argument("--n", type=int, default=1000)
    au.add_argument("--out", required=True, help="the HDF5 file to write")
    au.add_argument("--seed", type=int, default=0)
    fl = _command(d, "filter", "keep successful demos / the first N",
                  "prism demos filter --dataset demos.hdf5 --out ok.hdf5 --max 40")
    _input(fl, "--dataset", "the demo file (HDF5)", positional=True, required=True, metavar="FILE")
    fl.add_argument("--out", required=True, help="the HDF5 file to write")
    fl.add_argument("--keep-failures", action="store_true")
    fl.add_argument("--max", type=int, help="keep at most this many demos")
    mg = _command(d, "merge", "merge datasets recorded on the same scene",
                  "prism demos merge --dataset a.hdf5 b.hdf5 --out ab.hdf5")
    _input(mg, "--dataset", "the demo files (HDF5)", positional=True, required=True, nargs="+", metavar="FILE")
    mg.add_argument("--out", required=True, help="the HDF5 file to write")
    for sp in (c, i, rp, au, fl, mg):
        sp.set_defaults(func=cmd_demos)

    il = _command(sub, "il", "imitation learning",
                  "prism il train --dataset demos.hdf5 --out runs/il").add_subparsers(dest="il_cmd", required=True)
    t = _command(il, "train", "train the BC-GMM-RNN policy",
                 "prism il train --dataset demos.hdf5 --extra augmented.hdf5 --epochs 120 --out runs/il")
    t.add_argument("--dataset", required=True, help="the demo file (HDF5)")
    t.add_argument("--extra", nargs="*", help="additional (e.g. augmented) datasets")
    _out(t, "the stage directory (best.pt, last.pt, metrics)", resumable=True)
    _config_options(t)          # their il.* keys apply; the flags below win over them
    _setting(t, "--epochs", int, "il.train.epochs", "epochs of --steps-per-epoch gradient steps")
    _setting(t, "--steps-per-epoch", int, "il.train.steps_per_epoch")
    _setting(t, "--lr", float, "il.train.lr")
    _setting(t, "--min-std", float, "il.train.min_std",
             "floor of the GMM scales (robomimic: 1e-4; docs/results.md compares 0.01 on 50 demos)")
    _setting(t, "--obs-noise", float, "il.train.obs_noise",
             "training-observation noise in dataset std units (docs/results.md compares 0.05 on 50 demos)")
    _setting(t, "--seed", int, "il.train.seed")
    _setting(t, "--eval-episodes", int, "il.train.eval_episodes")
    _setting(t, "--final-episodes", int, "il.final_episodes")
    _every_setting(t, "il")
    t.set_defaults(func=cmd_il_train)

    e = _command(sub, "eval", "evaluate a policy",
                 "prism eval --policy runs/q/refine/policy.pt --task PickToss --episodes 100")
    e.add_argument("--policy", required=True, help="the checkpoint (e.g. runs/X/refine/policy.pt)")
    e.add_argument("--task", choices=tasks, default="PickToss")
    e.add_argument("--episodes", type=int, default=500)
    e.add_argument("--seed", type=int, default=10_000)
    e.add_argument("--mode", default="low_noise", choices=["low_noise", "mean_of_best", "stochastic"])
    e.add_argument("--video", action="store_true")
    e.add_argument("--out", help="the summary's directory (default: eval_<task> beside the checkpoint)")
    e.set_defaults(func=cmd_eval)

    x = _command(sub, "export", "export a policy to TorchScript (and ONNX when available)",
                 "prism export --policy runs/q/personalize/policy.pt --out exported/")
    x.add_argument("--policy", required=True, help="the checkpoint")
    x.add_argument("--out", required=True, help="the export directory (policy_step.ts, policy_step.json)")
    x.set_defaults(func=cmd_export)

    rf = _command(sub, "refine", "PPO + BC refinement",
                  "prism refine --policy runs/il/best.pt --dataset demos.hdf5 --steps 1.5M --out runs/refine")
    rf.add_argument("--policy", help="imitation checkpoint")
    rf.add_argument("--dataset", help="demo dataset (the BC regularizer's buffer D*)")
    rf.add_argument("--extra", nargs="*", help="additional (e.g. augmented) datasets for the buffer, as `prism run` uses")
    _config_options(rf)         # their refine.* keys apply; the flags below win over them
    _setting(rf, "--task", str, "refine.ppo.task", choices=tasks)
    _setting(rf, "--envs", int, "refine.ppo.num_envs")
    _setting(rf, "--steps", parse_steps, "refine.ppo.total_steps", "env steps, e.g. 1.5M")
    _setting(rf, "--bc-coef", float, "refine.ppo.bc_coef")
    _setting(rf, "--bc-decay", float, "refine.ppo.bc_decay")
    _setting(rf, "--actor-lr", float, "refine.ppo.actor_lr")
    _setting(rf, "--eval-every", int, "refine.ppo.eval_every")
    _setting(rf, "--eval-episodes", int, "refine.ppo.eval_episodes")
    _setting(rf, "--final-episodes", int, "refine.final_episodes")
    _setting(rf, "--seed", int, "refine.ppo.seed")
    rf.add_argument("--fresh", action="store_true", help="PPO from a fresh initialization")
    rf.add_argument("--ablate", action="store_true", help="PRISM vs gamma=0 vs fresh init, same budget")
    rf.add_argument("--seeds", type=int, default=1, help="with --ablate: seeds --seed .. --seed + K - 1")
    _out(rf, "the stage directory (policy.pt, last.pt, metrics)", resumable=True)
    _every_setting(rf, "refine")
    rf.set_defaults(func=cmd_refine)

    pe = _command(sub, "personalize", "instruction-to-reward loop with human feedback",
                  'prism personalize --policy runs/q/refine/policy.pt --dataset runs/q/demos/demos.hdf5 '
                  '--instruction "place the cube upright on the mark" --out runs/p')
    pe.add_argument("--policy", help="refined checkpoint (not needed for eureka-only)")
    pe.add_argument("--task", choices=tasks, default="PickPlaceUpright")
    pe.add_argument("--instruction", help="what the person wants, in words (default: the paper's)")
    pe.add_argument("--llm", choices=["offline", "openai"], default="offline")
    pe.add_argument("--model", help="LLM model name (or PRISM_LLM_MODEL)")
    pe.add_argument("--feedback", choices=["cli", "file", "simulated", "web", "none"], default="simulated")
    pe.add_argument("--feedback-file")
    pe.add_argument("--feedback-timeout", type=float)
    pe.add_argument("--mode", choices=["hybrid", "auto", "eureka-only"], default="hybrid")
    pe.add_argument("--dataset", help="demo dataset (observation statistics for eureka-only)")
    pe.add_argument("--preset", choices=["quick", "default"], default="default")
    _config_options(pe)         # their personalize.* keys apply; the flags below win over them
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
    pe.add_argument("--out", required=True, help="the stage directory (policy.pt, intent.json, iterations)")
    _every_setting(pe, "personalize", skip=tuple(f"personalize.{k}" for k in (
        "task", "instruction", "mode", "workers", "executor", "goal_input_gain", "gripper_mean_gain")))
    pe.set_defaults(func=cmd_personalize)

    it = _command(sub, "intent", "compile an instruction into an intent and print its success predicate",
                  'prism intent --instruction "place the cube on the mark and keep it below 10 cm" --json')
    _input(it, "--instruction", "what the person wants, in words", positional=True, metavar="TEXT")
    it.add_argument("--intent", help="check and print an intent file instead")
    it.add_argument("--llm", choices=["offline", "openai"], default="offline", help="who compiles it (default offline)")
    it.add_argument("--model", help="LLM model name (or PRISM_LLM_MODEL)")
    it.add_argument("--json", action="store_true", help="print JSON: the intent, the predicate in words, conflicts")
    it.set_defaults(func=cmd_intent)

    ru = _command(sub, "run", "the whole pipeline, offline, with a report", "prism run --preset quick --out runs/q")
    ru.add_argument("--preset", choices=["quick", "default"], default="default")
    _out(ru, "run directory (default runs/<preset>-<date>)", resumable=True, required=False)
    ru.add_argument("--feedback", choices=["simulated", "cli", "web", "file", "none"], default="simulated",
                    help="who answers at the human checkpoints (none: no checkpoints)")
    ru.add_argument("--feedback-file")
    ru.add_argument("--feedback-timeout", type=float,
                    help="seconds to wait for a person at a checkpoint before going on in auto mode")
    ru.add_argument("--llm", choices=["offline", "openai"], default="offline")
    ru.add_argument("--model")
    ru.add_argument("--instruction", help="what the person wants, in words (default: the paper's)")
    ru.add_argument("--no-augment", dest="augment", action="store_const", const=False, default=None,
                    help="skip the MimicGen-style augmentation of the demos (default: augment, as in the paper; "
                         "same as --set augment.enabled=false)")
    ru.add_argument("--seed", type=int, default=None,
                    help="seeds every stage (default: 0, or the config's `seed`)")
    _config_options(ru)
    ru.add_argument("--force", action="store_true", help="overwrite an existing run directory")
    _every_setting(ru, skip=("seed", "augment.enabled", "personalize.instruction"))
    ru.set_defaults(func=cmd_run)

    cf = _command(sub, "config", "print the resolved settings of `prism run`: every field, defaults < preset "
                                 "< --config < --set", "prism config --preset quick --set il.train.epochs=5")
    cf.add_argument("--preset", choices=["quick", "default"], default="default")
    _config_options(cf)
    cf.add_argument("--json", action="store_true", help="print JSON instead of YAML")
    _every_setting(cf)
    cf.set_defaults(func=cmd_config)

    co = _command(sub, "compare", "hybrid vs auto vs eureka-only over seeds (paper Fig. 3)",
                  "prism compare --preset quick --seeds 3 --out runs/compare")
    co.add_argument("--preset", choices=["quick", "default"], default="default")
    co.add_argument("--seeds", type=int, default=3)
    co.add_argument("--out", default="runs/compare", help="one run per seed (DIR/seed<k>/) and the comparison")
    co.add_argument("--modes", default="hybrid,auto,eureka-only",
                    help="arms to compare (default all three; hybrid always: it is each seed's prism run)")
    co.add_argument("--jobs", type=int, default=1,
                    help="parts (a seed's run, an arm) trained at once, each in its own process with an equal "
                         "share of the cores and its own log; 2 on a 2-core machine does the comparison in "
                         "less wall time (docs/results.md)")
    co.set_defaults(func=cmd_compare)

    b = _command(sub, "bench", "benchmarks against a baseline measured in the same run",
                 "prism bench personalize --policy runs/q/refine/policy.pt --preset quick")
    b.add_argument("what", choices=["sim", "ppo", "render", "demos", "sandbox", "personalize"])
    b.add_argument("--suite", help="personalize: a suite file (default: the public suite)")
    b.add_argument("--cases", help="personalize: comma-separated case names (default: all)")
    b.add_argument("--policy", help="personalize: the refined checkpoint every case starts from")
    b.add_argument("--dataset", help="personalize: the demo dataset (deadline checks)")
    b.add_argument("--modes", default="hybrid,auto", help="personalize: modes to run (default hybrid,auto)")
    b.add_argument("--preset", choices=["quick", "default"], default="default", help="personalize: budget preset")
    b.add_argument("--out", default="runs/bench-personalize", help="personalize: output folder (resumable)")
    b.add_argument("--json", action="store_true", help="one-line JSON")
    b.add_argument("--envs", type=int, default=256)
    b.add_argument("--arm", default=DEFAULT_ARM, choices=ARMS, help="sim: the scene's arm")
    b.add_argument("--threads", type=int, default=2)
    b.add_argument("--rnn-hidden", type=_positive_int, default=None,
                   help="ppo: PRISM's LSTM and GMM-MLP width instead of the pipeline's (128)")
    b.add_argument("--critic-hidden", type=parse_layer_sizes, default=None,
                   help="ppo: PRISM's critic layer sizes, e.g. 64,64, instead of the pipeline's (256,256)")
    b.add_argument("--processes", type=_positive_int, default=None,
                   help="ppo: train PRISM over N data-parallel processes, the --threads split evenly "
                        "(default 1, as the pipeline)")
    b.set_defaults(func=cmd_bench)

    u = _command(sub, "ui", "browse past runs in the browser", "prism ui --runs runs/")
    _input(u, "--runs", "the folder of runs to browse", positional=True, default="runs", metavar="DIR")
    u.add_argument("--host", default="127.0.0.1")
    u.add_argument("--port", type=int, default=0)
    u.set_defaults(func=cmd_ui)
    _show_defaults(p)
    return p


BUG_REPORT = ("prism: this is a bug in PRISM {version}, not a problem with your input; please report it to "
              "the PRISM maintainers with the command line and the traceback above")


def main(argv=None) -> int:
    """Run one command. Exit status: 0 done, 2 bad input (a PrismError or a path problem, printed
    as one line ``prism: error: <message>``; argparse uses 2 for bad options too), 130 interrupted,
    1 a bug (any other exception: its traceback and a line saying where to report it)."""
    args = build_parser().parse_args(argv)
    from prism.interrupt import install_interrupt_handler
    install_interrupt_handler()
    try:
        return args.func(args) or 0
    except KeyboardInterrupt:
        # a command without --resume (compare, personalize) reads every finished part back when run again
        how = "rerun with --resume" if hasattr(args, "resume") else "run the same command again"
        print(f"\ninterrupted: finished work is saved; {how} to continue", file=sys.stderr)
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
