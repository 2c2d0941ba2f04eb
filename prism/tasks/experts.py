"""Scripted experts: vectorized state machines over privileged state, one per task.

They are the basis of the synthetic operator (prism.demos.operator), which perturbs their parameters
and actions to behave like a non-expert person, and of tests. ``ExpertParams`` holds the knobs the
operator varies per episode (speed, approach height, grasp offset, release timing, hesitation).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from prism.sim import scene
from prism.sim.math3d import quat_conj, quat_mul, quat_to_axis_angle, quat_yaw, wrap_symmetric
from prism.sim.vec_env import MAX_ROTATION, MAX_TRANSLATION, _rot_to_quat_fast
from prism.tasks.state_api import CUBE_HALF, TABLE_Z

REACH, DESCEND, GRASP, LIFT, TRANSPORT, FINAL, RELEASE, DONE = range(8)
PHASE_NAMES = ("reach", "descend", "grasp", "lift", "transport", "final", "release", "done")

_U = np.array([math.cos(scene.CUPBOARD_YAW), math.sin(scene.CUPBOARD_YAW), 0.0])  # into the cupboard
OPENING = scene.CUPBOARD_POS + np.array([0, 0, 0]) - (scene.CUPBOARD_HALF_DEPTH + 2 * scene.WALL) * _U


@dataclass
class ExpertParams:
    """Per-env knobs, arrays of shape (num_envs,) (scalars broadcast)."""
    speed: np.ndarray | float = 1.0           # scales translation speed
    approach_height: np.ndarray | float = 0.08
    grasp_offset_x: np.ndarray | float = 0.0   # grasp point offset in the cube's frame (m)
    grasp_offset_y: np.ndarray | float = 0.0
    carry_height: np.ndarray | float = 0.15
    release_dist: np.ndarray | float = 0.07    # toss: release this far in front of the opening (m)
    toss_speed: np.ndarray | float = 0.6      # toss: action magnitude of the forward swing
    lateral: np.ndarray | float = 0.0          # toss: lateral offset of the swing (m), varies paths
    via_height: np.ndarray | float = 0.0       # extra height of a mid-transport waypoint (path variety)


def _desired_rot(yaw: np.ndarray) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    r = np.zeros((len(yaw), 3, 3))
    r[:, 0, 0], r[:, 1, 0] = c, s       # hand x
    r[:, 0, 1], r[:, 1, 1] = s, -c      # hand y (finger axis)
    r[:, 2, 2] = -1.0                   # hand z points down
    return r


def _cube_yaw(quat: np.ndarray) -> np.ndarray:
    return wrap_symmetric(quat_yaw(quat), 4)       # closest face pair to hand yaw 0


class ScriptedExpert:
    """Call ``act(state)`` each step; ``reset(rows)`` when envs start a new episode."""

    def __init__(self, task: str, num_envs: int, params: ExpertParams | None = None, place_gain: float = 1.0):
        self.task = task
        self.n = num_envs
        self.params = params or ExpertParams()
        self.phase = np.zeros(num_envs, np.int64)
        self.timer = np.zeros(num_envs, np.int64)
        self.grasp_yaw = np.zeros(num_envs)

    def reset(self, rows=None):
        rows = np.arange(self.n) if rows is None else rows
        self.phase[rows] = REACH
        self.timer[rows] = 0

    def _p(self, name):
        return np.broadcast_to(np.asarray(getattr(self.params, name), dtype=np.float64), (self.n,))

    def act(self, st: dict) -> np.ndarray:
        n = self.n
        tcp, cube = st["eef_pos"], st["cube_pos"]
        phase = self.phase
        target = tcp.copy()
        grip = np.full(n, -1.0)
        speed = self._p("speed").copy()
        cyaw = _cube_yaw(st["cube_quat"])
        yaw = np.where(phase <= DESCEND, cyaw, self.grasp_yaw)
        # grasp point: cube centre plus an offset in the cube's yaw frame
        ox, oy = self._p("grasp_offset_x"), self._p("grasp_offset_y")
        c, s = np.cos(cyaw), np.sin(cyaw)
        grasp_pt = cube + np.stack([c * ox - s * oy, s * ox + c * oy, np.zeros(n)], 1)
        dist = lambda a, b: np.linalg.norm(a - b, axis=1)  # noqa: E731

        m = phase == REACH
        tgt = grasp_pt + np.stack([np.zeros(n), np.zeros(n), self._p("approach_height")], 1)
        target[m] = tgt[m]
        done = m & (dist(tcp, tgt) < 0.02)
        phase[done] = DESCEND

        m = phase == DESCEND
        tgt = grasp_pt.copy()
        tgt[:, 2] = TABLE_Z + CUBE_HALF + 0.003
        target[m] = tgt[m]
        speed[m] *= 0.7
        done = m & (dist(tcp, tgt) < 0.012)
        phase[done] = GRASP
        self.timer[done] = 0
        self.grasp_yaw[done] = cyaw[done]

        m = phase == GRASP
        grip[m] = 1.0
        self.timer[m] += 1
        done = m & (self.timer >= 4)
        phase[done] = LIFT

        m = phase == LIFT
        grip[m] = 1.0
        tgt = tcp.copy()
        tgt[:, 2] = TABLE_Z + self._p("carry_height")
        target[m] = tgt[m]
        done = m & (tcp[:, 2] > TABLE_Z + self._p("carry_height") - 0.03)
        phase[done] = TRANSPORT
        # lost the cube while lifting: start over
        lost = m & (self.timer > 6) & (st["grasped"] < 0.5) & (st["cube_height"] < CUBE_HALF + 0.01)
        self.timer[m] += 1
        phase[lost] = REACH

        if self.task == "PickToss":
            self._toss(st, target, grip, speed)
        else:
            self._place(st, target, grip, speed)

        a = np.zeros((n, 7))
        a[:, :3] = np.clip((target - tcp) / MAX_TRANSLATION * 1.2, -1, 1) * speed[:, None]
        a[:, :3] = np.clip(a[:, :3], -1, 1)
        q_des = _rot_to_quat_fast(_desired_rot(yaw))
        err = quat_to_axis_angle(quat_mul(q_des, quat_conj(st["eef_quat"])))
        a[:, 3:6] = np.clip(err / MAX_ROTATION, -1, 1)
        a[:, 6] = grip
        return a

    def _toss(self, st, target, grip, speed):
        tcp, phase, n = st["eef_pos"], self.phase, self.n
        lat = np.cross(np.array([0, 0, 1.0]), _U)
        carry = TABLE_Z + self._p("carry_height")
        start = OPENING[None] - 0.24 * _U[None] + self._p("lateral")[:, None] * lat[None]
        start = np.concatenate([start[:, :2], carry[:, None]], 1)
        m = phase == TRANSPORT
        grip[m] = 1.0
        target[m] = start[m]
        done = m & (np.linalg.norm(tcp - start, axis=1) < 0.03)
        phase[done] = FINAL
        m = phase == FINAL          # the swing towards the opening
        grip[m] = 1.0
        swing = OPENING[None] + 0.05 * _U[None] + np.zeros((n, 3))
        swing[:, 2] = carry + 0.02
        target[m] = swing[m]
        speed[m] = self._p("toss_speed")[m] * 3.0
        along = (tcp - OPENING[None]) @ _U
        rel = m & (along > -self._p("release_dist"))
        phase[rel] = RELEASE
        self.timer[rel] = 0
        m = phase == RELEASE
        grip[m] = -1.0
        back = OPENING[None] - 0.25 * _U[None] + np.zeros((n, 3))
        back[:, 2] = carry + 0.05
        target[m] = np.where(self.timer[m, None] < 2, tcp[m] + 0.02 * _U, back[m])
        self.timer[m] += 1
        phase[m & (self.timer > 8)] = DONE
        m = phase == DONE
        target[m] = tcp[m]

    def _place(self, st, target, grip, speed):
        tcp, phase, n = st["eef_pos"], self.phase, self.n
        goal = st["target_pos"]
        carry = TABLE_Z + self._p("carry_height")
        above = np.concatenate([goal[:, :2], carry[:, None]], 1)
        m = phase == TRANSPORT
        grip[m] = 1.0
        target[m] = above[m]
        done = m & (np.linalg.norm((tcp - above)[:, :2], axis=1) < 0.01)
        phase[done] = FINAL
        m = phase == FINAL          # lower gently until the cube sits on the table
        grip[m] = 1.0
        down = goal + np.array([0, 0, CUBE_HALF + 0.002])
        # hold the cube-centre offset seen in the gripper so the cube (not the TCP) lands on the pad
        offs = st["cube_pos"] - tcp
        down = down - np.concatenate([offs[:, :2], np.zeros((n, 1))], 1)
        target[m] = down[m]
        speed[m] *= np.where(tcp[m, 2] - down[m, 2] < 0.04, 0.35, 0.8)
        placed = m & (st["cube_height"] < CUBE_HALF + 0.004) & (np.linalg.norm(st["cube_linvel"], axis=1) < 0.05)
        phase[placed] = RELEASE
        self.timer[placed] = 0
        m = phase == RELEASE
        grip[m] = -1.0
        up = tcp.copy()
        up[:, 2] = TABLE_Z + 0.12
        target[m] = np.where(self.timer[m, None] < 3, tcp[m], up[m])
        speed[m] *= 0.5
        self.timer[m] += 1
        phase[m & (self.timer > 10)] = DONE
        m = phase == DONE
        target[m] = tcp[m]


def run_expert(task: str, num_envs: int = 100, seed: int = 0, params: ExpertParams | None = None,
               threads: int | None = None) -> dict:
    """Run one episode per env with the scripted expert; returns per-episode metric arrays."""
    from prism.sim.vec_env import BatchedEnv

    env = BatchedEnv(task, num_envs, seed=seed, threads=threads, autoreset=False)
    env.reset(seed=seed)
    expert = ScriptedExpert(task, num_envs, params)
    expert.reset()
    finished = np.zeros(num_envs, bool)
    results: dict[str, np.ndarray] = {}
    for _ in range(env.horizon):
        _, _, term, trunc, info = env.step(expert.act(env.state), active=~finished)   # finished: left as it ended
        if "episode" in info:
            rows = info["final_rows"]
            new = ~finished[rows]
            for k, v in info["episode"].items():
                if isinstance(v, np.ndarray):
                    results.setdefault(k, np.zeros(num_envs, v.dtype))[rows[new]] = v[new]
            fm = info["episode"]["failure_modes"]
            for k, v in fm.items():
                results.setdefault("fail_" + k, np.zeros(num_envs, bool))[rows[new]] = v[new]
            # what happened on the way (episode aggregates of the state API), e.g. whether it tossed
            for k in ("ever_tossed", "ever_grasped", "max_cube_height", "max_eef_speed"):
                results.setdefault(k, np.zeros(num_envs))[rows[new]] = env.state[k][rows][new]
            finished[rows] = True
        if finished.all():
            break
    return results
