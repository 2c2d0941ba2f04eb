"""`prism compare --jobs N`: the comparison's parts trained N at once, each in its own process.

A part is one seed's `prism run` (its hybrid arm) or one of that seed's other arms (auto,
eureka-only), which start from the run's refined policy. Each part runs in a fresh spawned process
with an equal share of the cores (two jobs of one thread each on 2 cores did 1.7x the work of one
2-thread job: docs/results.md, "Two whole stages at --threads 1 each"). The parts are the ones
`--jobs 1` trains, with the same seeds and budgets; their PPO numbers can part at float level from a
2-thread run's after a few iterations (reductions split by the thread count), as between any two
`--threads` settings.

A part writes its progress to its own log (``OUT/logs/seed<k>_<part>.log``); the parent prints
each running part's last progress line. Parts run in their own process group, so Ctrl-C reaches the
parent alone; it passes one Ctrl-C to every running part's process group (the part and the
candidate workers it started, as a terminal would), each saves where it stands (a later compare
resumes it), and the command exits as interrupted.
"""
from __future__ import annotations

import multiprocessing as mp
import os
import queue
import signal
import sys
import time
from pathlib import Path
from typing import Callable

from prism.errors import PipelineError

PROGRESS_EVERY_S = 30.0


def part_name(seed: int, part: str) -> str:
    return f"seed {seed} {'run' if part == 'run' else part}"


def part_log(out_p: Path, seed: int, part: str) -> Path:
    # beside the seed folders, not in them: a run refuses to start in a folder that holds other files
    return out_p / "logs" / f"seed{seed}_{part}.log"


def available_cores() -> int:
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def _part_main(out_p: Path, preset: str, seed: int, part: str, policy: str | None, threads: int,
               log_path: Path, results) -> None:
    """A part in its own process: its output to its log, its result (or failure) to ``results``."""
    os.setpgrp()   # out of the terminal's process group: the parent passes Ctrl-C on, exactly once
    log_path.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(log_path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    os.dup2(fd, 1)
    os.dup2(fd, 2)
    os.close(fd)
    sys.stdout.reconfigure(line_buffering=True)
    from prism.interrupt import install_interrupt_handler
    install_interrupt_handler()
    try:
        from prism import compare as cmp
        if part == "run":
            payload = cmp.seed_run(out_p, preset, seed, progress=True, threads=threads)
        else:
            cmp.mode_arm(out_p, preset, seed, part, policy, progress=True, threads=threads)
            payload = None
        results.put(("done", seed, part, payload))
    except KeyboardInterrupt:
        print(f"[compare] {part_name(seed, part)} interrupted; a later compare resumes it", flush=True)
        results.put(("interrupted", seed, part, None))
    except Exception as exc:  # reported by the parent, with this log's path; the traceback is in the log
        import traceback
        traceback.print_exc()
        results.put(("failed", seed, part, f"{type(exc).__name__}: {exc}"))


def _last_line(path: Path) -> str:
    """The last progress line a part wrote (progress bars rewrite their line with \\r)."""
    try:
        with open(path, "rb") as f:
            f.seek(max(0, f.seek(0, 2) - 4096))
            tail = f.read().decode("utf-8", "replace")
    except OSError:
        return ""
    lines = [s.strip() for s in tail.replace("\r", "\n").split("\n") if s.strip()]
    return lines[-1][:160] if lines else ""


def _next_message(results, timeout: float | None):
    """A part's message, waiting up to ``timeout`` s (None: only one already there); None if none."""
    try:
        return results.get(timeout=timeout) if timeout else results.get_nowait()
    except queue.Empty:
        return None


def run_parts_in_parallel(out_p: Path, preset: str, seeds: int, modes: tuple[str, ...], jobs: int,
                          seed_done: Callable[[int, dict], None], progress: bool = True) -> None:
    """Train every part of the comparison, ``jobs`` at a time; ``seed_done(seed, run_summary)`` is
    called (in this process) once a seed's run and all its arms are trained. Earlier seeds' parts
    go first, so their table rows come early. The first failure stops new parts from starting; the
    running ones finish, then it is raised, naming the part and its log."""
    ctx = mp.get_context("spawn")
    results = ctx.Queue()
    threads = max(1, available_cores() // jobs)
    ready: list[tuple[int, int, str]] = [(s, 0, "run") for s in range(seeds)]   # (seed, order, part)
    running: dict[tuple[int, str], tuple] = {}                                   # -> (process, started)
    summaries: dict[int, dict] = {}
    arms_left = {s: set(modes[1:]) for s in range(seeds)}
    failure: str | None = None
    interrupting = False   # Ctrl-C passed on: a part that fails now failed of it (e.g. inside an import)
    last_print = 0.0

    def say(msg: str) -> None:
        if progress:
            print(f"[compare] {msg}", flush=True)

    def handle(kind: str, seed: int, part: str, payload) -> None:
        nonlocal failure
        proc, started = running.pop((seed, part))
        if proc is not None:
            proc.join()
        minutes = (time.perf_counter() - started) / 60
        if kind == "failed" and interrupting:
            kind = "interrupted"
        if kind != "done":
            what = "was interrupted" if kind == "interrupted" else f"failed ({payload})"
            failure = failure or f"{part_name(seed, part)} {what}; its log: {part_log(out_p, seed, part)}"
            say(f"{part_name(seed, part)} {what} after {minutes:.1f} min")
            return
        say(f"{part_name(seed, part)} finished in {minutes:.1f} min")
        if part == "run":
            summaries[seed] = payload
            ready.extend((seed, 1 + i, m) for i, m in enumerate(modes[1:]))
        else:
            arms_left[seed].discard(part)
        if seed in summaries and not arms_left[seed]:
            seed_done(seed, summaries[seed])

    try:
        say(f"{jobs} parts at a time, {threads} thread{'s' if threads > 1 else ''} each; "
            f"each part's progress goes to {out_p / 'logs'}")
        while running or (ready and failure is None):
            while ready and failure is None and len(running) < jobs:
                ready.sort()
                seed, _, part = ready.pop(0)
                if part != "run" and (out_p / f"seed{seed}" / f"personalize_{part}" / "summary.json").exists():
                    running[(seed, part)] = (None, time.perf_counter())   # trained by an earlier compare
                    handle("done", seed, part, None)
                    continue
                log = part_log(out_p, seed, part)
                policy = summaries[seed]["refine"]["policy"] if part != "run" else None
                proc = ctx.Process(target=_part_main, name=f"prism-compare-{seed}-{part}",
                                   args=(out_p, preset, seed, part, policy, threads, log, results))
                proc.start()
                running[(seed, part)] = (proc, time.perf_counter())
                say(f"{part_name(seed, part)} started (log: {log})")
            if (msg := _next_message(results, 1.0)) is not None:
                handle(*msg)
            for (seed, part), (proc, _) in list(running.items()):
                if not proc.is_alive() and (seed, part) in running:
                    while (msg := _next_message(results, None)) is not None:   # sent just as it exited
                        handle(*msg)
                    if (seed, part) in running:
                        handle("failed", seed, part, f"its process exited with code {proc.exitcode}")
            if progress and running and time.perf_counter() - last_print >= PROGRESS_EVERY_S:
                last_print = time.perf_counter()
                for (seed, part) in sorted(running):
                    say(f"{part_name(seed, part)}: {_last_line(part_log(out_p, seed, part))}")
    except KeyboardInterrupt:
        interrupting = True
        for proc, _ in running.values():
            if proc is not None and proc.is_alive():
                os.killpg(proc.pid, signal.SIGINT)   # the part and its candidate workers, as a terminal would
        while running:   # each part saves where it stands and says so
            if (msg := _next_message(results, 1.0)) is not None:
                handle(*msg)
                continue
            for key, (proc, _) in list(running.items()):
                if proc is None or not proc.is_alive():
                    running.pop(key)
        raise
    if failure is not None:
        raise PipelineError(failure)
