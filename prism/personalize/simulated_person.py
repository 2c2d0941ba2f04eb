"""A simulated person with a hidden intent, for benchmarks (**not a person**).

It holds an :class:`~prism.intent.Intent` the loop never sees -- what the person really wants,
which may differ from what the instruction said (a constraint forgotten, a looser threshold). At a
checkpoint it sees what a person watching the checkpoint's rollouts would see: the last states of
the best policy's evaluation episodes (``Checkpoint.rollouts``), on which it measures its own
intent's goal and constraint rates. It never sees the policy, the reward or the loop's intent.

It accepts when its own success rate reaches ``accept_success``; otherwise it names, in one
sentence, the item it finds most wrong (the one with the most failures of its own among the goal
and its constraints: a deadline missed by a cube that never got there counts against the goal,
:meth:`~prism.intent.schema._Constraint.blamed`) with its own threshold -- sentences the intent editor (:func:`prism.intent.edit_intent`) and the offline
reward author both read. Said twice in a row about the same item, it insists.
"""
from __future__ import annotations

from prism.errors import ConfigError

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from prism.intent import Intent, as_intent
from prism.personalize.types import Checkpoint, Feedback

__all__ = ["SimulatedPerson", "sentence_for"]


def sentence_for(intent: Intent, item: str) -> str:
    """What the person says about ``item`` (the goal's metric or a constraint's name)."""
    g = intent.goal
    if item == g.metric:
        if g.kind == "place_on_pad":
            return f"Put the cube down on the marked spot, within {g.tolerance_m * 100:g} cm, and let go of it."
        if g.kind == "toss_into_cupboard":
            return "Get the cube into the cupboard."
        return f"Put the cube down on the {g.region} half of the table and let go of it."
    c = intent.get(item)
    if c is None:
        raise KeyError(f"{item!r} is neither the goal nor a constraint of the intent")
    if c.kind == "upright":
        return f"Keep the cube upright, within {c.max_tilt_deg:g} degrees."
    if c.kind == "max_height":
        return f"Keep the cube below {c.max_height_m * 100:g} cm."
    if c.kind == "min_carry_height":
        return f"Lift the cube at least {c.min_height_m * 100:g} cm while you carry it."
    if c.kind == "speed_limit":
        return f"Move slower, at most {c.max_speed_mps:g} m/s."
    if c.kind == "gripper_down":
        return f"Keep the gripper pointing down, within {c.max_angle_deg:g} degrees."
    if c.kind == "keep_out":
        if c.region == "cupboard":
            return f"Stay away from the cupboard, at least {c.radius_m * 100:g} cm."
        return f"Avoid the {c.region} side beyond {c.boundary_m * 100:g} cm."
    if c.kind == "deadline":
        return f"Finish within {c.deadline_s:g} seconds."
    if c.kind == "gentle_release":
        return (f"Release the cube gently from at most {c.max_drop_height_m * 100:g} cm above the table, "
                f"at under {c.max_release_speed_mps:g} m/s.")
    if c.kind == "no_toss":
        return "Don't toss the cube."
    raise KeyError(f"no sentence for constraint kind {c.kind!r}")


def _mean_rates(metrics: dict) -> dict[str, float]:
    return {k: float(np.mean(v)) for k, v in metrics.items()}


@dataclass
class SimulatedPerson:
    hidden_intent: Intent
    accept_success: float = 0.97      # a demanding person: at the paper's final level (96.8 %)
    seed: int = 0
    name: str = "simulated-person"
    said: list[str] = field(default_factory=list)     # the items complained about, in order

    def __post_init__(self):
        self.hidden_intent = as_intent(self.hidden_intent)
        if not 0.0 < float(self.accept_success) <= 1.0:
            raise ConfigError(f"accept_success must be in (0, 1], got {self.accept_success}")

    def _states(self, checkpoint: Checkpoint) -> dict | None:
        """The last states of the checkpoint's rollouts (None when there are none)."""
        path = checkpoint.rollouts
        if path and not Path(path).is_absolute() and checkpoint.run_dir:
            path = str(Path(checkpoint.run_dir) / path)
        if not path or not Path(path).exists():
            return None
        from prism.evaluate import load_final_states
        states = load_final_states(path)
        if not states or len(next(iter(states.values()))) == 0:
            return None
        return states

    def rates(self, checkpoint: Checkpoint) -> dict[str, float] | None:
        """Its own intent's rates on the checkpoint's rollouts (None when there are none)."""
        states = self._states(checkpoint)
        return None if states is None else _mean_rates(self.hidden_intent.evaluate(states))

    def judge(self, checkpoint: Checkpoint) -> dict:
        states = self._states(checkpoint)
        goal = self.hidden_intent.goal.metric
        if states is None:
            return {"accept": False, "item": goal, "rates": {}, "reason": "no rollouts to watch yet"}
        m = self.hidden_intent.evaluate(states)
        r = _mean_rates(m)
        if r["success"] >= self.accept_success:
            return {"accept": True, "item": None, "rates": r, "reason": "its intent is met"}
        # what it complains about: the item with the most failures of its own (a deadline missed
        # because the cube never got there is the goal's failure, not the clock's)
        failures = {goal: 1.0 - r[goal]}
        for c in self.hidden_intent.constraints:
            failures[c.name] = float(np.mean(c.blamed(states, m[goal])))
        items = list(failures)
        worst = max(items, key=lambda it: (failures[it], -items.index(it)))
        return {"accept": False, "item": worst, "rates": r, "reason": f"most failures of its own: {worst}"}

    def feedback(self, checkpoint: Checkpoint) -> Feedback:
        v = self.judge(checkpoint)
        if v["accept"]:
            return Feedback(text="Looks good, accept.", accept=True, source="simulated")
        text = sentence_for(self.hidden_intent, v["item"])
        if self.said and self.said[-1] == v["item"]:
            text = "Still not right. " + text
        self.said.append(v["item"])
        return Feedback(text=text, accept=False, source="simulated")

    __call__ = feedback
