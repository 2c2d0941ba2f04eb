"""The batched state that reward terms (built-in and generated) read.

Every reward term is a pure function of a ``dict[str, np.ndarray]`` whose entries have a leading
``num_envs`` axis. This module is the single source of truth for those names: the environment fills
them, the sandbox checks generated code against them, and :func:`state_api_markdown` renders the
document that both users and the LLM reward author read.

Frames: the world frame has its origin at the robot base, x pointing away from the robot across the
table, y to the robot's left, z up. The table top is at z = TABLE_Z. Units are SI (m, rad, m/s, rad/s).
"""
from __future__ import annotations

from dataclasses import dataclass

TABLE_Z = 0.0          # height of the table top (m)
CUBE_HALF = 0.025      # half edge length of the cube (m); the cube is 5 cm
CONTROL_HZ = 20.0      # control steps per second
MAX_TRANSLATION = 0.05  # m the controller moves the TCP target per control step at |action| = 1, per axis


@dataclass(frozen=True)
class StateField:
    name: str
    shape: str      # shape after the leading num_envs axis, e.g. "(3,)" or "()"
    units: str
    doc: str


STATE_FIELDS: tuple[StateField, ...] = (
    StateField("eef_pos", "(3,)", "m", "end-effector (grasp point between the fingertips) position, world frame"),
    StateField("eef_quat", "(4,)", "-", "end-effector orientation quaternion (w, x, y, z), world frame"),
    StateField("eef_linvel", "(3,)", "m/s", "end-effector linear velocity, world frame (finite difference over one control step)"),
    StateField("gripper_opening", "()", "m", "distance between the two fingers: 0 closed, 0.08 fully open"),
    StateField("gripper_cmd", "()", "-", "commanded gripper state in [-1, 1]: > 0 means close, <= 0 means open"),
    StateField("cube_pos", "(3,)", "m", "cube centre position, world frame"),
    StateField("cube_quat", "(4,)", "-", "cube orientation quaternion (w, x, y, z), world frame"),
    StateField("cube_linvel", "(3,)", "m/s", "cube linear velocity, world frame"),
    StateField("cube_angvel", "(3,)", "rad/s", "cube angular velocity, world frame"),
    StateField("cube_up", "(3,)", "-", "unit vector: the cube's initial up axis expressed in the world frame now"),
    StateField("cube_tilt", "()", "rad", "angle between cube_up and world +z (0 = upright)"),
    StateField("max_tilt", "()", "rad", "largest cube_tilt seen so far in this episode"),
    StateField("cube_height", "()", "m", "height of the cube centre above the table top (CUBE_HALF when resting on it)"),
    StateField("finger_contacts", "()", "-", "number of fingers (0, 1 or 2) touching the cube"),
    StateField("grasped", "()", "-", "1.0 when both fingers touch the cube and the gripper is commanded closed, else 0.0"),
    StateField("goal_pos", "(3,)", "m", "the task's goal point, world frame: the target pad centre on the table top "
                                          "(PickPlaceUpright) or the centre of the cupboard's interior floor (PickToss)"),
    StateField("target_pos", "(3,)", "m", "target pad centre on the table top, world frame"),
    StateField("cupboard_pos", "(3,)", "m", "centre of the cupboard's interior floor, world frame"),
    StateField("cube_in_cupboard", "()", "-", "1.0 when the cube centre is inside the cupboard's interior volume"),
    StateField("eef_to_cube", "(3,)", "m", "cube_pos - eef_pos"),
    StateField("cube_to_target", "(3,)", "m", "target_pos - cube_pos"),
    StateField("joint_pos", "(7,)", "rad", "arm joint positions"),
    StateField("joint_vel", "(7,)", "rad/s", "arm joint velocities"),
    StateField("action", "(7,)", "-", "the action just applied, in [-1, 1]: (dx, dy, dz, drx, dry, drz, gripper)"),
    StateField("prev_action", "(7,)", "-", "the action applied one step before"),
    StateField("step", "()", "steps", "control steps since the episode started (0 right after reset)"),
    StateField("horizon", "()", "steps", "episode length limit of the task"),
    StateField("eef_speed", "()", "m/s", "norm of eef_linvel"),
    StateField("gripper_down_angle", "()", "rad", "angle between the gripper's approach axis and straight down (0 = pointing down)"),
    # episode aggregates: what has happened so far in this episode (reset at the episode's start)
    StateField("ever_grasped", "()", "-", "1.0 once the cube has been grasped in this episode"),
    StateField("ever_tossed", "()", "-", "1.0 once the cube has flown free (not grasped, faster than 0.4 m/s, above the table) in this episode"),
    StateField("max_cube_height", "()", "m", "largest cube_height so far in this episode"),
    StateField("max_carry_height", "()", "m", "largest cube_height while grasped so far in this episode (0 if never grasped)"),
    StateField("max_eef_speed", "()", "m/s", "largest eef_speed so far in this episode"),
    StateField("max_gripper_down_angle", "()", "rad", "largest gripper_down_angle so far in this episode"),
    StateField("min_cupboard_dist", "()", "m", "smallest distance of the end effector or the cube to cupboard_pos so far in this episode"),
    StateField("max_side_y", "()", "m", "largest y of the end effector or the cube so far in this episode"),
    StateField("min_side_y", "()", "m", "smallest y of the end effector or the cube so far in this episode"),
    StateField("max_release_speed", "()", "m/s", "largest cube speed at a moment the grasp ended, so far in this episode (0 if never let go)"),
    StateField("max_release_height", "()", "m", "largest height of the cube's bottom above the table at a moment the grasp ended, so far (0 if never let go)"),
)

STATE_NAMES = frozenset(f.name for f in STATE_FIELDS)

REWARD_SIGNATURE = '''def compute_reward(state):
    """state: dict of numpy arrays, each with leading axis num_envs (see the state API).
    Returns (reward, components): reward is a float array of shape (num_envs,);
    components is a dict name -> float array of shape (num_envs,) whose sum is the reward."""'''


def state_api_markdown() -> str:
    """The state API as a Markdown document (what users and the LLM reward author read)."""
    lines = [
        "# PRISM state API",
        "",
        "Reward code receives `state`, a dict of numpy arrays with a leading `num_envs` axis.",
        "World frame: origin at the robot base, x away from the robot across the table, y left, z up.",
        f"Table top at z = {TABLE_Z} m; the cube is {2 * CUBE_HALF * 100:.0f} cm on a side; "
        f"control runs at {CONTROL_HZ:.0f} Hz.",
        "`np` (numpy) and `math` are available (`import numpy as np`, `import math` and `from typing import ...` "
        "are accepted); nothing else may be imported.",
        "",
        "| name | shape | units | meaning |",
        "|---|---|---|---|",
    ]
    for f in STATE_FIELDS:
        inner = f.shape[1:-1].rstrip(",")
        shape = f"(num_envs, {inner})" if inner else "(num_envs,)"
        lines.append(f"| `{f.name}` | {shape} | {f.units} | {f.doc} |")
    lines += ["", "Reward function signature:", "", "```python", REWARD_SIGNATURE, "```", ""]
    return "\n".join(lines)
