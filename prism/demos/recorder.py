"""Recording episodes of a BatchedEnv into robomimic-layout HDF5 (see prism.demos.dataset_io for the layout).

* :class:`EpisodeBuffer` accumulates per-step observations, env states, actions and the signals the
  segmenter needs, for any subset of the envs of a :class:`~prism.sim.vec_env.BatchedEnv`.
* :class:`DemoWriter` writes each finished episode as ``data/demo_i`` into ``<out>.partial`` and
  flushes it at once; :meth:`DemoWriter.finalize` adds masks and totals and moves the file to ``<out>``
  with ``os.replace``. The partial file is created with HDF5's file-space strategy "none" (freed space
  is never reused) and metadata-cache evictions disabled, so between flushes nothing that the last
  flushed state references is overwritten: a crash or ``kill -9`` while a demo is being written loses
  only that demo, and :func:`prism.demos.dataset_io.recover` salvages the rest.
* :func:`replay` re-executes a stored demo from its first state and reports how exactly the stored
  states and observations are reproduced.

``states`` rows are ``env.get_env_state(i)`` before each action: ``[0, nphys)`` MuJoCo
``mjSTATE_FULLPHYSICS`` (time, qpos, qvel, act, ...), ``[nphys, nphys + nctrl)`` ctrl + mocap_pos +
mocap_quat, then the env's episode trackers (step, max_tilt, action, prev_action, prev_tcp,
ever_grasped, tossed); ``env_args.env_kwargs.state_layout`` lists the slices.
"""
from __future__ import annotations

import datetime
import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

from prism.demos.dataset_io import (ENV_TYPE_PRISM, FORMAT, PARTIAL_SUFFIX, DatasetError, load_demo,
                                    recorded_arm, recover, scene_sha256, validate, write_masks)
from prism.demos.segment import segment_demo
from prism.errors import ConfigError

TRACE_KEYS = ("eef_pos", "cube_pos", "cube_linvel", "grasped", "goal_pos")


# ------------------------------------------------------------------------------------------ metadata
def state_layout(env) -> list[list]:
    """[[name, start, end], ...] of the env-state vector returned by ``env.get_env_state``."""
    layout = [["mujoco_fullphysics", 0, env.nphys], ["ctrl_mocap", env.nphys, env.nphys + env.nctrl]]
    try:
        from prism.sim.vec_env import _Trackers
        fields, widths = _Trackers.FIELDS, _Trackers.WIDTHS
    except ImportError:  # pragma: no cover
        fields, widths = ("trackers",), (env.nenv_state - env.nphys - env.nctrl,)
    off = env.nphys + env.nctrl
    for name, w in zip(fields, widths):
        layout.append([f"tracker_{name}", off, off + w])
        off += w
    return layout


def make_env_args(env, **extra) -> dict:
    from prism.sim.vec_env import MAX_ROTATION, MAX_TRANSLATION, OBS_DIMS, OBS_KEYS
    from prism.tasks.state_api import CONTROL_HZ

    kw = {"obs_keys": list(OBS_KEYS), "obs_dims": {k: int(OBS_DIMS[k]) for k in OBS_KEYS},
          "control_hz": int(CONTROL_HZ), "scene_sha256": scene_sha256(arm=env.arm), "arm": env.arm,
          "task": env.task.name,
          "horizon": int(env.horizon), "state_dim": int(env.nenv_state), "state_layout": state_layout(env),
          "action_scale": {"translation_m": MAX_TRANSLATION, "rotation_rad": MAX_ROTATION},
          "action_space": "(dx, dy, dz, drx, dry, drz, gripper) in [-1, 1]; TCP deltas in the world frame; "
                          "gripper > 0 closes"}
    kw.update(extra)
    return {"env_name": env.task.name, "type": ENV_TYPE_PRISM, "env_kwargs": kw}


def label_success(task, final_state: dict) -> int:
    """L_succ = 1{phi(s_T) >= delta}: the task's success predicate on the final state (one env or batched)."""
    from prism.tasks.specs import get_task

    vec = np.ndim(final_state["cube_pos"]) == 2
    st = {k: np.asarray(v) if vec else np.asarray(v)[None] for k, v in final_state.items()}
    res = np.asarray(get_task(task).success_fn(st)["success"], bool)
    return res.astype(np.int64) if vec else int(res[0])


# ------------------------------------------------------------------------------------------ episodes
@dataclass
class Episode:
    task: str
    obs: dict
    next_obs: dict
    actions: np.ndarray
    rewards: np.ndarray
    dones: np.ndarray
    states: np.ndarray
    success: int
    signals: dict
    segment_names: tuple
    segment_bounds: np.ndarray
    attrs: dict = field(default_factory=dict)
    operator_phase: np.ndarray | None = None

    @property
    def num_samples(self) -> int:
        return int(len(self.actions))


class EpisodeBuffer:
    """Per-env step buffers over a BatchedEnv. Call ``pre(rows)`` before ``env.step`` and
    ``post(rows, actions, rewards)`` after it; ``finish(i, ...)`` turns env i's buffer into an Episode."""

    def __init__(self, env):
        self.env = env
        self.steps: list[list[dict]] = [[] for _ in range(env.num_envs)]
        self._cur: dict[int, dict] = {}

    def clear(self, rows=None) -> None:
        for i in (range(self.env.num_envs) if rows is None else rows):
            self.steps[int(i)] = []
            self._cur.pop(int(i), None)

    def __len__(self):
        return sum(len(s) for s in self.steps)

    def length(self, i: int) -> int:
        return len(self.steps[i])

    def pre(self, rows) -> None:
        named, st = self.env.named_obs(), self.env.state
        states = self.env.get_env_states(rows)
        for i, state in zip(rows, states):
            i = int(i)
            self._cur[i] = {"obs": {k: v[i].copy() for k, v in named.items()},
                            "state": state,
                            "trace": {k: np.array(st[k][i], np.float64) for k in TRACE_KEYS}}

    def post(self, rows, actions, rewards, phase=None) -> None:
        named = self.env.named_obs()
        for i in rows:
            i = int(i)
            step = self._cur.pop(i)
            step["next_obs"] = {k: v[i].copy() for k, v in named.items()}
            step["action"] = np.asarray(actions[i], np.float32).copy()
            step["reward"] = float(rewards[i])
            if phase is not None:
                step["phase"] = int(phase[i])
            self.steps[i].append(step)

    def finish(self, i: int, success: int, attrs: dict | None = None) -> Episode:
        steps = self.steps[i]
        if not steps:
            raise ValueError(f"env {i} has no recorded steps")
        T = len(steps)
        keys = steps[0]["obs"].keys()
        trace = {k: np.stack([s["trace"][k] for s in steps]) for k in TRACE_KEYS}
        actions = np.stack([s["action"] for s in steps]).astype(np.float32)
        task = self.env.task.name
        signals, names, bounds = segment_demo(task, trace["eef_pos"], trace["cube_pos"], trace["cube_linvel"],
                                              trace["grasped"], actions, trace["goal_pos"])
        dones = np.zeros(T, np.int64)
        dones[-1] = 1
        ep = Episode(
            task=task,
            obs={k: np.stack([s["obs"][k] for s in steps]).astype(np.float32) for k in keys},
            next_obs={k: np.stack([s["next_obs"][k] for s in steps]).astype(np.float32) for k in keys},
            actions=actions, rewards=np.array([s["reward"] for s in steps], np.float64), dones=dones,
            states=np.stack([s["state"] for s in steps]).astype(np.float64), success=int(success),
            signals=signals, segment_names=tuple(names), segment_bounds=bounds, attrs=dict(attrs or {}),
            operator_phase=np.array([s["phase"] for s in steps], np.int8) if "phase" in steps[0] else None)
        self.steps[i] = []
        return ep


def episode_attrs(env, i: int, episode_info: dict | None, j: int | None, **extra) -> dict:
    """Per-demo attributes from the env's per-episode stats (row j of info["episode"]) plus ``extra``.

    ``episode_flags``: every flag the env raised (JSON list); ``failure_modes``: for a failed episode,
    the flags that explain a failure of this task (PickToss allows tossing and any final orientation,
    so "tossed" and "tilted" are not failure modes there); [] for a successful one.
    """
    attrs = dict(extra)
    if episode_info is not None and j is not None:
        fm = {k: bool(np.asarray(v)[j]) for k, v in episode_info.get("failure_modes", {}).items()}
        flags = sorted(k for k, v in fm.items() if v)
        success = bool(np.asarray(episode_info.get("success", [False]))[j])
        benign = {"tossed", "tilted"} if env.task.goal == "cupboard" else set()
        attrs["episode_flags"] = json.dumps(flags)
        attrs["failure_modes"] = json.dumps([] if success else [k for k in flags if k not in benign])
        attrs["max_tilt"] = float(episode_info["max_tilt"][j])
        for k in env.task.metrics:
            if k in episode_info:
                attrs[f"metric_{k}"] = int(bool(episode_info[k][j]))
    return attrs


# ------------------------------------------------------------------------------------------ writer
def _disable_mdc_evictions(f: h5py.File) -> None:
    """Keep dirty metadata in memory until flush() (so a crash between flushes cannot tear it)."""
    try:
        c = f.id.get_mdc_config()
        c.incr_mode = 0          # H5C_incr__off
        c.flash_incr_mode = 0    # H5C_flash_incr__off
        c.decr_mode = 0          # H5C_decr__off
        c.evictions_enabled = False
        f.id.set_mdc_config(c)
    except Exception:  # pragma: no cover - older HDF5 builds
        pass


class DemoWriter:
    """Append episodes to ``<out>.partial``; ``finalize()`` writes masks/totals and renames to ``out``.

    Each :meth:`add` flushes HDF5's buffers to the OS (safe against Ctrl-C, crashes and kill -9);
    ``fsync=True`` also forces them to the disk after every demo (safe against an OS crash or power
    loss; used for teleoperation, where demos are slow to make)."""

    def __init__(self, out, env_args: dict, seed: int = 0, valid_fraction: float = 0.1, data_attrs=None,
                 fsync: bool = False, overwrite_partial: bool = False):
        self.fsync = bool(fsync)
        self.out = Path(out)
        self.partial = self.out.with_name(self.out.name + PARTIAL_SUFFIX)
        self.out.parent.mkdir(parents=True, exist_ok=True)
        if self.partial.exists() and not overwrite_partial:
            raise FileExistsError(
                f"{self.partial} exists: an earlier recording to {self.out} was interrupted. Salvage its demos "
                f"with prism.demos.recover('{self.partial}') (or delete the file) before recording again")
        self.seed, self.valid_fraction = seed, valid_fraction
        self.env_args = env_args
        try:
            self.f = h5py.File(self.partial, "w", fs_strategy="none")
        except (TypeError, ValueError):  # pragma: no cover - h5py without fs_strategy
            self.f = h5py.File(self.partial, "w")
        _disable_mdc_evictions(self.f)
        from prism import __version__
        from prism.sim.scene import scene_xml
        self._model_xml = scene_xml(recorded_arm(env_args.get("env_kwargs", {})))
        data = self.f.create_group("data")
        data.attrs["env_args"] = json.dumps(env_args)
        data.attrs["format"] = FORMAT
        data.attrs["prism_version"] = __version__
        data.attrs["date"] = datetime.datetime.now().isoformat(timespec="seconds")
        data.attrs["total"] = 0
        for k, v in (data_attrs or {}).items():
            data.attrs[k] = v
        self.f.flush()
        self.names: list[str] = []
        self.successes: list[int] = []
        self.total = 0
        self.closed = False

    def __len__(self):
        return len(self.names)

    @property
    def num_successful(self) -> int:
        return int(sum(self.successes))

    def add(self, ep: Episode) -> str:
        """Write one episode as the next ``demo_i`` and flush it to disk."""
        if self.closed:
            raise RuntimeError("DemoWriter is closed")
        name = f"demo_{len(self.names)}"
        g = self.f["data"].create_group(name)
        for k, v in ep.obs.items():
            g.create_dataset(f"obs/{k}", data=v)
        for k, v in ep.next_obs.items():
            g.create_dataset(f"next_obs/{k}", data=v)
        g.create_dataset("actions", data=np.clip(ep.actions, -1.0, 1.0).astype(np.float32))
        g.create_dataset("rewards", data=ep.rewards)
        g.create_dataset("dones", data=ep.dones)
        g.create_dataset("states", data=ep.states)
        g.create_dataset("segments/names", data=np.array([s.encode() for s in ep.segment_names], dtype="S"))
        g.create_dataset("segments/bounds", data=np.asarray(ep.segment_bounds, np.int64))
        for k, v in ep.signals.items():
            g.create_dataset(f"subtask_signals/{k}", data=np.asarray(v, np.float32))
        if ep.operator_phase is not None:
            g.create_dataset("operator_phase", data=ep.operator_phase)
        g.attrs["model_file"] = self._model_xml
        g.attrs["success"] = int(ep.success)
        for k, v in ep.attrs.items():
            g.attrs[k] = v
        g.attrs["num_samples"] = ep.num_samples      # written last
        self.f["data"].attrs["total"] = self.total + ep.num_samples
        self._flush()
        self.names.append(name)
        self.successes.append(int(ep.success))
        self.total += ep.num_samples
        if len(self.names) % self.REOPEN_EVERY == 0:
            self._reopen()
        return name

    # With evictions disabled HDF5's metadata cache only grows (and each flush scans all of it), so
    # the file is closed and reopened every REOPEN_EVERY demos: memory and write time stay flat.
    REOPEN_EVERY = 50

    def _reopen(self) -> None:
        self.f.close()
        self.f = h5py.File(self.partial, "r+")     # the "none" file-space strategy persists in the file
        _disable_mdc_evictions(self.f)

    def _flush(self) -> None:
        self.f.flush()
        if self.fsync:     # also survive an OS crash / power loss, not just a dead process
            try:
                os.fsync(self.f.id.get_vfd_handle())
            except (OSError, TypeError, ValueError, AttributeError):  # pragma: no cover - non-sec2 drivers
                pass

    def close(self) -> None:
        """Close the partial file without finalizing (it stays recoverable; removed if it has no demos)."""
        if not self.closed:
            self.f.flush()
            self.f.close()
            self.closed = True
            if not self.names:
                self.partial.unlink(missing_ok=True)

    def abort(self, exc: BaseException) -> Path | None:
        """The recording stopped on ``exc``. Ctrl-C (the user ends it early): the complete demos so far
        become ``out`` (returned). Anything else: the partial file is closed and stays for
        :func:`~prism.demos.dataset_io.recover`, since the demos in it may need a look first."""
        self.close()
        if not isinstance(exc, KeyboardInterrupt) or not self.names:
            return None
        try:
            recover(self.partial, self.out, seed=self.seed)     # removes the partial
        except DatasetError:
            return None
        return self.out

    def finalize(self) -> Path | None:
        """Masks + totals, then atomically rename to ``out``. With no demos the partial is deleted (None)."""
        if self.closed:
            raise RuntimeError("DemoWriter is closed")
        if not self.names:
            self.f.close()
            self.closed = True
            self.partial.unlink(missing_ok=True)
            return None
        self.f["data"].attrs["total"] = self.total
        write_masks(self.f, self.names, self.successes, self.seed, self.valid_fraction)
        self.f.flush()
        self.f.close()
        self.closed = True
        os.replace(self.partial, self.out)
        return self.out

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if self.closed:
            return False
        if exc_type is None:
            self.finalize()
        else:
            self.close()
        return False


# ------------------------------------------------------------------------------------------ replay
def replay(path, demo=None, video=None, tol: float = 1e-6, camera: str | None = None, width: int = 480,
           height: int = 360) -> dict:
    """Replay stored actions from each demo's first stored state and compare with the stored data.

    ``demo``: a name ("demo_3"), an index, or None for every demo. Returns per-demo results
    (max abs error of the env state vs ``states[t+1]`` and of the observations vs ``obs``/``next_obs``,
    stored and replayed success) and ``ok`` when every error is <= ``tol``. ``video``: an mp4 path
    (one demo) rendered from the replay.
    """
    from prism.sim.vec_env import BatchedEnv

    path = Path(path)
    v = validate(path, check_scene=True, deep=False, arm=None)
    task = v["env_args"]["env_name"]
    names = list(v["demos"]) if demo is None else [demo]
    if video is not None and len(names) != 1:
        raise ConfigError("video needs a single demo")
    env = BatchedEnv(task, 1, seed=0, threads=1, autoreset=False, arm=recorded_arm(v["env_args"]["env_kwargs"]))
    env.reset(seed=0)
    results = []
    t0 = time.perf_counter()
    for name in names:
        d = load_demo(path, name)
        states, actions = d["states"], d["actions"]
        if states.shape[1] != env.nenv_state:
            raise DatasetError(path, f"state dim {states.shape[1]} but the env's is {env.nenv_state}",
                               d["name"], "states")
        keys = d["env_args"]["env_kwargs"]["obs_keys"]
        env.set_env_state(0, states[0])
        frames = [env.render_frame(0, camera, width, height)] if video else []
        obs_err = max(float(np.abs(env.named_obs()[k][0] - d["obs"][k][0]).max()) for k in keys)
        state_err = 0.0
        for t in range(len(actions)):
            env.step(actions[t:t + 1].astype(np.float64))
            named = env.named_obs()
            obs_err = max(obs_err, max(float(np.abs(named[k][0] - d["next_obs"][k][t]).max()) for k in keys))
            if t + 1 < len(actions):
                state_err = max(state_err, float(np.abs(env.get_env_state(0) - states[t + 1]).max()))
                obs_err = max(obs_err, max(float(np.abs(named[k][0] - d["obs"][k][t + 1]).max()) for k in keys))
            if video:
                frames.append(env.render_frame(0, camera, width, height))
        replayed = label_success(task, {k: v[0] for k, v in env.state.items()})
        stored = int(d["attrs"]["success"])
        results.append({"demo": d["name"], "num_steps": int(len(actions)), "max_state_error": state_err,
                        "max_obs_error": obs_err, "success_stored": stored, "success_replayed": int(replayed),
                        "ok": bool(state_err <= tol and obs_err <= max(tol, 1e-5) and stored == replayed)})
        if video:
            from prism.sim.render import write_video
            write_video(frames, video)
    env.close()
    out = {"path": str(path), "num_demos": len(results), "ok": all(r["ok"] for r in results),
           "max_state_error": max(r["max_state_error"] for r in results),
           "max_obs_error": max(r["max_obs_error"] for r in results),
           "time_s": time.perf_counter() - t0, "demos": results}
    if len(results) == 1:
        out.update(results[0])
    if video:
        out["video"] = str(video)
    return out


__all__ = ["Episode", "EpisodeBuffer", "DemoWriter", "make_env_args", "state_layout", "label_success",
           "episode_attrs", "replay"]
