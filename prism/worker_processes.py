"""The processes PRISM's workers run in: personalization candidates (``prism.personalize.executors``)
and the ranks of a data-parallel training (``prism.rl.data_parallel``).

Each worker is a new process (its own memory limit, timeout and crash), forked from one fork server
that imported PyTorch, MuJoCo and the trainer once, so a worker does not wait for a fresh
interpreter to import them (3-6 s each; docs/results.md). Where the platform has no fork server,
workers are spawned.
"""
from __future__ import annotations

import multiprocessing as mp
import os
import sys
import time

# What the fork server imports before it forks a worker; PyTorch's optimizers pull in torch._dynamo
# the first time one is made, and every training opens a TensorBoard writer (a missing package is
# skipped: the fork server ignores a preload that fails to import).
PRELOAD = ("prism.personalize.executors", "prism.rl.refine", "prism.rl.data_parallel",
           "prism.personalize.sandbox", "torch._dynamo", "torch.utils.tensorboard")


def worker_context() -> mp.context.BaseContext:
    """The multiprocessing context workers start in: a fork server with ``PRELOAD`` imported, where
    the platform has one, else spawn. The server starts with this process's environment on first
    use and lives as long as this process; a worker takes the environment of the moment it is
    started (:func:`start_worker`)."""
    if "forkserver" not in mp.get_all_start_methods():
        return mp.get_context("spawn")
    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(list(PRELOAD))
    return ctx


def start_server(ctx: mp.context.BaseContext) -> None:
    """Start ``ctx``'s fork server now, so its imports overlap the caller's own work."""
    if ctx.get_start_method() == "forkserver":
        from multiprocessing import forkserver
        forkserver.ensure_running()


def start_worker(ctx: mp.context.BaseContext, target, *args, name: str | None = None) -> mp.process.BaseProcess:
    """Start ``target(*args, started)`` in a new worker process of ``ctx`` and return the process.
    In the worker, ``os.environ`` is this process's environment now (not the fork server's from its
    start), and ``started`` says how the worker came up: ``start_s``, the seconds from this call to
    the worker running, and ``preloaded``, whether PyTorch was already loaded there (a spawned
    interpreter imports it itself)."""
    p = ctx.Process(target=_run_worker, args=(target, args, dict(os.environ), time.time()), name=name, daemon=False)
    p.start()
    return p


def _run_worker(target, args: tuple, environ: dict, started_at: float) -> None:
    started = {"start_s": round(time.time() - started_at, 3), "preloaded": "torch" in sys.modules}
    os.environ.clear()
    os.environ.update(environ)
    target(*args, started)
