"""The offline reward author's vocabulary: reward primitives, terms and the reward spec.

A :class:`Primitive` is one registry entry (kind, nominal weight, default parameters and their
bounds, a summary and example phrases); a :class:`RewardSpec` is a list of weighted, parameterised
:class:`Term` s. :mod:`prism.personalize.language` turns text into a spec, and
:mod:`prism.personalize.offline_author` turns a spec into reward code.
"""
from __future__ import annotations

import copy
import hashlib
from dataclasses import dataclass, field
from typing import Any

from prism.errors import InstructionError

DEFAULT_INSTRUCTION = ("Place the cube on the table at the marked spot instead of tossing it, "
                       "and keep it upright the whole time")
SPEC_MARKER = "# prism-offline-spec: "
SPEC_VERSION = 1

# Task constants the terminal penalties mirror (prism.tasks.specs; not imported to keep this module
# free of the simulator import chain).
TASK_PLACE_TOLERANCE = 0.03     # m, xy
TASK_ON_TABLE = 0.006           # |cube_height - CUBE_HALF| below this: resting on the table
TASK_REST_LINVEL = 0.05         # m/s
TASK_REST_ANGVEL = 0.5          # rad/s
TERMINAL_PENALTY = 5.0          # x weight: one-time cost of an episode ending the wrong way
MAX_WITHHELD = 0.95             # constraints withhold at most this share of a step's progress reward
FEEDBACK_EMPHASIS = 1.5         # weight factor for a primitive a person complains about
WEIGHT_RANGE = (0.25, 4.0)      # weights stay within these multiples of the nominal weight



# ----------------------------------------------------------------------------------------------
# vocabulary
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Primitive:
    name: str
    kind: str                       # "stage" (task progress) | "constraint"
    weight: float                   # nominal weight
    params: dict                    # default parameters (units in the name: _m, _deg, _mps, _s)
    summary: str
    examples: tuple[str, ...] = ()


PRIMITIVES: dict[str, Primitive] = {p.name: p for p in (
    Primitive("reach", "stage", 0.05, {},
              "reward for the gripper near the cube: 1 - tanh(d(eef, cube) / 5 cm); full once grasped",
              ("reach for the cube", "approach the block")),
    Primitive("grasp", "stage", 0.1, {},
              "reward while the cube is grasped (and once it is placed)",
              ("pick it up", "grab the cube", "lift the block")),
    Primitive("carry", "stage", 0.35, {"clearance_m": 0.05},
              "reward for the cube near the target while grasped or resting on the table, via a point "
              "`clearance_m` above the table while far (kernels of 30, 10 and 2 cm), plus the grasped "
              "cube's speed toward the target (up to 0.2 m/s)",
              ("carry it to the target", "bring the cube over")),
    Primitive("place", "stage", 0.5, {"tolerance_m": 0.03},
              "reward for the cube released (no finger touching it) on the table at the target pad: "
              "exp(-d_xy / tolerance_m), more at rest; on the way, for opening the gripper on the pad and "
              "lifting the open hand; a placement within `tolerance_m` earns the remaining steps' progress "
              "once, in full while every constraint the intent measures has held and less the further one "
              "went past its threshold; a terminal penalty if the cube falls off the table. Implies reach, "
              "grasp and carry",
              ("place the cube on the marked spot", "put the block down on the marker",
               "set the cube onto the target spot", "place it within 2 cm of the mark",
               "more precisely", "release it on the pad")),
    Primitive("toss", "stage", 0.85, {},
              "reward for the cube near and then inside the cupboard (a goal of an intent, not a phrase): "
              "1 - tanh(d(cube, cupboard goal) / 20 cm) while held or flying, full inside the cupboard; the "
              "remaining steps' progress once it rests inside, as for place. Implies reach and grasp",
              ()),
    Primitive("upright", "constraint", 1.0, {"max_tilt_deg": 15.0},
              "cost for the grasped cube's tilt above half of `max_tilt_deg`; a placement counts as "
              "finished only if the tilt never exceeded it (max_tilt), and placing such a cube costs a "
              "terminal penalty",
              ("keep it upright", "don't let it tip over", "keep it vertical", "without tilting",
               "within 10 degrees")),
    Primitive("no_toss", "constraint", 0.5, {"max_free_speed_mps": 0.1},
              "cost while the cube is free and airborne, free and moving faster than "
              "`max_free_speed_mps` away from the target or, anywhere, above the toss height (2 cm over "
              "resting), or in the cupboard",
              ("instead of tossing it", "don't throw it", "it still tosses the cube")),
    Primitive("gentle_release", "constraint", 0.3, {"release_speed_mps": 0.1, "drop_height_m": 0.02},
              "cost near the target while the free cube moves faster than `release_speed_mps` or "
              "falls from more than half of `drop_height_m` above the table (don't drop it)",
              ("put it down gently", "don't drop it", "be gentler", "lower it softly",
               "don't let go of it from higher than 3 cm")),
    Primitive("speed_limit", "constraint", 0.2, {"max_speed_mps": 0.25},
              "cost for end-effector speed above `max_speed_mps`",
              ("move slowly", "much slower", "max speed 0.2 m/s", "don't rush")),
    Primitive("smooth", "constraint", 0.05, {"rate_scale": 0.5},
              "cost for the action rate, the norm of a - a_prev over the arm dims, saturating at `rate_scale`",
              ("move smoothly", "no jerky motions")),
    Primitive("height_max", "constraint", 0.2, {"max_height_m": 0.15},
              "cost for the cube centre above `max_height_m` over the table",
              ("keep the cube below 20 cm", "keep it low", "don't lift it higher than 10 cm")),
    Primitive("height_min", "constraint", 0.2, {"min_height_m": 0.10},
              "cost while the grasped cube is below `min_height_m` away from the target (carry height)",
              ("lift it at least 10 cm", "carry it a bit higher")),
    Primitive("keep_out", "constraint", 0.3, {"region": "cupboard", "radius_m": 0.15, "boundary_m": 0.25},
              "cost for the gripper or cube inside a region: `cupboard` (within `radius_m` of the "
              "cupboard), `left` (y > `boundary_m`) or `right` (y < -`boundary_m`; the task's cube and pad "
              "ranges stay inside +-0.22 m); one component per region, named keep_out_<region>",
              ("stay away from the cupboard", "avoid the left side")),
    Primitive("gripper_down", "constraint", 0.2, {"max_angle_deg": 20.0},
              "cost for the gripper's approach axis (TCP z) deviating more than `max_angle_deg` from "
              "pointing straight down",
              ("keep the gripper pointing down", "grasp from above")),
    Primitive("time", "constraint", 0.1, {"deadline_s": 0.0},
              "cost growing with elapsed time until the cube is placed (deadline_s = 0: the horizon)",
              ("finish quickly", "within 4 seconds", "it takes too long")),
)}

ORDER = tuple(PRIMITIVES)
STAGES = ("reach", "grasp", "carry", "place", "toss")
IMPLIED = {"place": ("reach", "grasp", "carry"), "toss": ("reach", "grasp"), "carry": ("reach", "grasp"), "grasp": ("reach",)}
REGIONS = ("cupboard", "left", "right")

PARAM_BOUNDS: dict[str, tuple[float, float]] = {
    "tolerance_m": (0.005, 0.10), "max_tilt_deg": (2.0, 60.0), "max_free_speed_mps": (0.02, 1.0),
    "release_speed_mps": (0.01, 1.0), "max_speed_mps": (0.02, 2.0), "rate_scale": (0.05, 5.0),
    "max_height_m": (0.03, 1.0), "min_height_m": (0.0, 0.8), "radius_m": (0.02, 1.0),
    "boundary_m": (-0.6, 0.6), "max_angle_deg": (2.0, 90.0), "deadline_s": (0.0, 600.0),
    "clearance_m": (0.0, 0.3), "drop_height_m": (0.0, 0.3),
}


# ----------------------------------------------------------------------------------------------
# spec
# ----------------------------------------------------------------------------------------------

@dataclass
class Term:
    """One reward component: a primitive with its weight and parameters."""
    primitive: str
    weight: float
    params: dict[str, Any] = field(default_factory=dict)
    source: str = ""                # the phrase (or rule) that produced it

    @property
    def name(self) -> str:
        """Component name: the primitive, or keep_out_<region>."""
        if self.primitive == "keep_out":
            return f"keep_out_{self.params.get('region', 'cupboard')}"
        return self.primitive

    @property
    def nominal_weight(self) -> float:
        return PRIMITIVES[self.primitive].weight


def make_term(primitive: str, source: str = "", **params) -> Term:
    p = PRIMITIVES[primitive]
    merged = dict(p.params)
    merged.update(params)
    if primitive == "keep_out":
        merged.pop("boundary_m" if merged.get("region", "cupboard") == "cupboard" else "radius_m", None)
    return Term(primitive, p.weight, merged, source)


@dataclass
class RewardSpec:
    """What the code generator needs: the terms (in canonical order) and bookkeeping."""
    terms: list[Term] = field(default_factory=list)
    instruction: str = ""
    unmapped: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)          # what was parsed / revised, for rationale
    applied_feedback: list[str] = field(default_factory=list)
    instruction_sha1: str = ""      # set when read back from code (the stored instruction is cut)
    goal: dict = field(default_factory=dict)   # the intent's goal the stages serve ({} = the target pad)
    # the intent's own thresholds of the constraint terms (the term's name, or name.param for a
    # second one, -> value in the parameter's unit): what success means, where the term's
    # parameter sits a margin inside it
    limits: dict = field(default_factory=dict)

    def get(self, name: str) -> Term | None:
        for t in self.terms:
            if t.name == name:
                return t
        return None

    def find(self, primitive: str) -> list[Term]:
        return [t for t in self.terms if t.primitive == primitive]

    def has(self, name: str) -> bool:
        return self.get(name) is not None

    def weight(self, name: str) -> float:
        t = self.get(name)
        return 0.0 if t is None else t.weight

    def param(self, name: str, key: str) -> Any:
        t = self.get(name)
        return None if t is None else t.params.get(key)

    def ensure(self, primitive: str, source: str = "", **params) -> Term:
        """The term for ``primitive`` (for keep_out: with that region), added if missing, with the
        stage terms it implies."""
        name = f"keep_out_{params.get('region', 'cupboard')}" if primitive == "keep_out" else primitive
        t = self.get(name)
        if t is None:
            t = make_term(primitive, source, **params)
            self.terms.append(t)
            for imp in IMPLIED.get(primitive, ()):
                self.ensure(imp, source=f"implied by {primitive}")
            self.sort()
        return t

    def sort(self) -> None:
        self.terms.sort(key=lambda t: (ORDER.index(t.primitive), t.name))

    def copy(self) -> "RewardSpec":
        return copy.deepcopy(self)

    def primitives(self) -> set[str]:
        return {t.primitive for t in self.terms}

    def clamp(self) -> None:
        for t in self.terms:
            lo, hi = WEIGHT_RANGE
            t.weight = float(min(max(t.weight, lo * t.nominal_weight), hi * t.nominal_weight))
            for k, v in list(t.params.items()):
                if k in PARAM_BOUNDS and isinstance(v, (int, float)):
                    a, b = PARAM_BOUNDS[k]
                    t.params[k] = float(min(max(v, a), b))

    def to_dict(self) -> dict:
        return {"version": SPEC_VERSION, "instruction": self.instruction[:200],
                "instruction_sha1": self.instruction_sha1 or _sha1(self.instruction),
                "terms": [{"primitive": t.primitive, "weight": round(t.weight, 6),
                           "params": {k: (round(v, 6) if isinstance(v, float) else v)
                                      for k, v in sorted(t.params.items())},
                           "source": t.source[:80]} for t in self.terms],
                "applied_feedback": self.applied_feedback[-12:], "goal": dict(self.goal),
                **({"limits": {k: round(float(v), 6) for k, v in sorted(self.limits.items())}}
                   if self.limits else {})}

    @classmethod
    def from_dict(cls, d: dict) -> "RewardSpec":
        terms = []
        for td in d.get("terms", []):
            prim = td["primitive"]
            if prim not in PRIMITIVES:
                raise ValueError(f"unknown primitive {prim!r}")
            t = make_term(prim, str(td.get("source", "")), **td.get("params", {}))
            t.weight = float(td["weight"])
            terms.append(t)
        spec = cls(terms=terms, instruction=str(d.get("instruction", "")),
                   applied_feedback=[str(x) for x in d.get("applied_feedback", [])])
        spec.instruction_sha1 = str(d.get("instruction_sha1", ""))
        spec.goal = dict(d.get("goal") or {})
        limits = d.get("limits") or {}
        if not isinstance(limits, dict):
            raise ValueError("limits is not a mapping")
        spec.limits = {str(k): float(v) for k, v in limits.items()}
        spec.sort()
        return spec

    def same_instruction(self, instruction: str) -> bool:
        """True when this spec was compiled from ``instruction`` (compared by hash)."""
        return (self.instruction_sha1 or _sha1(self.instruction)) == _sha1(instruction)

    def describe(self) -> str:
        parts = []
        for t in self.terms:
            ps = ", ".join(f"{k}={_fmt_param(v)}" for k, v in sorted(t.params.items()) if k != "region")
            parts.append(f"{t.name}(w={t.weight:.3g}{', ' + ps if ps else ''})")
        return "; ".join(parts)


def _sha1(text: str) -> str:
    return hashlib.sha1(text.strip().encode("utf-8")).hexdigest()


def _fmt_param(v: Any) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)
