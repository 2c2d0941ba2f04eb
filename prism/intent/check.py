"""Intents that cannot be satisfied, refused before any training, naming the conflict.

The checks use the facts of the task every intent shares: the cube's reset range, the target pad's
range, the cupboard's position, the cube's size and the horizon.
"""
from __future__ import annotations

import numpy as np

from prism.errors import InstructionError
from prism.intent.schema import (Deadline, GentleRelease, Intent, KeepOut, MaxHeight, MinCarryHeight, NoToss,
                                 PlaceInRegion, PlaceOnPad, TossIntoCupboard)
from prism.sim import scene
from prism.tasks.state_api import CONTROL_HZ, CUBE_HALF

MIN_DEADLINE_S = 1.0     # nothing picks and places the cube faster (20 control steps)


class IntentConflictError(InstructionError):
    """The intent contradicts itself or cannot be met in the scene; the message names the conflict."""


def _pad_range():
    from prism.tasks.specs import TASKS
    t = TASKS["PickPlaceUpright"]
    return t.target_x, t.target_y, t.cube_x, t.cube_y


def intent_conflicts(intent: Intent, shortest_demo_s: float | None = None) -> list[str]:
    """Every reason the intent cannot be met ([] when it can)."""
    target_x, target_y, cube_x, cube_y = _pad_range()
    out: list[str] = []
    names = [c.name for c in intent.constraints]
    for n in sorted({n for n in names if names.count(n) > 1}):
        out.append(f"constraint {n} is given more than once")
    goal = intent.goal
    hi = next((c for c in intent.constraints if isinstance(c, MaxHeight)), None)
    lo = next((c for c in intent.constraints if isinstance(c, MinCarryHeight)), None)
    if hi is not None and hi.max_height_m <= CUBE_HALF + 0.005:
        out.append(f"max_height {hi.max_height_m * 100:.3g} cm is not above the cube's half size "
                   f"({CUBE_HALF * 100:.3g} cm): the cube's centre rests at {CUBE_HALF * 100:.3g} cm")
    if hi is not None and lo is not None and lo.min_height_m >= hi.max_height_m:
        out.append(f"min_carry_height {lo.min_height_m * 100:.3g} cm is not below max_height "
                   f"{hi.max_height_m * 100:.3g} cm")
    for c in intent.constraints:
        if isinstance(goal, TossIntoCupboard) and isinstance(c, (NoToss, GentleRelease)):
            out.append(f"the goal is to toss the cube into the cupboard, but {c.name} forbids tossing it")
        if isinstance(c, KeepOut):
            out += _keep_out_conflicts(c, goal, target_x, target_y, cube_y)
        if isinstance(c, Deadline):
            if c.deadline_s < MIN_DEADLINE_S:
                out.append(f"deadline {c.deadline_s:g} s is shorter than {MIN_DEADLINE_S:g} s, faster than "
                           "any pick and place")
            elif shortest_demo_s is not None and c.deadline_s < shortest_demo_s:
                out.append(f"deadline {c.deadline_s:g} s is shorter than every demonstration "
                           f"(the shortest took {shortest_demo_s:.3g} s)")
            out += _deadline_speed_conflicts(c, intent, goal, target_x, target_y, cube_x, cube_y)
    return out


def _deadline_speed_conflicts(c: Deadline, intent: Intent, goal, target_x, target_y, cube_x, cube_y) -> list[str]:
    """A deadline and a speed limit that leave no time to carry the cube to the nearest pad: the
    hand, holding the cube, covers at most speed x deadline, and no episode's cube starts closer."""
    from prism.intent.task import speed_cap
    speed = speed_cap(intent)
    if speed is None or not isinstance(goal, PlaceOnPad):
        return []
    gap_x = max(0.0, cube_x[0] - target_x[1], target_x[0] - cube_x[1])
    gap_y = max(0.0, cube_y[0] - target_y[1], target_y[0] - cube_y[1])
    shortest = max(0.0, float(np.hypot(gap_x, gap_y)) - goal.tolerance_m)
    reach = speed * c.deadline_s
    if reach >= shortest:
        return []
    return [f"deadline {c.deadline_s:g} s at speed_limit {speed:g} m/s covers at most {reach * 100:.3g} cm, "
            f"but the nearest pad is {shortest * 100:.3g} cm from where the cube starts"]


def _keep_out_conflicts(c: KeepOut, goal, target_x, target_y, cube_y) -> list[str]:
    out = []
    if c.region == "cupboard":
        if isinstance(goal, TossIntoCupboard):
            out.append("the goal puts the cube into the cupboard, but keep_out_cupboard forbids entering it")
        elif isinstance(goal, PlaceOnPad):
            # the pad point nearest to the cupboard, with the cube resting on it
            near = np.array([np.clip(scene.CUPBOARD_POS[0], *target_x), np.clip(scene.CUPBOARD_POS[1], *target_y),
                             CUBE_HALF])
            d = float(np.linalg.norm(near - scene.CUPBOARD_POS)) - goal.tolerance_m
            if c.radius_m > d:
                out.append(f"keep_out_cupboard's radius {c.radius_m * 100:.3g} cm reaches target pads "
                           f"(the nearest pad placement is {d * 100:.3g} cm from the cupboard)")
    elif c.region == "left":
        if isinstance(goal, PlaceOnPad) and target_y[1] + goal.tolerance_m > c.boundary_m:
            out.append(f"keep_out_left starts at y = {c.boundary_m:g} m, but target pads lie up to "
                       f"y = {target_y[1]:g} m")
        if isinstance(goal, TossIntoCupboard) and scene.CUPBOARD_POS[1] > c.boundary_m:
            out.append(f"keep_out_left starts at y = {c.boundary_m:g} m, but the cupboard is at "
                       f"y = {scene.CUPBOARD_POS[1]:g} m")
        if isinstance(goal, PlaceInRegion) and goal.region == "left" and c.boundary_m <= 0.06:
            out.append("the goal is the left half of the table, but keep_out_left covers all of it")
    elif c.region == "right":
        if -cube_y[0] > c.boundary_m:
            out.append(f"keep_out_right starts at y = -{c.boundary_m:g} m, but the cube starts as far right "
                       f"as y = {cube_y[0]:g} m")
        if isinstance(goal, PlaceInRegion) and goal.region == "right" and c.boundary_m <= 0.06:
            out.append("the goal is the right half of the table, but keep_out_right covers all of it")
    return out


def intent_notes(intent: Intent) -> list[str]:
    """Things worth saying that do not stop a run."""
    from prism.intent.task import MAX_SLOWDOWN, base_task, slowdown, speed_cap, task_from_intent
    base_horizon = base_task(intent).horizon
    horizon = task_from_intent(intent).horizon
    speed = speed_cap(intent)
    notes = []
    if horizon > base_horizon:
        note = (f"at {speed:g} m/s a motion takes longer: episodes last up to "
                f"{horizon / CONTROL_HZ:g} s instead of {base_horizon / CONTROL_HZ:g} s")
        if slowdown(speed) > MAX_SLOWDOWN:      # the cap cut the stretch short
            note += f" (stretched at most {MAX_SLOWDOWN:g}x; the task may not fit in it at this speed)"
        notes.append(note)
    for c in intent.constraints:
        if isinstance(c, Deadline) and c.deadline_s * CONTROL_HZ >= horizon:
            notes.append(f"deadline {c.deadline_s:g} s is not shorter than the episode ({horizon / CONTROL_HZ:g} s): "
                         "it never binds")
    from prism.personalize.spelling import corrections
    typos = corrections(intent.instruction or "")
    if typos:
        notes.append("read as typos: " + ", ".join(f"'{w}' as '{c}'" for w, c in typos))
    return notes


def check_intent(intent: Intent, shortest_demo_s: float | None = None) -> None:
    """Raise :class:`IntentConflictError` naming every conflict."""
    problems = intent_conflicts(intent, shortest_demo_s)
    if problems:
        raise IntentConflictError("the intent cannot be met: " + "; ".join(problems) +
                                  ". Change the instruction or the intent file.")


def shortest_demo_seconds(dataset: str | None) -> float | None:
    """The shortest successful demonstration's duration in a robomimic file (None when unknown)."""
    if not dataset:
        return None
    try:
        import h5py
        with h5py.File(dataset, "r") as f:
            lengths = [int(g.attrs.get("num_samples", len(g["actions"]))) for g in f["data"].values()]
    except Exception:
        return None
    return min(lengths) / CONTROL_HZ if lengths else None


__all__ = ["IntentConflictError", "intent_conflicts", "check_intent", "intent_notes", "shortest_demo_seconds"]
