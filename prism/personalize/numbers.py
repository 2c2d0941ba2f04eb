"""Which term a number belongs to: numbers with units read from a clause (speeds, angles, times,
distances, in SI units and degrees), and each attached to the term the words around it name (a
height's bound and its direction, a release's drop height, a keep-out's radius, a pad's tolerance).
"""
from __future__ import annotations

import math
import re

from prism.errors import InstructionError

from prism.personalize.clauses import Clause, Hit, content_words, negated_before, negated_within
from prism.personalize.lexicon import (ANGLE_RE, ARM_MOTION_RE, DIST_RE, FILLER_RE, HEIGHT_BOUNDS, HEIGHT_CUE_RE,
                                       MIN_SPEED_BEFORE_RE, MIN_TIME_BEFORE_RE, NEG_REACH_WORDS, PLACE_CUE_RE, RX,
                                       SPEED_RE, STRETCH_BEFORE_RE, TIME_RE, VERTICAL_AFTER_RE, VERTICAL_BOUND_RE,
                                       metres_per)
from prism.tasks.state_api import CONTROL_HZ


# a bound said to hold all along, not at one moment: a height bound of the carry, not of the release
EVERY_STEP_RE = re.compile(r"\b(?:never|always|at all times|the whole time|all the time|throughout|ever|though|however)\b")


def about_release(n: str) -> bool:
    """A clause about letting go and not about the arm's motion ("release it slower", "no faster
    than 0.2 m/s when you let go"): its speed is the cube's when let go."""
    # ("don't release it while it's moving faster than 0.1 m/s": the cube moving as it is let go)
    return bool(RX["release"].search(n)) and (not ARM_MOTION_RE.search(n) or bool(
        re.search(r"\b(?:while|when|as) (?:it'?s|it is|it was|the cube is) (?:still )?moving\b", n)))


def extract_numbers(norm: str) -> tuple[dict[str, list[tuple[float, int, str]]], str]:
    """Values with units in SI/degrees: {"speed"|"angle"|"dist"|"time": [(value, position, text)]}."""
    out: dict[str, list[tuple[float, int, str]]] = {"speed": [], "angle": [], "dist": [], "time": []}
    s = norm

    def blank(m: re.Match) -> str:
        return " " * (m.end() - m.start())

    for m in SPEED_RE.finditer(s):
        v, unit = float(m.group(1)), m.group(2)
        out["speed"].append((v * metres_per(unit), m.start(), m.group(0)))
    s = SPEED_RE.sub(blank, s)
    for m in ANGLE_RE.finditer(s):
        v, unit = float(m.group(1)), m.group(2)
        out["angle"].append((math.degrees(v) if unit.startswith("rad") else v, m.start(), m.group(0)))
    s = ANGLE_RE.sub(blank, s)
    for m in TIME_RE.finditer(s):
        v, unit = float(m.group(1)), m.group(2)
        if "step" in unit:
            v = v / CONTROL_HZ
        elif unit.startswith(("ms", "milli")):
            v = v / 1000.0
        elif unit.startswith("min"):
            v = v * 60.0
        out["time"].append((v, m.start(), m.group(0)))
    s = TIME_RE.sub(blank, s)
    for m in DIST_RE.finditer(s):
        v, unit = float(m.group(1)), m.group(2)
        out["dist"].append((v * metres_per(unit), m.start(), m.group(0)))
    s = DIST_RE.sub(blank, s)
    return out, s


# the words of a clause that is only a bound ("..., and slower than 5 cm/s", "or under 10 cm")
_BOUND_ONLY_RE = re.compile(r"\b(?:slow\w*|fast\w*|quick\w*|low\w*|high\w*|under|below|above|over|at most|at least|"
                            r"no more than|no less than|not more than|less than|more than|within|than|no|not|max(?:imum)?|"
                            r"min(?:imum)?|or|and|but)\b|[,;]")


def is_bound_fragment(num_free: str) -> bool:
    """Whether a clause, its numbers taken out (``num_free``), is a bare bound with nothing of its
    own to bound: its numbers belong to what the clause before it was about."""
    rest = _BOUND_ONLY_RE.sub(" ", FILLER_RE.sub("", num_free.strip()))
    return num_free.strip() != "" and not content_words(rest) and bool(_BOUND_ONLY_RE.search(num_free))


def _height_cue_nearest(prefix: str) -> bool:
    """Whether the words just before a distance are about height: of the height words (*lift*,
    *raise*, *high*) and the placement words (the pad, *within*, *tolerance*) before it, the last
    one is a height word."""
    h = [m.end() for m in HEIGHT_CUE_RE.finditer(prefix)]
    p = [m.end() for m in RX["target"].finditer(prefix)] + [m.end() for m in PLACE_CUE_RE.finditer(prefix)]
    return bool(h) and (not p or max(h) > max(p))


def _height_bound(n: str, pos: int) -> str | None:
    """Which way the height number at ``pos`` bounds ("max" | "min" | None): the bound phrase that
    ends last before it decides (the longer one on a tie: "no lower than" over "lower than"), turned
    round by a negation a few words before it where the phrase allows ("don't lift it higher than")."""
    best = None
    for rx, direction, flips in HEIGHT_BOUNDS:
        for m in rx.finditer(n, max(0, pos - 50), pos):
            if best is None or (m.end(), -m.start()) > best[0]:
                best = ((m.end(), -m.start()), direction, flips, m.start())
    if best is None:
        return None
    _, direction, flips, start = best
    # ("don't let it lift the cube higher than"; not "no steep climbs: cube stays below", past a colon)
    if flips and negated_within(n, start, NEG_REACH_WORDS + 2) and negated_before(n, start):
        return "min" if direction == "max" else "max"
    return direction


# "decrease θ_max by 5°", "tighten the tilt by 5 degrees", "loosen the speed cap by 0.1 m/s": a change by the number
_CHANGE_BY_RE = re.compile(r"\b(?:(increas|rais|loosen|relax|widen|extend|lengthen|grow|bump|buff|(?:goes|go|going|went|moves?|moved) up)|"
                           r"(decreas|reduc|lower|cut|tighten|narrow|shorten|shrink|trim|nerf|(?:goes|go|going|went|moves?|moved) down))"
                           r"\w*\b[^.;,]{0,40}?\bby\s*$")
# "trim 3 degrees", "shave 2 seconds off", "add 5 cm": the change said by its verb alone, right before the number
_CHANGE_DIRECT_RE = re.compile(r"\b(?:(add|another|(?:move|bump|push|raise|nudge) (?:it|that|this) up)|"
                               r"(trim|shave|knock off|take off|(?:move|bump|push|lower|nudge) (?:it|that|this) down))\s*$")


def changed_by(n: str, pos: int) -> int:
    """+1 or -1 when the number at ``pos`` says by how much a bound goes up or down, else 0."""
    m = _CHANGE_BY_RE.search(n[max(0, pos - 60):pos]) or _CHANGE_DIRECT_RE.search(n[max(0, pos - 20):pos])
    return 0 if not m else 1 if m.group(1) else -1


def assign_numbers(cl: Clause, nums: dict, prims: list[str], feedback: bool = False) -> None:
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

    asked = {kind for kind, _ in cl.intents}
    for v, _pos, txt in nums["angle"]:
        # "allow a couple of degrees more tilt", "5 degrees less": a change of the bound, not a new one
        # ("5 degrees tighter", "a few degrees looser": the same change, said by its strictness)
        change = re.match(r"\s*(more|extra|less|fewer|tighter|stricter|looser)\b", n[_pos + len(txt):])
        by = changed_by(n, _pos) if feedback else 0
        if (change or by) and not asked & {"tilt", "gripper_other"}:
            prim, param = ("gripper_down", "max_angle_deg") if "gripper_down" in prims else ("upright", "max_tilt_deg")
            get(prim).delta[param] = by * v if by else v if change.group(1) in ("more", "extra", "looser") else -v
            continue
        # an angle bounds the gripper's tilt or the cube's ("keep it within 10 degrees"), the one
        # angle an intent bounds; "rotated 90 degrees" is about neither
        if asked & {"tilt", "gripper_other"}:
            continue                            # the angle of a request reported as unsupported
        if re.search(r"\b(?:rotat\w*|turn\w*|spin\w*)(?: \w+){0,2} $", n[max(0, _pos - 30):_pos]) \
                and not negated_within(n, _pos):
            cl.numbers_unassigned.append(txt.strip())     # "turn it 45 degrees": a rotation asked for
            continue
        if "gripper_down" in prims:
            get("gripper_down").params["max_angle_deg"] = v
        elif "upright" in prims or not RX["rotate"].search(n):
            get("upright").params["max_tilt_deg"] = v
        else:
            cl.numbers_unassigned.append(txt.strip())
    for v, pos, _txt in nums["speed"]:
        if feedback and (by := changed_by(n, pos)) and "gentle_release" not in prims:
            get("speed_limit").delta["max_speed_mps"] = by * v      # "reduce the speed limit by 0.1 m/s"
            continue
        # (said after watching, "it went much faster than 0.6 m/s" is the limit it broke)
        # ("don't release it while it's moving faster than 0.1 m/s" bounds the release)
        if not feedback and MIN_SPEED_BEFORE_RE.search(n[max(0, pos - 25):pos]) \
                and not negated_within(n, pos, NEG_REACH_WORDS + 2) and not RX["release"].search(n):
            cl.intents.append(("min_speed", cl.text))       # "at a speed of at least 0.5 m/s"
            continue
        # a speed about letting go ("release it slower, under 0.05 m/s") is the cube's speed then
        # a clause about the arm's motion ("move at up to 0.5 m/s", "it goes way past 30 cm/s") is the arm's speed
        arm_moves = bool(ARM_MOTION_RE.search(n) or re.search(r"\b(?:go|goes|going|went)\b|\b(?:the|its) speed\b|"
                                                              r"\bspeed (?:cap|limit|ceiling|max\w*|bound)\b|"
                                                              r"^\W*(?:max\w* |top |peak )?speed\b", n)) \
            and not re.search(r"\brelease speed\b", n)
        of_release = "gentle_release" in prims and not arm_moves and (
            "speed_limit" not in prims or re.search(r"\b(?:releas\w*|drop\w*|let go|land\w*|put|place|set)\b", n))
        # ("moving at under 2 cm/s when released": the cube's speed at the release)
        at_release = re.search(r"\bwhen (?:it(?:'s| is| was)? )?(?:released|let go)|\bat (?:the )?(?:release|moment of release)", n) or \
            (not arm_moves and RX["put_down"].search(n[:pos]))     # "set it down at no more than 5 cm/s"
        if of_release or about_release(n) or at_release:
            get("gentle_release").params["release_speed_mps"] = v
        # (the cube's free speed only where this clause forbids the toss or says the cube flies: "no
        # tossing. stay under 0.2 m/s" bounds the arm)
        elif "no_toss" in prims and "speed_limit" not in prims and not RX["slow"].search(n) and not arm_moves and (
                any(h.primitive == "no_toss" for h in cl.hits) or re.search(r"\b(?:fl[yi]\w*|flew|thr[oe]w\w*|toss\w*|airborne|free)\b", n)):
            get("no_toss").params["max_free_speed_mps"] = v
        else:
            get("speed_limit").params["max_speed_mps"] = v
    for v, pos, _txt in nums["time"]:
        if feedback and (by := changed_by(n, pos)) and not re.match(r"\s*(?:off|from)\b", n[pos + len(_txt):]):
            get("time").delta["deadline_s"] = by * v      # "raise the deadline by 5 seconds"
            continue
        if feedback and re.search(r"\b(?:an? )?(?:extra|additional|another)\s*$", n[max(0, pos - 25):pos]):
            get("time").delta["deadline_s"] = v          # "prescribe an extra 5 seconds"
            continue
        if MIN_TIME_BEFORE_RE.search(n[max(0, pos - 25):pos]) and not negated_within(n, pos, NEG_REACH_WORDS + 2):
            cl.intents.append(("min_time", cl.text))        # "take at least 10 seconds"
            continue
        # "2 seconds more", "a couple of seconds sooner": a change of the deadline, not a new one
        change = re.match(r"\s*(more|longer|extra|later|fewer|less|sooner|earlier|quicker|faster|shorter)\b",
                          n[pos + len(_txt):])
        if change:
            get("time").delta["deadline_s"] = v if change.group(1) in ("more", "longer", "extra", "later") else -v
            continue
        # "shave a second off it", "cut 2 s off the time limit", "add 3 seconds"
        if re.search(r"\b(?:shave|cut|take|knock|trim|shorten (?:it|that) by)\w*(?: \w+)?\W*$", n[max(0, pos - 25):pos]) \
                and re.match(r"\s*(?:off|from)\b", n[pos + len(_txt):]):
            get("time").delta["deadline_s"] = -v
            continue
        if re.search(r"\b(?:add|give it another|give it an extra|extend (?:it|that|the \w+) by)\W*$", n[max(0, pos - 25):pos]):
            get("time").delta["deadline_s"] = v
            continue
        if v <= 0.0:        # (a deadline of 0 would read as "no deadline": the horizon)
            raise InstructionError(f"{cl.text.strip()!r} asks for the task done in {v:g} s, which no "
                                   "placement can meet; give a deadline above 0 s")
        get("time").params["deadline_s"] = v
    for v, pos, txt in nums["dist"]:
        before = n[max(0, pos - 30):pos]
        after = n[pos + len(txt):pos + len(txt) + 25]
        if STRETCH_BEFORE_RE.search(before):
            continue                            # "it let the cube fall the last few centimetres": no bound
        # "lift it 5 cm higher than now": a change of the height bound, not a new one
        rel = re.match(r"\s*(higher|lower|more|less)(?: than (?:now|before|currently|that|it is|last time))?\b", after)
        if rel and re.search(r"\b(?:lift\w*|rais\w*|carr\w*|high\w*|low\w*|height)\b", n):
            up = rel.group(1) in ("higher", "more")
            prim = next((p for p in ("height_min", "height_max") if p in prims), "height_min")
            h = get(prim)
            h.delta["min_height_m" if prim == "height_min" else "max_height_m"] = v if up else -v
            h.scale.pop("min_height_m", None)
            h.scale.pop("max_height_m", None)
            continue
        bound = _height_bound(n, pos)
        # "10 cm max height", "a 12 cm height cap": the bound said after the number
        said_after = re.match(r"\W*(?:(max(?:imum)?|at most|or less|height (?:cap|limit|ceiling)|ceiling|cap)|"
                              r"(min(?:imum)?|at least|or more))\b", after)
        if said_after:
            bound = "max" if said_after.group(1) else "min"
        to_something = bool(re.match(r"\W*(?:from|of|away|off|to the (?:left|right))\b", after))   # "2 cm from the mark"
        # "don't let go of it from higher than 3 cm", "releasing it at most 2 cm above the table",
        # "releasing it no higher than 1 cm": the height it is let go from, not how high it may be carried
        # (the same for a clause of its own after one about letting go: "it drops it from 5 cm, keep it under 1 cm")
        # (but not a bound that holds throughout: "released slowly, never more than 10 in off the table")
        release_clause = RX["release"].search(n) or RX["drop"].search(n) or re.search(r"\blet (?:it|the \w+) fall\b", n) or \
            not cl.hits and "gentle_release" in prims and not EVERY_STEP_RE.search(n) \
            and not re.search(r"\b(?:height|ceiling)\b", n)     # ("..., stay under 25 cm height": its own quantity)
        if release_clause and (
                re.search(r"\bfrom\b|\b(?:drop|fall) of\W*$", before)
                or re.search(r"^\W*(?:above|over|off) the (?:table|surface)\b", after)
                or bound == "max" and not to_something and not RX["move"].search(n)):
            get("gentle_release").params["drop_height_m"] = v
            continue
        own_keep_out = [h for h in cl.hits if h.primitive == "keep_out"]
        # "stay an extra 5 cm away from the cupboard": a wider berth by that much
        if re.search(r"\b(?:an? )?(?:extra|additional|further|another)\s*$", before) and \
                (own_keep_out or RX["avoid"].search(n)):
            for h in own_keep_out or [get("keep_out", "cupboard")]:
                if h.params.get("region", "cupboard") == "cupboard":
                    h.delta["radius_m"] = v
                else:
                    h.delta["boundary_m"] = -v
            continue
        # ("keep out of the right lane beyond 0.4 m, and keep the cube below 20 cm": a clause of its
        # own with a vertical bound is a height, not the keep-out before it)
        vertical_bound = not own_keep_out and (re.search(r"\b(?:below|under|beneath|above|high\w*|low\w*|height|tall)\W*$", before)
                                               or re.search(r"\b(?:height|high\w*|tall|lift\w*|rais\w*)\b", n))
        if any(p == "keep_out" for p in prims) and not vertical_bound:
            side = re.search(r"\bto the (left|right)\b", n)       # "past 40 cm from the middle, to the right"
            by = changed_by(n, pos) if feedback else 0      # "raise the cupboard keep-out by 10 cm"
            for h in own_keep_out or [get("keep_out", side.group(1) if side else "cupboard")]:
                key = "radius_m" if h.params.get("region", "cupboard") == "cupboard" else "boundary_m"
                if by:
                    h.delta[key] = by * v
                else:
                    h.params[key] = v
            continue
        # "error under 5 mm", "placement accuracy within 1 cm": how far from the mark, not a height
        if re.search(r"\b(?:error|offset|accuracy|precision|deviation|tolerance)\s+(?:(?:of|is|under|below|within|less than|"
                     r"at most|max(?:imum)?|<=?|≤|=)\s*)*$", before) and "keep_out" not in prims:
            get("place").params["tolerance_m"] = v
            continue
        height_ctx = bool(RX["height"].search(n)) and not RX["target"].search(n) \
            or any(p in prims for p in ("height_min", "height_max")) \
            or _height_cue_nearest(n[:pos]) \
            or bool(VERTICAL_AFTER_RE.match(after)) \
            or bool(VERTICAL_BOUND_RE.search(before)) and not to_something
        # (the last two: "8 cm above the table", "at least 10 cm up", "the cube never going over 9 cm")
        if height_ctx:
            is_max = bound == "max"
            is_min = bound == "min" or bound is None and bool(re.search(r"\b(?:lift\w*|rais\w*|clearance)\b", n))
            if is_max or ("height_max" in prims and not is_min):
                get("height_max").params["max_height_m"] = v
                continue
            # a height stated with no bound ("carry it 5 cm above the table") is one to reach
            if is_min or "height_min" in prims or bound is None:
                get("height_min").params["min_height_m"] = v
                continue
        # "within 3 cm is close enough": a placement's tolerance, said without the pad
        close_enough = re.search(r"\b(?:close|accurate|precise|near|good) enough\b", n) and (
            re.search(r"\bwithin\W*$", before) or re.match(r"\W*(?:from|of|off) (?:the )?(?:cent|middle|pad|mark|spot|target)", after))
        # "a 5 cm tolerance", "within 4 cm of the centre"
        said_tolerance = re.match(r"\W*(?:tolerance|accuracy|precision)\b", after) or \
            re.search(r"\b(?:tolerance|accuracy|precision|error) of\W*$", before) or \
            re.search(r"\bwithin\W*$", before) and re.match(r"\W*(?:of|from) (?:the )?(?:cent(?:er|re)|middle)\b", after) or \
            (re.search(r"\b(?:inside|within|close|circle|at most|no more than|less than|further than|farther than)\b", n)
             or not before.strip()) and \
            re.match(r"\W*(?:of|from) (?:the )?(?:cent(?:er|re)|middle)\b", after) and "keep_out" not in prims
        if close_enough or said_tolerance:      # "3 cm from the centre is accurate enough": the tolerance itself
            get("place").params["tolerance_m"] = v
            continue
        if "place" in prims or RX["target"].search(n):
            qualified = re.search(r"\b(?:within|inside|less than|under|at most|no more than|no further than|"
                                  r"tolerance|accuracy|precision|error of|to)\W*$", before) or \
                re.search(r"^\W*(?:tolerance|accuracy|precision|or (?:less|closer|better))\b", after) or \
                re.search(r"\b(?:at most|at the most|or less|or closer|max(?:imum)?)\W*$", n[pos + len(txt):])
            complaint = re.search(r"^\s*(?:off|away|short|from|wide|too far|to the (?:left|right)|out)\b", after) \
                or RX["more_precise"].search(n)
            if complaint and not qualified and v > 0:     # "it stops 5 cm off the mark": be more precise
                sc = get("place").scale
                sc["tolerance_m"] = min(sc.get("tolerance_m", 1.0), 0.67)
            else:
                get("place").params["tolerance_m"] = v
            continue
        cl.numbers_unassigned.append(txt.strip())
