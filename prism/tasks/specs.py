"""Task specifications: reset distribution, success predicate phi(s) >= delta, horizon, reward terms.

Success predicates are pure functions of the batched state, so they can be tested on constructed
states. They return a dict of boolean arrays: ``success`` plus the task's own metrics.
"""
from __future__ import annotations

from prism.errors import ConfigError

import math
from dataclasses import dataclass, field

import numpy as np

from prism.sim import scene
from prism.tasks.state_api import CUBE_HALF, TABLE_Z

REST_LINVEL = 0.05      # m/s: below this (and REST_ANGVEL) the cube counts as at rest
REST_ANGVEL = 0.5       # rad/s
ON_TABLE_TOL = 0.006    # m: |cube_height - CUBE_HALF| below this: resting on the table top
PLACE_TOLERANCE = 0.03  # m: cube centre within this of the target pad centre (xy)
MAX_TILT = math.radians(15.0)
TOSS_SPEED = 0.4        # m/s: cube faster than this while free and above the table counts as tossed
TOSS_HEIGHT = CUBE_HALF + 0.02  # m: "above the table" for a toss: the cube centre 2 cm over resting


def cube_in_cupboard(cube_pos: np.ndarray) -> np.ndarray:
    """Cube centre inside the cupboard's interior volume (cupboard frame test)."""
    rel = cube_pos - scene.CUPBOARD_POS
    c, s = math.cos(scene.CUPBOARD_YAW), math.sin(scene.CUPBOARD_YAW)
    lx = c * rel[..., 0] + s * rel[..., 1]
    ly = -s * rel[..., 0] + c * rel[..., 1]
    lz = rel[..., 2]
    return ((np.abs(lx) <= scene.CUPBOARD_HALF_DEPTH) & (np.abs(ly) <= scene.CUPBOARD_HALF_WIDTH)
            & (lz >= 0.0) & (lz <= scene.CUPBOARD_HEIGHT))


def at_rest(state: dict) -> np.ndarray:
    return ((np.linalg.norm(state["cube_linvel"], axis=-1) < REST_LINVEL)
            & (np.linalg.norm(state["cube_angvel"], axis=-1) < REST_ANGVEL))


def off_target(state: dict, tolerance: float = PLACE_TOLERANCE) -> np.ndarray:
    """Failure mode: the cube lies on the table, let go, farther than ``tolerance`` from the pad (xy)."""
    resting = (np.abs(state["cube_height"] - CUBE_HALF) < ON_TABLE_TOL) & (state["finger_contacts"] < 0.5)
    return resting & (np.linalg.norm(state["cube_to_target"][..., :2], axis=-1) > tolerance)


def pick_toss_success(state: dict) -> dict[str, np.ndarray]:
    inside = state["cube_in_cupboard"] > 0.5
    success = inside & at_rest(state)
    return {"success": success, "in_cupboard": inside}


def pick_place_upright_success(state: dict) -> dict[str, np.ndarray]:
    dist = np.linalg.norm(state["cube_to_target"][..., :2], axis=-1)
    on_table = np.abs(state["cube_height"] - CUBE_HALF) < ON_TABLE_TOL
    # let go = no finger touches the cube (robosuite's PickPlace checks "not grasped" the same way);
    # the gripper may be closed again beside it, which the cube at rest on the pad does not care about
    released = state["finger_contacts"] < 0.5
    placed = (dist <= PLACE_TOLERANCE) & on_table & released & at_rest(state)
    upright = state["max_tilt"] <= MAX_TILT
    return {"success": placed & upright, "place_success": placed, "upright_success": upright}


def reach_success(state: dict) -> dict[str, np.ndarray]:
    """Small test task: the TCP (open gripper) within 4 cm of the cube centre."""
    return {"success": np.linalg.norm(state["eef_to_cube"], axis=-1) < 0.04}


@dataclass(frozen=True)
class TaskSpec:
    name: str
    horizon: int
    goal: str                                   # "cupboard" | "target"
    success_fn: object
    # reset distribution
    cube_x: tuple[float, float] = (0.40, 0.60)
    cube_y: tuple[float, float] = (-0.22, -0.02)
    cube_yaw: tuple[float, float] = (-math.pi, math.pi)
    # the target pad: in front of the cupboard's opening, where the generic (toss) behaviour already
    # carries the cube, so "place it there instead of tossing it" changes the last primitives only.
    # It is drawn in every task (a distractor in PickToss), so personalization starts in-distribution.
    target_x: tuple[float, float] = (0.20, 0.30)
    target_y: tuple[float, float] = (0.20, 0.32)
    joint_noise: float = 0.02
    # episodes end when this metric first holds ("success" for the generic task; for the personalized
    # task the episode ends once the cube is placed, whether or not it stayed upright)
    terminate_on: str = "success"
    reward_terms: dict[str, float] = field(default_factory=lambda: {"task_success": 1.0})
    metrics: tuple[str, ...] = ("success",)
    description: str = ""
    # the prism.intent.Intent a personalized task was built from (None for the built-in tasks)
    intent: object = None
    # the controller's Cartesian speed limit on the TCP target (m/s; None: the action's full range).
    # A person's speed limit is a robot setting, as on a real arm's controller, not a habit to learn.
    max_tcp_speed: float | None = None


TASKS: dict[str, TaskSpec] = {
    "PickToss": TaskSpec(
        name="PickToss", horizon=100, goal="cupboard", success_fn=pick_toss_success,
        metrics=("success", "in_cupboard"),
        description="Pick the cube from a randomized pose and get it into the cupboard, any trajectory, "
                    "any final orientation. Success: cube at rest inside the cupboard's volume."),
    "PickPlaceUpright": TaskSpec(
        name="PickPlaceUpright", horizon=120, goal="target", success_fn=pick_place_upright_success,
        terminate_on="place_success", metrics=("success", "place_success", "upright_success"),
        description="Place the cube on the tabletop with its centre within 3 cm of the target pad, "
                    "at rest and touched by no finger, and keep its tilt <= 15 degrees at every step."),
    "Reach": TaskSpec(
        name="Reach", horizon=30, goal="target", success_fn=reach_success,
        reward_terms={"task_success": 1.0, "reach_tanh": 0.1},
        description="A small variant for tests: bring the open gripper to the cube."),
}


def get_task(name: str) -> TaskSpec:
    if isinstance(name, TaskSpec):
        return name
    if name not in TASKS:
        raise ConfigError(f"unknown task '{name}'; known tasks: {', '.join(TASKS)}")
    return TASKS[name]


__all__ = ["TaskSpec", "TASKS", "get_task", "pick_toss_success", "pick_place_upright_success",
           "cube_in_cupboard", "CUBE_HALF", "TABLE_Z"]
