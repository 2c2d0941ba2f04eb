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

# What the fork server imports before it forks a worker; PyTorch's optimizers pull in torch._dynamo
# the first time one is made.
PRELOAD = ("prism.personalize.executors", "prism.rl.refine", "prism.rl.data_parallel",
           "prism.personalize.sandbox", "torch._dynamo")


def worker_context() -> mp.context.BaseContext:
    """The multiprocessing context workers start in: a fork server with ``PRELOAD`` imported, where
    the platform has one, else spawn. The server starts with this process's environment on first
    use and lives as long as this process; a worker takes the environment of the moment it is
    started (:func:`adopt_environment`)."""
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


def adopt_environment(environ: dict | None) -> None:
    """In a worker: the environment its parent had when it started the worker, not the fork
    server's from the server's own start."""
    if environ is not None:
        os.environ.clear()
        os.environ.update(environ)
