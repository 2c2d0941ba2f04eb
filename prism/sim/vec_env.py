"""The batched PRISM environment: N MuJoCo worlds stepped together by ``mujoco.rollout`` threads.

Actions are 7-vectors in [-1, 1]: (dx, dy, dz, drx, dry, drz, gripper). The first six are relative
task-space deltas of the tool-centre point (TCP), scaled to at most 5 cm and 0.5 rad per control step
(20 Hz); the rotation delta is a rotation vector in the world frame. gripper > 0 closes the fingers.
The deltas move a mocap target welded to the TCP; the arm's joints follow through the constraint
solver, so they are real, limited state.

Auto-reset follows Gymnasium's SAME_STEP mode: when an episode ends, ``step`` returns the first
observation of the next episode and puts the last one in ``info["final_obs"]``; per-episode
statistics (success metrics, failure modes, per-term reward sums) are in ``info["episode"]`` for the
envs flagged in ``info["done"]``.
"""
from __future__ import annotations

from prism.errors import ConfigError

import math
import os
from dataclasses import dataclass

import gymnasium as gym
import mujoco
import mujoco.rollout
import numpy as np

from prism.rewards.manager import RewardManager, RewTerm
from prism.rewards.terms import make_terms
from prism.sim import scene
from prism.sim.kinematics import ArmKinematics
from prism.sim.math3d import (axis_angle_to_quat, mat_to_quat, quat_axis_z, quat_mul, quat_to_mat, quat_yaw,
                              wrap_symmetric, yaw_quat)
from prism.tasks.specs import (ON_TABLE_TOL, TOSS_HEIGHT, TOSS_SPEED, MAX_TILT, TaskSpec, at_rest, cube_in_cupboard, get_task,
                               off_target)
from prism.tasks.state_api import CUBE_HALF, MAX_TRANSLATION, TABLE_Z

ACT_DIM = 7
GRIPPER_ACTION_DIM = 6       # > 0 closes the fingers
MAX_ROTATION = 0.5          # rad per control step at |action| = 1
HAND_RADIUS = 0.10          # m: the fingertips' distance from the wrist, for the speed limit
SETTLED_MISS_STEPS = 10      # 0.5 s of a cube lying still off the goal ends a training episode (stop_settled_misses)
SETTLED_MISS_HAND_M = 0.06   # ... while the hand is at least this far from it (not about to pick it up again)
# The TCP target never goes below the height where the fingertip pads touch the table (pads pressed
# into the tabletop jam, the fingers cannot open and the cube stays in contact with them;
# docs/results.md, "Letting go"), nor so low that the hand's underside comes within PALM_CLEARANCE of
# the top of a cube standing on the table: the Panda's underside is only 3.7 cm above the TCP, so a
# 5 cm cube held with the pads at the table is pressed by the palm and tips over when dragged
# (docs/results.md, "The Panda's palm"). For the capsule hand the pads set the floor.
PALM_CLEARANCE = 0.006
# Near the table the controller levels the hand: a tilted hand lowers one edge of its underside, over
# a cube centred between the pads by PALM_REACH (the cube's half-diagonal) times the sine of the tilt,
# so the commanded tilt is capped where that edge would come within half of PALM_CLEARANCE of a
# standing cube's top. At the Panda's floor the cap is 4.9 degrees, at the capsule hand's 16; it
# lifts with the TCP (docs/design.md, "Levelling near the table"). The experts never tilt the hand.
PALM_REACH = CUBE_HALF * math.sqrt(2)
WORKSPACE_HI = np.array([0.85, 0.60, TABLE_Z + 0.55])


def workspace_lo(arm: str = scene.DEFAULT_ARM) -> np.ndarray:
    """The lowest TCP target (x, y, z) of the scene with ``arm`` (see above)."""
    floor = max(scene.FINGER_PAD_HALF_HEIGHT + 0.002, 2 * CUBE_HALF + PALM_CLEARANCE - scene.palm_above_tcp(arm))
    return np.array([0.15, -0.55, TABLE_Z + floor])


def max_hand_tilt(tcp_z, palm_above_tcp: float):
    """The largest tilt (rad) of the TCP axis from straight down that the controller lets a hand
    whose underside is ``palm_above_tcp`` above the TCP take at TCP height ``tcp_z`` (world z)."""
    spare = np.asarray(tcp_z) - TABLE_Z + palm_above_tcp - 2 * CUBE_HALF - PALM_CLEARANCE / 2
    return np.arcsin(np.clip(spare / PALM_REACH, 0.0, 1.0))


def level_hand(quat: np.ndarray, tcp_z: np.ndarray, palm_above_tcp: float) -> np.ndarray:
    """Target orientations (n, 4, w first) turned towards straight down, about the horizontal axis
    that keeps their heading, where they tilt more than :func:`max_hand_tilt` allows at ``tcp_z``."""
    axis_z = quat_axis_z(quat)                                # the TCP axis, pointing along the fingers
    tilt = np.arccos(np.clip(-axis_z[:, 2], -1.0, 1.0))
    excess = tilt - max_hand_tilt(tcp_z, palm_above_tcp)
    rows = np.flatnonzero(excess > 1e-9)
    if len(rows) == 0:
        return quat
    pivot = np.cross(axis_z[rows], np.array([0.0, 0.0, -1.0]))  # turning about it brings the axis down
    pivot /= np.maximum(np.linalg.norm(pivot, axis=1, keepdims=True), 1e-12)
    out = quat.copy()
    out[rows] = quat_mul(axis_angle_to_quat(pivot * excess[rows, None]), quat[rows])
    return out


CONTROL_DT = scene.PHYSICS_DT * scene.SUBSTEPS
# PickToss's goal point: the centre of a cube resting on the cupboard's interior floor
CUPBOARD_GOAL = scene.CUPBOARD_POS + np.array([0.0, 0.0, CUBE_HALF])

# Observation layout: robomimic-style keys, concatenated in this order into the flat vector.
# Both landmarks of the scene are observed in every task (not just "the task's goal"), so a policy
# trained on PickToss sees the same kind of observation on PickPlaceUpright: personalization starts
# in-distribution and only has to learn to use the target pad it has so far ignored.
OBS_KEYS = ("object", "object_face_yaw", "target_rel", "cube_to_target", "cupboard_rel", "robot0_eef_pos",
            "robot0_eef_quat", "robot0_joint_pos", "robot0_joint_vel", "robot0_gripper_qpos", "prev_action")
OBS_DIMS = {"object": 7, "object_face_yaw": 1, "target_rel": 3, "cube_to_target": 3, "cupboard_rel": 3,
            "robot0_eef_pos": 3, "robot0_eef_quat": 4,
            "robot0_joint_pos": 7, "robot0_joint_vel": 7, "robot0_gripper_qpos": 2, "prev_action": 7}
OBS_DOCS = {
    "object": "cube position relative to the TCP (3, world axes, m) and cube quaternion (4, w >= 0)",
    "object_face_yaw": "turn about world z (rad, in [-pi/4, pi/4)) that lines the fingers up with the cube's "
                       "nearest pair of faces",
    "target_rel": "target pad centre relative to the TCP (world axes, m)",
    "cube_to_target": "target pad centre relative to the cube (world axes, m)",
    "cupboard_rel": "cupboard goal point (interior floor centre + half a cube) relative to the TCP (world axes, m)",
    "robot0_eef_pos": "TCP position (world, m)",
    "robot0_eef_quat": "TCP orientation quaternion (w >= 0)",
    "robot0_joint_pos": "arm joint positions (rad)",
    "robot0_joint_vel": "arm joint velocities (rad/s)",
    "robot0_gripper_qpos": "finger joint positions (m)",
    "prev_action": "the previous control action, in [-1, 1]",
}
OBS_DIM = sum(OBS_DIMS.values())
# the observations that carry a task's goal; only their horizontal (x, y) parts vary with it
GOAL_OBS_KEYS = {"target": ("target_rel", "cube_to_target"), "cupboard": ("cupboard_rel",)}


def goal_obs_dims(task: str | TaskSpec) -> list[int]:
    """Indices, in the flat observation, of the x and y components of the task's goal inputs."""
    keys = GOAL_OBS_KEYS[get_task(task).goal]
    starts = dict(zip(OBS_KEYS, np.cumsum([0] + [OBS_DIMS[k] for k in OBS_KEYS[:-1]])))
    return [int(starts[k]) + j for k in keys for j in (0, 1)]
TOUCH_THRESHOLD = 0.05      # N
# episode aggregates exposed in the state under their tracker names
_AGGREGATES = ("max_cube_height", "max_carry_height", "max_eef_speed", "max_gripper_down_angle",
               "min_cupboard_dist", "max_side_y", "min_side_y", "max_release_speed", "max_release_height")


@dataclass
class _Trackers:
    """Per-env episode bookkeeping that is not MuJoCo state (saved with it for exact replay).

    The episode aggregates (``max_*``, ``min_*``, ``ever_*``) make "at every step" constraints of an
    intent pure functions of the current state (see prism.tasks.state_api)."""
    step: np.ndarray
    max_tilt: np.ndarray
    action: np.ndarray
    prev_action: np.ndarray
    prev_tcp: np.ndarray
    ever_grasped: np.ndarray
    tossed: np.ndarray
    was_grasped: np.ndarray
    max_cube_height: np.ndarray
    max_carry_height: np.ndarray
    max_eef_speed: np.ndarray
    max_gripper_down_angle: np.ndarray
    min_cupboard_dist: np.ndarray
    max_side_y: np.ndarray
    min_side_y: np.ndarray
    max_release_speed: np.ndarray
    max_release_height: np.ndarray

    FIELDS = ("step", "max_tilt", "action", "prev_action", "prev_tcp", "ever_grasped", "tossed", "was_grasped",
              "max_cube_height", "max_carry_height", "max_eef_speed", "max_gripper_down_angle",
              "min_cupboard_dist", "max_side_y", "min_side_y", "max_release_speed", "max_release_height")
    WIDTHS = (1, 1, ACT_DIM, ACT_DIM, 3, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1)
    DTYPES = {"step": np.int64, "ever_grasped": bool, "tossed": bool, "was_grasped": bool}
    # value at an episode's start (running minima start high, maxima of signed values low)
    START = {"min_cupboard_dist": np.inf, "max_side_y": -np.inf, "min_side_y": np.inf}

    @staticmethod
    def zeros(n: int) -> "_Trackers":
        arrays = {}
        for name, w in zip(_Trackers.FIELDS, _Trackers.WIDTHS):
            shape = (n, w) if w > 1 else (n,)
            arrays[name] = np.full(shape, _Trackers.START.get(name, 0), _Trackers.DTYPES.get(name, np.float64))
        return _Trackers(**arrays)

    def reset_rows(self, rows) -> None:
        for name in self.FIELDS:
            getattr(self, name)[rows] = self.START.get(name, 0)


class BatchedEnv(gym.vector.VectorEnv):
    """N worlds of one task, stepped together. See the module docstring for the action semantics."""

    metadata = {"autoreset_mode": gym.vector.AutoresetMode.SAME_STEP, "render_modes": ["rgb_array"]}

    def __init__(self, task: str | TaskSpec = "PickToss", num_envs: int = 16, seed: int = 0,
                 threads: int | None = None, reward_terms: dict[str, float] | None = None,
                 autoreset: bool = True, arm: str = scene.DEFAULT_ARM, stop_settled_misses: bool = False):
        self.task = get_task(task)
        # training only: an episode whose cube was picked up, let go and lies still off the goal,
        # with the hand away from it, is truncated after SETTLED_MISS_STEPS (bootstrapped, not ended):
        # its return is the critic's, and the steps go to new attempts instead of a cube lying there
        self.stop_settled_misses = bool(stop_settled_misses)
        if num_envs < 1:
            raise ConfigError(f"num_envs must be >= 1, got {num_envs}")
        self.num_envs = int(num_envs)
        self.autoreset = autoreset
        self.arm = arm  # scene.ARMS: the arm's geometry (the chain and the control are the same)
        self.workspace_lo = workspace_lo(arm)
        self.palm_above_tcp = scene.palm_above_tcp(arm)
        self.model, self.idx = scene.build_model(arm)
        self.kin = ArmKinematics(self.model)
        self.threads = max(1, min(threads or (os.cpu_count() or 1), self.num_envs))
        self._datas = [mujoco.MjData(self.model) for _ in range(self.threads)]
        self._rollout = mujoco.rollout.Rollout(nthread=self.threads)
        self._layout()
        n = self.num_envs
        self._phys = np.zeros((n, self.nphys))
        self._ctrl = np.zeros((n, self.nctrl))
        self._touch = np.zeros((n, 2))
        self._trk = _Trackers.zeros(n)
        self._settled = np.zeros(n, np.int64)      # steps the cube has lain still off the goal (not checkpointed)
        self._state_out = np.zeros((n, scene.SUBSTEPS, self.nphys))
        self._sens_out = np.zeros((n, scene.SUBSTEPS, self.model.nsensordata))
        self._ctrl_seq = np.zeros((n, scene.SUBSTEPS, self.nctrl))
        self._models = [self.model] * n
        self._rng = np.random.default_rng(seed)
        self._state: dict[str, np.ndarray] | None = None
        self.reward_manager = RewardManager(n, make_terms(reward_terms or dict(self.task.reward_terms)))
        self.horizon = self.task.horizon
        self.obs_dim, self.act_dim = OBS_DIM, ACT_DIM
        self.single_observation_space = gym.spaces.Box(-np.inf, np.inf, (OBS_DIM,), np.float32)
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, (ACT_DIM,), np.float32)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, n)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, n)
        self._renderer = None

    # ------------------------------------------------------------------ layout
    def _layout(self):
        m = self.model
        full = mujoco.mjtState.mjSTATE_FULLPHYSICS
        self.phys_spec = full
        self.nphys = mujoco.mj_stateSize(m, full)
        # locate qpos / qvel inside the FULLPHYSICS vector empirically (robust to layout changes)
        d = mujoco.MjData(m)
        d.qpos[:] = np.arange(m.nq) + 1000.0
        d.qvel[:] = np.arange(m.nv) + 5000.0
        d.time = 777.0
        buf = np.zeros(self.nphys)
        mujoco.mj_getState(m, d, buf, full)
        self.qpos_off = int(np.flatnonzero(buf == 1000.0)[0])
        self.qvel_off = int(np.flatnonzero(buf == 5000.0)[0])
        self.time_off = int(np.flatnonzero(buf == 777.0)[0])
        self.ctrl_spec = (mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_MOCAP_POS
                          | mujoco.mjtState.mjSTATE_MOCAP_QUAT)
        self.nctrl = mujoco.mj_stateSize(m, self.ctrl_spec)
        self.tcp_mocap = int(m.body("tcp_target").mocapid[0])
        self.pad_mocap = int(m.body("target_pad").mocapid[0])
        nu, nmo = m.nu, m.nmocap
        self._c_ctrl = slice(0, nu)
        self._c_mpos = slice(nu, nu + 3 * nmo)
        self._c_mquat = slice(nu + 3 * nmo, nu + 7 * nmo)
        self.nenv_state = self.nphys + self.nctrl + sum(_Trackers.WIDTHS)

    def _mocap_pos(self, rows=slice(None)):
        return self._ctrl[rows, self._c_mpos].reshape(-1, self.model.nmocap, 3)

    # ------------------------------------------------------------------ reset
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self.reward_manager.pop_episode_sums(np.arange(self.num_envs))
        self._reset_rows(np.arange(self.num_envs))
        self._state = self._observe(np.arange(self.num_envs))
        return self._obs_from_state(self._state), {}

    def _settled_misses(self, st: dict, metrics: dict, rows: np.ndarray | None) -> np.ndarray:
        """Worlds whose cube has lain still off the goal for SETTLED_MISS_STEPS: picked up once, let
        go, at rest on the table, the hand at least SETTLED_MISS_HAND_M from it, the goal not holding."""
        still = ((st["ever_grasped"] > 0.5) & (st["grasped"] < 0.5) & (st["finger_contacts"] < 0.5)
                 & (np.abs(st["cube_height"] - CUBE_HALF) < ON_TABLE_TOL) & at_rest(st)
                 & (np.linalg.norm(st["eef_to_cube"], axis=-1) > SETTLED_MISS_HAND_M)
                 & ~np.asarray(metrics[self.task.terminate_on], dtype=bool))
        if rows is None:
            self._settled = np.where(still, self._settled + 1, 0)
            return self._settled >= SETTLED_MISS_STEPS
        self._settled[rows] = np.where(still[rows], self._settled[rows] + 1, 0)
        out = np.zeros(self.num_envs, bool)
        out[rows] = self._settled[rows] >= SETTLED_MISS_STEPS
        return out

    def _reset_rows(self, rows: np.ndarray):
        """Sample the task's reset distribution for the given envs (MuJoCo state + trackers)."""
        t, k, rng = self.task, len(rows), self._rng
        qpos = np.tile(self.model.qpos0, (k, 1))
        qpos[:, self.idx.arm_qpos] = scene.HOME_QPOS + rng.uniform(-t.joint_noise, t.joint_noise, (k, 7))
        qpos[:, self.idx.finger_qpos] = scene.FINGER_OPEN
        cube = qpos[:, self.idx.cube_qpos]
        cube[:, 0] = rng.uniform(*t.cube_x, k)
        cube[:, 1] = rng.uniform(*t.cube_y, k)
        cube[:, 2] = TABLE_Z + CUBE_HALF
        cube[:, 3:7] = yaw_quat(rng.uniform(*t.cube_yaw, k))
        qpos[:, self.idx.cube_qpos] = cube
        target = np.stack([rng.uniform(*t.target_x, k), rng.uniform(*t.target_y, k), np.full(k, TABLE_Z)], 1)
        phys = np.zeros((k, self.nphys))
        phys[:, self.qpos_off:self.qpos_off + self.model.nq] = qpos
        self._phys[rows] = phys
        tcp_pos, tcp_rot = self.kin.tcp_pose(qpos[:, self.idx.arm_qpos])
        ctrl = np.zeros((k, self.nctrl))
        ctrl[:, self._c_ctrl] = scene.FINGER_OPEN
        mpos = np.zeros((k, self.model.nmocap, 3))
        mquat = np.zeros((k, self.model.nmocap, 4))
        mpos[:, self.tcp_mocap] = tcp_pos
        mquat[:, self.tcp_mocap] = mat_to_quat(tcp_rot)
        mpos[:, self.pad_mocap] = target
        mquat[:, self.pad_mocap] = [1.0, 0.0, 0.0, 0.0]
        ctrl[:, self._c_mpos] = mpos.reshape(k, -1)
        ctrl[:, self._c_mquat] = mquat.reshape(k, -1)
        self._ctrl[rows] = ctrl
        self._touch[rows] = 0.0
        self._trk.reset_rows(rows)
        self._trk.prev_tcp[rows] = tcp_pos

    # ------------------------------------------------------------------ step
    def _check_actions(self, actions) -> tuple[np.ndarray, int]:
        a = np.asarray(actions)
        if a.shape != (self.num_envs, ACT_DIM):
            raise ValueError(f"actions must have shape ({self.num_envs}, {ACT_DIM}), got {a.shape}")
        if not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
            raise TypeError(f"actions must be a float array, got dtype {a.dtype}")
        a = a.astype(np.float64)
        bad = ~np.all(np.isfinite(a), axis=1)
        if bad.any():
            raise ValueError(f"actions contain NaN or inf for envs {np.flatnonzero(bad)[:8].tolist()}; "
                             "the simulation was not stepped")
        clipped = int(np.any(np.abs(a) > 1.0, axis=1).sum())
        return np.clip(a, -1.0, 1.0), clipped

    def step(self, actions, *, active=None):
        """One control step of every world. ``active`` (bool, (num_envs,), optional) steps only those
        worlds: the others are left exactly as they are (not simulated, no reward, never done) and
        their rows of the returned observation repeat their last one. An evaluation passes the worlds
        whose episode has not ended, so finished ones cost nothing; each stepped world comes out as
        it would from a full step, its physics and state being its own."""
        if self._state is None:
            raise RuntimeError("call reset() before step()")
        a, clipped = self._check_actions(actions)
        n = self.num_envs
        rows = self._active_rows(active)    # None: every world
        if rows is not None and len(rows) == 0:     # nothing to step
            none = np.zeros(n, bool)
            return (self._obs_from_state(self._state), np.zeros(n, np.float32), none, none.copy(),
                    {"done": none.copy(), "diverged": none.copy(), "clipped_actions": clipped,
                     "reward_terms": {key: np.zeros(n) for key in self.reward_manager.last_values}})
        sel = slice(None) if rows is None else rows
        k = n if rows is None else len(rows)
        st = self._state if rows is None else {key: v[rows] for key, v in self._state.items()}
        a_sel = a if rows is None else a[rows]
        # task-space deltas -> mocap target of the TCP (relative to where the TCP is now)
        delta, turn = MAX_TRANSLATION * a_sel[:, :3], MAX_ROTATION * a_sel[:, 3:6]
        if self.task.max_tcp_speed is not None:
            # the controller's speed limit: shorten the step so that no point of the hand within
            # HAND_RADIUS of the TCP moves faster than the limit (|v| <= |v_tcp| + r |omega|)
            reach = np.linalg.norm(delta, axis=1, keepdims=True) + HAND_RADIUS * np.linalg.norm(turn, axis=1, keepdims=True)
            scale = np.minimum(1.0, self.task.max_tcp_speed * CONTROL_DT / np.maximum(reach, 1e-12))
            delta, turn = delta * scale, turn * scale
        target_pos = np.clip(st["eef_pos"] + delta, self.workspace_lo, WORKSPACE_HI)
        target_quat = level_hand(quat_mul(axis_angle_to_quat(turn), st["eef_quat"]), target_pos[:, 2], self.palm_above_tcp)
        mpos = self._mocap_pos(sel).copy()
        mquat = self._ctrl[sel, self._c_mquat].reshape(k, -1, 4).copy()
        mpos[:, self.tcp_mocap] = target_pos
        mquat[:, self.tcp_mocap] = target_quat
        self._ctrl[sel, self._c_mpos] = mpos.reshape(k, -1)
        self._ctrl[sel, self._c_mquat] = mquat.reshape(k, -1)
        self._ctrl[sel, self._c_ctrl] = np.where(a_sel[:, GRIPPER_ACTION_DIM:GRIPPER_ACTION_DIM + 1] > 0.0, 0.0,
                                                 scene.FINGER_OPEN)
        self._trk.prev_action[sel] = self._trk.action[sel]
        self._trk.action[sel] = a_sel
        self._trk.prev_tcp[sel] = st["eef_pos"]

        # skip_checks avoids per-call validation; it wants one model per world and untiled controls
        phys = self._phys if rows is None else self._phys[rows]
        ctrl_seq, state_out, sens_out = self._ctrl_seq[:k], self._state_out[:k], self._sens_out[:k]
        ctrl_seq[:] = self._ctrl[sel, None, :]
        t_before = phys[:, self.time_off].copy()
        self._rollout.rollout(self._models[:k], self._datas, phys, ctrl_seq,
                              control_spec=self.ctrl_spec, nstep=scene.SUBSTEPS, skip_checks=True,
                              state=state_out, sensordata=sens_out)
        self._phys[sel] = state_out[:, -1]
        self._touch[sel] = sens_out[:, -1]
        self._trk.step[sel] += 1

        all_rows = np.arange(n)
        diverged = np.zeros(n, bool)
        diverged[sel] = self._diverged(t_before, sel)
        if diverged.any():  # never let a blown-up world reach the policy: reset it and flag it
            self._reset_rows(np.flatnonzero(diverged))
        if rows is None:
            st = self._observe(all_rows)
            metrics = self.task.success_fn(st)
            st.update(metrics)
            reward = self.reward_manager.compute(st)
        else:   # the stepped worlds' state, metrics and reward, written into the last full state
            sub = self._observe(rows)
            sub_metrics = self.task.success_fn(sub)
            sub.update(sub_metrics)
            reward = np.zeros(n)
            reward[rows] = self.reward_manager.compute(sub, rows)
            st = {key: v.copy() for key, v in self._state.items()}
            for key, v in sub.items():
                if key not in st:   # a metric, the first step after a reset
                    st[key] = np.zeros((n,) + v.shape[1:], v.dtype)
                st[key][rows] = v
            metrics = {key: st[key] for key in sub_metrics}
        dropped = st["cube_pos"][:, 2] < TABLE_Z - 0.05
        terminated = metrics[self.task.terminate_on] | dropped | diverged
        truncated = (self._trk.step >= self.horizon) & ~terminated
        if self.stop_settled_misses:
            truncated |= self._settled_misses(st, metrics, rows) & ~terminated
        if rows is not None:    # a world left alone does not end
            left = np.ones(n, bool)
            left[rows] = False
            terminated[left] = truncated[left] = False
        done = terminated | truncated
        info: dict = {"done": done, "diverged": diverged, "clipped_actions": clipped,
                      "reward_terms": self.reward_manager.last_values}
        obs = self._obs_from_state(st)
        if done.any():
            rows = np.flatnonzero(done)
            info["final_obs"] = obs[rows].copy()
            info["final_rows"] = rows
            info["episode"] = self._episode_stats(rows, st, metrics, dropped, truncated)
            if self.autoreset:
                self._reset_rows(rows)
                sub = self._observe(rows)
                for k, v in sub.items():
                    st[k][rows] = v
                for k in metrics:
                    st[k][rows] = False
                obs[rows] = self._obs_from_state(sub)
        self._state = st
        return obs, reward.astype(np.float32), terminated, truncated, info

    def _active_rows(self, active) -> np.ndarray | None:
        """``step``'s ``active`` mask as the indices of the worlds to step; None for all of them."""
        if active is None:
            return None
        m = np.asarray(active)
        if m.shape != (self.num_envs,) or m.dtype != bool:
            raise ValueError(f"active must be a bool array of shape ({self.num_envs},), got "
                             f"{m.dtype} {m.shape}")
        return None if m.all() else np.flatnonzero(m)

    def _diverged(self, t_before: np.ndarray, rows=slice(None)) -> np.ndarray:
        """Worlds (of ``rows``) that blew up. MuJoCo resets a world whose state turned NaN/huge (with a
        warning) to its initial state, so besides checking values we check that simulated time advanced."""
        phys = self._phys[rows]
        q = phys[:, self.qpos_off:self.qpos_off + self.model.nq + self.model.nv]
        expected = t_before + scene.SUBSTEPS * scene.PHYSICS_DT
        time_broken = np.abs(phys[:, self.time_off] - expected) > 0.5 * scene.PHYSICS_DT
        return ~np.all(np.isfinite(q), axis=1) | np.any(np.abs(q) > 1e3, axis=1) | time_broken

    def _episode_stats(self, rows, st, metrics, dropped, truncated) -> dict:
        tilted = self._trk.max_tilt[rows] > MAX_TILT
        ep = {k: metrics[k][rows].copy() for k in self.task.metrics}
        ep["length"] = self._trk.step[rows].copy()
        ep["max_tilt"] = self._trk.max_tilt[rows].copy()
        failure = {
            "dropped": dropped[rows],
            "tossed": self._trk.tossed[rows].copy(),
            "tilted": tilted,
            "never_grasped": ~self._trk.ever_grasped[rows],
            "timeout": truncated[rows],
        }
        if self.task.intent is not None:
            from prism.intent.task import intent_failure_modes
            failure = intent_failure_modes(self.task.intent, {k: v[rows] for k, v in st.items()}, failure)
        elif self.task.goal == "cupboard":
            # PickToss: tossing is the task and any orientation counts, so neither is a failure
            del failure["tossed"], failure["tilted"]
        elif self.task.goal == "target":
            failure["off_target"] = off_target({k: st[k][rows] for k in ("cube_height", "finger_contacts",
                                                                          "cube_to_target")})
        ep["failure_modes"] = failure
        ep["reward_terms"] = self.reward_manager.pop_episode_sums(rows)
        return ep

    # ------------------------------------------------------------------ state
    def _observe(self, rows: np.ndarray) -> dict[str, np.ndarray]:
        """The named batched state (prism.tasks.state_api) for the given envs."""
        ix, trk = self.idx, self._trk
        phys = self._phys[rows]
        qpos = phys[:, self.qpos_off:self.qpos_off + self.model.nq]
        qvel = phys[:, self.qvel_off:self.qvel_off + self.model.nv]
        arm_q = qpos[:, ix.arm_qpos]
        tcp_pos, tcp_rot = self.kin.tcp_pose(arm_q)
        tcp_quat = _rot_to_quat_fast(tcp_rot)
        cube = qpos[:, ix.cube_qpos]
        cube_pos, cube_quat = cube[:, :3], cube[:, 3:7] / np.linalg.norm(cube[:, 3:7], axis=1, keepdims=True)
        cube_quat = cube_quat * np.where(cube_quat[:, :1] < 0, -1.0, 1.0)
        cube_rot = quat_to_mat(cube_quat)
        cvel = qvel[:, ix.cube_qvel]
        cube_angvel = np.einsum("nij,nj->ni", cube_rot, cvel[:, 3:6])  # free-joint angvel is body-local
        cube_up = cube_rot[:, :, 2]
        tilt = np.arccos(np.clip(cube_up[:, 2], -1.0, 1.0))
        trk.max_tilt[rows] = np.maximum(trk.max_tilt[rows], tilt)
        # finger contact: touch sensor on the pad AND the cube between the fingers (pads also touch the table)
        cube_in_hand = np.einsum("nji,nj->ni", tcp_rot, cube_pos - tcp_pos)
        between = (np.abs(cube_in_hand[:, 0]) < 0.035) & (np.abs(cube_in_hand[:, 1]) < 0.05) & \
                  (np.abs(cube_in_hand[:, 2]) < 0.04)
        touches = (self._touch[rows] > TOUCH_THRESHOLD) & between[:, None]
        finger_contacts = touches.sum(1).astype(np.float64)
        gripper_cmd = np.where(self._ctrl[rows, 0] < 0.5 * scene.FINGER_OPEN, 1.0, -1.0)
        grasped = ((finger_contacts > 1.5) & (gripper_cmd > 0)).astype(np.float64)
        mpos = self._mocap_pos(rows)
        target = mpos[:, self.pad_mocap].copy()
        cupboard = np.broadcast_to(scene.CUPBOARD_POS, target.shape).copy()
        goal = target if self.task.goal == "target" else np.broadcast_to(CUPBOARD_GOAL, target.shape).copy()
        cube_height = cube_pos[:, 2] - TABLE_Z
        cube_linvel = cvel[:, :3]
        tossed_now = (grasped < 0.5) & (np.linalg.norm(cube_linvel, axis=1) > TOSS_SPEED) & \
                     (cube_height > TOSS_HEIGHT) & (finger_contacts < 0.5)
        trk.tossed[rows] |= tossed_now
        step = trk.step[rows]
        eef_linvel = np.where(step[:, None] > 0, (tcp_pos - trk.prev_tcp[rows]) / CONTROL_DT, 0.0)
        eef_speed = np.linalg.norm(eef_linvel, axis=1)
        gripper_down_angle = np.arccos(np.clip(-tcp_rot[:, 2, 2], -1.0, 1.0))  # approach axis vs straight down
        held = grasped > 0.5
        released_now = trk.was_grasped[rows] & ~held
        cupboard_dist = np.minimum(np.linalg.norm(tcp_pos - scene.CUPBOARD_POS, axis=1),
                                   np.linalg.norm(cube_pos - scene.CUPBOARD_POS, axis=1))
        side_y_hi = np.maximum(tcp_pos[:, 1], cube_pos[:, 1])
        side_y_lo = np.minimum(tcp_pos[:, 1], cube_pos[:, 1])
        trk.ever_grasped[rows] |= held
        trk.was_grasped[rows] = held
        trk.max_cube_height[rows] = np.maximum(trk.max_cube_height[rows], cube_height)
        trk.max_carry_height[rows] = np.maximum(trk.max_carry_height[rows], np.where(held, cube_height, 0.0))
        trk.max_eef_speed[rows] = np.maximum(trk.max_eef_speed[rows], eef_speed)
        trk.max_gripper_down_angle[rows] = np.maximum(trk.max_gripper_down_angle[rows], gripper_down_angle)
        trk.min_cupboard_dist[rows] = np.minimum(trk.min_cupboard_dist[rows], cupboard_dist)
        trk.max_side_y[rows] = np.maximum(trk.max_side_y[rows], side_y_hi)
        trk.min_side_y[rows] = np.minimum(trk.min_side_y[rows], side_y_lo)
        cube_speed = np.linalg.norm(cube_linvel, axis=1)
        trk.max_release_speed[rows] = np.where(released_now, np.maximum(trk.max_release_speed[rows], cube_speed),
                                               trk.max_release_speed[rows])
        trk.max_release_height[rows] = np.where(
            released_now, np.maximum(trk.max_release_height[rows], cube_height - CUBE_HALF), trk.max_release_height[rows])
        return {
            "eef_pos": tcp_pos, "eef_quat": tcp_quat, "eef_rot": tcp_rot, "eef_linvel": eef_linvel,
            "gripper_opening": qpos[:, ix.finger_qpos].sum(1), "gripper_cmd": gripper_cmd,
            "finger_qpos": qpos[:, ix.finger_qpos].copy(),
            "cube_pos": cube_pos.copy(), "cube_quat": cube_quat, "cube_linvel": cube_linvel.copy(),
            "cube_angvel": cube_angvel, "cube_up": cube_up.copy(), "cube_tilt": tilt,
            "max_tilt": trk.max_tilt[rows].copy(), "cube_height": cube_height,
            "finger_contacts": finger_contacts, "grasped": grasped,
            "goal_pos": goal, "target_pos": target, "cupboard_pos": cupboard,
            "cube_in_cupboard": cube_in_cupboard(cube_pos).astype(np.float64),
            "eef_to_cube": cube_pos - tcp_pos, "cube_to_target": target - cube_pos,
            "joint_pos": arm_q.copy(), "joint_vel": qvel[:, ix.arm_qvel].copy(),
            "action": trk.action[rows].copy(), "prev_action": trk.prev_action[rows].copy(),
            "step": step.astype(np.float64), "horizon": np.full(len(rows), float(self.horizon)),
            "eef_speed": eef_speed, "gripper_down_angle": gripper_down_angle,
            "ever_grasped": trk.ever_grasped[rows].astype(np.float64),
            "ever_tossed": trk.tossed[rows].astype(np.float64),
            **{k: getattr(trk, k)[rows].copy() for k in _AGGREGATES},
        }

    @staticmethod
    def _obs_from_state(st: dict) -> np.ndarray:
        parts = obs_parts(st)
        return np.concatenate([parts[k] for k in OBS_KEYS], axis=1).astype(np.float32)

    def named_obs(self) -> dict[str, np.ndarray]:
        """The current observation as robomimic-style named arrays (float32)."""
        return {k: v.astype(np.float32) for k, v in obs_parts(self._state).items()}

    @property
    def state(self) -> dict[str, np.ndarray]:
        """The current batched state dict (read-only view for reward code and experts)."""
        return self._state

    def get_env_state(self, i: int) -> np.ndarray:
        """Full state of env i: MuJoCo FULLPHYSICS, controls + mocap, and episode trackers."""
        return self.get_env_states([i])[0]

    def get_env_states(self, rows=None) -> np.ndarray:
        """:meth:`get_env_state` of the envs ``rows`` (every env when None), one row each, in one pass."""
        sel = np.arange(self.num_envs) if rows is None else np.asarray(rows, dtype=np.int64).reshape(-1)
        parts = [self._phys[sel], self._ctrl[sel]]
        for name in _Trackers.FIELDS:
            a = getattr(self._trk, name)
            parts.append(a[sel].reshape(len(sel), int(np.prod(a.shape[1:]))).astype(np.float64))
        return np.concatenate(parts, axis=1)

    def set_env_state(self, i: int, vec: np.ndarray) -> None:
        vec = np.asarray(vec, dtype=np.float64)
        if vec.shape != (self.nenv_state,):
            raise ValueError(f"env state must have shape ({self.nenv_state},), got {vec.shape}")
        self._phys[i] = vec[:self.nphys]
        self._ctrl[i] = vec[self.nphys:self.nphys + self.nctrl]
        off = self.nphys + self.nctrl
        for name, w in zip(_Trackers.FIELDS, _Trackers.WIDTHS):
            arr = getattr(self._trk, name)
            arr[i] = vec[off:off + w].reshape(arr[i].shape) if w > 1 else vec[off]
            off += w
        self._touch[i] = 0.0
        if self._state is None:
            self._state = self._observe(np.arange(self.num_envs))
        else:
            sub = self._observe(np.array([i]))
            for k, v in sub.items():
                self._state[k][i] = v[0]

    @property
    def rng_state(self) -> dict:
        """State of the generator that samples resets (numpy ``bit_generator.state``), for exact resume."""
        return self._rng.bit_generator.state

    def set_rng_state(self, state: dict) -> None:
        """Restore the reset generator from ``rng_state``."""
        self._rng.bit_generator.state = state

    # ------------------------------------------------------------------ rendering
    def render_frame(self, i: int = 0, camera: str | None = None, width: int = 480, height: int = 360) -> np.ndarray:
        from prism.sim.render import render_state
        return render_state(self, i, camera, width, height)

    def close(self, **kwargs):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def obs_parts(st: dict) -> dict[str, np.ndarray]:
    cube_quat = st["cube_quat"]
    return {
        "object": np.concatenate([st["eef_to_cube"], cube_quat], axis=1),
        # the cube's 4-fold symmetry made explicit: from a raw quaternion the policy would have to learn
        # a map with a jump at every diagonal, and a hand closing across a diagonal tips the cube
        "object_face_yaw": wrap_symmetric(quat_yaw(cube_quat) - quat_yaw(st["eef_quat"]), 4)[:, None],
        "target_rel": st["target_pos"] - st["eef_pos"],
        "cube_to_target": st["cube_to_target"],
        "cupboard_rel": CUPBOARD_GOAL - st["eef_pos"],
        "robot0_eef_pos": st["eef_pos"],
        "robot0_eef_quat": st["eef_quat"],
        "robot0_joint_pos": st["joint_pos"],
        "robot0_joint_vel": st["joint_vel"],
        "robot0_gripper_qpos": st["finger_qpos"],
        "prev_action": st["action"],
    }


def _rot_to_quat_fast(r: np.ndarray) -> np.ndarray:
    """Vectorized rotation -> quaternion (w >= 0), Shepperd's method with per-row branch selection."""
    n = r.shape[0]
    tr = r[:, 0, 0] + r[:, 1, 1] + r[:, 2, 2]
    cand = np.stack([tr, r[:, 0, 0], r[:, 1, 1], r[:, 2, 2]], axis=1)
    k = np.argmax(cand, axis=1)
    q = np.empty((n, 4))
    s0 = np.sqrt(np.maximum(1.0 + tr, 1e-12)) * 2
    s1 = np.sqrt(np.maximum(1.0 + r[:, 0, 0] - r[:, 1, 1] - r[:, 2, 2], 1e-12)) * 2
    s2 = np.sqrt(np.maximum(1.0 + r[:, 1, 1] - r[:, 0, 0] - r[:, 2, 2], 1e-12)) * 2
    s3 = np.sqrt(np.maximum(1.0 + r[:, 2, 2] - r[:, 0, 0] - r[:, 1, 1], 1e-12)) * 2
    opts = [
        np.stack([0.25 * s0, (r[:, 2, 1] - r[:, 1, 2]) / s0, (r[:, 0, 2] - r[:, 2, 0]) / s0, (r[:, 1, 0] - r[:, 0, 1]) / s0], 1),
        np.stack([(r[:, 2, 1] - r[:, 1, 2]) / s1, 0.25 * s1, (r[:, 0, 1] + r[:, 1, 0]) / s1, (r[:, 0, 2] + r[:, 2, 0]) / s1], 1),
        np.stack([(r[:, 0, 2] - r[:, 2, 0]) / s2, (r[:, 0, 1] + r[:, 1, 0]) / s2, 0.25 * s2, (r[:, 1, 2] + r[:, 2, 1]) / s2], 1),
        np.stack([(r[:, 1, 0] - r[:, 0, 1]) / s3, (r[:, 0, 2] + r[:, 2, 0]) / s3, (r[:, 1, 2] + r[:, 2, 1]) / s3, 0.25 * s3], 1),
    ]
    for j in range(4):
        m = k == j
        q[m] = opts[j][m]
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return q * np.where(q[:, :1] < 0, -1.0, 1.0)


def make_vec_env(task: str = "PickToss", num_envs: int = 16, seed: int = 0, threads: int | None = None,
                 reward_terms: dict[str, float] | None = None) -> BatchedEnv:
    return BatchedEnv(task, num_envs, seed, threads, reward_terms)


__all__ = ["BatchedEnv", "make_vec_env", "OBS_KEYS", "OBS_DIMS", "OBS_DIM", "ACT_DIM", "RewTerm", "goal_obs_dims", "GRIPPER_ACTION_DIM"]
