"""Where reward candidates train: one worker process per candidate, behind one interface.

``LocalExecutor`` runs up to ``workers`` candidates at once, each in a new process with its own
wall-clock timeout and memory limit (the candidate's reward code runs inside that process, so a
runaway reward only takes its own candidate down). The processes are forked from the fork server of
``prism.worker_processes``, so a candidate does not wait for a fresh interpreter to import PyTorch,
MuJoCo and the trainer. ``RayExecutor`` submits the same job function as Ray tasks
so a cluster can train all K candidates at once.
"""
from __future__ import annotations

import json
import time
import traceback
from multiprocessing.connection import wait as wait_for_exit
from pathlib import Path

from prism.errors import ConfigError, PersonalizeError
from prism.io import write_json_atomic as _write_json
from prism.worker_processes import start_server, start_worker, worker_context


# A worker that exits with code 1 before reporting failed while starting up; the usual cause
STARTUP_FAILURE_HINT = ("the worker process failed while starting; a script that runs personalization must "
                        "guard its entry point with `if __name__ == \"__main__\":` (each worker imports it again)")


def worker_death_message(what: str, exitcode) -> str:
    """Why a worker ended without a result, for the candidate's record and the author."""
    if exitcode == 1:
        return f"{what} died with exit code 1 ({STARTUP_FAILURE_HINT})"
    return f"{what} died with exit code {exitcode} (killed by the memory limit or a signal?)"


def train_candidate(job: dict, worker: dict | None = None) -> dict:
    """Train one reward candidate (runs in a worker). Writes and returns its result dict;
    ``worker`` (how the worker process started) goes into it as given."""
    import torch

    from prism.personalize.sandbox import apply_limits, compile_reward
    from prism.rl.ppo import PPOConfig
    from prism.rl.refine import refine

    out = Path(job["out_dir"])
    out.mkdir(parents=True, exist_ok=True)
    if job.get("memory_mb"):
        apply_limits(job["memory_mb"])
    torch.set_num_threads(job.get("threads", 2))
    reward_fn = compile_reward(job["code"])
    cfg = PPOConfig(**job["ppo"])
    summary = refine(job["init_policy"], out, cfg, dataset_path=job.get("dataset"), fresh=job.get("fresh", False),
                     resume=True, eval_episodes=job["fitness_episodes"], progress=job.get("progress", False),
                     extra_terms=[("pers", reward_fn, 1.0, True)], log_name=job.get("log_name", "candidate"))
    ev = summary["evaluation"]
    curves = torch.load(out / "last.pt", weights_only=False).get("term_curves", {})
    result = {
        "status": "ok", "fitness": ev["success_rate"], "metrics": ev["metrics"],
        "failure_modes": ev["failure_modes"], "success_ci95": ev["success_ci95"],
        "env_steps": summary["env_steps"], "wall_s": summary["wall_s"], "policy": summary["policy"],
        "term_curves": curves, "curve": summary["curve"],
    }
    if worker is not None:
        result["worker"] = worker
    _write_json(out / "result.json", result)
    return result


def _worker_entry(job: dict, started: dict) -> None:
    out = Path(job["out_dir"])
    try:
        train_candidate(job, started)
    except KeyboardInterrupt:   # Ctrl-C is no verdict on the reward: no result, so a resume trains on
        raise SystemExit(130) from None     # from the candidate's last.pt
    except BaseException as exc:  # report why the candidate failed, never take the loop down
        _write_json(out / "result.json", {"status": "failed", "fitness": 0.0,
                                          "error": f"{type(exc).__name__}: {exc}",
                                          "traceback": traceback.format_exc(limit=6)})


def read_result(out_dir: str | Path) -> dict | None:
    p = Path(out_dir) / "result.json"
    if not p.exists():
        return None
    try:
        return json.loads(p.read_text())
    except json.JSONDecodeError:
        return None


class LocalExecutor:
    name = "local"

    def __init__(self, workers: int = 1, timeout_s: float | None = None, poll_s: float = 0.5, progress=None):
        self.workers = max(1, workers)
        self.timeout_s = timeout_s
        self.poll_s = poll_s
        self.progress = progress
        self._ctx = worker_context()
        start_server(self._ctx)     # its imports overlap the loop's own start

    def run(self, jobs: list[dict]) -> list[dict]:
        """Run jobs (dicts for train_candidate); finished ones (result.json present) are reused."""
        results: dict[int, dict] = {}
        pending = []
        for i, job in enumerate(jobs):
            done = read_result(job["out_dir"])
            if done is not None:
                results[i] = done
            else:
                pending.append(i)
        running: dict[int, tuple] = {}
        try:
            while pending or running:
                while pending and len(running) < self.workers:
                    i = pending.pop(0)
                    running[i] = (start_worker(self._ctx, _worker_entry, jobs[i]), time.monotonic())
                for i, (p, t0) in list(running.items()):
                    if not p.is_alive():
                        p.join()
                        res = read_result(jobs[i]["out_dir"])
                        if res is None:
                            res = {"status": "failed", "fitness": 0.0,
                                   "error": worker_death_message("worker", p.exitcode)}
                        results[i] = res
                        del running[i]
                    elif self.timeout_s and time.monotonic() - t0 > self.timeout_s:
                        p.kill()
                        p.join()
                        res = {"status": "failed", "fitness": 0.0,
                               "error": f"candidate exceeded its wall-clock limit of {self.timeout_s:.0f} s"}
                        _write_json(Path(jobs[i]["out_dir"]) / "result.json", res)
                        results[i] = res
                        del running[i]
                if running:     # until a worker exits (its sentinel), or poll_s for the timeouts
                    wait_for_exit([p.sentinel for p, _ in running.values()], timeout=self.poll_s)
        finally:
            for p, _ in running.values():  # Ctrl-C: stop the workers, keep what finished
                p.kill()
        return [results[i] for i in range(len(jobs))]


class RayExecutor:
    """Runs candidates as Ray tasks (``pip install prism-robot[ray]``); all K at once on a cluster."""
    name = "ray"

    def __init__(self, address: str | None = None, num_cpus_per_task: float = 2.0, timeout_s: float | None = None):
        try:
            import ray
        except ImportError as exc:
            raise PersonalizeError("--executor ray needs Ray: pip install 'prism-robot[ray]'") from exc
        self.ray = ray
        if not ray.is_initialized():
            ray.init(address=address, ignore_reinit_error=True, include_dashboard=False, log_to_driver=False)
        self.remote = ray.remote(num_cpus=num_cpus_per_task)(_ray_task)
        self.timeout_s = timeout_s

    def run(self, jobs: list[dict]) -> list[dict]:
        out: list[dict | None] = [read_result(j["out_dir"]) for j in jobs]
        refs = {i: self.remote.remote(j, self.timeout_s) for i, j in enumerate(jobs) if out[i] is None}
        for i, ref in refs.items():
            try:
                # the task enforces the timeout on its child; this one only catches a lost task
                out[i] = self.ray.get(ref, timeout=None if self.timeout_s is None else self.timeout_s + 60)
            except Exception as exc:  # a task error or timeout fails that candidate only
                self.ray.cancel(ref, force=True)
                out[i] = {"status": "failed", "fitness": 0.0, "error": f"ray task failed: {exc}"}
                _write_json(Path(jobs[i]["out_dir"]) / "result.json", out[i])
        return out  # type: ignore[return-value]


def _ray_task(job: dict, timeout_s: float | None = None) -> dict:
    # The candidate runs in a child process of the Ray worker, as with the local executor: its
    # address-space limit (RLIMIT_AS) would abort Ray's own worker, which maps far more virtual
    # memory than it uses, and a crash or a timeout then takes down only the child.
    return LocalExecutor(workers=1, timeout_s=timeout_s).run([job])[0]


def make_executor(name: str, workers: int = 1, timeout_s: float | None = None):
    if name == "local":
        return LocalExecutor(workers=workers, timeout_s=timeout_s)
    if name == "ray":
        return RayExecutor(timeout_s=timeout_s)
    raise ConfigError(f"unknown executor '{name}' (choose local or ray)")
