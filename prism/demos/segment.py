"""Rule-based segmentation of demonstrations into object-centric subtasks.

Like MimicGen's / Isaac Lab Mimic's *subtask term signals*, the boundaries come from simple per-step
signals computed from the state, not from whoever produced the demo:

======================  ==========================================================================
signal                  meaning (per step t, from the state s_t before action a_t)
======================  ==========================================================================
``eef_cube_dist``       distance TCP -> cube centre (m)
``grasped``             1.0 while both fingers touch the cube and the gripper is commanded closed
``gripper_cmd``         +1 when action a_t closes the gripper (a_t[6] > 0), -1 when it opens it
``gripper_close``       1.0 at steps where the command switches open -> close
``gripper_open``        1.0 at steps where the command switches close -> open
``cube_height``         cube centre above the table top (m); CUBE_HALF when resting
``cube_speed``          |cube linear velocity| (m/s)
``goal_dist``           xy distance of the cube to the goal (m): the centre of the cupboard's opening
                        (PickToss) or the target pad centre (PickPlaceUpright)
``<segment>_done``      binary term signal: 1.0 from the step at which that segment has ended
======================  ==========================================================================

Segments (per task, always in this order, contiguous, covering ``[0, T)``; a segment whose event never
happened is empty, ``start == end``, and only trailing segments can be empty that way):

* ``reach``     [0, t_close): approach the cube (earlier failed grasp attempts belong here).
* ``grasp``     [t_close, t_lift): the gripper-close command that led to the last stable grasp, until
  the grasped cube is LIFT_HEIGHT above its resting height.
* ``transport`` [t_lift, t_final): carry the cube towards the goal.
* ``toss`` (PickToss) / ``place`` (PickPlaceUpright) [t_final, t_release): the final approach -- the
  grasped cube within TOSS_ZONE (xy) of the cupboard's opening, or within PLACE_ZONE (xy) of the pad.
* ``release``   [t_release, T): from the gripper-open command after the lift to the end.

Reference objects (used by augmentation): ``reach`` and ``grasp`` are relative to the cube, the rest
relative to the goal (the cupboard, fixed in this scene, or the target pad).
"""
from __future__ import annotations

import math

import numpy as np

from prism.errors import ConfigError
from prism.sim import scene
from prism.tasks.state_api import CUBE_HALF, TABLE_Z

SEGMENT_NAMES: dict[str, tuple[str, ...]] = {
    "PickToss": ("reach", "grasp", "transport", "toss", "release"),
    "PickPlaceUpright": ("reach", "grasp", "transport", "place", "release"),
}
SEGMENT_REFERENCE = {"reach": "cube", "grasp": "cube", "transport": "goal", "toss": "goal",
                     "place": "goal", "release": "goal"}

STABLE_GRASP_STEPS = 3      # a grasp counts once `grasped` holds this many consecutive steps
LIFT_HEIGHT = 0.01          # m above the resting height: the cube has been lifted
TOSS_ZONE = 0.22            # m (xy) from the cupboard opening's centre: the toss/swing begins
PLACE_ZONE = 0.02           # m (xy) from the target pad centre: the placing descent begins

CUPBOARD_AXIS = np.array([math.cos(scene.CUPBOARD_YAW), math.sin(scene.CUPBOARD_YAW), 0.0])
CUPBOARD_OPENING = scene.CUPBOARD_POS - (scene.CUPBOARD_HALF_DEPTH + 2 * scene.WALL) * CUPBOARD_AXIS

CONTINUOUS_SIGNALS = ("eef_cube_dist", "grasped", "gripper_cmd", "gripper_close", "gripper_open",
                      "cube_height", "cube_speed", "goal_dist")


def segment_names(task: str) -> tuple[str, ...]:
    name = getattr(task, "name", task)
    if name not in SEGMENT_NAMES:
        raise ConfigError(f"no segmentation rules for task {name!r}; known: {', '.join(SEGMENT_NAMES)}")
    return SEGMENT_NAMES[name]


def goal_distance(task: str, cube_pos: np.ndarray, goal_pos: np.ndarray) -> np.ndarray:
    """The ``goal_dist`` signal (see the module docstring)."""
    task = getattr(task, "name", task)
    cube_pos = np.asarray(cube_pos, np.float64)
    if task == "PickToss":
        return np.linalg.norm(cube_pos[:, :2] - CUPBOARD_OPENING[None, :2], axis=-1)
    return np.linalg.norm(np.asarray(goal_pos, np.float64)[:, :2] - cube_pos[:, :2], axis=-1)


def compute_signals(task: str, eef_pos, cube_pos, cube_linvel, grasped, actions, goal_pos) -> dict[str, np.ndarray]:
    """Continuous per-step signals from per-step arrays (T, ...) of the state and the actions."""
    eef_pos, cube_pos = np.asarray(eef_pos, np.float64), np.asarray(cube_pos, np.float64)
    actions = np.asarray(actions, np.float64)
    cmd = np.where(actions[:, 6] > 0.0, 1.0, -1.0)
    prev = np.concatenate([[-1.0], cmd[:-1]])          # the gripper starts open
    return {
        "eef_cube_dist": np.linalg.norm(cube_pos - eef_pos, axis=-1),
        "grasped": (np.asarray(grasped, np.float64) > 0.5).astype(np.float64),
        "gripper_cmd": cmd,
        "gripper_close": ((cmd > 0) & (prev <= 0)).astype(np.float64),
        "gripper_open": ((cmd <= 0) & (prev > 0)).astype(np.float64),
        "cube_height": cube_pos[:, 2] - TABLE_Z,
        "cube_speed": np.linalg.norm(np.asarray(cube_linvel, np.float64), axis=-1),
        "goal_dist": goal_distance(task, cube_pos, goal_pos),
    }


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) of each run of True."""
    m = np.concatenate([[False], mask.astype(bool), [False]])
    d = np.diff(m.astype(np.int8))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist()))


def segment_boundaries(task: str, signals: dict[str, np.ndarray]) -> tuple[tuple[str, ...], np.ndarray]:
    """Apply the rules of the module docstring. Returns (names, bounds (k, 2) int64 [start, end))."""
    names = segment_names(task)
    grasped = np.asarray(signals["grasped"]) > 0.5
    cmd = np.asarray(signals["gripper_cmd"])
    height = np.asarray(signals["cube_height"])
    goal = np.asarray(signals["goal_dist"])
    T = len(cmd)
    for k in ("grasped", "cube_height", "goal_dist"):
        if len(signals[k]) != T:
            raise ValueError(f"signal {k!r} has {len(signals[k])} steps, gripper_cmd has {T}")
    closes = np.flatnonzero((cmd > 0) & (np.concatenate([[-1.0], cmd[:-1]]) <= 0))
    opens = np.flatnonzero((cmd <= 0) & (np.concatenate([[-1.0], cmd[:-1]]) > 0))

    stable = [(s, e) for s, e in _runs(grasped) if e - s >= STABLE_GRASP_STEPS or e == T]
    t_close = t_lift = t_final = t_rel = T
    if stable:
        g0, g1 = stable[-1]                      # the last stable grasp decides the outcome
        before = closes[closes <= g0]
        t_close = int(before[-1]) if len(before) else g0
        lifted = np.flatnonzero(grasped[g0:g1] & (height[g0:g1] > CUBE_HALF + LIFT_HEIGHT))
        t_lift = g0 + int(lifted[0]) if len(lifted) else g1
        rel = opens[opens >= t_lift]
        t_rel = int(rel[0]) if len(rel) else T
        zone = TOSS_ZONE if getattr(task, "name", task) == "PickToss" else PLACE_ZONE
        near = np.flatnonzero(grasped[t_lift:t_rel] & (goal[t_lift:t_rel] < zone))
        t_final = t_lift + int(near[0]) if len(near) else t_rel
    cuts = np.maximum.accumulate(np.array([0, t_close, t_lift, t_final, t_rel, T], np.int64))
    cuts = np.minimum(cuts, T)
    bounds = np.stack([cuts[:-1], cuts[1:]], axis=1)
    return names, bounds


def term_signals(names, bounds: np.ndarray, T: int) -> dict[str, np.ndarray]:
    """MimicGen-style binary subtask term signals: ``<name>_done`` is 1 from the end of that segment."""
    t = np.arange(T)
    return {f"{n}_done": (t >= int(b[1])).astype(np.float64) for n, b in zip(names[:-1], bounds[:-1])}


def segment_demo(task: str, eef_pos, cube_pos, cube_linvel, grasped, actions, goal_pos):
    """Signals (continuous + term) and segments of one demo. Returns (signals, names, bounds)."""
    sig = compute_signals(task, eef_pos, cube_pos, cube_linvel, grasped, actions, goal_pos)
    names, bounds = segment_boundaries(task, sig)
    sig.update(term_signals(names, bounds, len(sig["gripper_cmd"])))
    return sig, names, bounds


def check_segments(names, bounds, T: int) -> str | None:
    """None if the segments are contiguous, in order and cover [0, T); else what is wrong."""
    b = np.asarray(bounds)
    if b.ndim != 2 or b.shape[1] != 2:
        return f"bounds must have shape (k, 2), got {b.shape}"
    if len(names) != len(b):
        return f"{len(names)} names but {len(b)} bounds"
    if len(b) == 0:
        return "no segments"
    if b[0, 0] != 0:
        return f"first segment starts at {b[0, 0]}, not 0"
    if b[-1, 1] != T:
        return f"last segment ends at {b[-1, 1]}, the demo has {T} steps"
    if np.any(b[:, 1] < b[:, 0]):
        return "a segment ends before it starts"
    if np.any(b[1:, 0] != b[:-1, 1]):
        return "segments are not contiguous"
    return None


__all__ = ["SEGMENT_NAMES", "SEGMENT_REFERENCE", "compute_signals", "segment_boundaries", "segment_demo",
           "term_signals", "check_segments", "segment_names", "goal_distance"]
