"""The demo collection loops behind ``prism demos collect`` and ``prism bench demos``.

* :func:`record_synthetic` -- the synthetic operator (prism.demos.operator) in a BatchedEnv, many
  episodes at once (autoreset off: every round resets all envs and records until each has finished).
* :func:`record_teleop` -- a person (or a :class:`~prism.demos.devices.ScriptDevice`) driving one env,
  optionally in MuJoCo's interactive viewer at 20 Hz real time.
* :func:`collect` -- the CLI entry point dispatching on ``operator``.
* :func:`bench_demos` -- timing of 50 synthetic demos and of augmentation.

Interruption: demos are flushed one by one into ``<out>.partial``. Ctrl-C (KeyboardInterrupt) salvages
the complete demos into ``out`` and re-raises; any other crash, or kill -9, leaves ``<out>.partial``,
which :func:`prism.demos.dataset_io.recover` turns into a normal file.
"""
from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from prism.demos.devices import Device, DeviceError, KEYMAP_HELP, ScriptDevice, make_device
from prism.demos.operator import DEFAULT_SKILL, SyntheticOperator
from prism.errors import ConfigError
from prism.io import progress_mininterval
from prism.demos.recorder import DemoWriter, EpisodeBuffer, episode_attrs, label_success, make_env_args

OPERATORS = ("scripted", "keyboard", "spacemouse")


def _row(state: dict, i: int) -> dict:
    return {k: v[i] for k, v in state.items()}


# ------------------------------------------------------------------------------------------ synthetic
def record_synthetic(task: str = "PickToss", n: int = 50, out="demos.hdf5", seed: int = 0,
                     skill: float = DEFAULT_SKILL, num_envs: int = 25, threads: int | None = None,
                     successful_only: bool = False, progress: bool = False) -> dict:
    """Record ``n`` demos of the synthetic operator (``successful_only``: keep only successes)."""
    from prism.sim.vec_env import BatchedEnv

    if int(n) < 1:
        raise ConfigError(f"n must be >= 1, got {n}")
    t0 = time.perf_counter()
    num_envs = max(1, min(int(num_envs), int(n) if not successful_only else int(num_envs)))
    env = BatchedEnv(task, num_envs, seed=seed, threads=threads, autoreset=False)
    op = SyntheticOperator(task, num_envs, skill=skill, seed=seed)
    buf = EpisodeBuffer(env)
    writer = DemoWriter(out, make_env_args(env, operator="scripted", skill=float(skill)), seed=seed)
    attempts = 0
    lengths: list[int] = []
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=n, desc="collect", unit="demo", mininterval=progress_mininterval())
    try:
        first = True
        while len(writer) < n:
            if successful_only and attempts >= 50 * n:
                break
            env.reset(seed=seed if first else None)
            first = False
            op.reset()
            buf.clear()
            need = n - len(writer)
            active = np.arange(num_envs) < (num_envs if successful_only else need)
            init_cube = env.state["cube_pos"].copy()
            for _t in range(env.horizon):
                rows = np.flatnonzero(active)
                buf.pre(rows)
                a = op.act(env.state)
                a = np.clip(a, -1.0, 1.0).astype(np.float32).astype(np.float64)
                _, r, _, _, info = env.step(a, active=active)     # a finished world is left as it ended
                buf.post(rows, a, r, phase=op.phase)
                done = info["done"] & active
                if done.any():
                    fr = info["final_rows"]
                    for i in np.flatnonzero(done):
                        j = int(np.flatnonzero(fr == i)[0])
                        success = label_success(task, _row(env.state, i))
                        attempts += 1
                        if (success or not successful_only) and len(writer) < n:
                            attrs = episode_attrs(env, i, info["episode"], j, operator="scripted",
                                                  seed=int(seed), init_cube_pos=init_cube[i].tolist(),
                                                  **op.episode_info(i))
                            ep = buf.finish(i, success, attrs)
                            lengths.append(ep.num_samples)
                            writer.add(ep)
                            if bar is not None:
                                bar.update(1)
                        else:
                            buf.clear([i])
                    active &= ~done
                if not active.any():
                    break
    except BaseException as exc:
        writer.abort(exc)
        raise
    finally:
        if bar is not None:
            bar.close()
        env.close()
    ns = writer.num_successful
    nd = len(writer)
    path = writer.finalize()
    dt = time.perf_counter() - t0
    return {"out": str(path) if path else None, "operator": "scripted", "task": task, "num_demos": nd,
            "num_successful": ns, "success_rate": ns / max(nd, 1), "attempts": attempts,
            "mean_length": float(np.mean(lengths)) if lengths else 0.0, "time_s": dt, "skill": float(skill)}


# ------------------------------------------------------------------------------------------ teleop
def has_display() -> bool:
    if sys.platform == "darwin" or os.name == "nt":
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def require_display() -> None:
    """Raise DeviceError with the how-to when there is no display for MuJoCo's viewer."""
    if not has_display():
        raise DeviceError(
            "interactive teleoperation needs a display (DISPLAY is not set). Run it on a desktop, "
            "or under a virtual X server and watch it through VNC, e.g.\n"
            "  xvfb-run -a -s '-screen 0 1280x1024x24' prism demos collect --operator keyboard ...\n"
            "(see docs/teleoperation.md), or use --operator scripted for offline collection")


class _Viewer:
    """MuJoCo's passive viewer mirroring env 0 of a BatchedEnv, keys routed to the device."""

    def __init__(self, env, device: Device, camera: str = "front"):
        require_display()
        import mujoco
        import mujoco.viewer

        self.mj = mujoco
        self.env = env
        self.data = mujoco.MjData(env.model)
        self._copy()
        import threading

        before = set(threading.enumerate())
        try:
            self.handle = mujoco.viewer.launch_passive(env.model, self.data, key_callback=device.on_key)
        except Exception as e:  # pragma: no cover - depends on the display / GL stack
            raise DeviceError(f"cannot open MuJoCo's viewer: {e}") from e
        self._threads = [t for t in threading.enumerate() if t not in before]
        with self.handle.lock():
            self.handle.cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
            self.handle.cam.fixedcamid = env.model.camera(camera).id

    def _copy(self):
        env, mj = self.env, self.mj
        vec = env.get_env_state(0)
        mj.mj_setState(env.model, self.data, vec[:env.nphys], env.phys_spec)
        mj.mj_setState(env.model, self.data, vec[env.nphys:env.nphys + env.nctrl], env.ctrl_spec)
        mj.mj_forward(env.model, self.data)

    def running(self) -> bool:
        return self.handle.is_running()

    def sync(self, status: str = "") -> None:
        with self.handle.lock():
            self._copy()
        if status and hasattr(self.handle, "set_texts"):
            self.handle.set_texts((None, None, status, ""))
        self.handle.sync()

    def close(self):
        """Close the window and wait for the viewer's thread (exiting while it tears down GL crashes)."""
        self.handle.close()
        for t in self._threads:
            t.join(timeout=5.0)


def record_teleop(device: Device, task: str = "PickToss", n: int = 10, out="demos.hdf5", seed: int = 0,
                  viewer: bool = True, realtime: bool | None = None, save_failures: bool = True,
                  max_steps: int | None = None, log=print) -> dict:
    """Record demos from a teleoperation device in one env (see prism.demos.devices for the events).

    An attempt ends with "accept" (saved), "discard" (dropped), or when the episode ends (success or
    the horizon): it is then saved, failures too unless ``save_failures=False``. Every saved demo is
    labelled by the task's success predicate on its last state.
    """
    from prism.sim.vec_env import BatchedEnv

    realtime = viewer if realtime is None else realtime
    env = BatchedEnv(task, 1, seed=seed, threads=1, autoreset=False)
    env.reset(seed=seed)
    buf = EpisodeBuffer(env)
    stats = {"accepted": 0, "discarded": 0, "resets": 0, "episodes_ended": 0, "dropped_failures": 0}
    v = None
    steps = 0
    dt = 1.0 / 20.0
    try:                 # hardware and window first: a failure there leaves no file behind
        device.start()
        device.reset()
        if viewer:
            v = _Viewer(env, device)
    except BaseException:
        device.close()
        env.close()
        raise
    try:
        writer = DemoWriter(out, make_env_args(env, operator=device.name), seed=seed, fsync=True)
    except BaseException:
        device.close()
        if v is not None:
            v.close()
        env.close()
        raise
    try:
        if v is not None:
            log(f"teleoperation ({device.name}), {task}: {n} demos -> {out}\n{KEYMAP_HELP}")
        init = env.get_env_state(0)

        def new_scene():
            nonlocal init
            env.reset()
            init = env.get_env_state(0)
            buf.clear()
            device.reset()

        def save(reason: str, episode_info: dict | None = None) -> None:
            success = label_success(task, _row(env.state, 0))
            if not success and not save_failures:
                stats["dropped_failures"] += 1
                buf.clear()
                return
            attrs = episode_attrs(env, 0, episode_info, 0 if episode_info else None, operator=device.name,
                                  termination=reason, seed=int(seed))
            writer.add(buf.finish(0, success, attrs))
            if v is not None:
                log(f"saved demo {len(writer)}/{n}: {'success' if success else 'failure'} ({reason})")

        tick = time.perf_counter()
        while len(writer) < n:
            if v is not None and not v.running():
                break
            if max_steps is not None and steps >= max_steps:
                break
            cmd = device.poll(_row(env.state, 0))
            if cmd.event == "quit":
                break
            if cmd.event == "reset":
                env.set_env_state(0, init)
                buf.clear([0])
                device.reset()
                stats["resets"] += 1
            elif cmd.event == "discard":
                stats["discarded"] += 1
                new_scene()
            elif cmd.event == "accept":
                if buf.length(0):
                    stats["accepted"] += 1
                    save("accepted")
                    new_scene()
            else:
                buf.pre([0])
                a = cmd.action[None].astype(np.float32).astype(np.float64)
                _, r, _, _, info = env.step(a)
                buf.post([0], a, r)
                steps += 1
                if info["done"][0]:
                    stats["episodes_ended"] += 1
                    ep = info.get("episode")
                    save("success" if ep is not None and bool(ep["success"][0]) else "episode_end", ep)
                    new_scene()
            if v is not None:
                step_no = int(env.state["step"][0])
                v.sync(f"demos {len(writer)}/{n}   step {step_no}/{env.horizon}   "
                       f"gripper {'closed' if device.gripper_closed else 'open'}")
            if realtime:
                tick += dt
                delay = tick - time.perf_counter()
                if delay > 0:
                    time.sleep(delay)
                else:
                    tick = time.perf_counter()
    except BaseException as exc:
        writer.abort(exc)
        raise
    finally:
        device.close()
        if v is not None:
            v.close()
        env.close()
    nd, ns = len(writer), writer.num_successful
    path = writer.finalize()
    return {"out": str(path) if path else None, "operator": device.name, "task": task, "num_demos": nd,
            "num_successful": ns, "success_rate": ns / max(nd, 1), "steps": steps, **stats}


# ------------------------------------------------------------------------------------------ CLI
def collect(operator: str | Device = "scripted", task: str = "PickToss", n: int = 50, out="demos.hdf5",
            seed: int = 0, skill: float = DEFAULT_SKILL, num_envs: int = 25, *, successful_only: bool = False,
            progress: bool = False, viewer: bool = True, **kwargs) -> dict:
    """``prism demos collect``: ``operator`` is "scripted" (synthetic operator, batched, headless),
    "keyboard" or "spacemouse" (interactive, needs a display), or a Device instance (e.g. ScriptDevice)."""
    if isinstance(operator, Device):
        return record_teleop(operator, task, n, out, seed, viewer=viewer and not isinstance(operator, ScriptDevice),
                             save_failures=not successful_only, **kwargs)
    if operator == "scripted":
        return record_synthetic(task, n, out, seed, skill, num_envs, successful_only=successful_only,
                                progress=progress, **kwargs)
    if operator in ("keyboard", "spacemouse"):
        if operator == "keyboard" and not viewer:
            raise ConfigError("the keyboard operator needs MuJoCo's viewer (its keys come from the viewer window)")
        if viewer:
            require_display()          # fail before touching the hardware or the output file
        return record_teleop(make_device(operator), task, n, out, seed, viewer=viewer,
                             save_failures=not successful_only, **kwargs)
    raise ConfigError(f"unknown operator {operator!r}; expected one of {', '.join(OPERATORS)}")


def bench_demos(n: int = 50, num_envs: int = 25, augment_n: int = 200, augment_envs: int = 50,
                task: str = "PickToss", seed: int = 0, workdir=None) -> dict:
    """Time to collect ``n`` synthetic-operator demos (target <= 30 s) and augmentation throughput
    (successful generated demos per minute, target >= 200)."""
    from prism.demos.augment import augment

    with tempfile.TemporaryDirectory(dir=workdir) as tmp:
        src = Path(tmp) / "bench_src.hdf5"
        c = record_synthetic(task, n, src, seed=seed, num_envs=num_envs)
        a = augment(src, augment_n, Path(tmp) / "bench_aug.hdf5", seed=seed + 1, num_envs=augment_envs)
    return {
        "task": task,
        "collect": {"num_demos": c["num_demos"], "num_envs": num_envs, "time_s": round(c["time_s"], 3),
                    "success_rate": c["success_rate"], "mean_length": c["mean_length"],
                    "target_s": 30.0, "ok": c["time_s"] <= 30.0},
        "augment": {"requested": augment_n, "successes": a["successes"], "attempts": a["attempts"],
                    "success_rate": a["success_rate"], "time_s": round(a["time_s"], 3),
                    "rate_per_min": round(a["rate_per_min"], 1), "target_per_min": 200.0,
                    "ok": a["rate_per_min"] >= 200.0},
        "cpu_count": os.cpu_count(),
    }


__all__ = ["collect", "record_synthetic", "record_teleop", "bench_demos", "has_display", "require_display", "OPERATORS"]
