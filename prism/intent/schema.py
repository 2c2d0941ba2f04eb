"""What a person wants, as data: a goal and constraints with thresholds (pydantic v2 models).

An :class:`Intent` is the contract between the person and the personalization loop. The success
predicate, the fitness, the final evaluation, the report and the simulated person of a benchmark
all read it; reward code is only a means to it and never changes how success is measured.

Every goal and constraint is a pure predicate over the batched state of
:mod:`prism.tasks.state_api` (the episode aggregates there, such as ``max_tilt`` or
``max_eef_speed``, make "at every step" checks a function of the current state), so each can be
tested on constructed states. ``success = goal and every constraint held``.

The JSON Schema of :class:`Intent` (``Intent.model_json_schema()``) is what an LLM fills in.
"""
from __future__ import annotations

import math
from typing import Annotated, ClassVar, Literal, Union

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from prism.tasks.state_api import CONTROL_HZ, CUBE_HALF

from prism.tasks.specs import ON_TABLE_TOL, at_rest  # noqa: E402  (the facts the built-in tasks use)

TABLE_CENTRE_XY = (0.45, 0.0)   # the table's centre (world frame); halves are split through it
TABLE_REGIONS = ("left", "right", "front", "back")
KEEP_OUT_REGIONS = ("cupboard", "left", "right")


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


def _resting_released(state: dict) -> np.ndarray:
    """The cube lies at rest on the table top and no finger touches it."""
    on_table = np.abs(state["cube_height"] - CUBE_HALF) < ON_TABLE_TOL
    return on_table & (state["finger_contacts"] < 0.5) & at_rest(state)


def in_table_region(xy: np.ndarray, region: str) -> np.ndarray:
    """Points (..., 2) in a half of the table: left (+y), right (-y), front (near the robot, -x), back."""
    cx, cy = TABLE_CENTRE_XY
    return {"left": xy[..., 1] > cy, "right": xy[..., 1] < cy,
            "front": xy[..., 0] < cx, "back": xy[..., 0] > cx}[region]


# ------------------------------------------------------------------------------------------ goals
class PlaceOnPad(_Model):
    """The cube placed at rest on the target pad: centre within ``tolerance_m`` of the pad centre
    (horizontally), on the table top, touched by no finger."""
    kind: Literal["place_on_pad"] = "place_on_pad"
    tolerance_m: float = Field(0.03, gt=0.0, le=0.2, description="horizontal distance to the pad centre (m)")

    @property
    def metric(self) -> str:
        return "place_success"

    def holds(self, state: dict) -> np.ndarray:
        dist = np.linalg.norm(state["cube_to_target"][..., :2], axis=-1)
        return (dist <= self.tolerance_m) & _resting_released(state)

    def describe(self) -> str:
        return f"the cube placed at rest on the target pad, within {self.tolerance_m * 100:.3g} cm of its centre"


class TossIntoCupboard(_Model):
    """The cube at rest inside the cupboard's interior, any trajectory (PickToss's success)."""
    kind: Literal["toss_into_cupboard"] = "toss_into_cupboard"

    @property
    def metric(self) -> str:
        return "toss_success"

    def holds(self, state: dict) -> np.ndarray:
        return (state["cube_in_cupboard"] > 0.5) & at_rest(state)

    def describe(self) -> str:
        return "the cube at rest inside the cupboard"


class PlaceInRegion(_Model):
    """The cube picked up and placed at rest, released, on the table in a half of it (not in the
    cupboard). Left is +y (the robot's left), front is the half nearer the robot."""
    kind: Literal["place_in_region"] = "place_in_region"
    region: Literal["left", "right", "front", "back"]

    @property
    def metric(self) -> str:
        return "region_success"

    def holds(self, state: dict) -> np.ndarray:
        inside = in_table_region(state["cube_pos"][..., :2], self.region)
        return (inside & _resting_released(state) & (state["ever_grasped"] > 0.5)
                & (state["cube_in_cupboard"] < 0.5))

    def describe(self) -> str:
        return f"the cube picked up and placed at rest on the {self.region} half of the table"


Goal = Annotated[Union[PlaceOnPad, TossIntoCupboard, PlaceInRegion], Field(discriminator="kind")]
GOAL_KINDS = ("place_on_pad", "toss_into_cupboard", "place_in_region")


# ------------------------------------------------------------------------------------ constraints
class _Constraint(_Model):
    # "every step": a bound on an episode aggregate of the state; "at the end": checked when the episode ends
    checked: ClassVar[str] = "every step"
    # the threshold a person tightens or relaxes, and which way is stricter (-1: smaller is stricter)
    threshold_field: ClassVar[str] = ""
    stricter: ClassVar[int] = -1

    @property
    def name(self) -> str:
        return self.kind  # type: ignore[attr-defined]

    @property
    def metric(self) -> str:
        return f"{self.name}_success"

    @property
    def threshold(self) -> float | None:
        return getattr(self, self.threshold_field) if self.threshold_field else None

    def blamed(self, state, goal_met):
        """The episodes whose failure is this constraint's (what a person watching would complain
        about, and the failure mode a reward revision reads): those where it did not hold."""
        return ~np.asarray(self.holds(state), dtype=bool)


class _AggregateBound(_Constraint):
    """A bound on one episode aggregate of the state: ``aggregate <= threshold`` (``stricter`` -1) or
    ``>= threshold`` (+1); thresholds in degrees are compared in radians."""
    aggregate: ClassVar[str] = ""

    def holds(self, state):
        t = self.threshold
        t = math.radians(t) if self.threshold_field.endswith("_deg") else t
        return state[self.aggregate] <= t if self.stricter < 0 else state[self.aggregate] >= t


class Upright(_AggregateBound):
    kind: Literal["upright"] = "upright"
    max_tilt_deg: float = Field(15.0, gt=0.0, le=90.0, description="largest tilt of the cube's up axis (deg)")

    threshold_field: ClassVar[str] = "max_tilt_deg"

    aggregate: ClassVar[str] = "max_tilt"

    def describe(self):
        return f"the cube's tilt never above {self.max_tilt_deg:g} degrees"


class MaxHeight(_AggregateBound):
    kind: Literal["max_height"] = "max_height"
    max_height_m: float = Field(0.15, gt=0.0, le=1.0, description="highest the cube centre may be above the table (m)")

    threshold_field: ClassVar[str] = "max_height_m"

    aggregate: ClassVar[str] = "max_cube_height"

    def describe(self):
        return f"the cube never higher than {self.max_height_m * 100:.3g} cm above the table"


class MinCarryHeight(_AggregateBound):
    kind: Literal["min_carry_height"] = "min_carry_height"
    checked: ClassVar[str] = "at the end"
    min_height_m: float = Field(0.10, gt=0.0, le=1.0, description="the grasped cube lifted at least this high (m)")

    threshold_field: ClassVar[str] = "min_height_m"

    stricter: ClassVar[int] = 1

    aggregate: ClassVar[str] = "max_carry_height"

    def describe(self):
        return f"the cube carried at least {self.min_height_m * 100:.3g} cm above the table"


class SpeedLimit(_AggregateBound):
    kind: Literal["speed_limit"] = "speed_limit"
    max_speed_mps: float = Field(0.25, gt=0.0, le=5.0, description="largest end-effector speed (m/s)")

    threshold_field: ClassVar[str] = "max_speed_mps"

    aggregate: ClassVar[str] = "max_eef_speed"

    def describe(self):
        return f"the gripper never faster than {self.max_speed_mps:g} m/s"


class GripperDown(_AggregateBound):
    kind: Literal["gripper_down"] = "gripper_down"
    max_angle_deg: float = Field(20.0, gt=0.0, le=180.0, description="largest angle of the gripper's approach axis from straight down (deg)")

    threshold_field: ClassVar[str] = "max_angle_deg"

    aggregate: ClassVar[str] = "max_gripper_down_angle"

    def describe(self):
        return f"the gripper pointing down, never more than {self.max_angle_deg:g} degrees off"


class KeepOut(_Constraint):
    """Neither the gripper nor the cube enters a region: within ``radius_m`` of the cupboard's
    interior floor centre, or beyond ``boundary_m`` to the left (+y) or right (-y)."""
    kind: Literal["keep_out"] = "keep_out"
    region: Literal["cupboard", "left", "right"] = "cupboard"
    radius_m: float = Field(0.15, gt=0.0, le=1.0, description="cupboard: the zone's radius (m)")
    boundary_m: float = Field(0.25, ge=0.0, le=0.7, description="left/right: the zone starts this far from y = 0 (m)")

    @property
    def name(self) -> str:
        return f"keep_out_{self.region}"

    @property
    def threshold_field(self):  # type: ignore[override]
        return "radius_m" if self.region == "cupboard" else "boundary_m"

    @property
    def stricter(self):  # type: ignore[override]
        return 1 if self.region == "cupboard" else -1

    def holds(self, state):
        if self.region == "cupboard":
            return state["min_cupboard_dist"] >= self.radius_m
        if self.region == "left":
            return state["max_side_y"] <= self.boundary_m
        return state["min_side_y"] >= -self.boundary_m

    def describe(self):
        if self.region == "cupboard":
            return f"the gripper and the cube never within {self.radius_m * 100:.3g} cm of the cupboard"
        return f"the gripper and the cube never more than {self.boundary_m * 100:.3g} cm to the {self.region}"


class Deadline(_Constraint):
    kind: Literal["deadline"] = "deadline"
    checked: ClassVar[str] = "at the end"
    deadline_s: float = Field(..., gt=0.0, le=600.0, description="the goal reached within this time (s)")

    threshold_field: ClassVar[str] = "deadline_s"

    def holds(self, state):
        return state["step"] <= self.deadline_s * CONTROL_HZ

    def blamed(self, state, goal_met):
        # a goal never reached is the goal's failure, not the clock's: only a goal reached late is
        return np.asarray(goal_met, dtype=bool) & ~np.asarray(self.holds(state), dtype=bool)

    def describe(self):
        return f"done within {self.deadline_s:g} s"


class GentleRelease(_Constraint):
    kind: Literal["gentle_release"] = "gentle_release"
    max_release_speed_mps: float = Field(0.1, gt=0.0, le=5.0, description="largest cube speed when let go (m/s)")
    max_drop_height_m: float = Field(0.02, ge=0.0, le=1.0, description="largest height of the cube's bottom above the table when let go (m)")

    threshold_field: ClassVar[str] = "max_release_speed_mps"

    def holds(self, state):
        return ((state["max_release_speed"] <= self.max_release_speed_mps)
                & (state["max_release_height"] <= self.max_drop_height_m))

    def describe(self):
        return (f"the cube let go gently: slower than {self.max_release_speed_mps:g} m/s and at most "
                f"{self.max_drop_height_m * 100:.3g} cm above the table")


class NoToss(_Constraint):
    kind: Literal["no_toss"] = "no_toss"

    def holds(self, state):
        return state["ever_tossed"] < 0.5

    def describe(self):
        return "the cube never tossed (never flying free)"


Constraint = Annotated[Union[Upright, MaxHeight, MinCarryHeight, SpeedLimit, GripperDown, KeepOut, Deadline,
                             GentleRelease, NoToss], Field(discriminator="kind")]
CONSTRAINT_TYPES = {c.model_fields["kind"].default: c for c in
                    (Upright, MaxHeight, MinCarryHeight, SpeedLimit, GripperDown, KeepOut, Deadline,
                     GentleRelease, NoToss)}
CONSTRAINT_KINDS = tuple(CONSTRAINT_TYPES)


class IntentEdit(_Model):
    """One change of the intent and the sentence that caused it."""
    sentence: str
    change: Literal["added", "tightened", "relaxed", "removed", "set"]
    item: str                       # the constraint's name (or "goal")
    before: float | str | None = None
    after: float | str | None = None
    iteration: int | None = None

    def describe(self) -> str:
        what = {"added": "added", "tightened": "tightened", "relaxed": "relaxed", "removed": "removed",
                "set": "set"}[self.change]
        if self.before is not None and self.after is not None:
            vals = f" ({self.before:g} -> {self.after:g})" if isinstance(self.after, float) else f" ({self.before} -> {self.after})"
        elif self.after is not None:
            vals = f" (= {self.after:g})" if isinstance(self.after, float) else f" (= {self.after})"
        else:
            vals = ""
        return f"{self.item} {what}{vals} by {self.sentence!r}"


class Intent(_Model):
    """What the person wants: a goal, constraints with thresholds, and what was asked but is not
    measured (``preferences``: shaped in the reward, no threshold) or not understood (``unmapped``)."""
    goal: Goal
    constraints: list[Constraint] = Field(default_factory=list)
    preferences: list[str] = Field(default_factory=list, description="asked for but not measured (e.g. 'smooth')")
    unmapped: list[str] = Field(default_factory=list, description="phrases that map to no goal or constraint")
    instruction: str = ""
    edits: list[IntentEdit] = Field(default_factory=list)

    # -- lookups ---------------------------------------------------------------------------
    def get(self, name: str):
        for c in self.constraints:
            if c.name == name:
                return c
        return None

    @property
    def metric_names(self) -> tuple[str, ...]:
        return (self.goal.metric,) + tuple(c.metric for c in self.constraints)

    # -- the success predicate ----------------------------------------------------------------
    def evaluate(self, state: dict) -> dict[str, np.ndarray]:
        """``success`` (goal and every constraint), the goal's metric and each constraint's."""
        goal = np.asarray(self.goal.holds(state), dtype=bool)
        out = {self.goal.metric: goal}
        success = goal.copy()
        for c in self.constraints:
            ok = np.asarray(c.holds(state), dtype=bool)
            out[c.metric] = ok
            success &= ok
        out["success"] = success
        return out

    def describe(self) -> str:
        """The success predicate in words."""
        lines = [f"goal: {self.goal.describe()}"]
        for c in self.constraints:
            lines.append(f"constraint ({c.checked}): {c.describe()}")
        if not self.constraints:
            lines.append("constraints: none")
        lines.append("success = the goal and every constraint held")
        for p in self.preferences:
            lines.append(f"shaped in the reward, not measured: {p}")
        for u in self.unmapped:
            lines.append(f"not understood (ignored): {u}")
        return "\n".join(lines)

    def fingerprint(self) -> str:
        """What changes success (goal + constraints), as canonical JSON."""
        import json
        return json.dumps({"goal": self.goal.model_dump(), "constraints": [c.model_dump() for c in self.constraints]},
                          sort_keys=True)


__all__ = ["Intent", "IntentEdit", "Goal", "Constraint", "PlaceOnPad", "TossIntoCupboard", "PlaceInRegion",
           "Upright", "MaxHeight", "MinCarryHeight", "SpeedLimit", "GripperDown", "KeepOut", "Deadline",
           "GentleRelease", "NoToss", "CONSTRAINT_TYPES", "CONSTRAINT_KINDS", "GOAL_KINDS", "TABLE_REGIONS",
           "in_table_region"]
