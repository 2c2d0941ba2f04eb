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

import dataclasses
import math
import re

from pydantic import ValidationError

from prism.errors import InstructionError
from prism.intent.schema import (CONSTRAINT_TYPES, Deadline, GentleRelease, GripperDown, Intent, IntentEdit,
                                 KeepOut, MaxHeight, MinCarryHeight, NoToss, PlaceInRegion, PlaceOnPad,
                                 SpeedLimit, TossIntoCupboard, Upright)
from prism.intent.sentence_edits import (correction_edits, field_scale, named_direction_edits, one_edit_per_item, out_of_range,
                                         set_field)
from prism.personalize import language as L
from prism.personalize.asides import fact_of_other
from prism.personalize.clauses import Clause, describes_what_happened
from prism.personalize.lexicon import (NUM, ASKS_RE, AS_BEFORE_RE, MEASURED_RE, PASSED_RE, NO_HURRY_RE, NOT_PERFECTLY_RE, QUESTION_RE, REMOVE_RE, SATISFIED_RE, TOO_STRICT_RE,
                                       TAKEN_BACK_RE, TOSS_HARDER_RE, VIOLATION_SAID_RE)

GOALS_TEXT = ("place it on the target pad (e.g. 'place the cube on the marked spot')",
              "toss it into the cupboard (e.g. 'toss the cube into the cupboard')",
              "place it on a half of the table (e.g. 'put the cube down on the left half of the table')")

# "on the left half", "to the table's back side", "into the left-hand part", "to the back of the table"
_REGION_RE = re.compile(r"\b(?:on|onto|in|into|to|at|over|toward|towards|near|by|along|meant|wanted|want|prefer|asked for)\s+(?:the\s+|its\s+|their\s+)?"
                        r"(?:(?:robot|table)(?:'?s)?\s+)?"
                        r"(left|right|front|back|far|near|rear)(?:[- ]hand)?"
                        r"(?:\s*(?:half|side|part|end|portion|area|edge|region|zone|section|bit)\b|\s+of\s+the\s+table\b)"
                        r"(?!\s+of\s+the\s+(?:pad|target|mark\w*|spot|goal|circle|cross|dot)\b)"   # "the left edge of the pad"
                        # "place it on the left", "... on the right without tipping it": left / right
                        # alone, not the side of something ("on the left of the pad", "left corner")
                        r"|\b(?:on|onto)\s+the\s+(left|right)\b(?!\s*(?:of\b|-|hand\b|side\b|half\b|part\b|"
                        r"portion\b|end\b|edge\b|area\b|corner\b|one\b))"
                        # "move the cube to the front", "towards the back": the front or back half
                        r"|\b(?:to|towards?|onto)\s+the\s+(front|back|rear)\b(?!\s*(?:of\b|-|hand\b|side\b|half\b|"
                        r"part\b|portion\b|end\b|edge\b|area\b|corner\b))"
                        # "left half; ...", "far half, slowly": a half named on its own, at the clause's start
                        # ("it's the front half!": said as what it is)
                        r"|^\W*(?:(?:so|well|okay|ok|right|and|now|then|alright)\W+)*"       # ("so the right half": said aloud)
                        r"(?:(?:place|put|move|set|leave|drop|bring|get|take)(?:\s+(?:it|the\s+cube|cube))?\s+|it'?s\s+|it\s+is\s+)?(?:the\s+)?"
                        r"(left|right|front|back|far|near|rear)(?:[- ]hand)?\s+(?:half|side)\b(?!\s+of\s+the\s+(?:pad|target|mark\w*|spot))"
                        # "the half of the table nearest the robot" (front), "... farthest from it" (back)
                        r"|\b(?:on|onto|in|into|to|at|over|toward|towards)\s+the\s+(?:half|side|part|end)\s+(?:of\s+(?:the\s+)?table\s+)?"
                        r"(?:(nearest|closest|nearer|closer|by|next\s+to|beside|near)(?:\s+to)?|(farthest|furthest|further|farther)\s+from|"
                        r"(?:away|far)\s+from)\s+(?:(?:the\s+)?robot(?:'?s)?(?:\s+base)?|the\s+base)\b")

_REGION_ALIASES = {"far": "back", "rear": "back", "near": "front"}
# ("cube to cupboard", "cupboard please": a short instruction's destination)
_CUPBOARD_GOAL_RE = re.compile(r"\b(?:in|into|inside|to)\s+(?:the\s+|that\s+|this\s+)?(?:cupboard|cabinet|shelf|closet|cubby|bin|crate|open box)\b|"
                               r"^\W*(?:the\s+)?(?:cube\s+)?(?:cupboard|cabinet|cubby|bin|crate)(?:\s+please)?\W*$")
_RELAX_RE = re.compile(r"\b(?:may|can|could|allowed to|(?:it'?s|is) (?:ok|okay|fine)|allow\w*|relax\w*|"
                       r"loosen\w*|looser|less strict|not so strict|more tolerance|tolerate\w*|"
                       r"(?:too|overly) (?:strict|tight|harsh|restrictive|conservative)|"
                       # "a bit more tilt is fine", not "a bit more careful"
                       r"a bit more (?:tilt|lean|slack|room|leeway|freedom|height|speed|time)|"
                       # "could it let the cube lean a little more?", "it's being overly careful", "cramped"
                       r"(?:tilt|lean|tip)\w* (?:a (?:little|bit|touch) )?more(?! than)|let (?:it|the cube|the block) (?:tilt|lean|tip)\w*|"
                       r"(?:too|overly|excessively) (?:careful|cautious|timid|generous with)|cramped|too tight|too narrow)\b")

# a complaint that what is constrained still goes wrong: a stricter threshold
_STILL_WRONG_RE = re.compile(r"\b(?:still|keeps|again|every time|not \w+(?: \w+)? enough|not enough|more|better|"
                             r"too much|too far)\b")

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


# "put it on the back half, not the front half", "don't place the cube; toss it": what the goal replaces
_NOT_THE_RE = re.compile(r"^\W*(?:and |but )?(?:not|never|don'?t|do not) (?:(?:place|put|set|leave|move)"
                         r"(?: (?:it|the cube|the block))?(?: (?:on|onto|in|into) the \w+(?: half| side)?)?|(?:on |in )?the "
                         r"(?:left|right|front|back|far|near) (?:half|side)|(?:on |onto )?the (?:pad|mark\w*|spot|target)|"
                         r"(?:just )?roughly(?: on it| there)?)"
                         r"(?: either)?\W*$")


def _is_contrast(phrase: str) -> bool:
    p = phrase.strip().lower()
    return p.startswith(("instead of", "rather than")) or bool(_NOT_THE_RE.match(p))


# the arm's motion just before a region ("swung out over", "strayed over to", "went way past")
_WENT_BEFORE_RE = re.compile(r"\b(?:swung|swing\w*|strayed|stray\w*|wander\w*|shot|drift\w*|reach\w*|veer\w*|went)\b"
                             r"(?:\s+\S+){0,3}\s*$")


def _goal_region(norm: str):
    """The first region mention that is a destination: not the object of an avoid word just before
    it (*"avoid the left half"*, *"stay away from the left side"*), wherever else the clause avoids
    something (*"put it on the left half while avoiding the cupboard"*)."""
    for m in _REGION_RE.finditer(norm):
        if L.avoided(norm, m) or ((m.group(2) or m.group(3)) and L.RX["target"].search(norm)):
            continue            # a bare "on the left" next to the pad says where the pad is
        if re.search(r"\b(?:stay\w*|remain\w*|keep\w* (?:\w+ )?)\s*$", norm[:m.start()]):
            continue            # "stay on the left side": where the arm keeps to, a keep-out
        if re.search(r"\b(?:cupboard|cabinet|shelf|closet)\s*$", norm[:m.start()]):
            continue            # "the cupboard on the far side is a Victorian piece": where the cupboard is
        if fact_of_other(norm[:m.start()]):
            continue            # "personnel are working on the left-hand side", "our cameras are on the right"
        if _WENT_BEFORE_RE.search(norm[:m.start()]) and not re.search(r"\bthe (?:cube|block) went\s*$", norm[:m.start()]):
            # "the arm swung out over the right edge": where it went, not where the cube goes ("it would
            # be lovely if the cube went on the left half": where the cube is wished to go)
            continue
        return m
    return None


def _region_name(m) -> str:
    # "<side> half", a bare "on the left", "to the front", "<side> half" opening a clause
    word = m.group(1) or m.group(2) or m.group(3) or m.group(4)
    if word is None:                                   # the half near the robot, or away from it
        return "front" if m.group(5) else "back"
    return _REGION_ALIASES.get(word, word)


# a later destination said to replace the one before
_REPLACES_RE = re.compile(r"\b(?:instead|actually|rather|i mean|i meant|i wanted|i asked for|correction|on second thought|"
                          r"scratch that|change of plans?|no wait|sorry)\b")


# a request for what the scene does not have: more cubes ("stack 2 cubes", "both cubes", "another
# cube") or a person to hand the cube to ("put it into my hand", "hand it to me")
_NOT_IN_SCENE_RE = re.compile(r"\b(?:stack(?:s|ed|ing)?\b(?:\s+\S+){0,3}?\s+(?:on top|cubes?|blocks?|them)\b|"
                              r"(?:[2-9]|two|three|four|five|both|all(?: the)?|several|multiple|many|these|those|other|more)\s+"
                              r"(?:\w+\s+)?(?:cubes|blocks)\b|(?:another|a second|the second|the other|a 2nd) (?:cube|block)\b|"
                              r"(?:into|in|to|onto|on) (?:my|your|his|her|their|someone'?s|a person'?s|the operator'?s) "
                              r"(?:hands?|palm|lap|desk)\b|\bhand (?:it|the cube|the block) (?:over )?to (?:me|him|her|them|someone|the operator)\b|"
                              r"\bover to me\b)")
_NOT_IN_SCENE_TEXT = "the scene has one cube, the pad, the cupboard and the table, and no one to hand it to"


def _goal_from_text(clauses, text: str):
    """(goal or None, the clause texts that stated it, contradictions)."""
    norm = L.normalize(text)
    toss = [phrase for cl in clauses for kind, phrase in cl.intents if kind == "toss"]
    into_cupboard = set()      # clauses whose destination is the cupboard: a "drop / put it" there is that goal
    for cl in clauses:
        # ("there's a fragile sensor inside the cupboard": where something else is, no destination)
        m = None if cl.filler and fact_of_other(cl.norm) else _CUPBOARD_GOAL_RE.search(cl.norm)
        # ("don't exceed 0.4 m/s on the way into the cupboard": the negation is the speed's)
        on_its_way = m and re.search(r"\b(?:its|the|their) way\s*$", cl.norm[:m.start()])
        if m and (on_its_way or not L.negated_within(cl.norm, m.start(), 6)) and not L.RX["avoid"].search(cl.norm):
            toss.append(cl.text)
            into_cupboard.add(id(cl))
    region = None
    region_clauses = []
    problems = []
    for cl in clauses:
        m = _goal_region(cl.norm)
        # (a negation a few words before: "don't put it on the left half"; not "don't let it tilt on
        # its way to the right half")
        # ("never more than 40 cm to the right side": a distance toward a side keeps out of it, no destination)
        kept_out = m and _region_name(m) in {h.params.get("region") for h in cl.hits if h.primitive == "keep_out"} \
            and re.search(r"\d\s*[a-z]+\s*$", cl.norm[:m.start()])
        if m and not L.negated_within(cl.norm, m.start(), 6) and not kept_out:
            # two halves asked for, the later not said to replace the earlier ("put it on the left
            # half, actually the right half instead" replaces it): the instruction contradicts itself
            if region is not None and _region_name(m) != region and not _REPLACES_RE.search(cl.norm):
                problems.append(f"'{region_clauses[-1]}' asks for the {region} half of the table, but "
                                f"'{cl.text}' asks for the {_region_name(m)} half")
            region = _region_name(m)
            region_clauses.append(cl.text)
    for cl in clauses:      # "put it on both sides at the same time": no one place
        m_both = re.search(r"\b(?:on|onto|to|in|into) both (?:sides|halves|halfs|ends)\b", cl.norm)
        if m_both and not L.negated_within(cl.norm, m_both.start(), 6):
            problems.append(f"'{cl.text}' asks for the cube on both halves of the table at once")
    if region is None:
        m = _goal_region(norm)
        avoided_regions = {h.params.get("region") for cl in clauses for h in cl.hits if h.primitive == "keep_out"}
        if m and _region_name(m) not in avoided_regions and not L.negated_within(norm, m.start()):
            region = _region_name(m)
    # ("toss it; carry it high before release": letting go is part of a toss, no placement)
    # ("toss it in, don't get sloppy": a precision word alone asks for an accurate toss, no placement)
    place = [h.phrase for cl in clauses if id(cl) not in into_cupboard and not (toss and (_only_lets_go(cl.norm) or _only_precision(cl.norm)))
             for h in cl.hits if h.mention and h.primitive == "place" and not _is_contrast(h.phrase)]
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


def _build(cls, phrase: str, **values):
    """A goal or constraint from values read in ``phrase``; a value outside the schema's range
    (*"within half a metre"* as a pad tolerance) is an :class:`InstructionError` naming the phrase and
    the field, not a validation traceback."""
    try:
        return cls(**values)
    except ValidationError as exc:
        raise InstructionError(f"{phrase.strip()!r} reads as {cls.__name__} {out_of_range(exc)}; say the number "
                               "differently or in other units") from None


def _says_toss_goal(phrase: str) -> bool:
    """A phrase that names the cupboard as where the cube goes ("the Robot shall toss the Cube into
    the Cupboard", "not throw into cupboard"): about the toss goal, not a rule against tossing."""
    return bool(_CUPBOARD_GOAL_RE.search(L.normalize(phrase)))


def _only_lets_go(norm: str) -> bool:
    """A clause whose only placement word is letting go (no pad, no *put down*, no table)."""
    return bool(L.RX["release"].search(norm)) and not (L.RX["target"].search(norm) or L.RX["put_down"].search(norm)
                                                       or L.RX["on_table"].search(norm))


def _only_precision(norm: str) -> bool:
    """A clause whose only placement word is about precision (*sloppy*, *precisely*), with no pad and no putting down."""
    return bool(L.RX["more_precise"].search(norm) or L.RX["precise"].search(norm)) and not (
        L.RX["target"].search(norm) or L.RX["put_down"].search(norm) or L.RX["on_table"].search(norm))


def _forbids_tossing(phrase: str) -> bool:
    """A phrase that forbids the toss itself: a toss word negated ("don't throw it", "tossing is
    prohibited", "no tossing", "never in free flight")."""
    n = L.normalize(phrase)
    m = L.RX["toss"].search(n) or re.search(r"\b(?:free flight|ballistic|flight phase|in flight|fl(?:y|ies|ying|ew) free|airborne)\b", n)
    return bool(m) and (L.negated_before(n, m.start()) or bool(
        re.search(r"\b(?:prohibited|forbidden|not allowed|not permitted|banned|off the table)\b", n[m.end():])))


def _constraints_from_spec(spec, goal, toss_forbidden: bool = False) -> tuple[list, list[str], list[str]]:
    """Constraints, preferences and ignored phrases from the reward spec the same text compiles to
    (``toss_forbidden``: a clause forbids the toss in so many words)."""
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
        # (letting go gently said in so many words is kept too: "toss it, but let go of it gently" contradicts itself)
        if isinstance(goal, TossIntoCupboard) and t.primitive in ("no_toss", "gentle_release") \
                and not (t.primitive == "no_toss" and toss_forbidden) \
                and not (t.primitive == "gentle_release" and L.RX["release"].search(L.normalize(t.source))):
            # ("toss it in, don't drop it on the way": a drop is no rule against the toss); a toss
            # forbidden in so many words is kept, and the conflict check refuses the two together
            if t.primitive == "no_toss" and _says_toss_goal(t.source):
                continue        # "the Robot shall toss the Cube into the Cupboard": the goal itself said
            ignored.append(f"{t.source} (ignored: the goal is to toss the cube)")
            continue
        kind, fields = PRIMITIVE_TO_CONSTRAINT[t.primitive]
        values = {f: t.params[p] for p, f in fields.items() if p in t.params}
        constraints.append(_build(CONSTRAINT_TYPES[kind], t.source, **values))
    return constraints, prefs, ignored


def compile_instruction(text: str) -> Intent:
    """Compile an instruction into an :class:`Intent` (offline). Raises :class:`InstructionError`
    when it names no goal or contradicts itself; phrases it cannot map are kept in ``unmapped``."""
    if not isinstance(text, str) or not text.strip():
        raise InstructionError("the instruction is empty; say what the robot should do, e.g. "
                               "'place the cube on the marked spot and keep it upright'")
    clauses = L.analyse_text(text)
    # a clause about what the scene lacks asks nothing that can be done: reported, and refused when
    # nothing else says where the one cube goes
    # ("several cubes went flying" yesterday: what happened, not a request for more cubes)
    outside = [cl.text for cl in clauses if (m := _NOT_IN_SCENE_RE.search(cl.norm)) and not L.negated_within(cl.norm, m.start(), 6)
               and not describes_what_happened(cl.norm, any_subject=True)]
    clauses = [Clause(cl.text, "", filler=True) if cl.text in outside else cl for cl in clauses]
    goal, goal_phrases, problems = _goal_from_text(clauses, re.sub("|".join(map(re.escape, outside)) or r"(?!)", " ", text))
    if outside and (goal is None or not goal_phrases):     # (no goal, or only the default one)
        raise InstructionError(f"{outside[0].strip()!r} asks for what is not in the scene: {_NOT_IN_SCENE_TEXT} "
                               "(say where the cube goes, e.g. 'place the cube on the marked spot')")
    if problems:
        raise InstructionError("contradictory instruction: " + "; ".join(problems) + ".")
    if goal is None:
        raise InstructionError(f"no recognizable goal in {text.strip()!r}; the goals that exist: "
                               + "; ".join(GOALS_TEXT))
    spec = L.spec_from_clauses(clauses, text, clamp=False)
    if isinstance(goal, PlaceOnPad) and spec.has("place"):
        goal = _build(PlaceOnPad, text, tolerance_m=float(spec.param("place", "tolerance_m")))
    constraints, prefs, ignored = _constraints_from_spec(spec, goal, any(_forbids_tossing(cl.text) for cl in clauses))
    unmapped = []
    for cl in clauses:
        # the goal explains its clause, but not every word or number of it
        # "instead of placing it, toss it": the contrast names what the goal replaces
        if _is_contrast(cl.text):
            continue
        for u in L.clause_unmapped(cl, explained=cl.text in goal_phrases):
            if isinstance(goal, TossIntoCupboard) and "tossing the cube" in u:
                continue
            unmapped.append(u)
    unmapped += _destination_notes(clauses, goal, goal_phrases)
    unmapped += [f"{t} (not done: {_NOT_IN_SCENE_TEXT})" for t in outside]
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
# the merged hit's key of a constraint kind (the reward primitive it comes from)
_KEY_OF = {kind: prim for prim, (kind, _) in PRIMITIVE_TO_CONSTRAINT.items() if kind != "keep_out"}
# a question that asks for a looser bound ("could it let the cube lean a little more?")
_ASKS_LOOSER_RE = re.compile(r"\b(?:(?<!n't )(?<!not )let (?:it|the cube|the block) (?:\w+ )?(?:tilt|lean|tip|go|move|lift)\w*|more (?:tilt|lean|slack|"
                             r"room|leeway|time)|(?:tilt|lean)\w* (?:a (?:little|bit|touch) )?more(?! than)|a (?:bit|little|touch) "
                             r"(?:faster|quicker|higher|looser|longer)|faster|quicker)\b")
# a clause that only takes back the one before: "well, not faster", "no, not higher"
_NOT_THAT_RE = re.compile(r"^\W*(?:well|ok|okay|hmm|actually|no)?\W*(?:no,? )?not (?:faster|slower|higher|lower|quicker|"
                          r"that|so fast|so slow|so high|so low|more|less)\W*$")
# a clause that only approves what the one before reported: "Max height 0.19 m, fine."
_APPROVAL_RE = re.compile(r"^\W*(?:(?:that'?s|that is|is|it'?s|which is|all)\s+)?(?:fine|ok|okay|good|acceptable|all good|"
                          r"no problem|within (?:spec|limits?|tolerance)|passes|passed|as expected|as asked)\W*$")
# "other side pls", "the opposite half": the goal's half mirrored
_OTHER_SIDE_RE = re.compile(r"\b(?:the )?(?:other|opposite) (?:side|half)\b")
_MIRRORED = {"left": "right", "right": "left", "front": "back", "back": "front"}
# a clause about what the one before said: "that doesn't matter anymore", "forget it"
_POINTS_BACK_RE = re.compile(r"^\W*(?:(?:but|and|so|actually|ok|okay)\W+)*(?:that|this|it|those|these)\b")
# a clause that is only a noun phrase ("..., and the speed limit"): an item of the list before it
_LIST_ITEM_RE = re.compile(r"^\W*(?:the|its|your|that|this)\b")
# a sentence that changes the goal says so: "actually, toss it in instead", "I meant the right half"
_GOAL_SWITCH_RE = re.compile(r"\b(?:instead|actually|rather|change of plans?|on second thought|scratch that|new plan|let'?s try|"
                             r"new goal|change the goal|goal change|"
                             r"i meant|i wanted|i asked for|i said|make it|"
                             # "wrong side! right half!", a bug report's "expected: the back half"
                             r"wrong (?:side|half|end|place|spot)|switch (?:it|sides|halves)|expected|"
                             # "front, not back", "to the front side, not the right side": one half against another
                             r"(?<=[,;] )not (?:the |on the |to the )?(?:left|right|front|back|near|far)(?= half| side|\W*$|\W)|"
                             r"supposed to (?:go|be|end up)|"
                             # "the task has changed: it should now be tossed in", "forget the cupboard, set it on the pad"
                             r"should now|now (?:goes|should|must|needs to|has to)|forget (?:about )?(?:the|it|that)|"
                             r"(?:task|requirement|goal|plan|spec|brief) (?:has |have |is )?changed|no longer|from now on)\b")
# a clause that names its own subject: "the time box stays as is" (not "that stays as it is")
_NAMED_SUBJECT_RE = re.compile(r"^\W*(?:and |but |so )?(?:the|its|your|our) (?!same\b)[a-z]+(?: [a-z]+)? (?:stays?|remains?|is|can stay|should stay|"
                               r"is kept|is fine|looks fine)\b")
_PUT_IT_RE = re.compile(r"^\W*(?:(?:just|please|now|then|so|and|but|ok|okay|instead)\W+)*(?:place|put|set|lay|move|bring|deliver|toss|throw|"
                        r"chuck|fling|lob|drop|get|take|park|pop|stash)\s+(?:it|the cube|the block|that)\b")
_GOAL_VERBS = ("place", "put", "set", "lay", "leave", "move", "get", "take", "bring", "drop", "toss", "throw", "fling",
               "lob", "chuck", "hurl", "pop", "stash", "park", "deliver", "go", "just")
# a bug report's label before the goal it expected: "expected per updated spec: ..."
_EXPECTED_LABEL = r"expected\b[^:]{0,40}:\s*"
# a new goal said by its label: "New mark: the back half", "the deliverable is now the front half"
_NEW_MARK = r"new (?:mark|target|goal|destination|spot|location|place|blocking)"
_GOAL_IS = r"(?:deliverable|destination|objective|end state) (?:is|now is|is now|will be|becomes)"
_NEW_GOAL_LABEL_RE = re.compile(r"^.{0,40}?\b(?:" + _NEW_MARK + r"\W*(?::|is)?|(?:the )?" + _GOAL_IS + r")\s*(?:now\s+)?")
_STATED_RE = re.compile(r"\bi(?: (?:meant|wanted|asked for|said|want|would rather|would like|would prefer|prefer)|'d (?:rather|like|prefer))\b|"
                        r"\blet(?:'?s| us) (?:try|do|go with|go for|have|put|make it)\b|"
                        r"^\W*(?:(?:nah|no|so|and|but|well|ok|okay|honestly|whatever)\W+)*(?:the cube|it) (?:now )?(?:goes|should go|must go|belongs|"
                        r"should be put|is to go) (?:now )?(?:on|in|into|to|onto)\b|"
                        # "New mark: the back half", "the deliverable is now the front half"
                        r"\b" + _NEW_MARK + r"\b|\b" + _GOAL_IS + r"\b|"
                        # "the provision is amended to read 'left half'"
                        r"\b(?:amended|changed|revised|updated) to (?:read )?['\"]?(?:the )?(?:left|right|front|back|pad|cupboard)|"
                        r"(?:^\W*|[:;]\s*)(?:the cube|it) (?:should|must|shall|needs to|has to|is to)(?: now| instead| hereafter)? (?:be (?:tossed|thrown|placed|put|set|moved|"
                        r"dropped|delivered)|go|end up)\b|"
                        # "Right half!", "expected per updated spec: back half of the table": the half alone
                        r"^\W*(?:" + _EXPECTED_LABEL + r")?(?:the )?(?:left|right|front|back|far|near)(?:[- ]hand)? (?:half|side)"
                        r"(?: of the table)?\W*$|"
                        r"^\W*(?:the )?(?:left|right|front|back)\W*$|"
                        r"^\W*(?:meh|nah|ok|okay|hmm)?\W*(?:the )?(?:left|right|front|back) (?:half|side)(?: of the table)?(?: instead| please| pls)*\W*$")
_BARE_SIDE_RE = re.compile(r"^\W*(?:the )?(left|right|front|back)\W*$")


# a clause that is only a value: "like 0.2", "put it at 0.2", "make it 12"
_VALUE_ONLY_RE = re.compile(r"^\W*(?:(?:make it|put it at|set it (?:to|at)|put it to|to|say|at|more like|try|go with|use|maybe)\s+)?"
                            r"(\d+(?:\.\d+)?|\.\d+)\W*$")


def _value_of_change(h, value: float, intent: Intent) -> None:
    """Give a hit that scales a threshold (``slower``) the value said after it instead, in the unit
    of the field's that puts it nearest the intent's threshold (0.2 for a 0.25 m/s cap is 0.2 m/s)."""
    param = _threshold_param(h)
    if not param:
        return
    kind, fields = PRIMITIVE_TO_CONSTRAINT[h.primitive]
    field = fields[param]
    current = next((c for c in intent.constraints if c.kind == kind and c.threshold is not None), None)
    scales = field_scale(field, None) or [1.0]
    scale = min(scales, key=lambda sc: abs(math.log(value * sc / float(current.threshold)))) \
        if current is not None and value > 0 else scales[0]
    h.params[param] = value * scale
    h.scale.pop(param, None)


def _threshold_param(h) -> str | None:
    """The reward parameter of the threshold a hit's constraint has (*max_speed_mps* of a speed limit)."""
    if h.primitive not in PRIMITIVE_TO_CONSTRAINT:
        return None
    kind, fields = PRIMITIVE_TO_CONSTRAINT[h.primitive]
    if kind == "keep_out":
        field = "radius_m" if h.params.get("region", "cupboard") == "cupboard" else "boundary_m"
    else:
        field = CONSTRAINT_TYPES[kind].threshold_field
    return next((p for p, f in fields.items() if f == field), None)


def _goal_label(goal) -> str:
    return goal.region + " half" if isinstance(goal, PlaceInRegion) else goal.kind


def _goal_switch(intent: Intent, sentence: str, clauses):
    """The goal a sentence of feedback switches to (None: it keeps the goal). A switch is said
    outright: a cue word (*instead*, *actually*, *I meant*) and a goal stated by an imperative
    (*"actually, toss it in"*) or by what the person meant (*"I meant the right half"*); a
    description of what happened (*"it ended up on the right half"*) changes nothing."""
    norm = L.normalize(sentence)
    m_other = _OTHER_SIDE_RE.search(norm)
    if isinstance(intent.goal, PlaceInRegion) and m_other and not L.negated_within(norm, m_other.start(), 3):
        return PlaceInRegion(region=_MIRRORED[intent.goal.region])
    cue = bool(_GOAL_SWITCH_RE.search(norm) or _GOAL_SWITCH_RE.search(sentence.lower().replace("\u2019", "'")))
    # (the raw text too: "I'd rather it tossed it" loses its "rather" as a hedge)
    # ("could it just set it down on the marked spot?": a request as a question)
    # ("drop the rule about the cupboard": a rule dropped, no destination)
    stating = [cl for cl in clauses if (L.is_imperative(QUESTION_RE.sub("", cl.norm).strip(), _GOAL_VERBS)
               or _STATED_RE.search(cl.norm) or _STATED_RE.search(cl.text.lower().replace("\u2019", "'")))
               and not REMOVE_RE.search(cl.norm)]
    # without a cue word, a destination said outright switches too ("put it on the left half", "I want
    # it on the left half now"); "go easy on the left half" names no new place for the cube
    if not cue:
        stating = [cl for cl in stating if _PUT_IT_RE.match(cl.norm) or _STATED_RE.search(cl.norm)]
    if not stating:
        return None
    stating = [dataclasses.replace(cl, norm=_NEW_GOAL_LABEL_RE.sub("put it on ", re.sub(r"^\W*" + _EXPECTED_LABEL, "", cl.norm)))
               for cl in stating]     # (no part of the goal: "new mark: the back half", "the deliverable is now ...")
    # ("Wrong half. Front, not back.": the half by its side alone)
    stating = [dataclasses.replace(cl, norm=f"the {m.group(1)} half") if (m := _BARE_SIDE_RE.match(cl.norm)) else cl
               for cl in stating]
    goal, _phrases, problems = _goal_from_text(stating, " ".join(cl.text for cl in stating))
    if goal is None or problems or _goal_label(goal) == _goal_label(intent.goal):
        return None
    if isinstance(goal, PlaceOnPad) and not any(L.RX["target"].search(cl.norm) for cl in stating):
        return None         # "actually, put it down gently": no destination, not a new goal
    return goal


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
    sides = {c.region for c in intent.constraints if isinstance(c, KeepOut) and c.region != "cupboard"}
    clauses = L.analyse_text(sentence, feedback=True, bounded_side=next(iter(sides)) if len(sides) == 1 else None)
    goal = _goal_switch(intent, sentence, clauses)
    if goal is not None:
        if isinstance(goal, PlaceOnPad) and isinstance(intent.goal, PlaceOnPad):
            goal = intent.goal
        edits.append(IntentEdit(sentence=sentence.strip(), change="set", item="goal", before=_goal_label(intent.goal),
                                after=_goal_label(goal), iteration=iteration))
        new.goal = goal
        if isinstance(goal, TossIntoCupboard):      # a toss lets the cube fly into the cupboard: what forbade it goes
            for c in [c for c in new.constraints if c.kind in ("no_toss", "gentle_release") or c.name == "keep_out_cupboard"]:
                new.constraints.remove(c)
                edits.append(IntentEdit(sentence=sentence.strip(), change="removed", item=c.name, iteration=iteration))
    # one hit per constraint over the sentence's clauses ("keep it upright, within 10 degrees" is two
    # clauses about one constraint), with the clause's relax / remove words
    merged: dict[str, tuple] = {}
    removing = False
    said_before: list[str] = []     # the keys of the clause before, for one that takes it back
    # "Test passed: max speed recorded 0.27 m/s. No issues found.": a report that all is well; its
    # numbers are measurements, and only a clause that asks for something changes the intent
    passed = bool(PASSED_RE.search(L.normalize(sentence)))
    for i, cl in enumerate(clauses):
        if re.match(r"^\W*(?:rather than|instead of)\b", cl.norm):
            continue            # "I'd rather it gets it right than rushes it": what is not wanted names no change
        if (passed or MEASURED_RE.search(cl.norm)) and not ASKS_RE.search(cl.norm):
            continue
        if i + 1 < len(clauses) and _APPROVAL_RE.match(clauses[i + 1].norm) and re.search(r"\d", cl.norm) \
                and not ASKS_RE.search(cl.norm) and not _RELAX_RE.search(cl.norm):
            continue            # "Max height 0.19 m, fine.": a value seen, and approved
        if L.describes_what_happened(cl.norm):
            # "it lifted the cube to about 40 cm", "it took 12 seconds": numbers seen, not asked for
            # (a limit said again, "it went above my 10 cm line", is the one it broke)
            # (the limit's unit is the number's: "lifted to 40 cm" under a 0.4 m/s cap restates nothing)
            limits = [(c.threshold_field.rsplit("_", 1)[-1], float(c.threshold)) for c in new.constraints
                      if c.threshold is not None and c.threshold_field]
            for h in cl.hits:
                h.params = {k: v for k, v in h.params.items() if k == "region" or isinstance(v, (int, float)) and
                            any(u == k.rsplit("_", 1)[-1] and math.isclose(float(v), t, rel_tol=1e-6) for u, t in limits)}
        if not cl.hits and REMOVE_RE.search(cl.norm):
            # "forget about the left side": a removal naming a side the intent keeps out of
            cl.hits = [L.Hit("keep_out", cl.text, {"region": side}, {}, True) for side in dict.fromkeys(
                re.findall(r"\bthe (left|right)\b", cl.norm)) if new.get(f"keep_out_{side}") is not None]
        keys = [L.hit_key(h) for h in cl.hits]
        # "maybe faster... actually no, keep the speed where it is", "hmm, scratch that, 0.6 is fine
        # as it is": what was asked before is taken back, and what is kept is not changed
        if _NOT_THAT_RE.match(cl.norm) and said_before:     # (alone, "not so high" asks for lower)
            # "faster... well, not faster, but finish sooner": the clause before taken back
            for k in said_before:
                merged.pop(k, None)
            said_before = []
            continue
        m_value = _VALUE_ONLY_RE.match(cl.norm)
        if m_value and not keys and len(said_before) == 1 and said_before[0] in merged:
            # "slower, like 0.2", "it goes too fast, put it at 0.2": the number is the value the
            # clause before asked to move
            _value_of_change(merged[said_before[0]][0], float(m_value.group(1)), new)
            continue
        kept = bool(AS_BEFORE_RE.search(cl.norm) or SATISFIED_RE.match(cl.norm))
        # ("drop the tilt rule. The time box stays as is.": what is kept is named, and is not the tilt)
        kept_other = kept and not keys and bool(_NAMED_SUBJECT_RE.match(cl.norm))
        if TAKEN_BACK_RE.search(cl.norm) or kept and not keys and not kept_other:
            for k in said_before if (TAKEN_BACK_RE.search(cl.norm) or not keys) else []:
                merged.pop(k, None)
        if kept:
            # "keep it at 0.3": the constraint whose threshold that is
            for c in new.constraints if not keys else ():
                for v in re.findall(r"(?<![\w.])" + NUM + r"(?![\w.])", cl.norm):
                    if c.threshold_field and any(math.isclose(float(v) * sc, float(c.threshold), rel_tol=1e-3)
                                                 for sc in field_scale(c.threshold_field, None)):
                        merged.pop(_KEY_OF.get(c.kind, c.name), None)
            for k in keys:
                merged.pop(k, None)
            said_before = keys or said_before
            continue
        said_before = keys or said_before
        partly = bool(NOT_PERFECTLY_RE.search(cl.norm))     # "it doesn't have to be perfectly vertical"
        # ("could it keep the cube upright?" asks; "it could go faster" permits)
        relax = (bool(_RELAX_RE.search(cl.norm)) or partly) and not AS_BEFORE_RE.search(cl.norm) \
            and (not QUESTION_RE.match(cl.norm) or bool(_ASKS_LOOSER_RE.search(cl.norm)))
        # "forget the gentle release and the speed limit": an item of the list keeps the removal
        remove = bool(REMOVE_RE.search(cl.norm)) and not partly or removing and bool(_LIST_ITEM_RE.match(cl.norm))
        removing = remove
        m_factor = L.FACTOR_RE.search(cl.norm)
        if m_factor and keys and not NO_HURRY_RE.search(cl.norm):
            # "gripper angle: double it": the factor scales the bound the clause names
            for h in cl.hits:
                param = _threshold_param(h)
                if param and param not in h.params and not [k for k in h.scale if k != "weight"]:
                    h.scale[param] = L.factor_of(m_factor.group(1))
        elif m_factor and not NO_HURRY_RE.search(cl.norm):
            # "that was too fast; halve it": the factor scales the bound the clause before was about
            for k in said_before:
                if k in merged:
                    h0 = merged[k][0]
                    param = _threshold_param(h0)
                    if param:
                        h0.scale[param] = L.factor_of(m_factor.group(1))
                        h0.params.pop(param, None)
            continue
        if remove and not keys and (_POINTS_BACK_RE.match(cl.norm) or re.search(r"\b(?:it|that|this|them)\b", cl.norm)):
            # "it can go near the cupboard, that doesn't matter anymore": what the clause before was about
            for k in said_before:
                if k in merged:
                    merged[k] = merged[k][:2] + (True,) + merged[k][3:]
            continue
        mild = bool(L.RX["mild"].search(cl.norm))
        hits = cl.hits
        if NO_HURRY_RE.search(cl.norm):     # "there's no hurry": a longer deadline, not a slower arm
            m_twice = L.FACTOR_RE.search(cl.norm)       # ("give it twice the time": by that factor)
            # ("give it two more seconds, no need to hurry": the time said is the change)
            said = [h for h in cl.hits if h.primitive == "time" and (h.delta or h.params)]
            hits, relax = said or [L.Hit("time", cl.text, {}, {"deadline_s": L.factor_of(m_twice.group(1))} if m_twice else {},
                                         mention=False)], True
        for h in hits:
            key = L.hit_key(h)
            # ("you can speed up a bit, 0.4 m/s is fine": a faster arm allowed, no deadline named)
            if h.primitive == "time" and relax and not (h.params or h.delta or h.scale) and any(x.primitive == "speed_limit" for x in hits) \
                    and not re.search(r"\b(?:deadline|time|seconds?|finish\w*|done|complet\w*|sooner|takes?|took|long)\b", cl.norm):
                continue
            if key not in merged:
                merged[key] = (L.Hit(h.primitive, h.phrase, dict(h.params), dict(h.scale), h.mention, dict(h.delta)),
                               relax, remove, mild, cl.text)
                continue
            m, r0, d0, mi0, text = merged[key]
            m.params.update(h.params)
            m.delta.update(h.delta)
            m.mention = m.mention or h.mention
            for k, f in h.scale.items():
                # "it takes too long, be faster": two clauses that imply one relaxation ask for one;
                # a factor said ("like, twice as high") is the change, not one more step
                implied = not h.mention and not m.mention
                m.scale[k] = f if L.FACTOR_RE.search(cl.norm) and k != "weight" else \
                    max(m.scale.get(k, 1.0), f, key=lambda x: abs(math.log(x))) if implied else m.scale.get(k, 1.0) * f
            merged[key] = (m, r0 or relax, d0 or remove, mi0 or mild, f"{text}, {cl.text}")
    # "takes forever, finish within 10 seconds": the deadline said is the change asked for, not a
    # faster arm as well
    if merged.get("time") and merged["time"][0].params.get("deadline_s") and "speed_limit" in merged \
            and not merged["speed_limit"][0].mention and merged["speed_limit"][0].scale.get("max_speed_mps", 1.0) > 1.0 \
            and not merged["speed_limit"][1]:       # ("..., and it can move a bit faster to make that happen": asked too)
        del merged["speed_limit"]
    # "it falls short of the cupboard, throw harder": the speed limit holds the throw back
    if isinstance(new.goal, TossIntoCupboard) and TOSS_HARDER_RE.search(L.normalize(sentence)) \
            and "speed_limit" not in merged:
        merged["speed_limit"] = (L.Hit("speed_limit", sentence, {}, {"max_speed_mps": 1.5}, False), False, False, False,
                                 sentence)
    if "place" in merged and isinstance(new.goal, PlaceOnPad):
        edits += _edit_tolerance(new, merged["place"], sentence, iteration)
    for h, relax, remove, mild, clause_text in merged.values():
        if h.primitive not in PRIMITIVE_TO_CONSTRAINT:
            continue
        if h.primitive == "no_toss" and (_is_contrast(h.phrase) or "gentle_release" in merged and not _forbids_tossing(h.phrase)):
            continue            # "it was dropping it": the gentle release it asks for bounds the drop
        if h.primitive == "no_toss" and goal is not None and _says_toss_goal(h.phrase):
            continue            # "not throw into cupboard, put cube on the pad instead": the goal replaced
        # a time without a number changes a deadline the intent has ("why does it take so long?",
        # "no hurry"); it adds none
        if h.primitive == "time" and not h.params.get("deadline_s") and not h.delta and not remove \
                and new.get("deadline") is None:
            continue
        if isinstance(new.goal, TossIntoCupboard) and h.primitive in ("no_toss", "gentle_release"):
            continue
        kind, fields = PRIMITIVE_TO_CONSTRAINT[h.primitive]
        name = f"keep_out_{h.params.get('region', 'cupboard')}" if kind == "keep_out" else kind
        current = new.get(name)
        sibling = {"max_height": "min_carry_height", "min_carry_height": "max_height"}.get(kind)
        if current is None and sibling and new.get(sibling) is not None and (remove or relax or h.delta):
            # "forget about how high it lifts it", "it can carry it higher": the height bound the intent
            # has, moved the same way (a number said for the other bound is not this one's)
            other = "height_max" if h.primitive == "height_min" else "height_min"
            param, other_param = PRIMITIVE_TO_CONSTRAINT[h.primitive][1], PRIMITIVE_TO_CONSTRAINT[other][1]
            rename = dict(zip(param, other_param))
            # (a relaxing number said with it is the sibling's: "it can go higher, like 30 cm" on a 25 cm cap)
            kept_params = {rename.get(k, k): v for k, v in h.params.items() if relax and isinstance(v, (int, float))
                           and (v > float(new.get(sibling).threshold)) == (sibling == "max_height")}
            h = L.Hit(other, h.phrase, kept_params, {rename.get(k, k): f for k, f in h.scale.items() if rename.get(k, k) not in kept_params},
                      h.mention, {rename.get(k, k): d for k, d in h.delta.items()})
            kind, fields = PRIMITIVE_TO_CONSTRAINT[other]
            name = kind
            current = new.get(name)
        # "no need to lift it 10 cm, 5 cm is fine": a new value said beside the removal is the change
        said_param = {f: p for p, f in fields.items()}.get(current.threshold_field) if current is not None else None
        if remove and said_param in h.params and not math.isclose(float(h.params[said_param]), float(current.threshold),
                                                                  rel_tol=1e-6):
            remove = False
        if remove:
            if current is not None:
                new.constraints = [c for c in new.constraints if c.name != name]
                edits.append(IntentEdit(sentence=sentence.strip(), change="removed", item=name, iteration=iteration))
            continue
        if current is None:
            if relax or not h.mention and not h.params:
                continue            # "it may tilt a bit" about a constraint it does not have
            values = {f: h.params[p] for p, f in fields.items() if p in h.params}
            try:
                c = CONSTRAINT_TYPES[kind](**values)
            except ValidationError as exc:      # "keep it under 3 metres": said, but out of the schema's range
                unused.append(f"{clause_text} (ignored: {out_of_range(exc)})")
                continue
            new.constraints.append(c)
            edits.append(IntentEdit(sentence=sentence.strip(), change="added", item=name,
                                    after=c.threshold, iteration=iteration))
            continue
        # another field than the threshold, stated ("don't let go of it from above 3 cm": the gentle
        # release's drop height) or complained about ("it drops the cube from too high")
        other_field_said = False
        for p, f in fields.items():
            if f == current.threshold_field or f == "region" or (p not in h.params and p not in h.scale):
                continue
            before_f = float(getattr(current, f))
            after_f = float(h.params[p]) if p in h.params else before_f * float(h.scale[p])
            if math.isclose(after_f, before_f, rel_tol=1e-6):
                continue
            if not set_field(current, f, after_f, clause_text, unused):
                continue
            other_field_said = other_field_said or p in h.params
            edits.append(IntentEdit(sentence=sentence.strip(), change="tightened" if after_f < before_f else "relaxed",
                                    item=f"{name}.{f}", before=round(before_f, 6), after=round(after_f, 6),
                                    iteration=iteration))
        field = current.threshold_field
        if not field:
            continue
        prim_param = {f: p for p, f in fields.items()}.get(field)
        before = float(getattr(current, field))
        after = None
        # "it went above my 10 cm line again": the limit restated in a complaint is to be tightened
        restated = prim_param in h.params and math.isclose(float(h.params[prim_param]), before, rel_tol=1e-6)
        said = L.normalize(clause_text)
        still_wrong = bool(_STILL_WRONG_RE.search(said) or VIOLATION_SAID_RE.search(said)) and (h.mention or restated)
        if prim_param in h.delta:
            after = before + float(h.delta[prim_param])      # "give it a couple more seconds"
        elif restated and TOO_STRICT_RE.search(said):
            # "5 seconds is too tight": the bound said is the one it has, and it is too strict
            factor = 1.5 ** (0.5 if mild else 1.0)
            after = before * (factor if current.stricter < 0 else 1.0 / factor)
        elif still_wrong and restated:
            # "it went much faster than 0.6 m/s, which I asked it not to": the limit said again, broken
            factor = 1.5 ** (0.5 if mild else 1.0)
            after = before / factor if current.stricter < 0 else before * factor
        elif restated and prim_param in h.scale:
            # "ten degrees seems generous; halve the tilt tolerance": the limit said, then scaled
            after = before * float(h.scale[prim_param])
        elif prim_param in h.params:
            after = float(h.params[prim_param])
        elif prim_param in h.scale:
            after = before * float(h.scale[prim_param])
        elif relax and not other_field_said:     # "from an inch up is fine": the drop height said is the change
            factor = 1.5 ** (0.5 if mild else 1.0)
            after = before * (factor if current.stricter < 0 else 1.0 / factor)
        elif still_wrong or h.primitive == "time" and "weight" in h.scale:
            # "the gripper is not pointing down enough", "it still tilts", "it took ages": complained
            # about though constrained, so stricter
            factor = 1.5 ** (0.5 if mild else 1.0)
            after = before / factor if current.stricter < 0 else before * factor
        if after is None or math.isclose(after, before, rel_tol=1e-6):
            continue
        if not set_field(current, field, after, clause_text, unused):
            continue
        stricter = (after - before) * current.stricter > 0
        edits.append(IntentEdit(sentence=sentence.strip(), change="tightened" if stricter else "relaxed",
                                item=name, before=round(before, 6), after=round(after, 6), iteration=iteration))
    edits += correction_edits(new, sentence, iteration, {e.item for e in edits})
    edits += named_direction_edits(new, clauses, sentence, iteration, {e.item for e in edits})
    edits = one_edit_per_item(edits)
    new.edits = list(intent.edits) + edits
    return new, edits, unused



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
