"""Data-parallel PPO: one training split over ``PPOConfig.processes`` processes on one machine.

Why: truncated BPTT runs the LSTM step by step on small (segments x hidden) shapes, and PyTorch's
intra-op threads and MuJoCo's rollout threads scale poorly there; on 2 cores two independent
processes with one thread each did 1.27-1.42x the PPO work of one process with two. One training
split this way measured only 1.03-1.08x there (each rank waits for the other at every minibatch),
less the ranks' start, so it is opt-in (``processes`` defaults to 1; docs/results.md,
"Data-parallel PPO").

How: rank 0 is the ``PPOTrainer`` the caller built. It starts ranks 1..P-1 as worker processes
(``prism.worker_processes``: forked from the fork server that has PyTorch and the trainer loaded),
each a ``PPOTrainer`` over its own share of the envs (``num_envs / P``, seeded apart) with a copy of the
same actor-critic, optimizers and demo buffer. In every minibatch each rank computes the gradient of
its own share of the rollout; one all-reduce averages the gradients (and carries the minibatch's KL
and losses), so every rank takes the same optimizer step and the weights stay identical without
being sent again. Advantages are normalised with the mean and std over all ranks. Rank 0 alone
evaluates, logs and saves; its checkpoint holds every rank's env worlds and random streams, so a
resume continues exactly.

Rank 0 drives: before every iteration it sends each rank a command (iterate, load a checkpoint's
state, stop). Transport: PyTorch's gloo process group over 127.0.0.1 (a TCP store on a free port).
A rank that fails exits; the others' next collective fails, and rank 0 reports that rank's log.
"""
from __future__ import annotations

import os
import pickle
import sys
import time
from datetime import timedelta
from pathlib import Path

import torch

from prism.errors import RefineError
from prism.worker_processes import start_worker, worker_context

# how long a rank waits for the others in one collective: rank 0 evaluates between iterations
# while the other ranks wait for their next command
TIMEOUT_S = 900


class Group:
    """The P ranks of one training: sums of tensors, and Python objects sent between ranks."""

    def __init__(self, store, rank: int, world: int):
        import torch.distributed as dist
        # the store is kept with the group: on rank 0 it is the server every rank connected to
        self.store, self.rank, self.world = store, rank, world
        # returns once every rank has connected
        self.pg = dist.ProcessGroupGloo(store, rank, world, timedelta(seconds=TIMEOUT_S))

    # -- tensors ---------------------------------------------------------------------------
    def allreduce_sum_(self, t: torch.Tensor) -> torch.Tensor:
        """``t`` summed over the ranks, in place (every rank gets the same sum)."""
        self.pg.allreduce([t]).wait()
        return t

    def average_gradients(self, params, extras: list[float]) -> list[float]:
        """Replace every parameter's gradient with its mean over the ranks; ``extras`` (floats to
        average as well, e.g. the minibatch's KL) ride in the same all-reduce. Returns their means."""
        # a parameter without a gradient counts as zeros, so every rank's buffer has the same layout
        flat = torch.cat([(p.grad if p.grad is not None else torch.zeros_like(p)).reshape(-1) for p in params]
                         + [torch.tensor(extras, dtype=torch.float32)])
        self.allreduce_sum_(flat).div_(self.world)
        offset = 0
        for p in params:
            n = p.numel()
            p.grad = flat[offset:offset + n].view_as(p).clone()
            offset += n
        return flat[offset:].tolist()

    # -- objects ---------------------------------------------------------------------------
    def send_object(self, obj, dst: int) -> None:
        data = torch.frombuffer(bytearray(pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)), dtype=torch.uint8)
        self.pg.send([torch.tensor([data.numel()], dtype=torch.int64)], dst, 0).wait()
        self.pg.send([data], dst, 1).wait()

    def recv_object(self, src: int):
        n = torch.zeros(1, dtype=torch.int64)
        self.pg.recv([n], src, 0).wait()
        data = torch.empty(int(n.item()), dtype=torch.uint8)
        self.pg.recv([data], src, 1).wait()
        return pickle.loads(data.numpy().tobytes())

    def gather_objects(self, obj) -> list | None:
        """Rank 0: every rank's ``obj`` in rank order; the other ranks send theirs and get None."""
        if self.rank != 0:
            self.send_object(obj, 0)
            return None
        return [obj] + [self.recv_object(r) for r in range(1, self.world)]


def rank_seed(seed: int, rank: int) -> int:
    """The seed of rank ``rank``'s envs and action samples (rank 0 keeps the run's own seed)."""
    return seed + 1_000_003 * rank


class Workers:
    """Rank 0's handle on ranks 1..P-1: starts them, sends commands, stops them, reports failures."""

    def __init__(self, spec: dict, world: int, log_dir: Path):
        self.world = world
        store = _store(0, world)        # rank 0 hosts it on a port the OS picks
        self.procs: list = []           # multiprocessing.Process of ranks 1..
        self.logs = [Path(log_dir) / f"rank{r}.log" for r in range(1, world)]
        ctx = worker_context()
        # pickled here and loaded by the rank once its output goes to its log, so that a spec that
        # cannot be loaded there is reported with the rank's log like any other failure
        data = pickle.dumps(spec, protocol=pickle.HIGHEST_PROTOCOL)
        try:
            for r, log in zip(range(1, world), self.logs):
                self.procs.append(start_worker(ctx, _rank_entry, r, world, store.port, data, str(log),
                                               name=f"prism-rank{r}"))
            self._wait_until_ready(store)
            self.group = Group(store, 0, world)
        except BaseException:
            self.close(ok=False)
            raise

    def _wait_until_ready(self, store) -> None:
        """Each rank says so in the store once built; one that exits first is reported at once
        (rather than when the process group's rendezvous times out)."""
        deadline = time.monotonic() + TIMEOUT_S
        for r, p in enumerate(self.procs, start=1):
            while not store.check([f"ready{r}"]):
                if p.exitcode is not None:
                    raise self._exited(r, "it exited while starting")
                if time.monotonic() > deadline:
                    raise RefineError(f"data-parallel rank {r} of {self.world} did not start in {TIMEOUT_S} s; "
                                      f"see {self.logs[r - 1]}")
                time.sleep(0.02)

    def _exited(self, r: int, fallback: str) -> RefineError:
        p, log = self.procs[r - 1], self.logs[r - 1]
        tail = log.read_text(errors="replace").strip().splitlines()[-12:] if log.exists() else []
        why = tail[-1] if tail else fallback
        return RefineError(f"data-parallel rank {r} of {self.world} exited with code {p.exitcode}: {why}; "
                           f"the end of its log {log}:\n" + "\n".join(tail))

    def command(self, cmd: dict) -> None:
        for r in range(1, self.world):
            self.group.send_object(cmd, r)

    def failure(self, exc: BaseException) -> RefineError | None:
        """When ``exc`` came from a rank that exited, the error to raise instead (with its log)."""
        for r, p in enumerate(self.procs, start=1):
            p.join(timeout=5)
            if p.exitcode is not None:
                return self._exited(r, f"{type(exc).__name__}: {exc}")
        return None

    def close(self, ok: bool) -> None:
        """Stop the ranks: a stop command when the training finished, else terminate them."""
        if ok:
            self.command({"op": "stop"})
        for p in self.procs:
            p.join(timeout=30 if ok else 0.5)
            if p.exitcode is None:
                p.kill()
                p.join()


def worker_spec(trainer) -> dict:
    """What ranks 1.. need to build their ``PPOTrainer``: everything but the envs and random streams."""
    return {"model": trainer.model, "cfg": trainer.cfg, "out_dir": str(trainer.out),
            "demo_dataset": trainer.demos, "extra_terms": trainer.extra_terms, "log_name": trainer.log_name}


def _rank_entry(rank: int, world: int, port: int, spec: bytes, log: str, started: dict) -> None:
    """A rank's process: its output to its log, then the training."""
    fd = os.open(log, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
        os.dup2(fd, stream.fileno())
    os.close(fd)
    print(f"data-parallel rank {rank} of {world}, pid {os.getpid()}, up {started['start_s']:.2f} s after rank 0 "
          f"started it ({'PyTorch preloaded' if started['preloaded'] else 'importing PyTorch'})", flush=True)
    sys.exit(_serve_as_rank(rank, world, port, spec))


def _serve_as_rank(rank: int, world: int, port: int, spec: bytes) -> int:
    from prism.rl.runner import PPOTrainer
    try:
        store = _store(port, world, host=False)
        spec = pickle.loads(spec)
        trainer = PPOTrainer(spec["model"], spec["cfg"], spec["out_dir"], demo_dataset=spec["demo_dataset"],
                             extra_terms=spec["extra_terms"], progress=False, log_name=spec["log_name"], rank=rank)
        # ready once built: rank 0's Workers() returns when every rank can iterate
        store.set(f"ready{rank}", "1")
        trainer.group = trainer.alg.group = Group(store, rank, world)
        trainer.serve()
    except KeyboardInterrupt:   # Ctrl-C reaches every rank; rank 0 saves and reports
        return 130
    return 0


def _store(port: int, world: int, host: bool = True):
    import torch.distributed as dist
    return dist.TCPStore("127.0.0.1", port, world, is_master=host, timeout=timedelta(seconds=TIMEOUT_S),
                         wait_for_workers=False)

