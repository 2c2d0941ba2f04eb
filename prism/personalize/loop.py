"""The personalization loop (paper §3.3; the Eureka paradigm with sparse human feedback).

For each iteration: the author proposes K reward candidates, revising the base's reward -> each is
validated in the sandbox -> each valid one fine-tunes the base policy for B env steps (in a worker
process) -> fitness = the intent's success on seeded evaluation episodes -> the best candidate is
kept -> a reflection on its training statistics goes back to the author. The base is the best
policy so far, or a later candidate that raised the weakest item (``_carries_forward``). After every N automated iterations
a human feedback prompt is requested (mode ``hybrid``); M cycles.

Everything is persisted under the run directory, one folder per iteration, so ``resume`` continues
after a crash without redoing finished candidates (a kill -9 loses only the candidates in flight).
"""
from __future__ import annotations

import json
import math
import shutil
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from prism.interrupt import raise_if_interrupted
from prism.io import write_json_atomic
from prism.personalize.executors import STARTUP_FAILURE_HINT
from prism.personalize.reflection import build_reflection, subsample
from prism.personalize.types import AuthorRequest, Checkpoint, Feedback
from prism.rl.config import thread_counts

DEFAULT_INSTRUCTION = ("Place the cube on the table at the marked spot instead of tossing it, "
                       "and keep it upright the whole time")
MODES = ("hybrid", "auto", "eureka-only")
STATE_FORMAT = "prism-personalize-2"
# a hybrid run's state at its first human prompt: where an auto run of the same loop can take over
PREFIX_SNAPSHOT = "state_at_first_prompt.json"
# config fields that change how a loop runs, not what it trains (thread counts: float-level differences at most)
RESULT_NEUTRAL_FIELDS = {"mode", "workers", "executor", "candidate_timeout_s", "memory_mb", "video_envs", "threads"}


from prism.errors import PersonalizeError  # noqa: E402


def relative_to_run(path: str, run_dir: Path) -> str:
    """A file of the run as a Checkpoint names it: relative to the run folder, whatever folder the
    command was started from (a path outside the run stays absolute; "" stays "")."""
    if not path:
        return ""
    p = Path(path).resolve()
    try:
        return str(p.relative_to(Path(run_dir).resolve()))
    except ValueError:
        return str(p)


def weakest_item(entry: dict, intent) -> float:
    """The lowest of a trained policy's item rates (goal and each constraint) on its fitness
    episodes; 0 for a policy not evaluated under this intent."""
    m = entry.get("metrics") or {}
    return min((float(m.get(k, 0.0)) for k in intent.metric_names), default=0.0)


@dataclass
class PersonalizeConfig:
    task: str = "PickPlaceUpright"
    instruction: str = DEFAULT_INSTRUCTION
    mode: str = "hybrid"
    iterations_per_cycle: int = 5        # N
    cycles: int = 2                      # M
    candidates: int = 2                  # K
    candidate_steps: int = 300_000       # B
    fitness_episodes: int = 100
    final_episodes: int = 500
    max_retries: int = 2                 # re-ask the author when every candidate of an iteration failed
    workers: int = 1
    threads: int = 2                     # CPU threads shared by the candidates trained at once
    executor: str = "local"
    candidate_timeout_s: float = 1800.0
    memory_mb: int = 6000
    video_envs: int = 6                  # rollouts recorded at each human checkpoint (0: no videos)
    # The refined policy never needed the target pad (a distractor in PickToss), so its weights on
    # the pad inputs are small and PPO learns to use them slowly: without a gain it places every cube
    # near the pad region's mean. The start checkpoint's pad inputs are amplified by this gain, without
    # changing its function (GMMRNNPolicy.amplify_inputs); docs/results.md compares gains 1, 4 and 8.
    # 1 disables it.
    # Only a start checkpoint is amplified: eureka-only's fresh policy is left as it is.
    goal_input_gain: float = 8.0
    # The refined policy's gripper mean sits deep in tanh's flat tail (pre-activation ~10 while it
    # holds the cube), so once a candidate stops letting go, PPO cannot learn to open it again and
    # the policy holds the cube on the pad (docs/results.md, "Letting go"). The start
    # checkpoint's gripper pre-activation is multiplied by this gain, which keeps its sign, so the
    # thresholded gripper command of the mean is unchanged (GMMRNNPolicy.soften_action_means).
    # 1 disables it. Eureka-only's fresh policy is left as it is.
    gripper_mean_gain: float = 0.25
    seed: int = 0
    ppo: dict = field(default_factory=lambda: {
        # a new behaviour, not a polish: a larger step and more exploration than refinement
        # (docs/results.md, "Budget and PPO", compares lr 2e-4 and 6e-4)
        "num_envs": 256, "rollout_len": 32, "actor_lr": 6e-4, "critic_lr": 1e-3, "clip": 0.2,
        "bc_coef": 0.0, "std_min": 0.1, "std_max": 0.3, "critic_warmup_iters": 2, "eval_every": 0,
        "target_kl": 0.1,
    })

    def __post_init__(self):
        if self.mode not in MODES:
            raise PersonalizeError(f"unknown mode '{self.mode}'; choose one of {', '.join(MODES)}")
        if not self.instruction or not self.instruction.strip():
            raise PersonalizeError("the instruction is empty: say what the robot should do differently")
        from dataclasses import fields as _fields

        from prism.rl.config import PPOConfig
        known = {f.name for f in _fields(PPOConfig)} - {"task", "intent", "total_steps", "seed"}
        unknown = sorted(set(self.ppo) - known)
        if unknown:     # a typo fails here, before anything trains, not in a worker an hour later
            raise PersonalizeError(f"unknown PPO setting(s) {unknown} in the personalize config; known: "
                                   f"{', '.join(sorted(known))}")
        if isinstance(self.threads, bool) or not isinstance(self.threads, int) or self.threads < 1:
            raise PersonalizeError(f"threads must be a whole number >= 1, got {self.threads!r}")
        for name in ("goal_input_gain", "gripper_mean_gain"):
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise PersonalizeError(f"{name} must be a finite number > 0, got {v!r}")

    @property
    def total_iterations(self) -> int:
        return self.iterations_per_cycle * self.cycles


def load_start_checkpoint(path: str | Path):
    """(model, metadata) of the policy personalization starts from; a policy of another observation
    layout is refused here, before anything trains, not in every candidate."""
    from prism.policies.gmm_rnn import CheckpointError, load_checkpoint
    from prism.sim.vec_env import OBS_DIM
    try:
        return load_checkpoint(path, expected_obs_dim=OBS_DIM)
    except CheckpointError as exc:
        raise PersonalizeError(str(exc)) from exc


class PersonalizationLoop:
    def __init__(self, cfg: PersonalizeConfig, out_dir: str | Path, init_policy: str | Path | None,
                 author, feedback=None, executor=None, dataset: str | Path | None = None,
                 base_terms_doc: str = "", progress: bool = True, share_prefix_from: str | Path | None = None,
                 intent=None):
        """``intent``: what success means (a prism.intent.Intent or its dict); None compiles the
        instruction offline. It is checked before anything trains."""
        from prism.intent import as_intent, check_intent, compile_instruction
        from prism.intent.check import shortest_demo_seconds
        self.cfg, self.out = cfg, Path(out_dir)
        intent = as_intent(intent) if intent is not None else compile_instruction(cfg.instruction)
        check_intent(intent, shortest_demo_seconds(str(dataset) if dataset else None))
        self.start_intent = intent
        self.out.mkdir(parents=True, exist_ok=True)
        self.author, self.feedback = author, feedback
        if executor is None:
            from prism.personalize.executors import make_executor
            executor = make_executor(cfg.executor, cfg.workers, cfg.candidate_timeout_s)
        self.executor = executor
        self.dataset = str(dataset) if dataset else None
        if cfg.mode == "eureka-only":
            init_policy = None             # the same loop from a fresh policy
        elif init_policy is None:
            raise PersonalizeError("hybrid/auto personalization starts from a refined policy: pass --policy")
        self.init_policy = str(init_policy) if init_policy else None
        self.base_terms_doc = base_terms_doc or "- task_success (weight 1): 1 on the step the cube is placed upright"
        self.progress_print = progress
        self._unmapped_shown = set(intent.unmapped)      # shown with the intent, before training
        self.state = self._load_state(share_prefix_from)

    # -- persistence --------------------------------------------------------------------------
    def _state_path(self) -> Path:
        return self.out / "state.json"

    def _load_state(self, share_prefix_from=None) -> dict:
        p = self._state_path()
        if p.exists():
            try:
                st = json.loads(p.read_text())
            except json.JSONDecodeError as exc:
                raise PersonalizeError(f"{p} is corrupted ({exc}); remove it to restart personalization") from exc
            if st.get("format") != STATE_FORMAT:
                raise PersonalizeError(f"{p} was written by an older PRISM version (format {st.get('format')!r}, "
                                       f"this one reads {STATE_FORMAT}); use a new --out")
            if st.get("config", {}).get("instruction") != self.cfg.instruction or \
                    st.get("config", {}).get("mode") != self.cfg.mode:
                raise PersonalizeError(f"{p} belongs to a run with another instruction or mode; use a new --out")
            if st.get("base") is None:
                st["base"] = dict(st["best"])
            return st
        if share_prefix_from is not None:
            st = self._shared_prefix(Path(share_prefix_from))
            if st is not None:
                st["base"] = st.get("base") or dict(st["best"])
                write_json_atomic(p, st)
                return st
        st = {"format": STATE_FORMAT, "config": asdict(self.cfg), "completed": 0,
                "intent": self.start_intent.model_dump(), "start_intent": self.start_intent.model_dump(),
                "best": {"fitness": -1.0, "policy": self._start_policy(), "code": "", "iteration": -1},
                # what the next iteration builds on (policy and reward): the best, or a later candidate
                # that raised the weakest item (see _carries_forward)
                "base": None,
                "metrics": [], "feedback_history": [], "reflection": "", "human_feedback": "",
                "errors": [], "tokens": {"prompt": 0, "completion": 0}, "accepted": False,
                "env_steps": 0, "wall_s": 0.0}
        st["base"] = dict(st["best"])
        return st

    def _start_task(self):
        from prism.intent import task_from_intent
        return task_from_intent(self.start_intent)

    def _start_policy(self) -> str | None:
        """The checkpoint the first iteration fine-tunes: the refined policy with its goal inputs
        amplified by ``goal_input_gain`` and its gripper mean softened by ``gripper_mean_gain``
        (written once into the run directory)."""
        cfg = self.cfg
        if self.init_policy is None:
            return None
        from prism.policies.gmm_rnn import _RESERVED, save_checkpoint
        from prism.sim.vec_env import GRIPPER_ACTION_DIM, goal_obs_dims
        model, meta = load_start_checkpoint(self.init_policy)
        if cfg.goal_input_gain == 1 and cfg.gripper_mean_gain == 1:
            return self.init_policy
        model.amplify_inputs(goal_obs_dims(self._start_task()), float(cfg.goal_input_gain))
        model.soften_action_means([GRIPPER_ACTION_DIM], float(cfg.gripper_mean_gain))
        keep = {k: v for k, v in meta.items() if k not in _RESERVED}   # save_checkpoint writes those
        keep["source"] = (f"{self.init_policy} with goal inputs amplified x{cfg.goal_input_gain:g} "
                          f"and the gripper mean's pre-activation scaled x{cfg.gripper_mean_gain:g}")
        return str(save_checkpoint(self.out / "start_policy.pt", model, keep))

    @property
    def intent(self):
        """The current intent (feedback may have changed it since the start)."""
        from prism.intent import Intent
        return Intent.model_validate(self.state["intent"])

    def _task(self):
        from prism.intent import task_from_intent
        return task_from_intent(self.intent)

    def _save_state(self) -> None:
        write_json_atomic(self._state_path(), self.state)

    def _shared_prefix(self, hybrid_dir: Path) -> dict | None:
        """An auto run's state taken over from a hybrid run's snapshot at its first human prompt.

        Until that prompt the two modes are the same loop (same config, author, seeds and start
        policy, no human input yet), so auto's first N iterations are the hybrid's: their folders are
        copied rather than trained again. None (train them) when this is not an auto run, the hybrid
        has not reached its first prompt, or the two runs differ in anything that changes results."""
        snap_path = hybrid_dir / PREFIX_SNAPSHOT
        if self.cfg.mode != "auto" or not snap_path.exists():
            return None
        try:
            st = json.loads(snap_path.read_text())
        except json.JSONDecodeError as exc:
            raise PersonalizeError(f"{snap_path} is corrupted ({exc}); remove it to train auto on its own") from exc
        mine = json.loads(json.dumps(asdict(self.cfg)))
        theirs = dict(st.get("config", {}))
        differ = sorted(k for k in set(mine) | set(theirs)
                        if k not in RESULT_NEUTRAL_FIELDS and mine.get(k) != theirs.get(k))
        theirs_init = st.pop("init_policy", None)
        if theirs_init is None or self.init_policy is None or Path(theirs_init).resolve() != Path(self.init_policy).resolve():
            differ.append("start policy")
        if differ:
            if self.progress_print:
                print(f"[personalize] not sharing {hybrid_dir}'s first iterations: it differs in {', '.join(differ)}")
            return None
        for k in range(st["completed"]):
            shutil.copytree(hybrid_dir / f"iter_{k:03d}", self.out / f"iter_{k:03d}", dirs_exist_ok=True)
        if (hybrid_dir / "start_policy.pt").exists():
            shutil.copy2(hybrid_dir / "start_policy.pt", self.out / "start_policy.pt")
        hybrid = hybrid_dir.resolve()

        def moved(path):    # a file outside the hybrid run is read where it is
            if path and Path(path).resolve().is_relative_to(hybrid):
                return str(self.out / Path(path).resolve().relative_to(hybrid))
            return path
        for e in [st["best"], *([st["base"]] if st.get("base") else []), *st.get("history", [])]:
            for k in ("policy", "episodes"):
                if e.get(k):
                    e[k] = moved(e[k])
        st["config"] = mine
        st["shared_prefix"] = {"from": str(hybrid_dir), "iterations": st["completed"]}
        if self.progress_print:
            print(f"[personalize] auto takes over the first {st['completed']} iterations of {hybrid_dir} "
                  f"(the same loop until its first human prompt)")
        return st

    # -- main loop -----------------------------------------------------------------------------
    def run(self) -> dict:
        cfg, st = self.cfg, self.state
        t_start = time.perf_counter() - st["wall_s"]
        while True:
            raise_if_interrupted()
            cycle = self._prompt_due()
            if cycle:
                if cycle == 1 and not (self.out / PREFIX_SNAPSHOT).exists():
                    # what an auto run of this loop would hold here (see _shared_prefix)
                    write_json_atomic(self.out / PREFIX_SNAPSHOT, {**st, "init_policy": self.init_policy})
                self._human_checkpoint(cycle=cycle, iteration=st["completed"] - 1)
                self._save_state()
            if st["completed"] >= cfg.total_iterations or st["accepted"]:
                break
            it = st["completed"]
            self._iteration(it)
            st["completed"] = it + 1
            st["wall_s"] = time.perf_counter() - t_start
            self._save_state()
        return self.finish(time.perf_counter() - t_start)

    def _prompt_due(self) -> int:
        """The cycle whose human prompt is owed now (0: none). A prompt is owed after every N
        iterations until it is answered, so a run killed while waiting for the person asks again."""
        cfg, st = self.cfg, self.state
        n = st["completed"]
        if cfg.mode != "hybrid" or self.feedback is None or n == 0 or n % cfg.iterations_per_cycle or st["accepted"]:
            return 0
        cycle = n // cfg.iterations_per_cycle
        answered = {r["cycle"] for r in st.get("feedback_records", [])}
        return 0 if cycle in answered else cycle

    def _iteration(self, it: int) -> None:
        cfg, st = self.cfg, self.state
        it_dir = self.out / f"iter_{it:03d}"
        it_dir.mkdir(exist_ok=True)
        errors = list(st.get("errors", []))
        results: list[dict] = []
        codes: list[str] = []
        for attempt in range(cfg.max_retries + 1):
            att_dir = it_dir if attempt == 0 else it_dir / f"retry_{attempt}"
            att_dir.mkdir(exist_ok=True)
            codes = self._propose(it, att_dir, errors)
            valid, jobs = self._validate(codes, att_dir)
            self._progress(stage="personalize", iteration=it + 1, total_iterations=cfg.total_iterations,
                           candidate=f"training {len(jobs)} of {len(codes)}", env_steps=st["env_steps"])
            trained = self.executor.run([j for _, j in jobs]) if jobs else []
            results = [None] * len(codes)  # type: ignore[list-item]
            for (ci, _), res in zip(jobs, trained):
                results[ci] = res
            for ci, v in enumerate(valid):
                if v is not None:
                    results[ci] = {"status": "invalid", "fitness": 0.0, "error": v}
            ok = [r for r in results if r and r.get("status") == "ok"]
            st["env_steps"] += sum(r.get("env_steps", 0) for r in ok)
            if ok:
                break
            errors = [f"candidate {ci}: {r.get('error')}" for ci, r in enumerate(results) if r]
            if results and all(r and STARTUP_FAILURE_HINT in str(r.get("error", "")) for r in results):
                # no worker could even start: not the reward's fault, asking the author again cannot help
                raise PersonalizeError(f"iteration {it + 1}: {results[0]['error']}. Finished work is kept; "
                                       "run the same command again after fixing it (prism run: with --resume).")
            if self.progress_print:
                print(f"[personalize] iteration {it + 1}: every candidate failed "
                      f"(attempt {attempt + 1}/{cfg.max_retries + 1}); errors go back to the author")
        # trained candidates first, then by fitness (an invalid one never wins a tie at 0 success)
        best_i = max(range(len(results)), key=lambda i: (bool(results[i]) and results[i].get("status") == "ok",
                                                          results[i].get("fitness", 0.0) if results[i] else -1.0))
        best = results[best_i]
        intent = self.intent
        bm = best.get("metrics", {})
        row = {"iteration": it + 1, "success": best.get("fitness", 0.0),
               "place_success": bm.get("place_success", 0.0),
               "upright_success": bm.get("upright_success", 0.0),
               "intent_metrics": {k: bm.get(k, 0.0) for k in intent.metric_names},
               "failure_modes": best.get("failure_modes", {}), "env_steps": st["env_steps"],
               "candidate": best_i, "status": best.get("status"),
               "candidates": [{"fitness": r.get("fitness", 0.0), "status": r.get("status"),
                               "error": r.get("error")} if r else None for r in results]}
        st["metrics"].append(row)
        st["errors"] = [] if best.get("status") == "ok" else errors
        for ci, r in enumerate(results):     # every trained candidate, for re-selection when the intent changes
            if r and r.get("status") == "ok":
                st.setdefault("history", []).append(self._entry(r, codes[ci], it, ci))
        carried = False
        if best.get("status") == "ok":
            carried = self._advance(self._entry(best, codes[best_i], it, best_i), intent)
            st["reflection"] = build_reflection(best, codes[best_i], cfg.fitness_episodes, it + 1, intent=intent)
        (it_dir / "reflection.txt").write_text(st["reflection"])
        st["human_feedback_used"] = st.get("human_feedback", "")
        st["human_feedback"] = ""    # a human prompt informs the iteration right after its checkpoint
        if self.progress_print:
            parts = ", ".join(f"{k.removesuffix('_success')} {100 * v:.1f}%" for k, v in row["intent_metrics"].items())
            print(f"[personalize] iteration {it + 1}/{cfg.total_iterations}: best candidate {best_i} "
                  f"success {100 * row['success']:.1f}% ({parts}), best so far "
                  f"{100 * max(0.0, st['best']['fitness']):.1f}%"
                  + (f"; the next iteration builds on it (its weakest item rose to "
                     f"{100 * weakest_item(st['base'], intent):.1f}%)" if carried else ""), flush=True)

    def _advance(self, entry: dict, intent) -> bool:
        """Keep an iteration's best candidate: it becomes the best when its success is at least the
        best's (and the base with it), else the base alone when it carries the loop forward.
        True when it became the base only."""
        st = self.state
        if entry["fitness"] >= st["best"]["fitness"]:
            st["best"] = st["base"] = entry
            return False
        if self._carries_forward(entry, st["base"], intent):
            st["base"] = entry
            return True
        return False

    @staticmethod
    def _carries_forward(candidate: dict, base: dict, intent) -> bool:
        """Whether the next iteration builds on ``candidate`` although it did not beat the best.

        Success needs every item at once, so it can be no higher than the weakest item's rate.
        A candidate that raises that bound above the base's has made progress on what limits success
        (a tighter threshold it now meets more often) even when another item slipped meanwhile.
        Building on it keeps the progress; restarting every iteration from the same policy and
        reward throws it away and repeats the same trade. The best policy is kept for the result
        whatever the base does."""
        return weakest_item(candidate, intent) > weakest_item(base, intent)

    @staticmethod
    def _entry(result: dict, code: str, it: int, ci: int) -> dict:
        return {"fitness": result["fitness"], "policy": result["policy"], "code": code, "iteration": it,
                "candidate": ci, "metrics": result.get("metrics", {}), "term_curves": result.get("term_curves", {}),
                "episodes": str(Path(result["policy"]).parent / "episodes.npz")}

    def _propose(self, it: int, att_dir: Path, errors: list[str]) -> list[str]:
        """Ask the author (or reuse the persisted reply on resume)."""
        cfg, st = self.cfg, self.state
        reply_path = att_dir / "reply.json"
        if reply_path.exists():
            return json.loads(reply_path.read_text())["codes"]
        req = AuthorRequest(instruction=cfg.instruction, num_candidates=cfg.candidates, iteration=it,
                            reflection=st.get("reflection", ""), human_feedback=st.get("human_feedback", ""),
                            previous_best_code=st["base"].get("code", ""), errors=errors,
                            feedback_history=list(st["feedback_history"]), intent=dict(st["intent"]))
        try:
            reply = self.author.propose(req)
        except Exception as exc:
            (att_dir / "author_error.txt").write_text(f"{type(exc).__name__}: {exc}")
            raise
        codes = [c.code for c in reply.candidates]
        st["tokens"]["prompt"] += reply.prompt_tokens
        st["tokens"]["completion"] += reply.completion_tokens
        for ci, c in enumerate(reply.candidates):
            cdir = att_dir / f"cand_{ci}"
            cdir.mkdir(exist_ok=True)
            (cdir / "reward.py").write_text(c.code)
        payload = {"request": asdict(req), "codes": codes, "author": getattr(self.author, "name", "?"),
                   "rationales": [c.rationale for c in reply.candidates],
                   "unmapped": sorted({u for c in reply.candidates for u in c.unmapped}),
                   "messages": reply.messages, "raw_replies": reply.raw_replies,
                   "dropped": list(getattr(reply, "dropped", [])),
                   "tokens": {"prompt": reply.prompt_tokens, "completion": reply.completion_tokens}}
        write_json_atomic(reply_path, payload)
        new = [u for u in payload["unmapped"] if u not in self._unmapped_shown]      # each phrase once
        self._unmapped_shown.update(new)
        if new and self.progress_print:
            print(f"[personalize] the author could not map: {'; '.join(new)}")
        return codes

    def _validate(self, codes: list[str], att_dir: Path) -> tuple[list[str | None], list[tuple[int, dict]]]:
        from prism.personalize.sandbox import trial_run, validate_source
        cfg, st = self.cfg, self.state
        verdicts: list[str | None] = []
        jobs = []
        for ci, code in enumerate(codes):
            cdir = att_dir / f"cand_{ci}"
            cdir.mkdir(exist_ok=True)
            errs = validate_source(code)
            if not errs:
                trial = trial_run(code)
                if not trial.ok:
                    errs = [trial.reason]
            (cdir / "validation.json").write_text(json.dumps({"ok": not errs, "errors": errs}, indent=2))
            verdicts.append("; ".join(errs) if errs else None)
            if errs:
                continue
            fresh = self.cfg.mode == "eureka-only" and st["base"]["policy"] is None
            ppo = dict(cfg.ppo)
            # the candidates trained at once, and each one's data-parallel ranks, share cfg.threads
            ppo.update(task=cfg.task, intent=dict(st["intent"]), total_steps=cfg.candidate_steps,
                       seed=cfg.seed + 1000 * st["completed"] + ci,
                       **thread_counts(cfg.threads, cfg.workers * ppo.get("processes", 1)))
            jobs.append((ci, {
                "code": code, "out_dir": str(cdir / "train"), "init_policy": st["base"]["policy"],
                "fresh": fresh, "dataset": self.dataset, "ppo": ppo, "fitness_episodes": cfg.fitness_episodes,
                "memory_mb": cfg.memory_mb, "threads": ppo["torch_threads"],
                "log_name": f"iter{st['completed'] + 1}-cand{ci}",
            }))
        return verdicts, jobs

    # -- human feedback ------------------------------------------------------------------------
    def _human_checkpoint(self, cycle: int, iteration: int) -> None:
        st = self.state
        videos = self._record_videos(cycle)
        curves = {k: [float(x) for x in v] for k, v in (st["best"].get("term_curves") or {}).items()}
        code_path = self.out / f"checkpoint_{cycle}" / "best_reward.py"
        code_path.parent.mkdir(parents=True, exist_ok=True)
        code_path.write_text(st["best"].get("code", ""))
        cp = Checkpoint(cycle=cycle, iteration=iteration + 1, instruction=self.cfg.instruction,
                        metrics=st["metrics"], reward_curves={k: subsample(v, 10) for k, v in curves.items()},
                        best_code=st["best"].get("code", ""), videos=videos,
                        feedback_history=list(st["feedback_history"]), run_dir=str(self.out),
                        best_code_path=str(code_path.relative_to(self.out)),
                        rollouts=relative_to_run(st["best"].get("episodes", ""), self.out),
                        intent_text=self.intent.describe())
        fb: Feedback = self.feedback.request(cp)
        record = {"cycle": cycle, "after_iteration": iteration + 1, "text": fb.text, "accept": fb.accept,
                  "source": fb.source}
        (self.out / f"feedback_cycle{cycle}.json").write_text(json.dumps(record, indent=2))
        st.setdefault("feedback_records", []).append(record)
        if fb.text:
            st["feedback_history"].append(fb.text)
            st["human_feedback"] = fb.text
            record["intent_edits"] = self._edit_intent(fb.text, iteration + 1)
        if fb.accept:
            st["accepted"] = True
        if self.progress_print:
            what = "accepted the policy" if fb.accept else (f'said: "{fb.text}"' if fb.text else "gave no feedback")
            print(f"[personalize] checkpoint {cycle}: the {fb.source} user {what}", flush=True)

    def _edit_intent(self, text: str, iteration: int) -> list[str]:
        """Revise the intent with the person's words; fitness follows: the best policy is re-scored
        on its own evaluation episodes under the new intent (the goal decides when an episode ends,
        so with an unchanged goal those episodes are exactly what the policy would do)."""
        from prism.intent import intent_conflicts
        from prism.intent.check import shortest_demo_seconds
        st = self.state
        old = self.intent
        new, edits, unused = self._revised_intent(old, text, iteration)
        conflicts = intent_conflicts(new, shortest_demo_seconds(self.dataset)) if edits else []
        if conflicts:
            msg = f"feedback {text!r} not applied to the intent: {'; '.join(conflicts)}"
            st.setdefault("intent_rejected", []).append(msg)
            if self.progress_print:
                print(f"[personalize] {msg}")
            return []
        lines = [e.describe() for e in edits]
        if not edits:
            return lines
        st["intent"] = new.model_dump()
        if self.progress_print:
            for ln in lines:
                print(f"[personalize] intent: {ln}")
        self._reselect_best(old)
        return lines

    def _revised_intent(self, old, text: str, iteration: int):
        """(new intent, edits, unused phrases): by the LLM when the reward author is one (the model
        returns the whole revised intent as validated JSON), else by the offline editor; an LLM
        that fails falls back to the offline editor, said in the log."""
        from prism.intent import edit_intent
        from prism.personalize.llm_author import LLMAuthor
        if isinstance(self.author, LLMAuthor):
            from prism.errors import LLMError
            from prism.intent.llm import LLMIntentCompiler
            try:
                res = LLMIntentCompiler(self.author).compile(self.cfg.instruction, current=old, feedback=text)
            except LLMError as exc:
                print(f"[personalize] the LLM could not revise the intent ({exc}); the offline editor does")
            else:
                edits = [e.model_copy(update={"iteration": iteration}) for e in res.intent.edits[len(old.edits):]]
                res.intent.edits = list(old.edits) + edits
                return res.intent, edits, []
        return edit_intent(old, text, iteration=iteration)

    def _reselect_best(self, old) -> None:
        """Fitness follows the revised intent: every policy trained so far is re-scored on its own
        evaluation episodes (the goal decides when an episode ends, so with the same goal, up to its
        tolerance, those episodes are what the policy would do), and the next iteration fine-tunes the best
        of them. The latest best was shaped by rewards that ignored what the person just added; an
        earlier policy may hold it better (ties on success go to the larger mean item rate)."""
        from prism.evaluate import load_final_states
        st, new = self.state, self.intent
        if st["best"]["fitness"] < 0 or not _same_episodes(old.goal, new.goal):
            # not re-scorable: any new candidate replaces the best
            st["best"]["fitness"] = 0.0 if st["best"]["fitness"] >= 0 else -1.0
            st["base"] = {**st["best"], "metrics": {}}
            return
        pool = [e for e in st.get("history", []) if Path(e["episodes"]).exists()] or \
            ([st["best"]] if Path(st["best"].get("episodes") or "").is_file() else [])
        if not pool:
            st["best"]["fitness"] = 0.0
            st["base"] = {**st["best"], "metrics": {}}
            return
        scored = []
        for e in pool:
            m = new.evaluate(load_final_states(e["episodes"]))
            success = float(np.mean(m["success"])) if len(m["success"]) else 0.0
            rates = {k: float(np.mean(m[k])) if len(m["success"]) else 0.0 for k in new.metric_names}
            items = float(np.mean(list(rates.values())))
            scored.append((success, items, e["iteration"], {**e, "metrics": {**e.get("metrics", {}), **rates}}))
        success, items, _, chosen = max(scored, key=lambda t: t[:3])
        before = (st["best"]["iteration"], st["best"]["fitness"])
        st["best"] = {**chosen, "fitness": success}
        st["base"] = dict(st["best"])
        if self.progress_print:
            print(f"[personalize] under the revised intent the best policy so far is iteration "
                  f"{chosen['iteration'] + 1}'s ({100 * success:.1f}% success, mean item rate {100 * items:.1f}%; "
                  f"the previous best, iteration {before[0] + 1}'s, scored {100 * before[1]:.1f}% before)")

    def _record_videos(self, cycle: int) -> dict:
        """A typical success and a typical failure of the current best policy (paths relative to out)."""
        if not self.cfg.video_envs:
            return {}
        try:
            from prism.report import record_policy_videos
            vids = record_policy_videos(self.state["best"]["policy"], self._task(),
                                        self.out / f"checkpoint_{cycle}", seed=7000 + cycle,
                                        num_envs=self.cfg.video_envs)
            return {k: str(Path(v).relative_to(self.out)) for k, v in vids.items()}
        except Exception as exc:  # videos help the person; their failure must not stop the loop
            print(f"[personalize] could not record checkpoint videos: {exc}")
            return {}

    def _progress(self, **info) -> None:
        if self.feedback is not None and hasattr(self.feedback, "progress"):
            try:
                self.feedback.progress(info)
            except Exception:
                pass

    # -- final ---------------------------------------------------------------------------------
    def finish(self, wall_s: float) -> dict:
        from prism.evaluate import evaluate_policy
        from prism.policies.gmm_rnn import load_checkpoint
        st, cfg = self.state, self.cfg
        best_policy = st["best"]["policy"]
        intent = self.intent
        summary = {"stage": "personalize", "task": "Personalized", "base_task": cfg.task, "mode": cfg.mode,
                   "instruction": cfg.instruction, "intent": intent.model_dump(),
                   "intent_described": intent.describe(), "start_intent": st.get("start_intent"),
                   "intent_edits": [e.model_dump() for e in intent.edits], "unmapped": list(intent.unmapped),
                   "intent_rejected": st.get("intent_rejected", []),
                   "iterations": st["completed"], "accepted_early": st["accepted"],
                   "env_steps": st["env_steps"], "wall_s": round(wall_s, 2), "llm_tokens": st["tokens"],
                   "metrics_per_iteration": st["metrics"], "feedback": st.get("feedback_records", []),
                   "author": getattr(self.author, "name", "?"),
                   "shared_iterations": st.get("shared_prefix", {}).get("iterations", 0)}
        if best_policy is None or st["best"]["fitness"] < 0:
            summary.update(success_rate=0.0, place_success=0.0, upright_success=0.0, best_code_path=None)
        else:
            model, _ = load_checkpoint(best_policy)
            actor = getattr(model, "actor", model)
            ev = evaluate_policy(actor, self._task(), episodes=cfg.final_episodes, seed=123_456,
                                 final_states_path=self.out / "final_episodes.npz")
            code_path = self.out / "best_reward.py"
            code_path.write_text(st["best"]["code"])
            final_policy = self.out / "policy.pt"
            shutil.copy2(best_policy, final_policy)     # the stage's result, where a user looks for it
            from prism.policies.export import export_policy
            task = self._task()
            exported = export_policy(actor, self.out / "export", onnx=False, meta={
                "task": "Personalized", "intent": intent.model_dump(),
                # the controller setting the policy was trained and evaluated under (a speed limit),
                # and the episode length that came with it
                "max_tcp_speed_mps": task.max_tcp_speed, "horizon_steps": task.horizon})
            summary["export"] = {k: str(v) for k, v in exported.items()}
            summary.update(success_rate=ev["success_rate"], success_ci95=ev["success_ci95"],
                           place_success=ev["metrics"].get("place_success", 0.0),
                           upright_success=ev["metrics"].get("upright_success", 0.0),
                           intent_metrics={k: ev["metrics"].get(k, 0.0) for k in intent.metric_names},
                           evaluation=ev, best_code_path=str(code_path), policy=str(final_policy),
                           best_candidate_policy=best_policy, final_episodes=str(self.out / "final_episodes.npz"),
                           best_iteration=st["best"]["iteration"] + 1)
        write_json_atomic(self.out / "intent.json", intent.model_dump())
        write_json_atomic(self.out / "summary.json", summary)
        return summary


def _same_episodes(old_goal, new_goal) -> bool:
    """Whether episodes run under ``old_goal`` can be re-scored under ``new_goal``: the same kind of
    goal (and region). A changed placement tolerance is re-scored on the same final states: an
    episode that ended placed is judged by where the cube came to rest."""
    fields = lambda g: {k: v for k, v in g.model_dump().items() if k != "tolerance_m"}  # noqa: E731
    return fields(old_goal) == fields(new_goal)
