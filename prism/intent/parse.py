"""Instruction -> intent, offline, and feedback -> intent edits.

Both read text with the same clause analysis as the offline reward author
(:mod:`prism.personalize.language`), so a phrase means the same thing to the success compiler and to
the reward: *"keep it upright, within 10 degrees"* is an ``upright`` reward term and an
``Upright(max_tilt_deg=10)`` constraint.

What is a constraint and what only shapes the reward:

* a goal comes from the stage words (*place it on the mark* -> :class:`PlaceOnPad`), a toss
  imperative or *into the cupboard* (:class:`TossIntoCupboard`), or *on the left / right / front /
  back half of the table* (:class:`PlaceInRegion`);
* ``upright``, ``height_max``, ``height_min``, ``speed_limit``, ``gripper_down``, ``keep_out``,
  ``gentle_release`` and ``no_toss`` become constraints with the parsed threshold (or the
  vocabulary's default); ``time`` becomes a :class:`Deadline` only with a number;
* *instead of tossing it* names what the goal replaces, not a constraint (a placement is already
  not a toss), so the paper's instruction compiles to PickPlaceUpright's predicate exactly;
* ``smooth`` and a ``time`` without a number are preferences: shaped in the reward, not measured.
"""
from __future__ import annotations

import math
import re

from prism.errors import InstructionError
from prism.intent.schema import (CONSTRAINT_TYPES, Deadline, GentleRelease, GripperDown, Intent, IntentEdit,
                                 KeepOut, MaxHeight, MinCarryHeight, NoToss, PlaceInRegion, PlaceOnPad,
                                 SpeedLimit, TossIntoCupboard, Upright)
from prism.personalize import language as L
from prism.personalize.lexicon import REMOVE_RE

GOALS_TEXT = ("place it on the target pad (e.g. 'place the cube on the marked spot')",
              "toss it into the cupboard (e.g. 'toss the cube into the cupboard')",
              "place it on a half of the table (e.g. 'put the cube down on the left half of the table')")

# "on the left half", "to the table's back side", "into the left-hand part", "to the back of the table"
_REGION_RE = re.compile(r"\b(?:on|onto|in|into|to|at|over|toward|towards|near|by|along)\s+the\s+"
                        r"(?:(?:robot|table)(?:'?s)?\s+)?"
                        r"(left|right|front|back|far|near|rear)(?:[- ]hand)?"
                        r"(?:\s*(?:half|side|part|end|portion|area|edge|region|zone|section)\b|\s+of\s+the\s+table\b)"
                        r"(?!\s+of\s+the\s+(?:pad|target|mark\w*|spot|goal|circle|cross|dot)\b)"   # "the left edge of the pad"
                        # "place it on the left", "... on the right without tipping it": left / right
                        # alone, not the side of something ("on the left of the pad", "left corner")
                        r"|\b(?:on|onto)\s+the\s+(left|right)\b(?!\s*(?:of\b|-|hand\b|side\b|half\b|part\b|"
                        r"portion\b|end\b|edge\b|area\b|corner\b|one\b))"
                        # "move the cube to the front", "towards the back": the front or back half
                        r"|\b(?:to|towards?|onto)\s+the\s+(front|back|rear)\b(?!\s*(?:of\b|-|hand\b|side\b|half\b|"
                        r"part\b|portion\b|end\b|edge\b|area\b|corner\b))")

_REGION_ALIASES = {"far": "back", "rear": "back", "near": "front"}
_CUPBOARD_GOAL_RE = re.compile(r"\b(?:in|into|inside)\s+(?:the\s+)?(?:cupboard|cabinet|shelf|closet|cubby|bin)\b")
_RELAX_RE = re.compile(r"\b(?:may|can|could|allowed to|(?:it'?s|is) (?:ok|okay|fine)|allow\w*|relax\w*|"
                       r"loosen\w*|looser|less strict|not so strict|more tolerance|tolerate\w*|"
                       r"(?:too|overly) (?:strict|tight|harsh|restrictive|conservative)|"
                       # "a bit more tilt is fine", not "a bit more careful"
                       r"a bit more (?:tilt|lean|slack|room|leeway|freedom|height|speed|time))\b")

# a complaint that what is constrained still goes wrong: a stricter threshold
_STILL_WRONG_RE = re.compile(r"\b(?:still|keeps|again|every time|not \w+(?: \w+)? enough|not enough|more|better)\b")

# reward primitive -> (constraint kind, {primitive param: constraint field})
PRIMITIVE_TO_CONSTRAINT: dict[str, tuple[str, dict[str, str]]] = {
    "upright": ("upright", {"max_tilt_deg": "max_tilt_deg"}),
    "height_max": ("max_height", {"max_height_m": "max_height_m"}),
    "height_min": ("min_carry_height", {"min_height_m": "min_height_m"}),
    "speed_limit": ("speed_limit", {"max_speed_mps": "max_speed_mps"}),
    "gripper_down": ("gripper_down", {"max_angle_deg": "max_angle_deg"}),
    "keep_out": ("keep_out", {"region": "region", "radius_m": "radius_m", "boundary_m": "boundary_m"}),
    "gentle_release": ("gentle_release", {"release_speed_mps": "max_release_speed_mps",
                                          "drop_height_m": "max_drop_height_m"}),
    "no_toss": ("no_toss", {}),
    "time": ("deadline", {"deadline_s": "deadline_s"}),
}
PREFERENCES = {"smooth": "smooth motion (small action changes)", "time": "finish quickly"}


def _is_contrast(phrase: str) -> bool:
    return phrase.strip().lower().startswith(("instead of", "rather than"))


def _goal_region(norm: str):
    """The first region mention that is a destination: not the object of an avoid word just before
    it (*"avoid the left half"*, *"stay away from the left side"*), wherever else the clause avoids
    something (*"put it on the left half while avoiding the cupboard"*)."""
    for m in _REGION_RE.finditer(norm):
        if L.avoided(norm, m) or ((m.group(2) or m.group(3)) and L.RX["target"].search(norm)):
            continue            # a bare "on the left" next to the pad says where the pad is
        if re.search(r"\b(?:stay\w*|remain\w*|keep\w* (?:\w+ )?)\s*$", norm[:m.start()]):
            continue            # "stay on the left side": where the arm keeps to, a keep-out
        return m
    return None


def _region_name(m) -> str:
    word = m.group(1) or m.group(2) or m.group(3)     # "<side> half", a bare "on the left", "to the front"
    return _REGION_ALIASES.get(word, word)


def _goal_from_text(clauses, text: str):
    """(goal or None, the clause texts that stated it, contradictions)."""
    norm = L.normalize(text)
    toss = [phrase for cl in clauses for kind, phrase in cl.intents if kind == "toss"]
    into_cupboard = set()      # clauses whose destination is the cupboard: a "drop / put it" there is that goal
    for cl in clauses:
        m = _CUPBOARD_GOAL_RE.search(cl.norm)
        if m and not L.negated_before(cl.norm, m.start()) and not L.RX["avoid"].search(cl.norm):
            toss.append(cl.text)
            into_cupboard.add(id(cl))
    region = None
    region_clauses = []
    for cl in clauses:
        m = _goal_region(cl.norm)
        if m and not L.negated_before(cl.norm, m.start()):
            region = _region_name(m)
            region_clauses.append(cl.text)
    if region is None:
        m = _goal_region(norm)
        avoided_regions = {h.params.get("region") for cl in clauses for h in cl.hits if h.primitive == "keep_out"}
        if m and _region_name(m) not in avoided_regions and not L.negated_within(norm, m.start()):
            region = _region_name(m)
    place = [h.phrase for cl in clauses if id(cl) not in into_cupboard for h in cl.hits
             if h.mention and h.primitive == "place" and not _is_contrast(h.phrase)]
    problems = []
    if toss and (place or region):
        problems.append(f"'{toss[0]}' asks to toss the cube, but '{(place or region_clauses or [region])[0]}' "
                        "asks to place it")
    if toss:
        return TossIntoCupboard(), toss, problems
    if region is not None:
        return PlaceInRegion(region=region), region_clauses, problems
    if place or any(h.mention and h.primitive in ("carry", "grasp") for cl in clauses for h in cl.hits):
        return PlaceOnPad(), place, problems
    return None, [], problems


def _constraints_from_spec(spec, goal) -> tuple[list, list[str], list[str]]:
    """Constraints, preferences and ignored phrases from the reward spec the same text compiles to."""
    constraints, prefs, ignored = [], [], []
    for t in spec.terms:
        if t.primitive in ("reach", "grasp", "carry", "place"):
            continue
        if t.primitive == "smooth":
            prefs.append(PREFERENCES["smooth"])
            continue
        if t.primitive == "time" and not float(t.params.get("deadline_s") or 0.0) > 0:
            prefs.append(PREFERENCES["time"])
            continue
        if t.primitive == "no_toss" and (_is_contrast(t.source) or t.source.startswith("implied")):
            continue
        if isinstance(goal, TossIntoCupboard) and t.primitive in ("no_toss", "gentle_release"):
            ignored.append(f"{t.source} (ignored: the goal is to toss the cube)")
            continue
        kind, fields = PRIMITIVE_TO_CONSTRAINT[t.primitive]
        values = {f: t.params[p] for p, f in fields.items() if p in t.params}
        constraints.append(CONSTRAINT_TYPES[kind](**values))
    return constraints, prefs, ignored


def compile_instruction(text: str) -> Intent:
    """Compile an instruction into an :class:`Intent` (offline). Raises :class:`InstructionError`
    when it names no goal or contradicts itself; phrases it cannot map are kept in ``unmapped``."""
    if not isinstance(text, str) or not text.strip():
        raise InstructionError("the instruction is empty; say what the robot should do, e.g. "
                               "'place the cube on the marked spot and keep it upright'")
    clauses = L.analyse_text(text)
    goal, goal_phrases, problems = _goal_from_text(clauses, text)
    if problems:
        raise InstructionError("contradictory instruction: " + "; ".join(problems) + ".")
    if goal is None:
        raise InstructionError(f"no recognizable goal in {text.strip()!r}; the goals that exist: "
                               + "; ".join(GOALS_TEXT))
    spec = L.spec_from_clauses(clauses, text, clamp=False)
    if isinstance(goal, PlaceOnPad) and spec.has("place"):
        goal = PlaceOnPad(tolerance_m=float(spec.param("place", "tolerance_m")))
    constraints, prefs, ignored = _constraints_from_spec(spec, goal)
    unmapped = []
    for cl in clauses:
        # the goal explains its clause, but not every word or number of it
        # "instead of placing it, toss it": the contrast names what the goal replaces
        replaced = _is_contrast(cl.text)
        for u in L.clause_unmapped(cl, explained=cl.text in goal_phrases or replaced):
            if isinstance(goal, TossIntoCupboard) and "tossing the cube" in u:
                continue
            unmapped.append(u)
    unmapped += _destination_notes(clauses, goal, goal_phrases)
    intent = Intent(goal=goal, constraints=_dedupe(constraints), preferences=sorted(set(prefs)),
                    unmapped=list(dict.fromkeys(unmapped + ignored)), instruction=text.strip())
    return intent


def _destination_notes(clauses, goal, goal_phrases) -> list[str]:
    """What the goal leaves out of where the cube goes: a second destination ("put it on the pad,
    then move it to the left half": the half is the goal, the pad is not), or none said at all
    ("pick up the cube and hold it": the pad is assumed)."""
    notes = []
    if isinstance(goal, PlaceInRegion):
        for cl in clauses:
            pad = L.RX["target"].search(cl.norm)
            if pad and cl.text not in goal_phrases and not L.negated_before(cl.norm, pad.start()) and \
                    any(h.primitive == "place" and h.mention for h in cl.hits):
                notes.append(f"{cl.text} (ignored: the goal is the {goal.region} half of the table, not the pad)")
    if isinstance(goal, PlaceOnPad) and not goal_phrases and \
            not any(L.RX["target"].search(cl.norm) or L.RX["place_verb"].search(cl.norm) for cl in clauses):
        notes.append("no destination said (the goal taken: the target pad)")
    return notes


def _dedupe(constraints: list) -> list:
    seen, out = set(), []
    for c in constraints:
        if c.name not in seen:
            seen.add(c.name)
            out.append(c)
    return out


# ---------------------------------------------------------------------------------- feedback edits
def edit_intent(intent: Intent, sentence: str, iteration: int | None = None) -> tuple[Intent, list[IntentEdit], list[str]]:
    """Revise an intent with a person's sentence: a new number sets a threshold, a comparative
    scales it, *may / can / it's fine* relaxes it, *doesn't matter / no need to* removes the
    constraint, and a constraint the intent lacks is added. Returns (new intent, edits, phrases
    not used). The goal is kept unless the sentence states another one. Never raises."""
    if not sentence or not sentence.strip():
        return intent, [], []
    new = intent.model_copy(deep=True)
    edits: list[IntentEdit] = []
    unused: list[str] = []
    # one hit per constraint over the sentence's clauses ("keep it upright, within 10 degrees" is two
    # clauses about one constraint), with the clause's relax / remove words
    merged: dict[str, tuple] = {}
    for cl in L.analyse_text(sentence, feedback=True):
        relax = bool(_RELAX_RE.search(cl.norm))
        remove = bool(REMOVE_RE.search(cl.norm))
        mild = bool(L.RX["mild"].search(cl.norm))
        for h in cl.hits:
            key = f"keep_out_{h.params.get('region', 'cupboard')}" if h.primitive == "keep_out" else h.primitive
            if key not in merged:
                merged[key] = (L.Hit(h.primitive, h.phrase, dict(h.params), dict(h.scale), h.mention),
                               relax, remove, mild, cl.text)
                continue
            m, r0, d0, mi0, text = merged[key]
            m.params.update(h.params)
            m.mention = m.mention or h.mention
            for k, f in h.scale.items():
                # "it takes too long, be faster": two clauses that imply one relaxation ask for one
                implied = not h.mention and not m.mention
                m.scale[k] = max(m.scale.get(k, 1.0), f, key=lambda x: abs(math.log(x))) if implied \
                    else m.scale.get(k, 1.0) * f
            merged[key] = (m, r0 or relax, d0 or remove, mi0 or mild, text)
    # "takes forever, finish within 10 seconds": the deadline said is the change asked for, not a
    # faster arm as well
    if merged.get("time") and merged["time"][0].params.get("deadline_s") and "speed_limit" in merged \
            and not merged["speed_limit"][0].mention and merged["speed_limit"][0].scale.get("max_speed_mps", 1.0) > 1.0:
        del merged["speed_limit"]
    if "place" in merged and isinstance(new.goal, PlaceOnPad):
        edits += _edit_tolerance(new, merged["place"], sentence, iteration)
    for h, relax, remove, mild, clause_text in merged.values():
        if h.primitive not in PRIMITIVE_TO_CONSTRAINT:
            continue
        if h.primitive == "no_toss" and _is_contrast(h.phrase):
            continue
        if h.primitive == "time" and not h.params.get("deadline_s"):
            continue
        if isinstance(new.goal, TossIntoCupboard) and h.primitive in ("no_toss", "gentle_release"):
            continue
        kind, fields = PRIMITIVE_TO_CONSTRAINT[h.primitive]
        name = f"keep_out_{h.params.get('region', 'cupboard')}" if kind == "keep_out" else kind
        current = new.get(name)
        if remove:
            if current is not None:
                new.constraints = [c for c in new.constraints if c.name != name]
                edits.append(IntentEdit(sentence=sentence.strip(), change="removed", item=name, iteration=iteration))
            continue
        if current is None:
            if relax or not h.mention and not h.params:
                continue            # "it may tilt a bit" about a constraint it does not have
            values = {f: h.params[p] for p, f in fields.items() if p in h.params}
            c = CONSTRAINT_TYPES[kind](**values)
            new.constraints.append(c)
            edits.append(IntentEdit(sentence=sentence.strip(), change="added", item=name,
                                    after=c.threshold, iteration=iteration))
            continue
        # another field than the threshold, stated ("don't let go of it from above 3 cm": the gentle
        # release's drop height) or complained about ("it drops the cube from too high")
        for p, f in fields.items():
            if f == current.threshold_field or f == "region" or (p not in h.params and p not in h.scale):
                continue
            before_f = float(getattr(current, f))
            after_f = float(h.params[p]) if p in h.params else before_f * float(h.scale[p])
            if math.isclose(after_f, before_f, rel_tol=1e-6):
                continue
            if not _set_field(current, f, after_f, clause_text, unused):
                continue
            edits.append(IntentEdit(sentence=sentence.strip(), change="set" if p in h.params else
                                    ("tightened" if after_f < before_f else "relaxed"), item=f"{name}.{f}",
                                    before=round(before_f, 6), after=round(after_f, 6), iteration=iteration))
        field = current.threshold_field
        if not field:
            continue
        prim_param = {f: p for p, f in fields.items()}.get(field)
        before = float(getattr(current, field))
        after = None
        if prim_param in h.params:
            after = float(h.params[prim_param])
        elif prim_param in h.scale:
            after = before * float(h.scale[prim_param])
        elif relax:
            factor = 1.5 ** (0.5 if mild else 1.0)
            after = before * (factor if current.stricter < 0 else 1.0 / factor)
        elif h.mention and _STILL_WRONG_RE.search(L.normalize(clause_text)):
            # "the gripper is not pointing down enough", "it still tilts": complained about though
            # constrained, so stricter
            factor = 1.5 ** (0.5 if mild else 1.0)
            after = before / factor if current.stricter < 0 else before * factor
        if after is None or math.isclose(after, before, rel_tol=1e-6):
            continue
        if not _set_field(current, field, after, clause_text, unused):
            continue
        stricter = (after - before) * current.stricter > 0
        edits.append(IntentEdit(sentence=sentence.strip(), change="tightened" if stricter else "relaxed",
                                item=name, before=round(before, 6), after=round(after, 6), iteration=iteration))
    new.edits = list(intent.edits) + edits
    return new, edits, unused


def _set_field(constraint, field: str, value: float, clause_text: str, unused: list[str]) -> bool:
    """Set one field of a constraint; a value its schema refuses is reported in ``unused``."""
    try:
        setattr(constraint, field, value)
    except ValueError as exc:
        unused.append(f"{clause_text} (ignored: {field}={value:g} is out of range: {exc})")
        return False
    return True


def _edit_tolerance(new: Intent, place: tuple, sentence: str, iteration: int | None) -> list[IntentEdit]:
    """The placement goal's tolerance: a stated one ("within 2 cm of the mark") sets it, *more /
    less precise* scales it. A complaint ("it stops 5 cm off the mark") shapes the reward only: it
    says the policy misses, not that the person wants a stricter goal."""
    h, relax, _remove, mild, clause_text = place
    norm = L.normalize(clause_text)
    before = float(new.goal.tolerance_m)
    step = 1.5 ** (0.5 if mild else 1.0)
    if "tolerance_m" in h.params:
        after = float(h.params["tolerance_m"])
    elif L.RX["less_precise"].search(norm) or relax and re.search(
            r"\b(?:off|precis\w*|exact\w*|accura\w*|near\w*|close|rough\w*|approximate\w*)\b", norm):
        after = before * step
    elif L.RX["more_precise_stated"].search(norm):
        after = before / step
    else:
        return []
    if math.isclose(after, before, rel_tol=1e-6):
        return []
    try:
        new.goal.tolerance_m = after
    except ValueError:
        return []
    return [IntentEdit(sentence=sentence.strip(), change="tightened" if after < before else "relaxed", item="goal",
                       before=round(before, 6), after=round(after, 6), iteration=iteration)]


__all__ = ["compile_instruction", "edit_intent", "GOALS_TEXT", "PRIMITIVE_TO_CONSTRAINT"]
