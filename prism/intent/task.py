"""Tasks from intents: a :class:`~prism.tasks.specs.TaskSpec` whose success, termination, metrics and
failure modes come from an :class:`~prism.intent.schema.Intent`.

The reset distribution is the one every PRISM task shares (cube on the right of the table, target
pad in front of the cupboard), so a policy refined on PickToss starts personalization in
distribution whatever the intent asks. Episodes end when the goal first holds (whether or not the
constraints held on the way), when the cube falls off the table, or at the horizon.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from prism.intent.schema import Intent, SpeedLimit, TossIntoCupboard


PERSONALIZED = "Personalized"

MAX_SLOWDOWN = 4.0      # the most a speed limit stretches the task's horizon (x)


class IntentPredicate:
    """``success_fn`` of a personalized task: the intent's metrics on a batched state (picklable)."""

    def __init__(self, intent: Intent):
        self.intent = intent

    def __call__(self, state: dict) -> dict[str, np.ndarray]:
        return self.intent.evaluate(state)

    def __reduce__(self):
        return (_predicate_from_json, (self.intent.model_dump_json(),))


def _predicate_from_json(text: str) -> IntentPredicate:
    return IntentPredicate(Intent.model_validate_json(text))


def as_intent(intent) -> Intent:
    """An :class:`Intent` from an Intent, a dict or a JSON string."""
    if isinstance(intent, Intent):
        return intent
    if isinstance(intent, str):
        return Intent.model_validate_json(intent)
    return Intent.model_validate(intent)


def speed_cap(intent: Intent) -> float | None:
    """The controller's speed limit under an intent: its tightest speed limit (m/s), or None."""
    limits = [c.max_speed_mps for c in intent.constraints if isinstance(c, SpeedLimit)]
    return min(limits) if limits else None


def slowdown(max_tcp_speed: float | None) -> float:
    """How many times longer a motion can take under the speed limit than at full speed: a control
    step moves the TCP up to ``MAX_TRANSLATION`` along an axis, so under ``v`` m/s the same motion
    takes up to ``full / v`` steps (1 without a limit or above full speed; not capped)."""
    if max_tcp_speed is None:
        return 1.0
    from prism.tasks.state_api import CONTROL_HZ, MAX_TRANSLATION
    return max(1.0, MAX_TRANSLATION * CONTROL_HZ / float(max_tcp_speed))


def horizon_under_speed_limit(horizon: int, max_tcp_speed: float | None) -> int:
    """The episode's length in control steps under the controller's speed limit: the task's horizon
    times the :func:`slowdown`, at most ``MAX_SLOWDOWN`` times. A person who asks for a slower arm
    asks for a slower task, not for one it has no time to finish."""
    return int(math.ceil(horizon * min(MAX_SLOWDOWN, slowdown(max_tcp_speed)) - 1e-9))


def base_task(intent: Intent) -> "TaskSpec":  # noqa: F821
    """The built-in task a personalized one starts from: PickToss for a toss, else PickPlaceUpright."""
    from prism.tasks.specs import TASKS
    return TASKS["PickToss" if isinstance(intent.goal, TossIntoCupboard) else "PickPlaceUpright"]


def task_from_intent(intent) -> "TaskSpec":  # noqa: F821
    intent = as_intent(intent)
    base = base_task(intent)
    # a speed limit is also the controller's (BatchedEnv.step): the policy learns the task under it
    max_tcp_speed = speed_cap(intent)
    return replace(base, name=PERSONALIZED, goal=base.goal, success_fn=IntentPredicate(intent),
                   terminate_on=intent.goal.metric, metrics=("success",) + intent.metric_names,
                   description=intent.describe(), intent=intent, max_tcp_speed=max_tcp_speed,
                   horizon=horizon_under_speed_limit(base.horizon, max_tcp_speed))


def held_at_goal(intent: Intent, state: dict) -> np.ndarray:
    """Episodes whose cube is still held, at rest where the goal would hold once the fingers let go."""
    released = dict(state, finger_contacts=np.zeros_like(np.asarray(state["finger_contacts"], dtype=float)))
    return (np.asarray(state["grasped"]) > 0.5) & np.asarray(intent.goal.holds(released), dtype=bool)


def intent_failure_modes(intent: Intent, state: dict, generic: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Failure modes of finished episodes under an intent: the generic ones that are failures for
    its goal (tossing is not a failure when the goal is a toss) and one ``violated_<constraint>`` per
    constraint: the episodes it is to blame for (:meth:`~prism.intent.schema._Constraint.blamed`; a
    deadline only where the goal was reached late). The rows of ``state`` are the finished episodes."""
    out = {k: v for k, v in generic.items() if k in ("dropped", "never_grasped", "timeout")}
    if "timeout" in out and not isinstance(intent.goal, TossIntoCupboard):
        # held at rest where the goal is, to the time limit: letting go is what is missing (apart
        # from a timeout elsewhere, which asks for the carry)
        timeout = np.asarray(out["timeout"], dtype=bool)
        held = held_at_goal(intent, state) & timeout
        out["held_at_goal"], out["timeout"] = held, timeout & ~held
    if not isinstance(intent.goal, TossIntoCupboard) and "tossed" in generic:
        out["tossed"] = generic["tossed"]
    if intent.goal.kind == "place_on_pad":
        from prism.tasks.specs import off_target
        out["off_target"] = off_target(state, intent.goal.tolerance_m)
    goal_met = np.asarray(intent.goal.holds(state), dtype=bool)
    for c in intent.constraints:
        out[f"violated_{c.name}"] = c.blamed(state, goal_met)
    return out


def resolve_task(task, intent=None):
    """The TaskSpec for a task name (or spec) and an optional intent (which wins)."""
    from prism.tasks.specs import get_task
    if intent is not None:
        return task_from_intent(intent)
    return get_task(task)
