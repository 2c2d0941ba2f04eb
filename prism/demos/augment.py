"""MimicGen-style data generation: new demos for new scenes from object-centric segments of source demos.

For each generation attempt (many run in parallel in one BatchedEnv, each on a freshly sampled scene
-- new cube pose, new target):

1. pick a successful source demo at random;
2. split it into *subtasks*: consecutive segments with the same reference object (prism.demos.segment:
   ``reach`` + ``grasp`` are cube-relative, ``transport`` + ``toss``/``place`` + ``release`` goal-relative);
3. at the start of each subtask, take the *commanded* TCP poses of the source (the pose targets its delta
   actions asked for: p* = p_t + 5 cm * a_t[:3], q* = exp(0.5 rad * a_t[3:6]) q_t) and transform them by
   the change of the reference object's pose, T_new T_src^-1. Objects rest flat on the table, so the
   transform is planar (xy translation + yaw about z; the cube's 4-fold symmetry is used to pick the yaw
   closest to the source's); the cupboard is fixed, so goal-relative subtasks of PickToss keep their world
   poses, and for PickPlaceUpright they follow the target pad;
4. prepend a linear (position) / slerp (orientation) interpolation from the current TCP pose to the first
   transformed pose (``interp_step`` m and ``interp_rot`` rad per step at most);
5. execute: each step converts the next target pose back into a delta action relative to the *current*
   TCP pose (so tracking errors do not accumulate), adds Gaussian action noise, and copies the source's
   gripper command;
6. keep the attempt only if the task's success predicate holds at its end and it has a grasp, a lift and a release.

:func:`augment` reports the generation success rate (yield) and throughput.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prism.demos.dataset_io import DatasetError, load_demo, validate
from prism.demos.recorder import DemoWriter, EpisodeBuffer, episode_attrs, label_success, make_env_args
from prism.demos.segment import SEGMENT_REFERENCE
from prism.errors import ConfigError
from prism.io import progress_mininterval
from prism.tasks.specs import get_task
from prism.sim.math3d import (axis_angle_to_quat, quat_conj, quat_mul, quat_to_axis_angle, quat_yaw, wrap_symmetric,
                              yaw_quat)
from prism.sim.vec_env import MAX_ROTATION, MAX_TRANSLATION, WORKSPACE_HI, BatchedEnv, workspace_lo


@dataclass
class SourceDemo:
    name: str
    target_pos: np.ndarray      # (T, 3) commanded TCP positions
    target_quat: np.ndarray     # (T, 4)
    grip: np.ndarray            # (T,) gripper action
    cube_pos: np.ndarray        # (T, 3)
    cube_quat: np.ndarray       # (T, 4)
    goal_pos: np.ndarray        # (T, 3)
    subtasks: list              # [(reference, start, end)]


def symmetric_yaw_delta(yaw_new: float, yaw_src: float, order: int = 4) -> float:
    """Smallest rotation about z taking the source cube frame to an equivalent (by the cube's
    ``order``-fold symmetry) frame of the new cube."""
    return float(wrap_symmetric(yaw_new - yaw_src, order))


def transform_poses(pos: np.ndarray, quat: np.ndarray, ref_src: np.ndarray, ref_new: np.ndarray,
                    dyaw: float) -> tuple[np.ndarray, np.ndarray]:
    """Apply T_new T_src^-1 (planar: yaw ``dyaw`` about z through ``ref_src``, then move to ``ref_new``)."""
    c, s = math.cos(dyaw), math.sin(dyaw)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    p = (np.asarray(pos) - ref_src) @ R.T + ref_new
    q = quat_mul(np.broadcast_to(yaw_quat(np.array(dyaw)), np.shape(quat)), quat)
    return p, q / np.linalg.norm(q, axis=-1, keepdims=True)


def _slerp(q0: np.ndarray, q1: np.ndarray, ts: np.ndarray) -> np.ndarray:
    q0, q1 = q0 / np.linalg.norm(q0), q1 / np.linalg.norm(q1)
    if np.dot(q0, q1) < 0:
        q1 = -q1
    d = quat_to_axis_angle(quat_mul(q1, quat_conj(q0)))          # world-frame rotation q0 -> q1
    return quat_mul(axis_angle_to_quat(ts[:, None] * d[None]), np.broadcast_to(q0, (len(ts), 4)))


def interpolate(p0, q0, p1, q1, step: float, rot_step: float, min_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Poses from (p0, q0) (exclusive) to (p1, q1) (inclusive), at most ``step`` m / ``rot_step`` rad apart."""
    dist = float(np.linalg.norm(np.asarray(p1) - p0))
    q0n, q1n = q0 / np.linalg.norm(q0), q1 / np.linalg.norm(q1)
    ang = 2 * math.acos(min(1.0, abs(float(np.dot(q0n, q1n)))))
    # ceil with a rounding margin: 0.6 / 0.15 computed as 4.000000000000001 is 4 steps, not 5
    k = max(int(min_steps), int(math.ceil(dist / step - 1e-9)), int(math.ceil(ang / rot_step - 1e-9)))
    if k == 0:
        return np.zeros((0, 3)), np.zeros((0, 4))
    ts = np.arange(1, k + 1) / k
    return np.asarray(p0) + ts[:, None] * (np.asarray(p1) - p0), _slerp(q0n, q1n, ts)


def _has_every_primitive(ep) -> bool:
    """A generated demo is kept only when the grasp ended in a lift (transport non-empty) and the
    cube was let go (release non-empty): successes that skipped a primitive teach the wrong skill."""
    b = dict(zip(ep.segment_names, np.asarray(ep.segment_bounds).tolist()))
    return all(k in b and b[k][1] > b[k][0] for k in ("grasp", "transport", "release"))


def load_sources(path, check_scene: bool = True) -> tuple[dict, list[SourceDemo]]:
    """The successful demos of ``path`` with a complete grasp, as commanded-pose sequences."""
    path = Path(path)
    v = validate(path, check_scene=check_scene, require_success=True)
    sources = []
    # the observation key that locates this task's goal (the same point as the state's goal_pos)
    goal_key = "target_rel" if get_task(v["env_args"]["env_name"]).goal == "target" else "cupboard_rel"
    for name, d in v["demos"].items():
        if not d["success"]:
            continue
        demo = load_demo(path, name)
        names, bounds = demo["segments"]["names"], demo["segments"]["bounds"]
        o, a = demo["obs"], demo["actions"].astype(np.float64)
        eef = o["robot0_eef_pos"].astype(np.float64)
        quat = o["robot0_eef_quat"].astype(np.float64)
        tpos = np.clip(eef + MAX_TRANSLATION * a[:, :3], workspace_lo(), WORKSPACE_HI)
        tquat = quat_mul(axis_angle_to_quat(MAX_ROTATION * a[:, 3:6]), quat)
        subtasks: list = []
        for sn, (s, e) in zip(names, bounds):
            if e <= s:
                continue
            ref = SEGMENT_REFERENCE.get(sn, "goal")
            if subtasks and subtasks[-1][0] == ref:
                subtasks[-1] = (ref, subtasks[-1][1], int(e))
            else:
                subtasks.append((ref, int(s), int(e)))
        lifted = dict(zip(names, bounds.tolist())).get("grasp", [0, 0])
        if lifted[1] <= lifted[0] or lifted[1] >= len(a) or len(subtasks) < 2:
            continue          # no complete grasp segment: cannot be used as a source
        sources.append(SourceDemo(
            name=name, target_pos=tpos, target_quat=tquat / np.linalg.norm(tquat, axis=1, keepdims=True),
            grip=a[:, 6].copy(), cube_pos=eef + o["object"][:, :3], cube_quat=o["object"][:, 3:7].astype(np.float64),
            goal_pos=eef + o[goal_key].astype(np.float64), subtasks=subtasks))
    if not sources:
        raise DatasetError(path, "no successful demo with complete segments (reach, grasp, ...) to generate from",
                           field="segments")
    return v["env_args"], sources


class _Plan:
    """One env's generation attempt: the current subtask's target poses and a cursor."""

    def __init__(self, src: SourceDemo):
        self.src = src
        self.k = -1
        self.pos = np.zeros((0, 3))
        self.quat = np.zeros((0, 4))
        self.grip = np.zeros(0)
        self.i = 0
        self.last_grip = -1.0

    def exhausted(self) -> bool:
        return self.i >= len(self.pos)

    def next_subtask(self, eef_pos, eef_quat, cube_pos, cube_quat, goal_pos, cfg) -> bool:
        """Build the next subtask's plan from the current scene. False when there is none left."""
        self.k += 1
        if self.k >= len(self.src.subtasks):
            return False
        ref, s, e = self.src.subtasks[self.k]
        src = self.src
        if ref == "cube":
            dyaw = symmetric_yaw_delta(float(quat_yaw(cube_quat)), float(quat_yaw(src.cube_quat[s])))
            p, q = transform_poses(src.target_pos[s:e], src.target_quat[s:e], src.cube_pos[s], cube_pos, dyaw)
        else:
            p, q = transform_poses(src.target_pos[s:e], src.target_quat[s:e], src.goal_pos[s], goal_pos, 0.0)
        p = np.clip(p, workspace_lo(), WORKSPACE_HI)
        ip, iq = interpolate(eef_pos, eef_quat, p[0], q[0], cfg["interp_step"], cfg["interp_rot"],
                             cfg["min_interp"] if self.k > 0 else 0)
        grip_hold = np.full(len(ip), self.last_grip)
        self.pos = np.concatenate([ip, p])
        self.quat = np.concatenate([iq, q])
        self.grip = np.concatenate([grip_hold, src.grip[s:e]])
        self.i = 0
        return True

    def target(self):
        j = min(self.i, len(self.pos) - 1)
        return self.pos[j], self.quat[j], self.grip[j]


def augment(source_path, n: int, out_path, seed: int = 0, *, num_envs: int = 50, action_noise: float = 0.05,
            interp_step: float = 0.03, interp_rot: float = 0.15, min_interp: int = 3,
            max_attempts: int | None = None, threads: int | None = None, check_scene: bool = True,
            progress: bool = False) -> dict:
    """Generate ``n`` successful demos for new scenes from the successful demos of ``source_path``.

    Returns a report: attempts, successes (written), ``success_rate`` (generation yield = successful
    attempts / attempts; the last round may produce more successes than needed),
    time, ``rate_per_min`` (successful demos per minute), and the output path. Only successes are
    written (robomimic layout, same as recorded demos; attrs ``generated=1``, ``source_demo``).
    """
    if int(n) < 1:
        raise ConfigError(f"n must be >= 1, got {n}")
    t0 = time.perf_counter()
    env_args, sources = load_sources(source_path, check_scene=check_scene)
    task = env_args["env_name"]
    max_attempts = int(max_attempts or max(20 * n, 100))
    env = BatchedEnv(task, num_envs, seed=seed, threads=threads, autoreset=False)
    rng = np.random.default_rng(seed)
    cfg = {"interp_step": interp_step, "interp_rot": interp_rot, "min_interp": min_interp}
    buf = EpisodeBuffer(env)
    writer = DemoWriter(out_path, make_env_args(env, generated_from=str(source_path)), seed=seed)
    attempts = successes = ok_total = incomplete = 0
    fail_modes: dict[str, int] = {}
    src_use: dict[str, list[int]] = {}
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=n, desc="augment", unit="demo", mininterval=progress_mininterval())
    try:
        first = True
        while successes < n and attempts < max_attempts:
            env.reset(seed=seed if first else None)
            first = False
            buf.clear()
            k = min(num_envs, max_attempts - attempts)
            active = np.arange(num_envs) < k
            plans = [_Plan(sources[int(rng.integers(len(sources)))]) for _ in range(num_envs)]
            init_cube = env.state["cube_pos"].copy()
            st = env.state
            for i in range(num_envs):
                plans[i].next_subtask(st["eef_pos"][i], st["eef_quat"][i], st["cube_pos"][i], st["cube_quat"][i],
                                      st["goal_pos"][i], cfg)
            for _t in range(env.horizon):
                st = env.state
                rows = np.flatnonzero(active)
                tp = np.zeros((num_envs, 3))
                tq = np.tile([1.0, 0, 0, 0], (num_envs, 1))
                g = np.full(num_envs, -1.0)
                for i in rows:
                    pl = plans[i]
                    while pl.exhausted():
                        if not pl.next_subtask(st["eef_pos"][i], st["eef_quat"][i], st["cube_pos"][i],
                                               st["cube_quat"][i], st["goal_pos"][i], cfg):
                            pl.i = len(pl.pos)          # hold the last target
                            break
                    tp[i], tq[i], g[i] = pl.target()
                a = np.zeros((num_envs, 7))
                a[:, :3] = (tp - st["eef_pos"]) / MAX_TRANSLATION
                a[:, 3:6] = quat_to_axis_angle(quat_mul(tq, quat_conj(st["eef_quat"]))) / MAX_ROTATION
                a[:, :6] += rng.normal(0.0, action_noise, (num_envs, 6))
                a[:, 6] = g
                a = np.clip(a, -1.0, 1.0).astype(np.float32).astype(np.float64)
                buf.pre(rows)
                _, r, _, _, info = env.step(a, active=active)     # a finished world is left as it ended
                buf.post(rows, a, r)
                for i in rows:
                    plans[i].last_grip = g[i]
                    plans[i].i += 1
                done = info["done"] & active
                if done.any():
                    fr = info["final_rows"]
                    for i in np.flatnonzero(done):
                        j = int(np.flatnonzero(fr == i)[0])
                        success = label_success(task, {kk: vv[i] for kk, vv in env.state.items()})
                        attempts += 1
                        ok_total += int(success)
                        use = src_use.setdefault(plans[i].src.name, [0, 0])
                        use[0] += 1
                        use[1] += int(success)
                        ep = None
                        if success and successes < n:
                            attrs = episode_attrs(env, i, info["episode"], j, operator="augment", generated=1,
                                                  source_demo=plans[i].src.name, source_file=str(source_path),
                                                  action_noise=float(action_noise),
                                                  init_cube_pos=init_cube[i].tolist())
                            ep = buf.finish(i, success, attrs)
                            if not _has_every_primitive(ep):
                                incomplete += 1     # e.g. the cube slid to the goal without a lift
                                ep = None
                        if ep is not None:
                            writer.add(ep)
                            successes += 1
                            if bar is not None:
                                bar.update(1)
                        else:
                            buf.clear([i])
                            if not success:
                                for m, vals in info["episode"]["failure_modes"].items():
                                    if m != "tossed" and bool(vals[j]):
                                        fail_modes[m] = fail_modes.get(m, 0) + 1
                    active &= ~done
                if not active.any():
                    break
    except BaseException as exc:
        writer.abort(exc)     # Ctrl-C keeps the demos generated so far as the output
        raise
    finally:
        if bar is not None:
            bar.close()
        env.close()
    path = writer.finalize()
    dt = time.perf_counter() - t0
    return {"out": str(path) if path else None, "task": task, "num_sources": len(sources), "attempts": attempts,
            "successes": successes, "successful_attempts": ok_total, "incomplete_discarded": incomplete,
            "success_rate": ok_total / max(attempts, 1),
            "time_s": dt,
            "rate_per_min": 60.0 * successes / max(dt, 1e-9), "failure_modes": fail_modes,
            "source_usage": {k: {"attempts": v[0], "successes": v[1]} for k, v in src_use.items()},
            "reached_n": successes >= n}


__all__ = ["augment", "load_sources", "transform_poses", "interpolate", "symmetric_yaw_delta", "SourceDemo"]
