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
from prism.tasks.specs import TOSS_HEIGHT
from prism.tasks.state_api import CONTROL_HZ, CUBE_HALF

__all__ = [
    "InstructionError", "Primitive", "PRIMITIVES", "Term", "RewardSpec", "Reflection",
    "parse_instruction", "apply_feedback", "parse_reflection", "revise_from_reflection",
    "spec_to_code", "spec_from_code", "vary_spec", "VARIATIONS", "OfflineAuthor",
    "vocabulary_markdown", "failure_mode_primitives", "FAILURE_KEYWORDS", "DEFAULT_INSTRUCTION",
    "SPEC_MARKER",
]

from prism.errors import InstructionError  # noqa: F401
from prism.personalize.language import _fingerprint, apply_feedback, parse_instruction, rescale_stages_under_cap  # noqa: F401
from prism.personalize.vocabulary import (DEFAULT_INSTRUCTION, MAX_WITHHELD, ORDER, PARAM_BOUNDS,  # noqa: F401
                                          PRIMITIVES, SPEC_MARKER, SPEC_VERSION, STAGES, TASK_ON_TABLE,
                                          TASK_PLACE_TOLERANCE, TASK_REST_ANGVEL, TASK_REST_LINVEL,
                                          TERMINAL_PENALTY, WEIGHT_RANGE, FEEDBACK_EMPHASIS, Primitive, RewardSpec, Term, _fmt_param,
                                          _sha1, make_term)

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
    """The primitives a failure mode's name points to (keyword match; () when unknown).
    ``violated_<constraint>`` (an intent's constraint) points to that constraint's term."""
    n = name.lower()
    if n.startswith("violated_"):
        from prism.intent.parse import PRIMITIVE_TO_CONSTRAINT
        kind = n.removeprefix("violated_")
        kind = "keep_out" if kind.startswith("keep_out") else kind
        for prim, (k, _fields) in PRIMITIVE_TO_CONSTRAINT.items():
            if k == kind:
                return (prim,)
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
        if len(prims) == 1 and PRIMITIVES[prims[0]].kind == "stage":
            # a failure one stage alone is to blame for (the cube held on the goal: the place stage's
            # letting go) shifts the stages' balance even where that stage sits at its cap
            rescale_stages_under_cap(spec)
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


# Constraint costs saturate at 1 (a full violation); beyond that they keep a smaller slope up to
# 1 + 2 * BEYOND_LIMIT, so a policy far outside a limit still sees which way is better. Without it a
# constraint a person adds after the policy learned to break it by a wide margin gives no gradient.
BEYOND_LIMIT = 0.5


def _threshold_kind(primitive: str, region: str = "cupboard") -> str:
    """The key of :data:`REWARD_MARGIN`: the primitive, with keep-out split into the cupboard's
    zone and a table side (their thresholds differ in kind)."""
    if primitive != "keep_out":
        return primitive
    return "keep_out_cupboard" if region == "cupboard" else "keep_out_side"


def _term_bounds(t: Term) -> list[tuple[str, str, str, float, str]]:
    """What a constraint term's success bounds, mirroring ``holds`` of its constraint in
    :mod:`prism.intent.schema`: for each threshold, (its parameter, the state value the intent
    compares, the comparison that holds, the factor from the parameter's units to the value's (-1
    for the right side: y < -boundary), the key of :data:`_FINISH_RAMP`). Every-step constraints
    compare an episode aggregate; those checked at the end are known when the episode finishes
    (the carry's highest point, the step it ended at, how the cube was let go). Empty for a term
    no constraint measures."""
    from prism.intent.parse import PRIMITIVE_TO_CONSTRAINT
    from prism.intent.schema import CONSTRAINT_TYPES
    if t.primitive not in PRIMITIVE_TO_CONSTRAINT:
        return []
    if t.primitive == "keep_out":
        region = t.params.get("region", "cupboard")
        return [{"cupboard": ("radius_m", 'state["min_cupboard_dist"]', ">=", 1.0, "keep_out_cupboard"),
                 "left": ("boundary_m", 'state["max_side_y"]', "<=", 1.0, "keep_out_side"),
                 "right": ("boundary_m", 'state["min_side_y"]', ">=", -1.0, "keep_out_side")}[region]]  # y < -boundary
    if t.primitive == "time":
        return [("deadline_s", 'state["step"]', "<=", float(CONTROL_HZ), "time")] \
            if float(t.params.get("deadline_s") or 0.0) > 0.0 else []
    if t.primitive == "gentle_release":
        return [("release_speed_mps", 'state["max_release_speed"]', "<=", 1.0, "gentle_release_speed"),
                ("drop_height_m", 'state["max_release_height"]', "<=", 1.0, "gentle_release_drop")]
    cls = CONSTRAINT_TYPES[PRIMITIVE_TO_CONSTRAINT[t.primitive][0]]
    aggregate = getattr(cls, "aggregate", "")
    fields = PRIMITIVE_TO_CONSTRAINT[t.primitive][1]
    if not aggregate or len(fields) != 1:
        return []
    value = "max_tilt" if aggregate == "max_tilt" else f'state["{aggregate}"]'
    param = next(iter(fields))
    return [(param, value, "<=" if cls.stricter < 0 else ">=", math.pi / 180.0 if param.endswith("_deg") else 1.0,
             t.primitive)]


def _limit_key(t: Term, i: int, param: str) -> str:
    """The key of ``spec.limits`` for a term's ``i``-th threshold in :func:`_term_bounds`: the term's
    name for its first, ``name.param`` for another (a gentle release's drop height)."""
    return t.name if i == 0 else f"{t.name}.{param}"


# How far past a constraint's threshold the finish's share falls to zero, in the state value's
# units (radians, control steps): the span over which the constraint's own cost grows, so a
# placement a little over a cap still pays most of the finish, and more the closer it stayed.
# None: the threshold itself. Upright is a step: its cost already grows from half the limit. A
# placement lets go of a cube still moving at 0.12-0.29 m/s (5th-95th percentile, a trained
# placement policy): over a 0.1 m/s limit, a ramp of the limit itself would pay those nothing, the
# step gate that kept a no-lift policy from ever placing; 0.4 m/s still pays them most of it.
_FINISH_RAMP: dict[str, float | None] = {"upright": 0.0, "height_max": 0.05, "height_min": 0.05,
                                         "speed_limit": None, "gripper_down": None, "keep_out_cupboard": None,
                                         "keep_out_side": 0.1, "time": None, "gentle_release_speed": 0.4,
                                         "gentle_release_drop": 0.02}


def constraints_held(spec: RewardSpec) -> str:
    """Code for the share of a finish an episode earns from the constraints the intent measures:
    1.0 while each has held at the intent's own threshold (``spec.limits``; the term's parameter
    without one), falling linearly to 0 over :data:`_FINISH_RAMP` past it, the product over the
    constraints. Paying a full finish after the cube went over a height cap teaches the policy
    that the cap costs a few steps' progress and nothing more; paying none makes a placement just
    over the cap worth no more than never placing."""
    parts = []
    for t in spec.terms:
        for i, (param, value, op, unit, ramp_key) in enumerate(_term_bounds(t)):
            limit = float(spec.limits.get(_limit_key(t, i, param), t.params[param])) * unit
            ramp = _FINISH_RAMP[ramp_key]
            ramp = abs(limit) if ramp is None else ramp
            if ramp <= 0.0:
                parts.append(f"1.0 * ({value} {op} {_f(limit)})")
                continue
            excess = f"{value} - {_f(limit)}" if op == "<=" else f"{_f(limit)} - {value}"
            parts.append(f"np.clip(1.0 - ({excess}) / {_f(ramp)}, 0.0, 1.0)")
        if t.primitive == "no_toss":    # NoToss holds on a flag, not a threshold: a tossed cube earns no finish
            parts.append('1.0 * (state["ever_tossed"] < 0.5)')
    return " * ".join(parts) if parts else "1.0"


def _graded(ratio: str) -> str:
    """A violation in [0, 1 + 2 * BEYOND_LIMIT] from ``ratio`` (0 at the limit, 1 at full violation)."""
    return f"(np.clip({ratio}, 0.0, 1.0) + {_f(BEYOND_LIMIT)} * np.clip({ratio} - 1.0, 0.0, 2.0))"


def _region_goal(spec: RewardSpec) -> bool:
    return (spec.goal or {}).get("kind") == "place_in_region"


def _picked_up(spec: RewardSpec) -> str:
    """The factor a table-half goal puts on credit for where the cube lies: the half is wide, and a
    cube never picked up would earn it where it started."""
    return ' * (state["ever_grasped"] > 0.5)' if _region_goal(spec) else ""


def _term_code(t: Term, spec: RewardSpec) -> list[str]:
    w, p, name = _f(t.weight), t.params, t.name
    k = _f(TERMINAL_PENALTY)
    if t.primitive == "reach":
        return [f"{name} = {w} * np.maximum(1.0 - np.tanh(d_eef / 0.05), np.maximum(held, placed))"]
    if t.primitive == "grasp":
        return [f"{name} = {w} * np.maximum(held, placed)"]
    if t.primitive == "carry":
        clearance = float(p["clearance_m"])
        if spec.has("height_min"):      # nor below the carry height asked for, into its cost
            clearance = max(clearance, float(spec.param("height_min", "min_height_m")) - CUBE_HALF)
        if spec.has("height_max"):      # the carry never aims above the height cap, into its cost
            cap = float(spec.param("height_max", "max_height_m"))
            clearance = min(clearance, max(cap - CUBE_HALF, 0.0))
        c = _f(clearance)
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
                "resting = on_table * (cube_speed < 0.1)" + _picked_up(spec),
                f"{name} = {w} * (np.maximum(np.maximum(held, resting) * carry_score, placed) + held * approach)"]
    if t.primitive == "place":
        tol = _f(p["tolerance_m"])
        miss_scale = _f(max(TASK_PLACE_TOLERANCE - p["tolerance_m"], 0.005))
        stage_sum = _f(sum(tt.weight for tt in spec.terms if PRIMITIVES[tt.primitive].kind == "stage"))
        return [f"place_score = contact_free * on_table * np.exp(-d_xy / {tol}) * (0.5 + 0.5 * at_rest){_picked_up(spec)}",
                # letting go is a two-step skill PPO does not find by chance: open the gripper with
                # the cube on the pad, then lift the hand clear (a finger still touching the cube
                # keeps pushing it). Each step earns a share of the place reward on the way
                f"on_pad = on_table * (d_xy <= {tol})",
                "let_go = on_pad * (1.0 - contact_free) * 0.5 * (1.0 - state[\"action\"][:, 6])",
                "lift_off = on_pad * (state[\"gripper_cmd\"] <= 0.0) * "
                "np.clip((0.02 - state[\"eef_to_cube\"][:, 2]) / 0.04, 0.0, 1.0)",
                ("within = 1.0" if _region_goal(spec) else
                 f"within = np.clip(1.0 - (d_xy - {tol}) / {miss_scale}, 0.0, 1.0)"),
                # the episode ends here: pay the progress reward of every step it gives up, so
                # finishing sooner is always better than lingering near the pad
                f"finished = ends_placed * within * {constraints_held(spec)}",
                f"{name} = {w} * (np.maximum(0.5 * (let_go + lift_off), place_score)) "
                f"+ finished * ({stage_sum} * remaining + {w} * {k}) - off_table * {w} * {k}"]
    if t.primitive == "toss":
        stage_sum = _f(sum(tt.weight for tt in spec.terms if PRIMITIVES[tt.primitive].kind == "stage"))
        return ["cup_goal = state[\"cupboard_pos\"] + np.array([0.0, 0.0, " + _f(CUBE_HALF) + "])",
                "d_cup = np.linalg.norm(state[\"cube_pos\"] - cup_goal, axis=-1)",
                "toward_cup = 1.0 - np.tanh(d_cup / 0.2)",
                f"finished = ends_placed * {constraints_held(spec)}",
                f"{name} = {w} * np.maximum(np.maximum(held, free * (height > 0.035)) * toward_cup, placed) "
                f"+ finished * ({stage_sum} * remaining + {w} * {k})"]
    if t.primitive == "upright":
        lim = _f(math.radians(p["max_tilt_deg"]))
        # tilt while the cube is in hand is what the policy controls; a cube that tipped after it was
        # let go loses the success bonus (and pays a terminal penalty if placed) but no progress, so
        # PPO keeps trying releases and learns the gentle ones instead of learning never to let go
        # graded beyond the limit too: a policy that already tilts every cube by 30 degrees (a
        # constraint added by feedback after it learned to) still gets a gradient back toward it
        return [f"tilt_soft = np.clip((tilt - 0.5 * {lim}) / (0.5 * {lim}), 0.0, 1.0) "
                f"+ {_f(BEYOND_LIMIT)} * np.clip((tilt - {lim}) / 0.5, 0.0, 2.0)",
                f"violated = 1.0 * (max_tilt > {lim})",
                f"v_{name} = held * tilt_soft"]
    if t.primitive == "no_toss":
        v = _f(p["max_free_speed_mps"])
        toss_h = _f(TOSS_HEIGHT)
        # a fast free cube costs away from the target at any height, and at the target too once it
        # is above the toss height: the success check counts a fast drop onto the pad as a toss
        return [f"airborne = free * contact_free * np.clip((height - {toss_h}) / 0.1, 0.0, 1.0)",
                f"lifted = np.clip((height - {_f(TOSS_HEIGHT - 0.01)}) / 0.01, 0.0, 1.0)",
                f"flung = free * np.clip((cube_speed - {v}) / 0.3, 0.0, 1.0) * "
                f"np.maximum(1.0 - np.exp(-np.square(d_xy / 0.1)), lifted)",
                f"v_{name} = np.maximum(np.maximum(airborne, flung), 1.0 * (state[\"cube_in_cupboard\"] > 0.5))"]
    if t.primitive == "gentle_release":
        v = _f(p["release_speed_mps"])
        return ["near_target = np.exp(-np.square(d_xy / 0.06))",
                f"hard_landing = np.clip((cube_speed - {v}) / {v}, 0.0, 1.0)",
                f"falling = contact_free * np.clip((height - {_f(CUBE_HALF + 0.5 * p['drop_height_m'])}) / 0.05, 0.0, 1.0)",
                f"v_{name} = free * near_target * np.maximum(hard_landing, falling)"]
    if t.primitive == "speed_limit":
        v = _f(p["max_speed_mps"])
        return ["eef_speed = np.linalg.norm(state[\"eef_linvel\"], axis=-1)",
                f"v_{name} = {_graded(f'(eef_speed - {v}) / {v}')}"]
    if t.primitive == "smooth":
        return ["rate = np.linalg.norm(state[\"action\"][:, :6] - state[\"prev_action\"][:, :6], axis=-1)",
                f"v_{name} = np.clip(rate / {_f(p['rate_scale'])}, 0.0, 1.0)"]
    if t.primitive == "height_max":
        hmax = _f(p["max_height_m"])
        return [f"v_{name} = {_graded(f'(height - {hmax}) / 0.05')}"]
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
                f"v_{name} = {_graded(f'(off_down - {a}) / {a}')}"]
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


# where the stages carry the cube for a table-half goal: a point well inside that half, reachable
REGION_TARGETS = {"left": (0.40, 0.15), "right": (0.45, -0.32), "front": (0.28, -0.12), "back": (0.66, -0.12)}


def _region_test(region: str) -> str:
    """prism.intent.schema.in_table_region as generated code."""
    from prism.intent.schema import TABLE_CENTRE_XY
    axis, op = {"left": (1, ">"), "right": (1, "<"), "front": (0, "<"), "back": (0, ">")}[region]
    return f'state["cube_pos"][:, {axis}] {op} {_f(TABLE_CENTRE_XY[axis])}'


def _goal_lines(goal: dict) -> list[str]:
    """Preamble lines that redefine where the cube goes and when it counts as delivered, for goals
    other than the target pad (the preamble's defaults)."""
    rest = f"(cube_speed < {_f(TASK_REST_LINVEL)}) * (spin < {_f(TASK_REST_ANGVEL)})"
    if goal.get("kind") == "toss_into_cupboard":
        return ["    # the goal: the cube at rest inside the cupboard",
                "    in_cup = 1.0 * (state[\"cube_in_cupboard\"] > 0.5)",
                "    placed = in_cup",
                f"    ends_placed = in_cup * {rest}"]
    if goal.get("kind") == "place_in_region":
        region = goal.get("region", "left")
        gx, gy = REGION_TARGETS[region]
        return [f"    # the goal: the cube placed at rest on the {region} half of the table; the stages aim at a point in it",
                f"    to_target = np.array([{_f(gx)}, {_f(gy)}, 0.0]) - state[\"cube_pos\"]",
                "    d_xy = np.sqrt(np.square(to_target[:, 0]) + np.square(to_target[:, 1]))",
                f"    in_region = 1.0 * ({_region_test(region)}) * (state[\"cube_in_cupboard\"] < 0.5) * "
                "(state[\"ever_grasped\"] > 0.5)",
                "    placed = free * on_table * in_region",
                f"    ends_placed = contact_free * (np.abs(height - {_f(CUBE_HALF)}) < {_f(TASK_ON_TABLE)}) * "
                f"in_region * {rest}"]
    return []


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
    goal = spec.goal or {"kind": "place_on_pad"}
    task_tol = goal.get("tolerance_m", TASK_PLACE_TOLERANCE)
    lines.append(_PREAMBLE.format(half=_f(CUBE_HALF), tol=_f(tol), on_tab=_f(TASK_ON_TABLE),
                                  task_tol=_f(task_tol), rest_v=_f(TASK_REST_LINVEL),
                                  rest_w=_f(TASK_REST_ANGVEL)).rstrip("\n"))
    lines.extend(_goal_lines(goal))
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
                   "max_free_speed_mps", "drop_height_m")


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


# How far inside an intent's threshold the reward aims: the predicate bounds an episode's extreme
# (e.g. its fastest step) and the policy is stochastic, so a cost that starts at the threshold
# leaves many episodes just over it. The upright template already costs from half the limit.
REWARD_MARGIN: dict[str, tuple[str, float]] = {
    "speed_limit": ("max_speed_mps", 0.8), "height_max": ("max_height_m", 0.8),
    "height_min": ("min_height_m", 1.25), "gripper_down": ("max_angle_deg", 0.7),
    "gentle_release": ("release_speed_mps", 0.7), "time": ("deadline_s", 0.8),
    "keep_out_cupboard": ("radius_m", 1.2), "keep_out_side": ("boundary_m", 0.8),
}
REGION_PLACE_TOLERANCE = 0.06   # m: the place stage's kernel around a table half's target point
_INTENT_TERMS = ("upright", "height_max", "height_min", "speed_limit", "gripper_down", "keep_out",
                 "gentle_release", "no_toss")


def sync_spec_with_intent(spec: RewardSpec, intent) -> RewardSpec:
    """The reward spec made to serve ``intent``: the stages lead to its goal, every constraint has
    its term with the threshold set a margin inside the intent's (:data:`REWARD_MARGIN`), and a
    constraint term the intent does not have is dropped (``no_toss`` from *instead of tossing*,
    ``smooth`` and an open-ended ``time`` stay: they shape, they are not measured). Weights are kept.
    ``spec.limits`` gets the intent's own thresholds of its every-step constraints."""
    from prism.intent.parse import PRIMITIVE_TO_CONSTRAINT
    from prism.intent.task import as_intent
    intent = as_intent(intent)
    spec = spec.copy()
    goal = intent.goal
    spec.goal = goal.model_dump()
    to_prim = {kind: (prim, fields) for prim, (kind, fields) in PRIMITIVE_TO_CONSTRAINT.items()}
    wanted: dict[str, tuple[str, dict]] = {}
    for c in intent.constraints:
        prim, fields = to_prim[c.kind]
        params = {p: getattr(c, f) for p, f in fields.items()}
        if prim == "keep_out":
            params = {"region": c.region, ("radius_m" if c.region == "cupboard" else "boundary_m"):
                      getattr(c, c.threshold_field)}
        wanted[c.name if prim == "keep_out" else prim] = (prim, params)
    keep = []
    for t in spec.terms:
        if t.primitive == "toss" and goal.kind != "toss_into_cupboard":
            continue
        if goal.kind == "toss_into_cupboard" and t.primitive in ("carry", "place", "no_toss", "gentle_release"):
            continue
        if t.primitive in _INTENT_TERMS and t.name not in wanted and not (t.primitive == "no_toss"):
            continue
        if t.primitive == "time" and float(t.params.get("deadline_s") or 0) > 0 and "time" not in wanted:
            continue
        keep.append(t)
    spec.terms = keep
    if goal.kind == "toss_into_cupboard":
        spec.ensure("toss", source="intent goal")
    else:
        place = spec.ensure("place", source="intent goal")
        place.params["tolerance_m"] = (goal.tolerance_m if goal.kind == "place_on_pad" else REGION_PLACE_TOLERANCE)
    for key, (prim, params) in wanted.items():
        t = spec.ensure(prim, source="intent", **({"region": params["region"]} if prim == "keep_out" else {}))
        for p, v in params.items():
            if p == "region":
                continue
            field, factor = REWARD_MARGIN.get(_threshold_kind(prim, params.get("region", "cupboard")), (p, 1.0))
            t.params[p] = float(v) * (factor if field == p else 1.0)
    # what success means, for the finish's gate (constraints_held); kept apart from the margin
    spec.limits = {}
    for t in spec.terms:
        for i, (param, *_) in enumerate(_term_bounds(t)):
            if t.name in wanted and param in wanted[t.name][1]:
                spec.limits[_limit_key(t, i, param)] = float(wanted[t.name][1][param])
    spec.sort()
    spec.clamp()
    return spec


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
        intent = getattr(request, "intent", None)
        if intent:
            from prism.intent.task import as_intent
            from prism.personalize.language import analyse_text, spec_from_clauses
            intent = as_intent(intent)
            base = sync_spec_with_intent(spec_from_clauses(analyse_text(request.instruction), request.instruction),
                                         intent)
            base.unmapped = list(intent.unmapped)
        else:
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
        if intent:
            spec = sync_spec_with_intent(spec, intent)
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
