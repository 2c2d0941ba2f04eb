"""Layers 3 and 4: running reward code in a separate, limited, killable worker process.

:class:`SandboxedReward` keeps one worker for every call (state and results through a shared-memory
file); :func:`trial_run` uses one to vet a candidate on sample states before training with it.
"""
from __future__ import annotations

import mmap
import multiprocessing
import os
import pickle
import tempfile
import time
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from prism.personalize.sandbox.compile import MAX_COMPONENTS, _num_envs, compile_reward
from prism.personalize.sandbox.errors import RewardCrash, RewardError, RewardTimeout, RewardValidationError
from prism.personalize.sandbox.limits import DEFAULT_MEMORY_MB, apply_limits
from prism.personalize.sandbox.samples import DEFAULT_TASK, trial_states
from prism.personalize.sandbox.validate import validate_source
from prism.tasks.specs import TaskSpec

__all__ = ["SandboxedReward", "trial_run", "TrialResult"]


def _align(x: int, a: int = 64) -> int:
    return (x + a - 1) // a * a


def _worker_main(conn, code: str, memory_mb: float | None, max_components: int) -> None:
    """Body of the sandbox worker process."""
    try:
        apply_limits(memory_mb, headroom=True, no_files=True)
        fn = compile_reward(code, max_components=max_components)
    except BaseException as e:  # noqa: BLE001
        try:
            conn.send(("error", str(e) if isinstance(e, RewardError) else f"{type(e).__name__}: {e}"))
        finally:
            return
    conn.send(("ready", None))
    mm = None
    template: dict[str, np.ndarray] = {}
    out = None
    n = 0
    last_names: tuple[str, ...] | None = None
    while True:
        try:
            msg = conn.recv_bytes()
        except (EOFError, OSError):
            return
        if msg == b"c":                       # hot path: raw bytes, no pickling
            try:
                reward, comps = fn._evaluate(dict(template), n)
                out[0] = reward
                for i, v in enumerate(comps.values()):
                    out[1 + i] = v
                names = tuple(comps)
                if names == last_names:
                    conn.send_bytes(b"o")
                else:
                    conn.send_bytes(b"n" + "\x00".join(names).encode())
                    last_names = names
            except RewardError as e:
                conn.send_bytes(b"e" + str(e).encode("utf-8", "replace"))
            except BaseException as e:  # noqa: BLE001
                conn.send_bytes(b"e" + f"{type(e).__name__}: {e}".encode("utf-8", "replace"))
            continue
        msg = pickle.loads(msg)
        op = msg[0]
        if op == "layout":
            _, path, specs, n, out_offset, size = msg
            template = {}
            out = None
            if mm is not None:
                try:
                    mm.close()
                except BufferError:
                    pass
            fd = os.open(path, os.O_RDWR)
            try:
                mm = mmap.mmap(fd, size)
            finally:
                os.close(fd)
            for name, shape, dtype, off in specs:
                a = np.ndarray(shape, dtype=np.dtype(dtype), buffer=mm, offset=off)
                a.flags.writeable = False
                template[name] = a
            out = np.ndarray((1 + max_components, n), dtype=np.float64, buffer=mm, offset=out_offset)
            last_names = None
            conn.send_bytes(b"l")
        elif op == "close":
            return


class SandboxedReward:
    """Run reward code in a separate worker process, one call per environment step.

    ``SandboxedReward(code)(state) -> (reward (N,) float64, {name: (N,) float64})``, like
    :class:`RewardFunction`, but the code runs in a child process with an address-space limit of
    ``memory_mb`` MiB beyond its start-up size, no permission to write files, and a wall-clock
    ``timeout_s`` per call.  The state travels through a shared-memory file (re-created only when
    the set of fields, shapes or dtypes changes) and a pipe carries only a tiny message each way.

    A timeout raises :class:`RewardTimeout`, a dead worker :class:`RewardCrash` (both
    :class:`RewardError`); the worker is killed and (with ``restart=True``) started again on the
    next call.  Faults of the code itself
    (exceptions, NaN, bad shapes) raise :class:`RewardError` and leave the worker running.

    The worker is a daemonic ``multiprocessing`` child (``start_method`` default ``"spawn"``, safe
    with threads in the parent); a daemonic process cannot create it, so call this from the main
    process or a non-daemonic worker.
    """

    def __init__(self, code: str, *, timeout_s: float = 2.0, memory_mb: float | None = DEFAULT_MEMORY_MB,
                 max_components: int = MAX_COMPONENTS, start_method: str = "spawn",
                 startup_timeout_s: float = 60.0, restart: bool = True):
        errors = validate_source(code)
        if errors:
            raise RewardValidationError(errors)
        self.code = code
        self.timeout_s = float(timeout_s)
        self.memory_mb = memory_mb
        self.max_components = int(max_components)
        self.startup_timeout_s = float(startup_timeout_s)
        self.restart = restart
        self._ctx = multiprocessing.get_context(start_method)
        self._proc = None
        self._conn = None
        self._dead_reason: str | None = None
        self._fatal: str | None = None      # the code does not compile in the worker: never restart
        self._layout_key: tuple | None = None
        self._mm: mmap.mmap | None = None
        self._in_views: list[tuple[str, np.ndarray]] = []
        self._out: np.ndarray | None = None
        self._names: tuple[str, ...] = ()
        self._n = 0
        self.calls = 0
        self.restarts = 0

    # -- lifecycle ---------------------------------------------------------------------------
    def start(self) -> None:
        """Start the worker now (otherwise the first call does); raises RewardError if it fails."""
        if self._proc is not None and self._proc.is_alive():
            return
        if self._fatal is not None:
            raise RewardError(self._fatal)
        if self._dead_reason is not None and not self.restart:
            raise RewardCrash(f"sandbox worker is dead: {self._dead_reason}")
        if self._dead_reason is not None:
            self.restarts += 1
        self._dead_reason = None
        parent, child = self._ctx.Pipe(duplex=True)
        proc = self._ctx.Process(target=_worker_main, name="prism-reward-sandbox",
                                 args=(child, self.code, self.memory_mb, self.max_components), daemon=True)
        proc.start()
        child.close()
        self._proc, self._conn = proc, parent
        self._layout_key = None
        if not parent.poll(self.startup_timeout_s):
            self._kill(f"worker did not start within {self.startup_timeout_s:.0f} s")
            raise RewardCrash(f"sandbox worker did not start within {self.startup_timeout_s:.0f} s")
        try:
            kind, info = parent.recv()
        except (EOFError, OSError):
            reason = self._exit_reason()
            self._kill(reason)
            raise RewardCrash(reason) from None
        if kind != "ready":
            self._kill(str(info))
            self._fatal = str(info)       # the code itself does not compile: restarting won't help
            raise RewardError(str(info))

    def _exit_reason(self) -> str:
        proc = self._proc
        if proc is None:
            return "sandbox worker is not running"
        proc.join(1.0)
        code = proc.exitcode
        if code is not None and code < 0:
            try:
                import signal
                sig = signal.Signals(-code).name
            except (ValueError, ImportError):
                sig = str(-code)
            return f"sandbox worker died (killed by signal {sig}; memory or CPU limit?)"
        if code == 1:
            from prism.personalize.executors import worker_death_message
            return worker_death_message("sandbox worker", code)
        return f"sandbox worker died (exit code {code})"

    def _kill(self, reason: str) -> None:
        self._dead_reason = reason
        proc, conn = self._proc, self._conn
        self._proc = self._conn = None
        if proc is not None and proc.is_alive():
            proc.kill()
        if proc is not None:
            proc.join(5.0)
        if conn is not None:
            conn.close()
        self._release_views()
        self._layout_key = None

    def _release_views(self) -> None:
        self._in_views = []
        self._out = None
        if self._mm is not None:
            try:
                self._mm.close()
            except BufferError:
                pass
            self._mm = None

    def close(self) -> None:
        """Stop the worker (idempotent)."""
        if self._conn is not None:
            try:
                self._conn.send_bytes(pickle.dumps(("close",)))
            except (OSError, ValueError):
                pass
        proc = self._proc
        if proc is not None:
            proc.join(0.5)
        self._kill("closed")

    def __enter__(self) -> "SandboxedReward":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:  # pragma: no cover - best effort
        try:
            self.close()
        except Exception:  # noqa: BLE001
            pass

    # -- calls -------------------------------------------------------------------------------
    def _setup_layout(self, arrays: list[tuple[str, np.ndarray]], n: int) -> None:
        specs = []
        off = 0
        for name, a in arrays:
            specs.append((name, a.shape, a.dtype.str, off))
            off = _align(off + a.nbytes)
        out_offset = off
        size = _align(out_offset + (1 + self.max_components) * n * 8, mmap.PAGESIZE)
        shm_dir = "/dev/shm" if os.path.isdir("/dev/shm") and os.access("/dev/shm", os.W_OK) else None
        fd, path = tempfile.mkstemp(prefix="prism-reward-", dir=shm_dir)
        try:
            os.ftruncate(fd, size)
            mm = mmap.mmap(fd, size)
        finally:
            os.close(fd)
        try:
            self._release_views()
            self._mm = mm
            self._in_views = [(name, np.ndarray(shape, dtype=np.dtype(dt), buffer=mm, offset=o))
                              for name, shape, dt, o in specs]
            self._out = np.ndarray((1 + self.max_components, n), dtype=np.float64, buffer=mm,
                                   offset=out_offset)
            self._send(pickle.dumps(("layout", path, specs, n, out_offset, size)))
            if self._wait(self.startup_timeout_s, "setting up shared memory") != b"l":
                raise RewardCrash("sandbox worker did not acknowledge the shared-memory layout")
        finally:
            os.unlink(path)                 # both sides have it mapped; nothing is left on disk
        self._n = n
        self._names = ()

    def _send(self, payload: bytes) -> None:
        try:
            self._conn.send_bytes(payload)
        except (OSError, ValueError):
            reason = self._exit_reason()
            self._kill(reason)
            raise RewardCrash(reason) from None

    def _wait(self, timeout: float, what: str):
        conn = self._conn
        if not conn.poll(timeout):
            self._kill(f"timed out after {timeout:g} s ({what})")
            raise RewardTimeout(f"reward code timed out after {timeout:g} s ({what}); "
                                f"infinite loop or far too slow? The worker was killed")
        try:
            return conn.recv_bytes()
        except (EOFError, OSError):
            reason = self._exit_reason()
            self._kill(reason)
            raise RewardCrash(reason) from None

    def __call__(self, state: Mapping[str, Any], num_envs: int | None = None
                 ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        if self._proc is None:
            self.start()
        n = _num_envs(state) if num_envs is None else int(num_envs)
        arrays = [(k, np.asarray(v)) for k, v in state.items()]
        key = (n, tuple((k, a.shape, a.dtype.str) for k, a in arrays))
        if key != self._layout_key:
            for k, a in arrays:
                if a.dtype.kind not in "biuf":
                    raise RewardError(f"state field {k!r} has unsupported dtype {a.dtype}")
            self._setup_layout(arrays, n)
            self._layout_key = key
        for (_, view), (_, a) in zip(self._in_views, arrays):
            view[...] = a
        self._send(b"c")
        reply = self._wait(self.timeout_s, "one reward call")
        self.calls += 1
        tag = reply[:1]
        if tag == b"e":
            raise RewardError(reply[1:].decode("utf-8", "replace"))
        if tag == b"n":
            body = reply[1:].decode()
            self._names = tuple(body.split("\x00")) if body else ()
        elif tag != b"o":
            raise RewardCrash(f"sandbox worker sent an unexpected reply {reply[:20]!r}")
        k = len(self._names)
        block = self._out[: 1 + k]
        if not np.isfinite(block).all():        # defence in depth: the child validated already
            raise RewardError("sandbox worker returned non-finite values")
        reward = block[0].copy()
        comps = {name: block[1 + i].copy() for i, name in enumerate(self._names)}
        return reward, comps


@dataclass
class TrialResult:
    """Outcome of :func:`trial_run`. ``stage``: ok | validation | compile | runtime | timeout | crash."""
    ok: bool
    stage: str
    reason: str = ""
    errors: list[str] = field(default_factory=list)
    component_names: list[str] = field(default_factory=list)
    reward_min: float = float("nan")
    reward_mean: float = float("nan")
    reward_max: float = float("nan")
    call_s: float = 0.0                 # slowest call (wall clock, including the IPC round trip)
    num_calls: int = 0


def trial_run(code: str, sample_state: Mapping[str, Any] | Sequence[Mapping[str, Any]] | None = None,
              timeout_s: float = 5.0, memory_mb: float | None = DEFAULT_MEMORY_MB, *,
              start_method: str = "spawn", startup_timeout_s: float = 60.0,
              task: str | TaskSpec = DEFAULT_TASK) -> TrialResult:
    """Vet a candidate once, in a killable child process with limits, before training with it.

    ``sample_state``: one state dict, a list of them, or None for the states of
    :func:`~prism.personalize.sandbox.samples.trial_states` of ``task`` (short rollouts of the real
    environment from reset to lifting, with 8 envs and with 1 env, the latter to catch code that
    hard-codes num_envs); the candidate is called once per state.
    ``timeout_s`` bounds each call (the child's start-up has its own ``startup_timeout_s``);
    ``memory_mb`` is the address space the code may allocate beyond the child's start-up size.
    Never raises for a faulty candidate: the reason is in the returned :class:`TrialResult`.
    """
    errors = validate_source(code)
    if errors:
        return TrialResult(False, "validation", "; ".join(errors), errors=errors)
    if sample_state is None:
        states: list[Mapping[str, Any]] = list(trial_states(task))
    elif isinstance(sample_state, Mapping):
        states = [sample_state]
    else:
        states = list(sample_state)
    sandbox = SandboxedReward(code, timeout_s=timeout_s, memory_mb=memory_mb, start_method=start_method,
                              startup_timeout_s=startup_timeout_s, restart=False)
    rewards = []
    names: list[str] = []
    slowest = 0.0
    try:
        try:
            sandbox.start()
        except RewardCrash as e:
            return TrialResult(False, "crash", str(e), errors=[str(e)])
        except RewardError as e:
            stage = "compile"
            return TrialResult(False, stage, str(e), errors=[str(e)])
        for st in states:
            t0 = time.perf_counter()
            try:
                reward, comps = sandbox(st)
            except RewardTimeout as e:
                return TrialResult(False, "timeout", str(e), errors=[str(e)], num_calls=len(rewards))
            except RewardCrash as e:
                return TrialResult(False, "crash", str(e), errors=[str(e)], num_calls=len(rewards))
            except RewardError as e:
                return TrialResult(False, "runtime", str(e), errors=[str(e)], num_calls=len(rewards))
            slowest = max(slowest, time.perf_counter() - t0)
            rewards.append(reward)
            names = list(comps)
    finally:
        sandbox.close()
    allr = np.concatenate(rewards) if rewards else np.zeros(0)
    return TrialResult(True, "ok", "", component_names=names,
                       reward_min=float(allr.min()) if allr.size else float("nan"),
                       reward_mean=float(allr.mean()) if allr.size else float("nan"),
                       reward_max=float(allr.max()) if allr.size else float("nan"),
                       call_s=slowest, num_calls=len(rewards))

