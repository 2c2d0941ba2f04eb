"""The offline reward author: a deterministic instruction-to-reward compiler (no network, no LLM).

It turns a natural-language instruction such as *"Place the cube on the table at the marked spot
instead of tossing it, and keep it upright the whole time"* into Python reward code in the Eureka
style (``compute_reward(state) -> (reward, components)`` over :mod:`prism.tasks.state_api`), using a
documented vocabulary of reward *primitives* (:data:`PRIMITIVES`; rendered by
:func:`vocabulary_markdown` and in ``docs/offline_author.md``).

Pipeline::

    instruction --parse_instruction--> RewardSpec --revise_from_reflection / apply_feedback-->
    RewardSpec --spec_to_code--> reward source (passes prism.personalize.sandbox.validate_source)

* **Parsing.**  The text is split into clauses (``, ; . ! ?``, *and*, *but*, *then*, *also*, and
  before *instead of* / *rather than*).  Each clause is matched against the vocabulary (with
  negation, so *"don't let it tip over"* asks for ``upright`` and *"flip it over"* asks for the
  opposite).  Numbers with units are parsed (``2 cm``, ``5 mm``, ``0.03 m``, ``10 degrees``,
  ``10°``, ``0.2 m/s``, ``5 seconds``); a clause that holds only a number (*"keep it upright,
  within 10 degrees"*) refines the clause before it.  Comparatives (*more precisely*, *much
  slower*, *a bit higher*, *gentler*, *tighter*) scale the parameters and weights of the terms they
  refer to (*much* squares the factor, *a bit* takes its square root).  Every clause with content
  that maps to nothing is reported in ``RewardCandidate.unmapped``; nothing is dropped silently.
  An empty or entirely unmappable instruction, and a contradictory one (*keep it upright* + *flip it
  over*, *move fast* + *move slowly*, *toss it* + *place it*, a minimum height above a maximum
  height) raise :class:`InstructionError`.
* **Reflection.**  ``AuthorRequest.reflection`` may be free text; the author reads only these
  machine-readable lines (one per line, case-insensitive, ``:``/``=`` may separate fields, leading
  ``-``/``*`` bullets are ignored, other lines are ignored)::

      success <rate>                       # e.g. "success 0.30"   (rates in [0, 1])
      place_success <rate>
      upright_success <rate>
      failure_mode <name> <rate>           # e.g. "failure_mode tilted 0.42"
      component <name> <stat> <value>      # e.g. "component upright mean -0.12" (stat: mean|min|max)

  Failure-mode names are matched by keyword (the env reports ``tilted``, ``tossed``, ``dropped``,
  ``off_target``, ``never_grasped``, ``timeout``; see :data:`FAILURE_KEYWORDS`).  Each failure mode
  with rate ``r >= 0.05`` multiplies the weights of its terms by ``1 + r`` (adding the term if the
  spec lacks it); without failure-mode lines, ``upright_success < place_success - 0.1`` raises the
  upright weight x1.2 (and vice versa for place).  From the ``component`` lines of the stages the
  *bottleneck* -- the first of reach, grasp, carry, place whose progress ``mean / weight`` is
  within 5% of the lowest stage's -- gets its weight x1.25 (only ratios count, so per-step means and per-episode
  sums both work).  With ``success >= 0.9`` nothing is changed.  Weights stay within [0.25, 4]
  times the primitive's nominal weight.
* **Human feedback** (``AuthorRequest.human_feedback``) is read in the same vocabulary as the
  instruction: every primitive it mentions gets its weight multiplied by 1.5 (or is added),
  comparatives and numbers revise parameters (*"it keeps knocking the cube over, be gentler"*
  raises the upright weight, strengthens ``gentle_release`` and lowers any speed limit).
  Contradictions inside feedback are reported in ``unmapped`` instead of raising.  Each feedback
  text is applied once (it is recorded in the spec); the author also remembers the feedback it was
  given per instruction and re-applies it to whatever spec it starts from.  Feedback that lifts a
  stage past its weight cap divides all stage weights by the overshoot, so it still shifts the
  stages' balance.
* **State across iterations.**  The generated code carries its spec as a JSON comment
  (``# prism-offline-spec: {...}``).  When ``previous_best_code`` holds such a comment for the same
  instruction, revisions start from that spec (hill climbing from the best candidate).  When
  ``request.errors`` is non-empty the author falls back to the nominal spec (re-applying the human
  feedback recorded in the previous best, but no reflection).
* **Candidates.**  :meth:`OfflineAuthor.propose` returns ``num_candidates`` deterministic variations
  (:data:`VARIATIONS`); candidate 0 is always the nominal spec.

Reward design (``docs/offline_author.md``, "Reward design").  Stages earn a bounded progress
reward that stays full once a later stage is reached; each constraint withholds a share of it while
violated, never all of it, so trying always beats idling.  Episodes of PickPlaceUpright terminate
once the cube is placed; a placement that meets the request earns the progress of every step it
gives up, so finishing sooner is always better.  Dropping the cube off the table, or placing it
after it tilted past the limit, costs a one-time terminal penalty.
"""
from __future__ import annotations

import copy
import hashlib
import json
import math
import re
from dataclasses import dataclass, field
from typing import Any

from prism.personalize.types import AuthorReply, AuthorRequest, RewardCandidate
from prism.tasks.state_api import CONTROL_HZ, CUBE_HALF

__all__ = [
    "InstructionError", "Primitive", "PRIMITIVES", "Term", "RewardSpec", "Reflection",
    "parse_instruction", "apply_feedback", "parse_reflection", "revise_from_reflection",
    "spec_to_code", "spec_from_code", "vary_spec", "VARIATIONS", "OfflineAuthor",
    "vocabulary_markdown", "failure_mode_primitives", "FAILURE_KEYWORDS", "DEFAULT_INSTRUCTION",
    "SPEC_MARKER",
]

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


class InstructionError(ValueError):
    """The instruction is empty, maps to no known primitive, or contradicts itself."""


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
              "once; a terminal penalty if the cube falls off the table. Implies reach, grasp and carry",
              ("place the cube on the marked spot", "put the block down on the marker",
               "set the cube onto the target spot", "place it within 2 cm of the mark",
               "more precisely", "release it on the pad")),
    Primitive("upright", "constraint", 1.0, {"max_tilt_deg": 15.0},
              "cost for the grasped cube's tilt above half of `max_tilt_deg`; a placement counts as "
              "finished only if the tilt never exceeded it (max_tilt), and placing such a cube costs a "
              "terminal penalty",
              ("keep it upright", "don't let it tip over", "keep it vertical", "without tilting",
               "within 10 degrees")),
    Primitive("no_toss", "constraint", 0.5, {"max_free_speed_mps": 0.1},
              "cost while the cube is free and airborne, free and moving faster than "
              "`max_free_speed_mps` away from the target, or in the cupboard",
              ("instead of tossing it", "don't throw it", "it still tosses the cube")),
    Primitive("gentle_release", "constraint", 0.3, {"release_speed_mps": 0.1},
              "cost near the target while the free cube moves faster than `release_speed_mps` or "
              "falls from above the table (don't drop it)",
              ("put it down gently", "don't drop it", "be gentler", "lower it softly")),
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
    Primitive("keep_out", "constraint", 0.3, {"region": "cupboard", "radius_m": 0.2, "boundary_m": 0.25},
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
STAGES = ("reach", "grasp", "carry", "place")
IMPLIED = {"place": ("reach", "grasp", "carry"), "carry": ("reach", "grasp"), "grasp": ("reach",)}
REGIONS = ("cupboard", "left", "right")

PARAM_BOUNDS: dict[str, tuple[float, float]] = {
    "tolerance_m": (0.005, 0.10), "max_tilt_deg": (2.0, 60.0), "max_free_speed_mps": (0.02, 1.0),
    "release_speed_mps": (0.01, 1.0), "max_speed_mps": (0.02, 2.0), "rate_scale": (0.05, 5.0),
    "max_height_m": (0.03, 1.0), "min_height_m": (0.0, 0.8), "radius_m": (0.02, 1.0),
    "boundary_m": (-0.6, 0.6), "max_angle_deg": (2.0, 90.0), "deadline_s": (0.0, 600.0),
    "clearance_m": (0.0, 0.3),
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
                "applied_feedback": self.applied_feedback[-12:]}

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


# ----------------------------------------------------------------------------------------------
# text analysis
# ----------------------------------------------------------------------------------------------

_NUMBER_WORDS = {
    "zero": 0, "one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "seven": 7, "eight": 8,
    "nine": 9, "ten": 10, "eleven": 11, "twelve": 12, "fifteen": 15, "twenty": 20, "thirty": 30,
    "forty": 40, "forty five": 45, "fifty": 50, "sixty": 60, "ninety": 90, "half a": 0.5, "half": 0.5,
}
_UNIT_AHEAD = (r"(?=\s*(?:mm\b|cm\b|m\b|m/s|millimet|centimet|met(?:er|re)|deg|°|rad|sec|s\b|"
               r"minute|step))")
_NUMWORD_RE = re.compile(r"\b(" + "|".join(sorted(_NUMBER_WORDS, key=len, reverse=True)) + r")\b" + _UNIT_AHEAD)

_NUM = r"(\d+(?:\.\d+)?|\.\d+)"
_SPEED_RE = re.compile(_NUM + r"\s*(m/s|cm/s|mm/s|(?:met(?:er|re)s?|centimet(?:er|re)s?|millimet(?:er|re)s?|"
                       r"cm|mm|m)\s*(?:per|a|/)\s*(?:second|sec|s)\b)")
_ANGLE_RE = re.compile(_NUM + r"\s*(°|degrees?\b|degs?\b|radians?\b|rads?\b)")
_DIST_RE = re.compile(_NUM + r"\s*(mm|millimet(?:er|re)s?|cm|centimet(?:er|re)s?|m|met(?:er|re)s?)\b")
_TIME_RE = re.compile(_NUM + r"\s*(seconds?\b|secs?\b|s\b|minutes?\b|mins?\b|(?:control )?steps?\b)")

_FILLER_RE = re.compile(r"^(?:(?:please|now|just|then|and|also|so|ok|okay|but|try to|make sure to|"
                        r"i want you to|i'd like you to|you should|could you|can you|always|instead|"
                        r"first|finally|next)\s+)*")
_NEG_RE = re.compile(r"\b(?:don'?t|do not|does not|doesn'?t|never|no|not|without|avoid\w*|stop\w*|"
                     r"instead of|rather than|nor|shouldn'?t|mustn'?t|can'?t|cannot|won'?t|isn'?t|"
                     r"prevent\w*|refrain\w*|less)\b")

_STOPWORDS = frozenset("""
please the a an it its it's this that these those cube block object box item thing robot arm you your
i we me my to of on in at and then also just now so do make sure whole time all always way again thanks
thank ok okay good great nice close almost nearly better well looks look still but is be are was were
getting there yes fine perfect cool hmm try could can would should let keep very much more bit little
one same like as too really quite pretty up for with from by while when every step steps entire whole
episode whole-time throughout task job can't going go lot getting getting doing does did done keeps
kept stays stay something some any
""".split())

_ANY = r"(?:\w+ ){0,3}"
RX = {
    # placement
    "target": re.compile(r"\b(?:target\w*|mark|marks|marked|marker\w*|marking\w*|spot|pad|goal|cross|dot|"
                         r"sticker|the x|tape|destination)\b"),
    "place_verb": re.compile(r"\b(?:place|places|placed|placing|put|puts|putting|set|sets|setting|lay|lays|"
                             r"laid|laying|position\w*|deposit\w*|rest|leave|leaves|leaving|bring\w*|"
                             r"brought|deliver\w*|land|lands|landing|stack\w*|release\w*|let go|lets go|"
                             r"letting go|drop it off|stand|stands)\b"),
    "on_table": re.compile(r"\b(?:on|onto|on to|at) the table\b"),
    "put_down": re.compile(r"\b(?:put|puts|putting|set|sets|setting|place|places|placing|lay|lays|lower|"
                           r"lowers|lowering)\b " + _ANY + r"down\b"),
    "release": re.compile(r"\b(?:release\w*|let go|lets go|letting go|open the gripper)\b"),
    "precise": re.compile(r"\b(?:precise|precisely|accurate|accurately|exact|exactly|cent(?:er|re)d?|"
                          r"right on|dead on|spot on)\b"),
    "more_precise": re.compile(r"\b(?:more precise(?:ly)?|more accurate(?:ly)?|more exact(?:ly)?|closer|"
                               r"tighter|off the mark|off target|miss|misses|missed|missing|short of|"
                               r"overshoot\w*|undershoot\w*|next to the (?:mark|target|pad|spot)|not on the)\b"),
    "less_precise": re.compile(r"\b(?:less precise(?:ly)?|looser|loosely|roughly|approximately|"
                               r"more tolerance|less strict)\b"),
    # orientation
    "upright": re.compile(r"\b(?:upright|uprightness|vertical\w*|level|straight up|flat|tilt\w*|lean\w*|"
                          r"wobbl\w*|orientation|tip\w*|topple\w*|fall\w* over|fell over|falls? on its side|"
                          r"on its side|knock\w* " + _ANY + r"over|roll\w* " + _ANY + r"over)\b"),
    "rotate": re.compile(r"\b(?:rotat\w*|spin\w*|turn\w*)\b"),
    "flip": re.compile(r"\b(?:flip\w*|invert\w*|upside down|turn\w* " + _ANY + r"over|tip\w* " + _ANY +
                       r"over|knock\w* " + _ANY + r"over|topple\w*|on its side)\b"),
    "more_upright": re.compile(r"\b(?:more upright|more vertical|straighter|more level|less tilt\w*|"
                               r"tilt\w* less|tighter tilt)\b"),
    # tossing / dropping
    "toss": re.compile(r"\b(?:toss\w*|throw\w*|threw|fling\w*|flung|hurl\w*|lob|lobs|lobbing|lobbed|"
                       r"chuck\w*|launch\w*|yeet\w*)\b"),
    "airborne": re.compile(r"\b(?:fly|flies|flying|flew|airborne|in the air|mid air|midair)\b"),
    "cupboard": re.compile(r"\b(?:cupboard|cabinet|shelf|shelves|closet|cubby|bin)\b"),
    "drop": re.compile(r"\bdrop(?:s|ped|ping)?\b(?! it off| off)"),
    "gentle": re.compile(r"\b(?:gentle|gently|softly|soft|careful|carefully|delicate\w*|cautious\w*|slam\w*|"
                         r"bang\w*|crash\w*|thud\w*|bounce\w*|rough\w*|hard|lower it|lower the \w+|"
                         r"lowers it|let it fall)\b"),
    "gentler": re.compile(r"\b(?:gentler|more gentl\w*|more careful\w*|softer|more soft\w*|too rough\w*|"
                          r"less rough\w*|less force\w*|too hard)\b"),
    # speed
    "slow": re.compile(r"\b(?:slow|slowly|slower|slowed|take (?:your|its|their) time|no rush|gradual\w*|"
                       r"leisurely|calm\w*|limit (?:the |its |your )?speed|speed limit|max(?:imum)? speed|"
                       r"reduce (?:the |its |your )?speed|lower (?:the |its |your )?speed)\b"),
    "slower": re.compile(r"\b(?:slower|more slowly|slow down|less fast|reduce (?:the |its |your )?speed|"
                         r"lower (?:the |its |your )?speed|too fast|too quick\w*|so fast)\b"),
    "fast": re.compile(r"\b(?:fast|faster|quick|quickly|quicker|rapid|rapidly|swift\w*|hurry|speed up|"
                       r"rush|rushes|rushing)\b"),
    "faster": re.compile(r"\b(?:faster|quicker|more quickly|speed up)\b"),
    "too_slow": re.compile(r"\b(?:too slow\w*|so slow\w*|too long|takes? (?:so |too |forever)?long|"
                           r"takes forever|dawdl\w*)\b"),
    "finish": re.compile(r"\b(?:finish\w*|complet\w*|done|task|job|sooner|soon|in time|asap|"
                         r"as soon as possible|efficient\w*|promptly|deadline)\b"),
    "move": re.compile(r"\b(?:move|moves|moving|movement\w*|motion\w*|go|goes|carry|carries|carrying|swing\w*|"
                       r"travel\w*|drive|arm)\b"),
    # smoothness
    "smooth": re.compile(r"\b(?:smooth\w*|jerk\w*|shak\w*|jitter\w*|twitch\w*|abrupt\w*|sudden\w*|"
                         r"oscillat\w*|vibrat\w*|steady|steadily|fluid\w*)\b"),
    "smoother": re.compile(r"\b(?:smoother|more smoothly|less jerk\w*|too jerk\w*|so jerk\w*)\b"),
    # height
    "height": re.compile(r"\b(?:high|higher|height|low|lower|lift\w*|rais\w*|clearance|altitude|elevat\w*|"
                         r"above the table|off the table|below|under|above|over the table)\b"),
    "keep_low": re.compile(r"\b(?:keep|carry|hold|stay|move)\w* " + _ANY + r"low\b|\bclose to the table\b|"
                           r"\bnear the table\b|\bdon'?t lift " + _ANY + r"(?:high|much)\b|\btoo high\b"),
    "keep_high": re.compile(r"\b(?:keep|carry|hold|stay|lift|raise|move)\w* " + _ANY + r"high\b|\btoo low\b|"
                            r"\bclear (?:of )?the table\b|\bdrag\w*\b"),
    "higher": re.compile(r"\bhigher\b"),
    "lower_cmp": re.compile(r"\blower\b(?! (?:it|the|them)\b)(?! (?:its |your )?speed)"),
    "max_words": re.compile(r"\b(?:below|under|beneath|lower than|at most|no higher than|not higher than|"
                            r"no more than|not more than|max(?:imum)?|up to|less than|never above|never higher)\b"),
    "min_words": re.compile(r"\b(?:above|over|higher than|at least|more than|min(?:imum)?|clearance of|"
                            r"no lower than|not lower than)\b"),
    # keep-out
    "avoid": re.compile(r"\b(?:avoid\w*|away from|clear of|stay out of|keep out of|out of the way of|"
                        r"steer clear|hit|hits|hitting|bump\w*|collid\w*|touch\w*|crash\w* into|"
                        r"knock\w* into)\b"),
    "near": re.compile(r"\b(?:near|close to|into|toward|towards|to|enter\w*|go|reach\w*|swing\w*)\b"),
    "left": re.compile(r"\bleft\b(?! (?:of the|alone))"),
    "right": re.compile(r"\bright\b(?! (?:on|away|there|now|above|next))"),
    "stay_side": re.compile(r"\bstay (?:on|to|at) the (left|right)\b"),
    # gripper
    "gripper": re.compile(r"\b(?:gripper|hand|fingers|end effector|eef|wrist|claw|tool|tcp)\b"),
    "down_dir": re.compile(r"\b(?:down|downward\w*|vertical\w*|straight|perpendicular|top down|from above|"
                           r"from the top|pointing)\b"),
    "top_grasp": re.compile(r"\b(?:top down grasp\w*|(?:grasp|grab|pick|approach|reach|come)\w*(?: \w+){0,3} "
                            r"from (?:directly )?(?:above|the top))\b"),
    # stages
    "grasp": re.compile(r"\b(?:pick\w*(?: \w+){0,2} up|pick|picks|grasp\w*|grab\w*|grip|grips|gripping|"
                        r"hold|holds|holding|lift|lifts|lifting|raise|raises|raising|firm\w*)\b"),
    "reach": re.compile(r"\b(?:reach\w*|approach\w*)\b"),
    "carry": re.compile(r"\b(?:carry|carries|carrying|carried|transport\w*|bring\w*|move it)\b"),
    # intensity
    "strong": re.compile(r"\b(?:much|a lot|way|significantly|considerably|really|far(?! from| away| off| too))\b"),
    "mild": re.compile(r"\b(?:a bit|a little|slightly|somewhat|a tad|bit)\b"),
}

_FLIP_VERBS = ("flip", "invert", "turn", "tip", "topple", "knock", "roll", "put", "place", "set", "lay",
               "leave", "make", "tilt", "stand", "rotate", "spin")
_TOSS_VERBS = ("toss", "throw", "fling", "hurl", "lob", "chuck", "launch", "yeet")


@dataclass
class Hit:
    """One primitive a clause asks for."""
    primitive: str
    phrase: str
    params: dict = field(default_factory=dict)      # explicit values (override)
    scale: dict = field(default_factory=dict)       # multiplicative factors ("weight" or a param)
    mention: bool = True                            # False: only a number/comparative refined it


@dataclass
class _Clause:
    text: str                # original text
    norm: str                # normalized text
    hits: list[Hit] = field(default_factory=list)
    intents: list[tuple[str, str]] = field(default_factory=list)    # ("flip"|"toss"|"fast", phrase)
    numbers_unassigned: list[str] = field(default_factory=list)
    filler: bool = False


def _normalize(text: str) -> str:
    s = text.lower().replace("\u2019", "'").replace("\u2018", "'").replace("º", "°")
    s = re.sub(r"(?<=[a-z])-(?=[a-z])", " ", s)
    s = re.sub(r"\s+", " ", s).strip()
    s = _NUMWORD_RE.sub(lambda m: str(_NUMBER_WORDS[m.group(1)]), s)
    s = re.sub(r"(\d)\s*,\s*(\d)", r"\1.\2", s)  # 1,5 cm
    return s


_SPLIT_RE = re.compile(r"[;!?\n]|(?<!\d),|,(?!\d)|(?<!\d)\.|\.(?!\d)|\b(?:and|but|then|also|plus)\b|(?=\binstead of\b)|"
                       r"(?=\brather than\b)", re.IGNORECASE)


def _split_clauses(text: str) -> list[str]:
    parts = [p.strip(" \t-*:\"'()") for p in _SPLIT_RE.split(text.replace("\u2019", "'"))]
    return [p for p in parts if p and p.strip()]


def _factor(base: float, clause: str) -> float:
    if RX["strong"].search(clause):
        return base ** 2
    if RX["mild"].search(clause):
        return base ** 0.5
    return base


def _negated_before(norm: str, pos: int) -> bool:
    return bool(_NEG_RE.search(norm[:pos]))


def _lead_word(norm: str) -> str:
    rest = _FILLER_RE.sub("", norm)
    m = re.match(r"[a-z']+", rest)
    return m.group(0) if m else ""


def _is_imperative(norm: str, verbs: tuple[str, ...]) -> bool:
    w = _lead_word(norm)
    return any(w == v or (w.startswith(v) and len(w) <= len(v) + 1) for v in verbs)


def _content_words(norm: str) -> list[str]:
    return [w for w in re.findall(r"[a-z][a-z']*", norm) if w not in _STOPWORDS and len(w) > 1]


def _extract_numbers(norm: str) -> tuple[dict[str, list[tuple[float, int, str]]], str]:
    """Values with units in SI/degrees: {"speed"|"angle"|"dist"|"time": [(value, position, text)]}."""
    out: dict[str, list[tuple[float, int, str]]] = {"speed": [], "angle": [], "dist": [], "time": []}
    s = norm

    def blank(m: re.Match) -> str:
        return " " * (m.end() - m.start())

    for m in _SPEED_RE.finditer(s):
        v, unit = float(m.group(1)), m.group(2)
        f = 0.001 if unit.startswith("mm") or unit.startswith("milli") else \
            0.01 if unit.startswith("cm") or unit.startswith("centi") else 1.0
        out["speed"].append((v * f, m.start(), m.group(0)))
    s = _SPEED_RE.sub(blank, s)
    for m in _ANGLE_RE.finditer(s):
        v, unit = float(m.group(1)), m.group(2)
        out["angle"].append((math.degrees(v) if unit.startswith("rad") else v, m.start(), m.group(0)))
    s = _ANGLE_RE.sub(blank, s)
    for m in _TIME_RE.finditer(s):
        v, unit = float(m.group(1)), m.group(2)
        if "step" in unit:
            v = v / CONTROL_HZ
        elif unit.startswith("min"):
            v = v * 60.0
        out["time"].append((v, m.start(), m.group(0)))
    s = _TIME_RE.sub(blank, s)
    for m in _DIST_RE.finditer(s):
        v, unit = float(m.group(1)), m.group(2)
        f = 0.001 if unit.startswith("m") and (unit.startswith("mm") or unit.startswith("milli")) else \
            0.01 if unit.startswith("c") else 1.0
        out["dist"].append((v * f, m.start(), m.group(0)))
    s = _DIST_RE.sub(blank, s)
    return out, s


def _analyse(raw: str, prev_prims: list[str]) -> _Clause:
    norm = _normalize(raw)
    cl = _Clause(raw, norm)
    nums, _ = _extract_numbers(norm)
    hits: dict[str, Hit] = {}

    def hit(prim: str, **kw) -> Hit:
        key = prim if prim != "keep_out" else f"keep_out_{kw.get('params', {}).get('region', 'cupboard')}"
        h = hits.get(key)
        if h is None:
            h = Hit(prim, raw)
            hits[key] = h
            h.mention = kw.get("mention", True)
        else:
            h.mention = h.mention or kw.get("mention", True)
        h.params.update(kw.get("params", {}))
        for k, f in kw.get("scale", {}).items():
            h.scale[k] = h.scale.get(k, 1.0) * f
        return h

    n = norm
    # -- gripper orientation (before upright: "keep the gripper vertical" is not about the cube)
    gripper_ctx = bool(RX["gripper"].search(n) and RX["down_dir"].search(n)) or bool(RX["top_grasp"].search(n))
    if gripper_ctx:
        hit("gripper_down")

    # -- flip / upright
    m_flip = RX["flip"].search(n)
    if m_flip and not _negated_before(n, m_flip.start()) and _is_imperative(n, _FLIP_VERBS):
        cl.intents.append(("flip", raw))
    elif not gripper_ctx:
        m_up = RX["upright"].search(n)
        m_rot = RX["rotate"].search(n)
        if m_up or (m_rot and _negated_before(n, m_rot.start())):
            hit("upright")
    tighter_tilt = bool(RX["upright"].search(n) and re.search(r"\btighter\b", n))
    if RX["more_upright"].search(n) or tighter_tilt:
        hit("upright", scale={"max_tilt_deg": _factor(0.67, n), "weight": _factor(1.5, n)})

    # -- toss
    m_toss = RX["toss"].search(n)
    if m_toss:
        if _negated_before(n, m_toss.start()):
            hit("no_toss")
        elif _is_imperative(n, _TOSS_VERBS):
            cl.intents.append(("toss", raw))
        else:
            hit("no_toss")                      # a complaint: "it still tosses the cube"
    if RX["airborne"].search(n):
        hit("no_toss")
    m_cup = RX["cupboard"].search(n)
    if m_cup and not RX["avoid"].search(n) and _negated_before(n, m_cup.start()) \
            and re.search(r"\b(?:in|into|inside)\b", n):
        hit("no_toss")                          # "not into the cupboard"

    # -- drop / gentle
    m_drop = RX["drop"].search(n)
    if m_drop:
        if _negated_before(n, m_drop.start()) or not _is_imperative(n, ("drop",)):
            hit("gentle_release")
            hit("no_toss")
        else:
            hit("place")                        # "drop it on the mark" (imperative)
    if RX["gentle"].search(n):
        hit("gentle_release")
    if RX["gentler"].search(n):
        hit("gentle_release", scale={"weight": _factor(1.5, n), "release_speed_mps": _factor(0.67, n)})
        hit("speed_limit", scale={"max_speed_mps": _factor(0.8, n)}, mention=False)

    # -- speed / time
    if RX["too_slow"].search(n):
        hit("time", scale={"weight": _factor(1.5, n)})
    else:
        m_fast = RX["fast"].search(n)
        fast_neg = bool(m_fast and _negated_before(n, m_fast.start()))
        if RX["slower"].search(n):
            hit("speed_limit", scale={"max_speed_mps": _factor(0.67, n), "weight": _factor(1.25, n)})
        elif fast_neg:
            hit("speed_limit")
        elif RX["slow"].search(n):
            m_slow = RX["slow"].search(n)
            if _negated_before(n, m_slow.start()) and not re.search(r"\bno rush\b", n):
                cl.intents.append(("fast", raw))          # "don't move slowly"
            else:
                hit("speed_limit")
        elif m_fast:
            if RX["finish"].search(n):
                hit("time")
            elif RX["move"].search(n):
                cl.intents.append(("fast", raw))
            else:
                hit("time")

    # -- smoothness
    if RX["smooth"].search(n):
        hit("smooth")
    if RX["smoother"].search(n):
        hit("smooth", scale={"weight": _factor(1.5, n)})

    # -- keep-out regions
    avoid = RX["avoid"].search(n)
    m_side = RX["stay_side"].search(n)
    if m_side:
        hit("keep_out", params={"region": "right" if m_side.group(1) == "left" else "left"})
    else:
        neg = bool(_NEG_RE.search(n))
        for region in REGIONS:
            m_reg = RX[region].search(n)
            if not m_reg:
                continue
            if avoid or (neg and RX["near"].search(n) and _negated_before(n, m_reg.start())):
                if region == "cupboard" and m_toss and not avoid:
                    continue
                hit("keep_out", params={"region": region})

    # -- height
    if RX["keep_low"].search(n):
        hit("height_max", scale={"max_height_m": 0.67} if re.search(r"\btoo high\b", n) else {})
    if RX["keep_high"].search(n) and not RX["keep_low"].search(n):
        hit("height_min", scale={"min_height_m": 1.5} if re.search(r"\btoo low\b", n) else {})
    if RX["higher"].search(n) and not RX["min_words"].search(n):
        hit("height_min", scale={"min_height_m": _factor(1.5, n)})
    if RX["lower_cmp"].search(n) and not RX["max_words"].search(n) and not RX["put_down"].search(n):
        hit("height_max", scale={"max_height_m": _factor(0.67, n)})

    # -- stages
    if RX["target"].search(n) or RX["put_down"].search(n) or RX["release"].search(n) or \
            (RX["on_table"].search(n) and RX["place_verb"].search(n)):
        hit("place")
    if RX["precise"].search(n) and not RX["more_precise"].search(n):
        hit("place", scale={"tolerance_m": 0.8})
    if RX["more_precise"].search(n) and not tighter_tilt:
        hit("place", scale={"tolerance_m": _factor(0.67, n), "weight": _factor(1.25, n)})
    if RX["less_precise"].search(n):
        hit("place", scale={"tolerance_m": _factor(1.5, n)})
    if RX["grasp"].search(n) and not gripper_ctx:
        hit("grasp")
    if RX["reach"].search(n):
        hit("reach")
    if RX["carry"].search(n):
        hit("carry")

    # -- numbers
    cl.hits = list(hits.values())
    _assign_numbers(cl, nums, [h.primitive for h in cl.hits] or prev_prims)

    if not cl.hits and not cl.intents and not cl.numbers_unassigned:
        cl.filler = not _content_words(n)
    return cl


def _assign_numbers(cl: _Clause, nums: dict, prims: list[str]) -> None:
    """Attach parsed numbers to the clause's primitives (``prims``: this clause's or the previous)."""
    n = cl.norm

    def get(prim: str, region: str | None = None) -> Hit:
        for h in cl.hits:
            if h.primitive == prim and (region is None or h.params.get("region") == region):
                return h
        h = Hit(prim, cl.text, mention=False)
        if region is not None:
            h.params["region"] = region
        cl.hits.append(h)
        return h

    for v, _pos, _txt in nums["angle"]:
        get("gripper_down" if "gripper_down" in prims else "upright").params[
            "max_angle_deg" if "gripper_down" in prims else "max_tilt_deg"] = v
    for v, _pos, _txt in nums["speed"]:
        if "gentle_release" in prims and re.search(r"\b(?:releas\w*|drop\w*|let go|land\w*|put|place|set)\b", n):
            get("gentle_release").params["release_speed_mps"] = v
        elif "no_toss" in prims and "speed_limit" not in prims and not RX["slow"].search(n):
            get("no_toss").params["max_free_speed_mps"] = v
        else:
            get("speed_limit").params["max_speed_mps"] = v
    for v, _pos, _txt in nums["time"]:
        get("time").params["deadline_s"] = v
    for v, pos, txt in nums["dist"]:
        before = n[max(0, pos - 30):pos]
        after = n[pos + len(txt):pos + len(txt) + 25]
        if any(p == "keep_out" for p in prims):
            for h in [h for h in cl.hits if h.primitive == "keep_out"] or [get("keep_out", "cupboard")]:
                if h.params.get("region", "cupboard") == "cupboard":
                    h.params["radius_m"] = v
                else:
                    h.params["boundary_m"] = v
            continue
        height_ctx = bool(RX["height"].search(n)) and not RX["target"].search(n) \
            or any(p in prims for p in ("height_min", "height_max"))
        if height_ctx:
            is_max = bool(RX["max_words"].search(before)) or (bool(_NEG_RE.search(before)) and
                                                              bool(RX["min_words"].search(before)))
            is_min = not is_max and (bool(RX["min_words"].search(before)) or
                                     bool(re.search(r"\b(?:lift\w*|rais\w*|clearance)\b", n)))
            if is_max or ("height_max" in prims and not is_min):
                get("height_max").params["max_height_m"] = v
                continue
            if is_min or "height_min" in prims:
                get("height_min").params["min_height_m"] = v
                continue
        if "place" in prims or RX["target"].search(n):
            qualified = re.search(r"\b(?:within|inside|less than|under|at most|no more than|no further than|"
                                  r"tolerance|accuracy|precision|error of|to)\W*$", before) or \
                re.search(r"^\W*(?:tolerance|accuracy|precision|or (?:less|closer|better))\b", after)
            complaint = re.search(r"^\s*(?:off|away|short|from|wide|too far|to the (?:left|right)|out)\b", after) \
                or RX["more_precise"].search(n)
            if complaint and not qualified:     # "it stops 5 cm off the mark": be more precise
                sc = get("place").scale
                sc["tolerance_m"] = min(sc.get("tolerance_m", 1.0), 0.67)
            else:
                get("place").params["tolerance_m"] = v
            continue
        cl.numbers_unassigned.append(txt.strip())


# ----------------------------------------------------------------------------------------------
# merging clauses into a spec
# ----------------------------------------------------------------------------------------------

_INTENT_OPPOSITE = {"flip": ("upright",), "toss": ("no_toss", "place", "gentle_release"), "fast": ("speed_limit",)}
_INTENT_TEXT = {"flip": "turning the cube over", "toss": "tossing the cube", "fast": "moving fast"}


def _analyse_text(text: str) -> list[_Clause]:
    clauses: list[_Clause] = []
    prev: list[str] = []
    for raw in _split_clauses(text):
        cl = _analyse(raw, prev)
        clauses.append(cl)
        if cl.hits:
            prev = [h.primitive for h in cl.hits]
    return clauses


def _apply_hit(spec: RewardSpec, h: Hit, emphasis: float = 1.0) -> Term | None:
    params = {k: v for k, v in h.params.items() if k == "region"}
    key = f"keep_out_{params.get('region', 'cupboard')}" if h.primitive == "keep_out" else h.primitive
    if not h.mention and not [k for k in h.params if k != "region"] and not spec.has(key):
        return None                 # a modifier ("gentler" -> lower the speed limit) of an absent term
    t = spec.ensure(h.primitive, source=h.phrase, **params)
    scaled = {}
    for k, f in h.scale.items():
        if k == "weight":
            t.weight *= f
        elif isinstance(t.params.get(k), (int, float)):
            scaled[k] = float(t.params[k]) * f
    for k, v in h.params.items():
        if k != "region":
            # a number bounds a comparative in the same clause: "more precisely, within 3 cm" when the
            # tolerance is already 3 cm still tightens it ("more" asks for a change); the number wins
            # when it asks for more than the comparative
            f = h.scale.get(k, 1.0)
            if k in scaled:
                v = min(float(v), scaled.pop(k)) if f < 1.0 else max(float(v), scaled.pop(k))
            t.params[k] = float(v)
    for k, v in scaled.items():
        t.params[k] = v
    if emphasis != 1.0:
        t.weight *= emphasis
    return t


def _rescale_stages_under_cap(spec: RewardSpec) -> None:
    """Feedback that raises a stage past its weight cap still shifts the stages' balance: all stage
    weights are divided by the overshoot, so their ratios are the ones asked for and the largest
    sits at its cap. (Clamping alone would undo a complaint about a stage the reflection had
    already raised to its cap, e.g. "put it down on the mark" with place at 4x nominal.) Progress
    is a sum of stage terms, and each constraint withholds a share of it, so only the stages'
    ratios and the success reward on top change."""
    stages = [t for t in spec.terms if PRIMITIVES[t.primitive].kind == "stage"]
    over = max((t.weight / (WEIGHT_RANGE[1] * t.nominal_weight) for t in stages), default=1.0)
    if over > 1.0:
        for t in stages:
            t.weight /= over
        spec.notes.append(f"feedback: stage weights divided by {over:.3g} to keep them under their cap")


def _check_heights(spec: RewardSpec) -> str | None:
    lo, hi = spec.param("height_min", "min_height_m"), spec.param("height_max", "max_height_m")
    if lo is not None and hi is not None and lo >= hi:
        return (f"the minimum carry height ({lo * 100:.3g} cm) is not below the maximum height "
                f"({hi * 100:.3g} cm)")
    return None


def _hit_key(h: Hit) -> str:
    return f"keep_out_{h.params.get('region', 'cupboard')}" if h.primitive == "keep_out" else h.primitive


def _merged_hits(clauses: list[_Clause]) -> list[tuple[Hit, bool]]:
    """One hit per term over all clauses (later numbers win; of repeated comparatives the strongest
    counts once), each with ``solo``: some clause mentioned it as its only primitive."""
    merged: dict[str, Hit] = {}
    solo: dict[str, bool] = {}
    for cl in clauses:
        n_mentions = sum(1 for x in cl.hits if x.mention)
        for h in cl.hits:
            key = _hit_key(h)
            m = merged.get(key)
            if m is None:
                m = merged[key] = Hit(h.primitive, h.phrase, dict(h.params), dict(h.scale), h.mention)
            else:
                m.params.update(h.params)
                m.mention = m.mention or h.mention
                for k, f in h.scale.items():
                    old = m.scale.get(k, 1.0)
                    m.scale[k] = f if abs(math.log(f)) > abs(math.log(old)) else old
            solo[key] = solo.get(key, False) or (h.mention and n_mentions <= 1)
    return [(h, solo[k]) for k, h in merged.items()]


def parse_instruction(text: str) -> RewardSpec:
    """Compile an instruction into a :class:`RewardSpec`; raise :class:`InstructionError` when it is
    empty, maps to nothing, or contradicts itself."""
    if not isinstance(text, str) or not text.strip():
        raise InstructionError("the instruction is empty; say what the robot should do, e.g. "
                               f"'{DEFAULT_INSTRUCTION}'")
    clauses = _analyse_text(text)
    spec = RewardSpec(instruction=text.strip())
    wanted: dict[str, str] = {}
    for cl in clauses:
        for h in cl.hits:
            if h.mention:
                wanted.setdefault(h.primitive, cl.text)
    problems = []
    for cl in clauses:
        for intent, phrase in cl.intents:
            for opp in _INTENT_OPPOSITE[intent]:
                if opp in wanted:
                    problems.append(f"'{phrase}' asks for {_INTENT_TEXT[intent]}, but '{wanted[opp]}' asks "
                                    f"for the opposite ({opp})")
                    break
    if problems:
        raise InstructionError("contradictory instruction: " + "; ".join(problems) +
                               ". Remove one of the conflicting phrases.")
    for h, _solo in _merged_hits(clauses):
        _apply_hit(spec, h)
    for cl in clauses:
        for intent, phrase in cl.intents:
            if intent == "fast":                # "move fast" (nothing asks for slow): a time term
                spec.ensure("time", source=phrase)
        spec.unmapped.extend(_clause_unmapped(cl))
    msg = _check_heights(spec)
    if msg:
        raise InstructionError(f"contradictory instruction: {msg}.")
    if not spec.terms:
        if spec.unmapped:
            raise InstructionError("could not map any part of the instruction to a reward primitive: " +
                                   "; ".join(repr(u) for u in spec.unmapped) + ". Known primitives: " +
                                   ", ".join(PRIMITIVES) + " (see docs/offline_author.md)")
        raise InstructionError(f"the instruction {text.strip()!r} says nothing the offline author can "
                               "turn into a reward")
    spec.clamp()
    spec.notes.append("instruction -> " + spec.describe())
    return spec


def _clause_unmapped(cl: _Clause) -> list[str]:
    out = []
    for intent, phrase in cl.intents:
        if intent == "fast":
            continue                            # handled as a time term below
        out.append(f"{phrase} (not supported: the offline author cannot reward {_INTENT_TEXT[intent]})")
    if cl.numbers_unassigned:
        out.append(f"{cl.text} (could not tell what {', '.join(cl.numbers_unassigned)} refers to)")
    if not cl.hits and not cl.intents and not cl.numbers_unassigned and not cl.filler:
        out.append(cl.text)
    return out


def _fingerprint(text: str) -> str:
    return re.sub(r"\s+", " ", text.strip().lower())[:300]


def apply_feedback(spec: RewardSpec, feedback: str) -> tuple[RewardSpec, list[str]]:
    """Revise ``spec`` with human feedback written in the instruction vocabulary; never raises.

    Returns the revised copy and the phrases that were not used (unmapped, or ignored because they
    contradict each other or ask for something the author cannot reward)."""
    spec = spec.copy()
    if not feedback or not feedback.strip():
        return spec, []
    fp = _fingerprint(feedback)
    if fp in spec.applied_feedback:
        return spec, []
    clauses = _analyse_text(feedback)
    unmapped: list[str] = []
    intents = {i for cl in clauses for i, _ in cl.intents}
    slower = any(h.primitive == "speed_limit" and h.mention for cl in clauses for h in cl.hits)
    conflict_fast = "fast" in intents and slower
    for cl in clauses:
        for intent, phrase in cl.intents:
            if intent == "fast" and not conflict_fast:
                t = spec.get("speed_limit")
                if t is not None:
                    t.params["max_speed_mps"] = float(t.params["max_speed_mps"]) * _factor(1.5, cl.norm)
                spec.ensure("time", source=phrase).weight *= FEEDBACK_EMPHASIS
                spec.notes.append(f"feedback '{phrase}': faster")
            elif intent == "fast":
                unmapped.append(f"feedback: {phrase} (ignored: contradicts the request to move slowly)")
            else:
                unmapped.append(f"feedback: {phrase} (not supported: the offline author cannot reward "
                                f"{_INTENT_TEXT[intent]})")
        if conflict_fast and any(h.primitive == "speed_limit" for h in cl.hits):
            unmapped.append(f"feedback: {cl.text} (ignored: contradicts the request to move fast)")
        for u in _clause_unmapped(cl):
            if not u.startswith(tuple(p for _, p in cl.intents)):
                unmapped.append("feedback: " + u)
    for h, solo in _merged_hits(clauses):
        if h.primitive == "speed_limit" and conflict_fast:
            continue
        emph = 1.0
        if h.mention and spec.has(_hit_key(h)) and (h.primitive not in ("reach", "grasp", "carry") or solo):
            emph = FEEDBACK_EMPHASIS        # a complaint about an existing term: it matters more
        _apply_hit(spec, h, emph)
    _rescale_stages_under_cap(spec)
    msg = _check_heights(spec)
    if msg:
        unmapped.append(f"feedback: {feedback.strip()} (height limits now conflict: {msg})")
    spec.clamp()
    spec.applied_feedback.append(fp)
    spec.notes.append(f"human feedback {feedback.strip()!r} -> " + spec.describe())
    return spec, unmapped


# ----------------------------------------------------------------------------------------------
# reflection
# ----------------------------------------------------------------------------------------------

FAILURE_KEYWORDS: tuple[tuple[tuple[str, ...], tuple[str, ...]], ...] = (
    (("tilt", "tip", "toppl", "upright", "fell_over", "knock", "orient"), ("upright",)),
    (("toss", "throw", "fling", "cupboard", "airborne"), ("no_toss",)),
    (("drop", "fell_off", "off_table", "fall"), ("place", "no_toss")),
    (("off_target", "miss", "far", "target", "misplac", "place"), ("place", "carry")),
    (("grasp", "pick", "reach"), ("reach", "grasp")),
    (("release", "held", "holding"), ("place",)),
    (("timeout", "time", "slow"), ("carry", "place")),
    (("speed", "fast"), ("speed_limit",)),
)


def failure_mode_primitives(name: str) -> tuple[str, ...]:
    """The primitives a failure mode's name points to (keyword match; () when unknown)."""
    n = name.lower()
    for keys, prims in FAILURE_KEYWORDS:
        if any(k in n for k in keys):
            return prims
    return ()


@dataclass
class Reflection:
    success: float | None = None
    place_success: float | None = None
    upright_success: float | None = None
    failure_modes: dict[str, float] = field(default_factory=dict)
    components: dict[str, dict[str, float]] = field(default_factory=dict)


def _num(s: str) -> float | None:
    try:
        v = float(s.rstrip("%"))
    except ValueError:
        return None
    if s.endswith("%"):
        v /= 100.0
    return v if math.isfinite(v) else None


def parse_reflection(text: str) -> Reflection:
    """Read the machine-readable lines of a reflection (see the module docstring); ignore the rest."""
    r = Reflection()
    for line in (text or "").splitlines():
        toks = re.sub(r"[:=,]", " ", line.strip().lstrip("-*> ").strip()).split()
        if not toks:
            continue
        key = toks[0].lower()
        if key in ("success", "place_success", "upright_success") and len(toks) >= 2:
            v = _num(toks[1])
            if v is not None:
                setattr(r, key, v)
        elif key == "failure_mode" and len(toks) >= 3:
            v = _num(toks[2])
            if v is not None:
                r.failure_modes[toks[1].lower()] = v
        elif key == "component" and len(toks) >= 4:
            v = _num(toks[3])
            if v is not None:
                r.components.setdefault(toks[1], {})[toks[2].lower()] = v
    return r


def revise_from_reflection(spec: RewardSpec, reflection: str) -> RewardSpec:
    """Revise weights from the reflection's statistics (rules in the module docstring)."""
    spec = spec.copy()
    r = parse_reflection(reflection)
    if r.success is not None and r.success >= 0.9:
        spec.notes.append(f"reflection: success {r.success:.2f} >= 0.9, weights kept")
        return spec
    changes = []
    for mode, rate in sorted(r.failure_modes.items(), key=lambda kv: (-kv[1], kv[0])):
        rate = min(max(rate, 0.0), 1.0)
        prims = failure_mode_primitives(mode)
        if rate < 0.05:
            continue
        if not prims:
            changes.append(f"failure mode {mode} not recognised")
            continue
        for p in prims:
            if p == "speed_limit" and not spec.has("speed_limit"):
                continue
            terms = spec.find(p) or [spec.ensure(p, source=f"reflection: {mode}")]
            for t in terms:
                t.weight *= 1.0 + rate
            changes.append(f"{mode} {rate:.2f}: {p} x{1 + rate:.2f}")
    if not r.failure_modes and r.place_success is not None and r.upright_success is not None:
        if r.upright_success < r.place_success - 0.1 and spec.has("upright"):
            spec.get("upright").weight *= 1.2
            changes.append("upright_success < place_success: upright x1.2")
        elif r.place_success < r.upright_success - 0.1 and spec.has("place"):
            spec.get("place").weight *= 1.2
            changes.append("place_success < upright_success: place x1.2")
    # the bottleneck stage: the first stage (reach -> grasp -> carry -> place) whose progress per unit
    # of weight is (nearly) as low as the lowest stage's. Only ratios are used, so per-step means and
    # per-episode sums both work.
    ratios = {}
    for name in STAGES:
        t, stats = spec.get(name), r.components.get(name, {})
        if t is not None and "mean" in stats and t.weight > 0:
            ratios[name] = max(stats["mean"], 0.0) / t.weight
    if ratios and min(ratios.values()) < 0.95 * max(ratios.values()):
        lowest = min(ratios.values())
        stuck = next(nm for nm in STAGES if nm in ratios and ratios[nm] <= 1.05 * lowest)
        spec.get(stuck).weight *= 1.25
        changes.append(f"bottleneck stage {stuck} (progress/weight {ratios[stuck]:.3g}, "
                       f"lowest {lowest:.3g}): x1.25")
    spec.clamp()
    if changes:
        spec.notes.append("reflection: " + "; ".join(changes))
    return spec


# ----------------------------------------------------------------------------------------------
# code generation
# ----------------------------------------------------------------------------------------------

def _f(x: float) -> str:
    s = f"{float(x):.6g}"
    return s if any(c in s for c in ".e") else s + ".0"


def _term_code(t: Term, spec: RewardSpec) -> list[str]:
    w, p, name = _f(t.weight), t.params, t.name
    k = _f(TERMINAL_PENALTY)
    if t.primitive == "reach":
        return [f"{name} = {w} * np.maximum(1.0 - np.tanh(d_eef / 0.05), np.maximum(held, placed))"]
    if t.primitive == "grasp":
        return [f"{name} = {w} * np.maximum(held, placed)"]
    if t.primitive == "carry":
        c = _f(p["clearance_m"])
        return [f"carry_z = {_f(CUBE_HALF)} + {c} * np.clip(d_xy / 0.1, 0.0, 1.0)",
                "d_carry = np.sqrt(np.square(d_xy) + np.square(height - carry_z))",
                # coarse to fine kernels: a gradient from anywhere on the table, precision near the pad
                "carry_score = 0.4 * (1.0 - np.tanh(d_carry / 0.3)) + 0.3 * (1.0 - np.tanh(d_carry / 0.1)) "
                "+ 0.3 * (1.0 - np.tanh(d_carry / 0.02))",
                # speed toward the carry point (over the pad, descending near it): the derivative of
                # d_carry, a dense signal however far away the cube is; it fades over the last 10 cm,
                # so the cube arrives slowly instead of being let go at speed and sliding past the pad
                "v = state[\"cube_linvel\"]",
                "v_toward = (to_target[:, 0] * v[:, 0] + to_target[:, 1] * v[:, 1] + (carry_z - height) * v[:, 2]) "
                "/ np.maximum(d_carry, 1e-6)",
                "approach = np.clip(v_toward / 0.2, -1.0, 1.0) * np.clip(d_carry / 0.1, 0.0, 1.0)",
                # credit for where the cube is, held or resting on the table: letting go near the pad
                # keeps it, so holding on is never worth more than putting the cube down
                "resting = on_table * (cube_speed < 0.1)",
                f"{name} = {w} * (np.maximum(np.maximum(held, resting) * carry_score, placed) + held * approach)"]
    if t.primitive == "place":
        tol = _f(p["tolerance_m"])
        miss_scale = _f(max(TASK_PLACE_TOLERANCE - p["tolerance_m"], 0.005))
        stage_sum = _f(sum(tt.weight for tt in spec.terms if PRIMITIVES[tt.primitive].kind == "stage"))
        tilt_ok = (f"1.0 * (max_tilt <= {_f(math.radians(spec.param('upright', 'max_tilt_deg')))})"
                   if spec.has("upright") else "1.0")
        return [f"place_score = contact_free * on_table * np.exp(-d_xy / {tol}) * (0.5 + 0.5 * at_rest)",
                # letting go is a two-step skill PPO does not find by chance: open the gripper with
                # the cube on the pad, then lift the hand clear (a finger still touching the cube
                # keeps pushing it). Each step earns a share of the place reward on the way
                f"on_pad = on_table * (d_xy <= {tol})",
                "let_go = on_pad * (1.0 - contact_free) * 0.5 * (1.0 - state[\"action\"][:, 6])",
                "lift_off = on_pad * (state[\"gripper_cmd\"] <= 0.0) * "
                "np.clip((0.02 - state[\"eef_to_cube\"][:, 2]) / 0.04, 0.0, 1.0)",
                f"within = np.clip(1.0 - (d_xy - {tol}) / {miss_scale}, 0.0, 1.0)",
                # the episode ends here: pay the progress reward of every step it gives up, so
                # finishing sooner is always better than lingering near the pad
                f"finished = ends_placed * within * {tilt_ok}",
                f"{name} = {w} * (np.maximum(0.5 * (let_go + lift_off), place_score)) "
                f"+ finished * ({stage_sum} * remaining + {w} * {k}) - off_table * {w} * {k}"]
    if t.primitive == "upright":
        lim = _f(math.radians(p["max_tilt_deg"]))
        # tilt while the cube is in hand is what the policy controls; a cube that tipped after it was
        # let go loses the success bonus (and pays a terminal penalty if placed) but no progress, so
        # PPO keeps trying releases and learns the gentle ones instead of learning never to let go
        return [f"tilt_soft = np.clip((tilt - 0.5 * {lim}) / (0.5 * {lim}), 0.0, 1.0)",
                f"violated = 1.0 * (max_tilt > {lim})",
                f"v_{name} = held * tilt_soft"]
    if t.primitive == "no_toss":
        v = _f(p["max_free_speed_mps"])
        return ["airborne = free * contact_free * np.clip((height - 0.045) / 0.1, 0.0, 1.0)",
                f"flung = free * np.clip((cube_speed - {v}) / 0.3, 0.0, 1.0) * (1.0 - np.exp(-np.square(d_xy / 0.1)))",
                f"v_{name} = np.maximum(np.maximum(airborne, flung), 1.0 * (state[\"cube_in_cupboard\"] > 0.5))"]
    if t.primitive == "gentle_release":
        v = _f(p["release_speed_mps"])
        return ["near_target = np.exp(-np.square(d_xy / 0.06))",
                f"hard_landing = np.clip((cube_speed - {v}) / {v}, 0.0, 1.0)",
                "falling = contact_free * np.clip((height - 0.035) / 0.05, 0.0, 1.0)",
                f"v_{name} = free * near_target * np.maximum(hard_landing, falling)"]
    if t.primitive == "speed_limit":
        v = _f(p["max_speed_mps"])
        return ["eef_speed = np.linalg.norm(state[\"eef_linvel\"], axis=-1)",
                f"v_{name} = np.clip((eef_speed - {v}) / {v}, 0.0, 1.0)"]
    if t.primitive == "smooth":
        return ["rate = np.linalg.norm(state[\"action\"][:, :6] - state[\"prev_action\"][:, :6], axis=-1)",
                f"v_{name} = np.clip(rate / {_f(p['rate_scale'])}, 0.0, 1.0)"]
    if t.primitive == "height_max":
        return [f"v_{name} = np.clip((height - {_f(p['max_height_m'])}) / 0.05, 0.0, 1.0)"]
    if t.primitive == "height_min":
        h = _f(max(p["min_height_m"], 0.01))
        return [f"v_{name} = held * (1.0 - np.exp(-np.square(d_xy / 0.08))) * "
                f"np.clip(({h} - height) / {h}, 0.0, 1.0)"]
    if t.primitive == "keep_out":
        region = p.get("region", "cupboard")
        if region == "cupboard":
            r = _f(p["radius_m"])
            return ["d_cup_eef = np.linalg.norm(state[\"eef_pos\"] - state[\"cupboard_pos\"], axis=-1)",
                    "d_cup_cube = np.linalg.norm(state[\"cube_pos\"] - state[\"cupboard_pos\"], axis=-1)",
                    f"v_{name} = np.clip(({r} - np.minimum(d_cup_eef, d_cup_cube)) / {r}, 0.0, 1.0)"]
        b = _f(p["boundary_m"])
        sign = "" if region == "left" else "-"
        return [f"side_y = np.maximum({sign}state[\"eef_pos\"][:, 1], {sign}state[\"cube_pos\"][:, 1])",
                f"v_{name} = np.clip((side_y - {b}) / 0.1, 0.0, 1.0)"]
    if t.primitive == "gripper_down":
        a = _f(math.radians(p["max_angle_deg"]))
        return ["q = state[\"eef_quat\"]",
                "tool_z = 1.0 - 2.0 * (np.square(q[:, 1]) + np.square(q[:, 2]))",
                "off_down = np.arccos(np.clip(-tool_z, -1.0, 1.0))",
                f"v_{name} = np.clip((off_down - {a}) / {a}, 0.0, 1.0)"]
    if t.primitive == "time":
        dl = float(p.get("deadline_s") or 0.0)
        steps = f"{_f(dl * CONTROL_HZ)} + 0.0 * state[\"horizon\"]" if dl > 0 else "np.maximum(state[\"horizon\"], 1.0)"
        return [f"deadline = {steps}",
                f"v_{name} = (1.0 - placed) * np.clip(state[\"step\"] / deadline, 0.0, 1.0)"]
    raise ValueError(f"no code template for primitive {t.primitive!r}")


_PREAMBLE = """\
    to_target = state["cube_to_target"]
    d_xy = np.sqrt(np.square(to_target[:, 0]) + np.square(to_target[:, 1]))
    d_eef = np.linalg.norm(state["eef_to_cube"], axis=-1)
    height = state["cube_height"]
    tilt = state["cube_tilt"]
    max_tilt = state["max_tilt"]
    cube_speed = np.linalg.norm(state["cube_linvel"], axis=-1)
    spin = np.linalg.norm(state["cube_angvel"], axis=-1)
    held = 1.0 * (state["grasped"] > 0.5)
    free = 1.0 - held
    contact_free = 1.0 * (state["finger_contacts"] < 0.5)
    on_table = 1.0 * (np.abs(height - {half}) < 0.01)
    at_rest = np.exp(-cube_speed / 0.05)
    # credit for a cube left on the pad: the stage rewards stay full once it lies within the
    # tolerance, so opening the gripper there never earns less than holding on
    placed = free * on_table * np.exp(-np.square(np.maximum(d_xy - {tol}, 0.0) / {tol}))
    # the env ends the episode on these (PickPlaceUpright: placed at the pad; or cube off the table)
    ends_placed = contact_free * (np.abs(height - {half}) < {on_tab}) * (d_xy <= {task_tol}) * \\
        (cube_speed < {rest_v}) * (spin < {rest_w})
    off_table = 1.0 * (height < -0.04)
    remaining = np.maximum(state["horizon"] - state["step"], 0.0)
"""


def spec_to_code(spec: RewardSpec) -> str:
    """Generate ``compute_reward`` source for ``spec`` (components named after the terms)."""
    if not spec.terms:
        raise ValueError("the spec has no terms")
    tol = spec.param("place", "tolerance_m") or PRIMITIVES["place"].params["tolerance_m"]
    instr = re.sub(r"[\x00-\x1f\x7f]+", " ", spec.instruction)[:300]
    lines = [
        "# Reward generated by PRISM's offline author (deterministic template compiler).",
        f"# instruction: {instr}",
        "# Task stages earn a bounded progress reward (>= 0); constraints are bounded costs (<= 0). The",
        "# episode ends when the cube is placed, so a placement that meets the request also earns the",
        "# progress of every step it gives up. The sparse success reward is added on top.",
        "# Terms (primitives of docs/offline_author.md):",
    ]
    for t in spec.terms:
        ps = ", ".join(f"{k}={_fmt_param(v)}" for k, v in sorted(t.params.items()))
        lines.append(f"#   {t.name}: weight {t.weight:.4g}{' (' + ps + ')' if ps else ''}")
    lines.append(SPEC_MARKER + json.dumps(spec.to_dict(), sort_keys=True, separators=(",", ":"),
                                          ensure_ascii=True))
    lines.append("")
    lines.append("")
    lines.append("def compute_reward(state):")
    lines.append('    """Returns (reward, components); components sum to the reward."""')
    lines.append(_PREAMBLE.format(half=_f(CUBE_HALF), tol=_f(tol), on_tab=_f(TASK_ON_TABLE),
                                  task_tol=_f(TASK_PLACE_TOLERANCE), rest_v=_f(TASK_REST_LINVEL),
                                  rest_w=_f(TASK_REST_ANGVEL)).rstrip("\n"))
    stages = [t for t in spec.terms if PRIMITIVES[t.primitive].kind == "stage"]
    constraints = [t for t in spec.terms if PRIMITIVES[t.primitive].kind == "constraint"]
    for t in stages:
        lines.append(f"    # {t.name}")
        lines.extend("    " + ln for ln in _term_code(t, spec))
    if stages and constraints:
        lines.append("    # task progress this step; each constraint below withholds a share of it")
        lines.append("    progress = np.maximum(" + " + ".join(t.name for t in stages) + ", 0.0)")
    for t in constraints:
        lines.append(f"    # {t.name}: its violation in [0, 1]")
        lines.extend("    " + ln for ln in _term_code(t, spec))
    # placing a cube that tipped over: a one-time penalty, whatever else the constraints do
    terminal = {t.name: f" - {_f(t.weight)} * {_f(TERMINAL_PENALTY)} * violated * ends_placed"
                for t in constraints if t.primitive == "upright"}
    if constraints and not stages:      # nothing to withhold: the constraints are plain costs
        for t in constraints:
            lines.append(f"    {t.name} = -{_f(t.weight)} * v_{t.name}{terminal.get(t.name, '')}")
    elif constraints:
        # share of the progress withheld per unit of violation: w / (w + 0.5), and never more than
        # MAX_WITHHELD in total, so a policy that tries and breaks a constraint still beats one that
        # never touches the cube (costs that outgrow progress teach PPO to idle)
        gains = {t.name: _f(t.weight / (t.weight + 0.5)) for t in constraints}
        lines.append("    share = " + " + ".join(f"{gains[t.name]} * v_{t.name}" for t in constraints))
        lines.append(f"    withheld = progress * np.minimum(1.0, {_f(MAX_WITHHELD)} / np.maximum(share, 1e-9))")
        for t in constraints:
            lines.append(f"    {t.name} = -{gains[t.name]} * v_{t.name} * withheld{terminal.get(t.name, '')}")
    names = [t.name for t in spec.terms]
    lines.append("    components = {" + ", ".join(f'"{n}": {n}' for n in names) + "}")
    lines.append("    reward = " + " + ".join(names))
    lines.append("    return reward, components")
    return "\n".join(lines) + "\n"


def spec_from_code(code: str) -> RewardSpec | None:
    """The spec embedded in code generated by :func:`spec_to_code` (None when absent or unreadable)."""
    if not code:
        return None
    for line in code.splitlines():
        if line.startswith(SPEC_MARKER):
            try:
                d = json.loads(line[len(SPEC_MARKER):])
                if d.get("version") != SPEC_VERSION:
                    return None
                return RewardSpec.from_dict(d)
            except (ValueError, KeyError, TypeError):
                return None
    return None


# ----------------------------------------------------------------------------------------------
# candidates
# ----------------------------------------------------------------------------------------------

# (label, constraint weight factor, stage weight factor, threshold factor (<1 = stricter), place factor)
VARIATIONS: tuple[tuple[str, float, float, float, float], ...] = (
    ("nominal", 1.0, 1.0, 1.0, 1.0),
    ("constraints x1.5", 1.5, 1.0, 1.0, 1.0),
    ("task progress x1.5", 1.0, 1.5, 1.0, 1.0),
    ("stricter thresholds x0.75", 1.0, 1.0, 0.75, 1.0),
    ("constraints x0.67", 0.67, 1.0, 1.0, 1.0),
    ("looser thresholds x1.33", 1.0, 1.0, 1.33, 1.0),
    ("placement x2", 1.0, 1.0, 1.0, 2.0),
    ("constraints x1.5, stricter thresholds x0.75", 1.5, 1.0, 0.75, 1.0),
)
_STRICT_SMALLER = ("tolerance_m", "max_tilt_deg", "max_speed_mps", "release_speed_mps", "max_angle_deg",
                   "max_free_speed_mps")


def _variation(i: int) -> tuple[str, float, float, float, float]:
    if i < len(VARIATIONS):
        return VARIATIONS[i]
    j = i - len(VARIATIONS)
    cw = 1.25 ** ((j % 5) - 2)
    sw = 1.25 ** (((j // 5) % 3) - 1)
    th = 0.9 ** (((j // 15) % 3) - 1)
    return (f"grid {j}: constraints x{cw:.3g}, progress x{sw:.3g}, thresholds x{th:.3g}", cw, sw, th, 1.0)


def vary_spec(spec: RewardSpec, i: int) -> tuple[RewardSpec, str]:
    """Deterministic variation ``i`` of ``spec`` (0 = unchanged) and its label."""
    label, cw, sw, th, pw = _variation(i)
    out = spec.copy()
    for t in out.terms:
        kind = PRIMITIVES[t.primitive].kind
        t.weight *= cw if kind == "constraint" else sw
        if t.primitive == "place":
            t.weight *= pw
        for k in list(t.params):
            if k in _STRICT_SMALLER:
                t.params[k] = float(t.params[k]) * th
            elif k == "radius_m":
                t.params[k] = float(t.params[k]) / th
    out.clamp()
    return out, label


class OfflineAuthor:
    """Deterministic :class:`~prism.personalize.types.RewardAuthor` (the default; no network)."""

    name = "offline"

    def __init__(self, max_candidates: int = 16):
        self.max_candidates = max_candidates
        # human feedback seen so far, per instruction: re-applied (idempotently) on every proposal, so
        # it survives iterations whose candidates did not become the best (whose code carries the spec)
        self.feedback_memory: dict[str, list[str]] = {}

    def propose(self, request: AuthorRequest) -> AuthorReply:
        """K deterministic candidates; raises :class:`InstructionError` for a bad instruction."""
        base = parse_instruction(request.instruction)
        notes: list[str] = []
        prev = spec_from_code(request.previous_best_code)
        same = prev is not None and prev.same_instruction(base.instruction)
        memory = self.feedback_memory.setdefault(_sha1(base.instruction), [])
        if request.errors:
            spec = base.copy()
            notes.append(f"{len(request.errors)} error(s) in the previous attempt: back to the nominal "
                         "weights")
            if same:
                memory[:0] = [fb for fb in prev.applied_feedback if fb not in memory]
        else:
            spec = prev if same else base.copy()
            if same:
                notes.append("starting from the previous best candidate's spec")
            if request.reflection and request.reflection.strip():
                spec = revise_from_reflection(spec, request.reflection)
        for fb in memory:                       # earlier feedback (no-op where the spec has it)
            spec, _ = apply_feedback(spec, fb)
        fb_unmapped: list[str] = []
        if request.human_feedback and request.human_feedback.strip():
            spec, fb_unmapped = apply_feedback(spec, request.human_feedback)
            fp = _fingerprint(request.human_feedback)
            if fp not in memory:
                memory.append(fp)
        spec.instruction = base.instruction
        spec.instruction_sha1 = ""
        spec.unmapped = list(base.unmapped)
        k = max(1, min(int(request.num_candidates or 1), self.max_candidates))
        cands = []
        revision_notes = [n for n in spec.notes if not n.startswith("instruction ->")][-3:]
        for i in range(k):
            s, label = vary_spec(spec, i)
            code = spec_to_code(s)
            rationale = (f"offline author, candidate {i} ({label}), iteration {request.iteration}: "
                         + s.describe())
            extra = notes + revision_notes
            if extra:
                rationale += ". " + ". ".join(extra)
            if base.unmapped or fb_unmapped:
                rationale += ". Not mapped: " + "; ".join(base.unmapped + fb_unmapped)
            cands.append(RewardCandidate(code=code, author=self.name, rationale=rationale,
                                         unmapped=list(base.unmapped) + list(fb_unmapped)))
        return AuthorReply(candidates=cands)


# ----------------------------------------------------------------------------------------------
# documentation
# ----------------------------------------------------------------------------------------------

def vocabulary_markdown() -> str:
    """The primitive vocabulary as a Markdown table (docs/offline_author.md embeds a copy)."""
    rows = ["| primitive | kind | nominal weight | parameters | what it costs | example phrases |",
            "|---|---|---|---|---|---|"]
    for p in PRIMITIVES.values():
        ps = ", ".join(f"`{k}`={_fmt_param(v)}" for k, v in p.params.items()) or "-"
        ex = "; ".join(f"*{e}*" for e in p.examples)
        rows.append(f"| `{p.name}` | {p.kind} | {p.weight:g} | {ps} | {p.summary} | {ex} |")
    return "\n".join(rows) + "\n"
