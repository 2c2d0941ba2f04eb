"""Reading instructions and feedback: clauses, negation, numbers with units, comparatives.

The text is split into clauses (:mod:`prism.personalize.clauses`), each clause is matched against the vocabulary of
:mod:`prism.personalize.vocabulary` (with negation, numbers with units and comparatives) into
:class:`Hit` s, and the hits of all clauses are merged into a :class:`RewardSpec`
(:func:`parse_instruction`) or applied to one (:func:`apply_feedback`). The success compiler
(:mod:`prism.intent.parse`) reads text through the same functions, so a phrase means the same
thing to the reward and to the measure of success.
"""
from __future__ import annotations

import math
import re

from prism.errors import InstructionError
from prism.personalize.asides import asides_marked
from prism.personalize.viewpoint import speaker_sides_as_robot_sides
from prism.personalize.clauses import (TASK_WORD_RE, Clause, Hit, clause_texts, content_words, describes_what_happened, looks_like_request, negated_before, negated_within,
                                       normalize as _normalize)
from prism.personalize.lexicon import (PURPOSE_RE, SLOW_COMPLAINT_RE, NAMED_DEADLINE_RE, ASKS_NOTHING_RE, SAYS_NOTHING_RE, CEILING_RE, DISCOURSE_RE, EMPHASIS_ONLY_RE, MIN_LIFT_RE, NAMED_HEIGHT_RE, NAMED_KEEP_OUT_RE, NAMED_RELEASE_RE, NAMED_GRIPPER_RE, NO_RUSH_RE,
                                       OFF_SIDE_RE, QUESTION_RE, REASON_RE, CLOSING_RE, SELF_CORRECTION_RE,
                                       factor_of, AS_MUCH_AS_BOUND, AS_MUCH_AS_RE, COMPLAINT_RE, DESCRIBED_RE, DIST_RE,
                                       EXPLAINED_ALWAYS, FACTOR_RE, FAST_COMPLAINT_RE, FILLER_RE, FLIP_VERBS, FURTHER_RE,
                                       HEIGHT_LIMIT_RE, JUST_ENOUGH_RE, LEAVE_TABLE_RE, NEG_RE, NEUTRAL_RE,
                                       NOT_LIFTED_M, NOT_LIFT_RE, NOT_TOO_RE, PASSIVE_PERMIT_RE, PRAISE_BEFORE_RE, RX,
                                       RX_MEANS, SIDE_APPROACH_RE, SLIDE_VERBS, STOPWORDS, TOO_HIGH_RE, TOSS_VERBS, UNSUPPORTED_RE)
from prism.personalize.rewrites import said_in_context
from prism.personalize.numbers import about_release, assign_numbers, extract_numbers, is_bound_fragment
from prism.personalize.vocabulary import (DEFAULT_INSTRUCTION, FEEDBACK_EMPHASIS, PRIMITIVES, REGIONS, WEIGHT_RANGE,
                                          RewardSpec, Term)

# ----------------------------------------------------------------------------------------------
# text analysis
# ----------------------------------------------------------------------------------------------


# an avoid word names what it governs within this many words after it ("avoid hitting the cupboard")
AVOID_REACH_WORDS = 4


def avoided(n: str, m_reg) -> bool:
    """Whether the region mention ``m_reg`` is what an avoid word in clause ``n`` governs: the word
    comes at most AVOID_REACH_WORDS words before it, or is a passive "avoided" right after it. In
    *"put it on the left half while avoiding the cupboard"* the cupboard is avoided, the left is not."""
    before = list(RX["avoid"].finditer(n[:m_reg.start()]))
    if before and len(n[before[-1].end():m_reg.start()].split()) <= AVOID_REACH_WORDS:
        return True
    return bool(re.match(r"\W*(?:\w+\W+)?(?:be |is |are )?avoided\b", n[m_reg.end():]))


def _factor(base: float, clause: str) -> float:
    if RX["strong"].search(clause):
        return base ** 2
    if RX["mild"].search(clause):
        return base ** 0.5
    return base


def _lead_word(norm: str) -> str:
    rest = FILLER_RE.sub("", norm.rsplit(":", 1)[-1].strip())     # "change of plan, though: toss it in"
    m = re.match(r"[a-z']+", rest)
    return m.group(0) if m else ""


def _is_imperative(norm: str, verbs: tuple[str, ...]) -> bool:
    w = _lead_word(norm)
    # "would you mind tossing it": the request's gerund
    gerund = w.endswith("ing") and bool(re.search(r"\bmind " + re.escape(w), norm))
    stem = w[:-3] if gerund else w
    return any(stem == v or (stem.startswith(v) and len(stem) <= len(v) + 1) or (gerund and v.startswith(stem))
               for v in verbs)


def _analyse(raw: str, prev_prims: list[str], feedback: bool = False, prev_numbered: list[str] = (),
             released_gently: bool = False) -> Clause:
    norm = _normalize(raw)
    cl = Clause(raw, norm)
    nums, num_free = extract_numbers(norm)
    # ("release it gently, no faster than 5 cm/s": a bare speed after a release said with its manner
    # is the release's; "gentle release, nothing faster than 0.3 m/s" lists two items)
    if not prev_numbered and released_gently and nums["speed"] and not (nums["angle"] or nums["dist"] or nums["time"]):
        prev_numbered = ["gentle_release"]
    if prev_numbered and any(nums.values()) and is_bound_fragment(num_free) and not _OTHER_QUANTITY_RE.search(norm):
        # "release it no more than 1 cm above the table and slower than 5 cm/s": the release's
        # speed (what the clause before gave its number to)
        assign_numbers(cl, nums, list(prev_numbered) + [p for p in prev_prims if PRIMITIVES[p].kind == "stage"],
                       feedback)
        return cl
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

    # "no rush, but finish within 6 s": in an instruction no hurry asks for no slower arm (said after
    # watching, it asks for a longer deadline: the intent editor reads it)
    n = norm if feedback else NO_RUSH_RE.sub(" ", norm)
    # the text the *too* of a complaint is read in. In an instruction "not too fast" asks for the
    # plain bound; said after watching the robot, "don't go too fast" still says it went too fast
    n_complaint = n if feedback else NOT_TOO_RE.sub(r"\1\2 ", n)
    # -- gripper orientation (before upright: "keep the gripper vertical" is not about the cube)
    gripper_ctx = bool(RX["gripper"].search(n) and RX["down_dir"].search(n)) or bool(RX["top_grasp"].search(n)) \
        or bool(RX["gripper_tilt"].search(n)) \
        or ("gripper_down" in prev_prims and bool(re.search(r"\b(?:off|from|of) (?:the )?vertical\b", n))
            and not re.search(r"\b(?:cube|block|tilt\w*)\b", n)) \
        or ("gripper_down" in prev_prims and bool(re.match(r"^\W*(?:but )?(?:not|no|never)?\s*(?:more than|over|above|beyond|"
                                                           r"within|at most|up to)\s+\d", n))
            and not re.search(r"\b(?:cube|block)\b", n))      # "keep the gripper down, not more than 15 degrees tilted"
    # a complaint that it still happens ("it tilts too much", "the hand still tilts a bit") asks
    # for a stricter limit on a constraint the intent has
    complaint = bool(COMPLAINT_RE.search(n))
    n_plain = re.sub(r"\btoo much\b", "", n)      # a complaint's "too much" is not "much stricter"
    if gripper_ctx:
        hit("gripper_down", scale={"max_angle_deg": _factor(0.67, n_plain)} if complaint and RX["gripper_tilt"].search(n) else {})

    # -- flip / upright
    m_flip = RX["flip"].search(n)
    if m_flip and not negated_before(n, m_flip.start()) and _is_imperative(n, FLIP_VERBS):
        cl.intents.append(("flip", raw))
    elif not gripper_ctx:
        m_up = RX["upright"].search(n)
        m_rot = RX["rotate"].search(n)
        if m_up and m_up.group(0) == "orientation" and m_rot and not negated_before(n, m_rot.start()):
            m_up = None     # "the yaw rotated by 90° from its initial orientation": a rotation asked for
        rot_of_cube = bool(m_rot) and negated_before(n, m_rot.start()) and \
            not RX["gripper"].search(n, m_rot.end(), m_rot.end() + 25)     # "without turning the gripper"
        if m_up or rot_of_cube or m_flip:   # m_flip: "without flipping it"
            hit("upright")
        if m_up and complaint and re.search(r"\b(?:tilt\w*|lean\w*|wobbl\w*|tip\w*)\b", n) \
                and not negated_before(n, m_up.start()):
            hit("upright", scale={"max_tilt_deg": _factor(0.67, n_plain), "weight": _factor(1.5, n_plain)})
    tighter_tilt = bool(RX["upright"].search(n) and re.search(r"\btighter\b", n))
    if (RX["more_upright"].search(n) or tighter_tilt) and gripper_ctx:
        hit("gripper_down", scale={"max_angle_deg": _factor(0.67, n)})     # "keep the gripper straighter"
    elif RX["more_upright"].search(n) or tighter_tilt:
        hit("upright", scale={"max_tilt_deg": _factor(0.67, n), "weight": _factor(1.5, n)})

    # -- toss
    m_toss = RX["toss"].search(n)
    # "great toss": praise, neither a request nor a complaint
    # ("the throws look great": praise after the word too)
    if m_toss and not PRAISE_BEFORE_RE.search(n[:m_toss.start()]) and not re.match(
            r"\s+(?:look|looks|looked|are|were|was|is|went)\s+(?:\w+\s+)?(?:great|good|nice|fine|perfect|lovely|excellent|in)\b",
            n[m_toss.end():]):
        if negated_before(n, m_toss.start()):
            hit("no_toss")
        elif _is_imperative(n, TOSS_VERBS) or re.search(r"\bby (?:a |an |means of (?:a )?)?" + re.escape(m_toss.group(0)) + r"\b", n) or \
                not feedback and _is_imperative(QUESTION_RE.sub("", n).strip(), TOSS_VERBS) or \
                re.search(r"\byou (?:should |must |can |could |will )?" + re.escape(m_toss.group(0)) + r"\b", n) or \
                re.search(r"\b(?:be|is|are|being|been|gets?) (?:thrown|tossed|flung|lobbed|chucked|hurled)\b", n) or \
                not feedback and re.search(r"\bthe (?:toss|throw)\b", n):
            # "toss it in", "... by throwing it", "it is to be tossed in", "the toss must happen within 8 s"
            cl.intents.append(("toss", raw))    # "toss it in", "get it into the cupboard by throwing it"
        else:
            hit("no_toss")                      # a complaint: "it still tosses the cube"
    m_air = RX["airborne"].search(n)
    if m_air and re.search(r"\b(?:arm|gripper|hand|robot|claw)\b(?:\s+\w+){0,3}\s*$", n[:m_air.start()]):
        # "the arm was flying around really fast": the arm's speed, not a cube in flight
        hit("speed_limit", scale={"max_speed_mps": _factor(0.67, n_plain)})
    elif m_air:
        hit("no_toss")
    m_off = OFF_SIDE_RE.search(n)
    if feedback and m_off and (describes_what_happened(n) or re.match(
            r"^\W*(?:it|the (?:arm|gripper|robot|hand|claw|cube|block))\s+(?:still |always |keeps? )?\w+s\b", n)):
        # "it carried the cube right off the left edge", "it swings way out to the right": a side it
        # should stay out of
        hit("keep_out", params={"region": next(g for g in m_off.groups() if g)})
    if feedback and describes_what_happened(n) and RX["keep_high"].search(n) and not re.search(
            r"\b(?:barely|only just|hardly|not (?:high|enough)|too low)\b", n):
        hits.pop("height_min", None)            # "it hoisted the cube way up": too high, not a lift asked for
        hit("height_max", scale={"max_height_m": 0.67})
    if feedback and SIDE_APPROACH_RE.search(n) and not gripper_ctx:
        hit("gripper_down")                     # "it came at the cube from the side": not pointing down
    m_cup = RX["cupboard"].search(n)
    if m_cup and not RX["avoid"].search(n) and negated_before(n, m_cup.start()) \
            and not re.match(r"\s*(?:area|zone|region|space|vicinity|surroundings)\b", n[m_cup.end():]) \
            and re.search(r"\b(?:in|into|inside)\b", n) \
            and not re.search(r"\b(?:its|the|their) way (?:in)?to (?:the )?$", n[:m_cup.start()]):
        hit("no_toss")                          # "not into the cupboard"

    # -- drop / gentle
    m_drop = RX["drop"].search(n)
    if m_drop:
        if negated_before(n, m_drop.start()) or not _is_imperative(n, ("drop",)):
            hit("gentle_release")
            hit("no_toss")
        else:
            hit("place")                        # "drop it on the mark" (imperative)
    m_gentle = RX["gentle"].search(n)
    # ("since the cupboard's shelves are fragile": fragile said of the scene, not of the cube)
    scene_fragile = m_gentle and m_gentle.group(0) in ("fragile", "delicate") and \
        re.search(r"\b(?:cupboard|shel\w+|table|pad|robot|arm|gripper|sensor\w*|camera\w*)\b", n[:m_gentle.start()]) and \
        not re.search(r"\b(?:cube|block|it)\b", n[:m_gentle.start()])
    # ("lagging so hard": an intensifier, with nothing let go of; "it's so cautious it looks timid",
    # said of what it did: too slow, not a softer release)
    intensifier = m_gentle and m_gentle.group(0) == "hard" and not re.search(
        r"\b(?:drop\w*|land\w*|releas\w*|let\w* (?:it |the cube )?(?:go|fall)|put\w*|set\w*|plac\w*|lower\w*|hit\w*|slam\w*|"
        r"bang\w*|down|fall\w*|bounc\w*)\b", n)
    too_careful = feedback and m_gentle and re.search(r"\b(?:so|too|overly|very|really) (?:cautious|careful)\w*", n) \
        and not RX["release"].search(n) and not re.search(r"\blet\w* (?:it |the cube )?go\b", n)
    if m_gentle and not scene_fragile and not intensifier and not too_careful:
        hit("gentle_release")
    if RX["gentler"].search(n):
        hit("gentle_release", scale={"weight": _factor(1.5, n), "release_speed_mps": _factor(0.67, n)})
        hit("speed_limit", scale={"max_speed_mps": _factor(0.8, n)}, mention=False)

    # -- speed / time
    # (feedback: "bit slow getting there", "it's giving slow", "a tad slow": a complaint, as too slow)
    m_slow_said = feedback and SLOW_COMPLAINT_RE.search(n)
    if RX["too_slow"].search(n) or m_slow_said and not negated_before(n, m_slow_said.start()):
        hit("time", scale={"weight": _factor(1.5, n)})
        if feedback:        # "much too slow": a speed limit the intent has is relaxed (none is added)
            hit("speed_limit", scale={"max_speed_mps": _factor(1.5, n)}, mention=False)
    else:
        m_fast = RX["fast"].search(n)
        fast_neg = bool(m_fast and negated_before(n, m_fast.start()))
        if about_release(n) and (RX["slower"].search(n) or fast_neg or RX["slow"].search(n)):
            hit("gentle_release", scale={"weight": _factor(1.5, n), "release_speed_mps": _factor(0.67, n)}
                if RX["slower"].search(n) else {})
        elif RX["slower"].search(n_complaint):
            hit("speed_limit", scale={"max_speed_mps": _factor(0.67, n), "weight": _factor(1.25, n)})
        elif fast_neg:
            hit("speed_limit")
        elif RX["slow"].search(n):
            m_slow = RX["slow"].search(n)
            described = feedback and DESCRIBED_RE.search(n[:m_slow.start()])    # "it went a bit slowly": what it did
            if not described and negated_before(n, m_slow.start()) and not re.search(r"\bno rush\b", n):
                cl.intents.append(("fast", raw))          # "don't move slowly"
            elif not described:
                hit("speed_limit")
        elif m_fast and feedback and FAST_COMPLAINT_RE.search(n) and not RX["faster"].search(n):
            # "it's still a bit fast": a complaint, a stricter limit
            hit("speed_limit", scale={"max_speed_mps": _factor(0.67, n), "weight": _factor(1.25, n)})
        elif m_fast:
            if feedback and RX["faster"].search(n):
                # "you can go a bit faster": a speed limit the intent has is relaxed (none is added)
                hit("speed_limit", scale={"max_speed_mps": _factor(1.5, n)}, mention=False)
            if RX["finish"].search(n):
                hit("time")
            elif RX["move"].search(n):
                cl.intents.append(("fast", raw))
            else:
                hit("time")

    # "speed doesn't matter", "forget about the speed": about the speed limit, though no speed word
    # above asked for one
    if "speed_limit" not in hits and RX["speed_word"].search(n) and RX["permit"].search(n):   # permit: removals too
        hit("speed_limit", mention=False)

    m_limit = HEIGHT_LIMIT_RE.search(n)
    if m_limit and not {"height_max", "height_min"} & set(hits):
        # "the height limit is too strict, 20 cm is fine"; "the min carry height constraint": a lift
        lower = re.search(r"\b(?:min(?:imum)?|lowest|least|carry|lift)\b(?:\W+\w+){0,2}\W*$", n[:m_limit.start()])
        hit("height_min" if lower else "height_max")

    # -- smoothness
    if RX["smooth"].search(n):
        hit("smooth")
    if RX["smoother"].search(n):
        hit("smooth", scale={"weight": _factor(1.5, n)})

    # -- keep-out regions ("keeping at least 20 cm from the cupboard": a clearance, so a keep-out)
    # "never bring the gripper within 10 cm of the cupboard": the same, negated
    if m_cup and DIST_RE.search(n[:m_cup.start()]) and (
            re.search(r"\b(?:away )?from (?:the )?$", n[:m_cup.start()]) or
            re.search(r"\bwithin \S+ ?\w* of (?:the )?$", n[:m_cup.start()]) and negated_before(n, m_cup.start())):
        hit("keep_out", params={"region": "cupboard"})
    # "it can get a bit closer to the cupboard": a narrower berth; "don't worry about the cupboard": it goes
    m_closer = re.search(r"\b(?:closer|nearer) to (?:the )?(?:cupboard|cabinet|shelf|closet)\b", n)
    if m_closer:
        hit("keep_out", params={"region": "cupboard"}, scale={"radius_m": _factor(0.67, n)}, mention=False)
    elif m_cup and RX["permit"].search(n) and not RX["avoid"].search(n):
        hit("keep_out", params={"region": "cupboard"}, mention=False)
    m_side = RX["stay_side"].search(n)
    if m_side:
        hit("keep_out", params={"region": "right" if m_side.group(1) == "left" else "left"})
    else:
        neg = bool(NEG_RE.search(n))
        for region in REGIONS:
            # every mention: "put it on the right half without ever going more than 35 cm to the right"
            for m_reg in RX[region].finditer(n):
                if re.search(r"\b(?:its|the|their) way (?:over )?(?:in)?(?:to|towards?) (?:the )?$", n[:m_reg.start()]):
                    continue                    # "on its way to the right half": where it goes
                avoid = avoided(n, m_reg)
                if avoid or (neg and RX["near"].search(n) and negated_before(n, m_reg.start())):
                    break
            else:
                continue
            if avoid or (neg and RX["near"].search(n) and negated_before(n, m_reg.start())):
                if region == "cupboard" and m_toss and not avoid:
                    continue
                # "stay further from the cupboard", "it got too close to it": a wider berth
                wider = region == "cupboard" and FURTHER_RE.search(n)
                hit("keep_out", params={"region": region}, scale={"radius_m": _factor(1.5, n)} if wider else {})

    # -- height
    m_leave = LEAVE_TABLE_RE.search(n)
    if NOT_LIFT_RE.search(n) or _is_imperative(n, SLIDE_VERBS) or \
            (m_leave and negated_within(n, m_leave.start())):
        # "without lifting it", "don't raise the cube", "slide it to the mark": it stays on the table
        hit("height_max", params={"max_height_m": NOT_LIFTED_M})
    # "it drops the cube from too high": the height it is let go from, not how high it is carried
    letting_go = bool(RX["release"].search(n) or m_drop) and not RX["move"].search(n)
    if RX["keep_low"].search(n) and letting_go:
        hit("gentle_release", scale={"drop_height_m": 0.67} if TOO_HIGH_RE.search(n_complaint) else {})
    elif RX["keep_low"].search(n):
        hit("height_max", scale={"max_height_m": 0.67} if TOO_HIGH_RE.search(n_complaint) else {})
    # said after watching, "it barely clears the table" is too low; asked for, it is a small lift
    barely = feedback and re.search(r"\b(?:barely|only just|hardly) clears?\b", n)
    m_high = RX["keep_high"].search(n)
    if m_high and not RX["keep_low"].search(n) and (barely or not JUST_ENOUGH_RE.search(n)) \
            and not _is_imperative(n, SLIDE_VERBS):     # "drag it to the mark" slides it; "it drags" is too low
        # a negation flips an ask to keep it high ("not lifting it high": kept low), not a word
        # that already names the fault ("carried, not dragged" is lifted)
        asks_high = not re.match(r"drag|too low|barely|only just|hardly", m_high.group())
        if not feedback and asks_high and negated_within(n, m_high.start(), 3) and negated_before(n, m_high.start()):
            hit("height_max")                   # "not lifting it high": kept low
        else:
            hit("height_min", scale={"min_height_m": 1.5} if barely or re.search(r"\btoo low\b", n_complaint) else {})
    m_higher = RX["higher"].search(n)
    # ("don't lift it higher than your nose": a ceiling without a number; with one, the number's)
    higher_negated = not feedback and bool(m_higher) and negated_within(n, m_higher.start(), 4) \
        and negated_before(n, m_higher.start()) and not DIST_RE.search(n)     # (a negation ends at a colon)
    if m_higher and (not RX["min_words"].search(n) or higher_negated):
        if higher_negated and "height_min" not in hits:
            hit("height_max")                   # "don't lift it higher than your nose": a ceiling
        elif CEILING_RE.search(n) and not MIN_LIFT_RE.search(n):
            hit("height_max", scale={"max_height_m": _factor(1.5, n)}, mention=False)   # "the ceiling can be higher"
        else:
            hit("height_min", scale={"min_height_m": _factor(1.5, n)})
    if RX["lower_cmp"].search(n) and not RX["max_words"].search(n) and not RX["put_down"].search(n):
        if MIN_LIFT_RE.search(n):               # "could the minimum lift be a bit lower": the lift asked for
            hit("height_min", scale={"min_height_m": _factor(0.67, n)})
        else:
            hit("height_max", scale={"max_height_m": _factor(0.67, n)})
    # a bound named by its noun ("the left boundary feels cramped", "that height requirement, forget
    # it"): the constraint the intent has, to be changed or dropped, never a new one
    m_named = NAMED_KEEP_OUT_RE.search(n)
    if m_named:
        hit("keep_out", params={"region": next(g for g in m_named.groups() if g)}, mention=False)
    if NAMED_RELEASE_RE.search(n) and "gentle_release" not in hits:
        hit("gentle_release", mention=False)
    if NAMED_GRIPPER_RE.search(n) and "gripper_down" not in hits:
        hit("gripper_down", mention=False)
    if NAMED_HEIGHT_RE.search(n) and not {"height_min", "height_max"} & set(hits):
        hit("height_min" if MIN_LIFT_RE.search(n) else "height_max", mention=False)
    # ("halve the time limit", "the deadline: double it", "the lift height, half that")
    if feedback and FACTOR_RE.search(n):
        if NAMED_DEADLINE_RE.search(n) and "time" not in hits:
            hit("time", mention=False)
        if re.search(r"\b(?:carry height|lift)\b", n) and not {"height_min", "height_max"} & set(hits):
            hit("height_min", mention=False)

    # -- stages
    if RX["target"].search(n) or RX["put_down"].search(n) or RX["release"].search(n) or \
            (RX["on_table"].search(n) and RX["place_verb"].search(n)):
        hit("place")
    if RX["precise"].search(n) and not RX["more_precise"].search(n) and not DIST_RE.search(n):  # a stated tolerance wins
        hit("place", scale={"tolerance_m": 0.8})
    if RX["more_precise"].search(n) and not tighter_tilt:
        hit("place", scale={"tolerance_m": _factor(0.67, n), "weight": _factor(1.25, n)})
    m_loose = RX["less_precise"].search(n)
    # ("not just roughly on it" asks for precision; "the gripper roughly facing down" is no placement)
    if m_loose and not negated_within(n, m_loose.start(), 2) and (
            RX["target"].search(n) or RX["place_verb"].search(n) or re.search(r"\b(?:placement|precision|accura\w*)\b", n)):
        hit("place", scale={"tolerance_m": _factor(1.5, n)})
    if RX["grasp"].search(n) and not gripper_ctx:
        hit("grasp")
    if RX["reach"].search(n):
        hit("reach")
    if RX["carry"].search(n):
        hit("carry")

    # -- requests nothing rewards (reported, see UNSUPPORTED_RE)
    lead = FILLER_RE.sub("", n)
    for kind, rx in UNSUPPORTED_RE.items():
        m_un = rx.search(lead if kind in ("shake", "tilt") else n)
        if not m_un or kind not in ("tilt", "hold_on") and negated_before(n, n.find(m_un.group(0))):
            continue                            # ("tilt" is a lead verb: "don't tilt it" never matches)
        # feedback says what happened ("it ends up next to the pad"), not a new request
        if kind == "grip_force":                # "squeeze it more softly" is no gentler release
            hits.pop("gentle_release", None)
            if "speed_limit" in hits and not hits["speed_limit"].mention:
                hits.pop("speed_limit")
        if feedback:
            if kind == "gripper_other":
                hit("gripper_down")             # "the gripper keeps twisting sideways": a complaint
            continue
        cl.intents.append((kind, raw))
        hits.pop({"tilt": "upright", "gripper_other": "gripper_down"}.get(kind, ""), None)
    if any(kind in ("conditional", "choice") for kind, _ in cl.intents):
        return cl                               # nothing of a condition or a choice holds always: reported

    # "lift it as high as you need", "go as fast as you like": the bound on that quantity is dropped
    m_as = AS_MUCH_AS_RE.search(n)
    if m_as:
        bound = AS_MUCH_AS_BOUND[re.sub(r"(?:er|est|ly)$", "", m_as.group(1))]
        for opposite in ("height_min", "height_max", "speed_limit", "time"):
            hits.pop(opposite, None)
        cl.intents = [(k, p) for k, p in cl.intents if k != "fast"]
        hit(bound, mention=False)
    elif RX["permit"].search(n) and re.search(r"\bheights?\b|\bhow (?:high|low)\b|\blift\w* (?:requirement|rule|limit)", n) \
            and not {"height_min", "height_max"} & set(hits):
        hit("height_max", mention=False)        # "forget the height thing" (the editor finds which bound)
    # (not "the whole time", "every time": how long a rule holds, no time limit)
    if RX["permit"].search(n) and re.search(r"\b(?:time limit|deadline|(?<!whole )(?<!entire )(?<!all the )(?<!every )(?<!each )"
                                            r"(?<!any )(?<!this )(?<!next )(?<!last )(?<!first )(?<!same )time)\b", n) \
            and "time" not in hits:
        hit("time", mention=False)              # "don't worry about the time limit"

    # -- numbers
    # "half as fast", "twice as high": the factor said, not the comparative's usual step
    m_factor = FACTOR_RE.search(n)
    if m_factor:
        for h in hits.values():
            for k in [k for k in h.scale if k != "weight"]:
                h.scale[k] = factor_of(m_factor.group(1))
    # "at release the cube should be moving slowly, at most 5 cm/s": the slowness is the release's
    if n.startswith("at release ") and "speed_limit" in hits and not hits["speed_limit"].params:
        hits.pop("speed_limit")
    cl.hits = list(hits.values())
    # (a clause about a quantity no rule has, "the yaw rotated by 90°", lends its number to no rule before it)
    assign_numbers(cl, nums, [h.primitive for h in cl.hits] or ([] if _OTHER_QUANTITY_RE.search(n) else prev_prims), feedback)

    if not cl.hits and not cl.intents and not cl.numbers_unassigned:
        # "away from the robot": only scene words; "which would spoil the test", "so that it clears
        # the clutter": a reason, which asks for nothing
        cl.filler = not content_words(NEUTRAL_RE.sub(" ", DISCOURSE_RE.sub(" ", n))) or bool(REASON_RE.match(n)) or \
            bool(CLOSING_RE.match(n)) or not feedback and bool(describes_what_happened(n, any_subject=True) or ASKS_NOTHING_RE.match(n)
                                                                or not looks_like_request(n))
    m_permit = RX["permit"].search(n)
    passive = m_permit and PASSIVE_PERMIT_RE.match(n, m_permit.start())
    cl.permits = bool(m_permit) and not (passive and negated_within(n, m_permit.start()))
    if not feedback and SAYS_NOTHING_RE.search(n):
        cl.hits, cl.intents, cl.numbers_unassigned, cl.filler = [], [], [], True
    cl.not_understood = [] if cl.filler else _unexplained_words(cl)
    return cl


def _unexplained_words(cl: Clause) -> list[str]:
    """The content words of a clause that no pattern behind its terms explains (*"scoot"*, *"from
    high up"* in a placement): reported, so that nothing a person asked for is dropped unsaid."""
    n = cl.norm
    found = {h.primitive for h in cl.hits} | {kind for kind, _ in cl.intents}
    covered = [False] * len(n)
    patterns = [RX[k] for k, means in RX_MEANS.items() if means is None or means & found]
    for rx in patterns + list(EXPLAINED_ALWAYS):
        for m in rx.finditer(n):
            covered[m.start():m.end()] = [True] * (m.end() - m.start())
    out = []
    for m in re.finditer(r"[a-z][a-z']*", n):
        w = m.group(0)
        if not covered[m.start()] and w not in STOPWORDS and len(w) > 1 and w not in out:
            out.append(w)
    return out


# ----------------------------------------------------------------------------------------------
# merging clauses into a spec
# ----------------------------------------------------------------------------------------------

_INTENT_OPPOSITE = {"flip": ("upright",), "toss": ("no_toss", "place", "gentle_release"), "fast": ("speed_limit",),
                    **{k: () for k in UNSUPPORTED_RE}, "min_speed": (), "min_time": ()}
_INTENT_TEXT = {"flip": "turning the cube over", "toss": "tossing the cube", "fast": "moving fast",
                "near_cupboard": "staying near the cupboard", "beside_pad": "a spot beside the pad or on its edge",
                "table_centre": "the centre of the table (the goal is the target pad or a half of the table)",
                "shake": "shaking or bouncing the cube", "gripper_other": "a gripper pointing other than down",
                "tilt": "tilting the cube on purpose (a tilt can only be bounded)", "avoid_pad": "avoiding the pad",
                "hold_on": "holding on to the cube (every goal lets go of it)",
                "conditional": "a condition (an intent holds always)", "choice": "a choice between requests",
                "min_speed": "a minimum speed (a speed can only be capped)",
                "min_time": "taking at least some time (a time can only be a deadline)",
                "grip_force": "how hard the fingers squeeze the cube (no constraint bounds the grip)"}


def _reads_something(raw: str, feedback: bool) -> bool:
    """Whether a clause asks for something the reader reads (a term, an intent, a number): what
    follows a self-correction's *sorry* replaces what it takes back ("sorry, that's probably
    silly" replaces nothing: an apology)."""
    cl = _analyse(raw, [], feedback)
    return bool(cl.hits or cl.intents or cl.numbers_unassigned or TASK_WORD_RE.search(raw))   # ("no, centimetres")


def _analyse_text(text: str, feedback: bool = False, bounded_side: str | None = None) -> list[Clause]:
    """The clauses of an instruction, or of a sentence of feedback (``feedback``); ``bounded_side``:
    the one side of the table the intent a feedback edits keeps out of."""
    text = said_in_context(speaker_sides_as_robot_sides(text), bounded_side)
    clauses: list[Clause] = []
    prev: list[str] = []
    numbered: list[str] = []    # what the clause before gave a number to: a bare bound after it continues that
    released_gently = False     # the clause before let go "gently", with no number
    condition = False
    raws = clause_texts(text, feedback)
    for i, raw in enumerate(raws):
        cl = _analyse(raw, prev, feedback, numbered, released_gently)
        # "put it in the cupboard, no sorry, on the pad": a self-correction takes back the clause before
        if EMPHASIS_ONLY_RE.match(cl.norm):    # "Never ever!", "no more": the clause before, said again
            clauses.append(Clause(raw, cl.norm, filler=True))
            continue
        # (a correction has something after it: "sorry!" at the very end apologizes, and so does
        # "toss it in, and - sorry, also count the tries")
        # ("Sorry, I know that's a lot! Thanks!": an apology, with nothing after it that asks)
        if SELF_CORRECTION_RE.match(cl.norm) and clauses and i + 1 < len(raws) and not re.search(
                re.escape(cl.norm.strip(" ,.-")) + r"\W+(?:and\W+)?(?:also|plus|one more thing|another thing)\b", text.lower()) \
                and any(_reads_something(r, feedback) for r in raws[i + 1:]):
            clauses[-1] = Clause(clauses[-1].text, "", filler=True)
            clauses.append(Clause(raw, cl.norm, filler=True))
            prev, numbered = [], []
            continue
        if PURPOSE_RE.match(cl.norm) and clauses and any(set(h.params) - {"region"} for h in clauses[-1].hits):
            cl = Clause(raw, cl.norm, filler=True)      # (the number before it is what it asks; the purpose asks nothing more)
        if not (cl.hits or cl.intents or cl.numbers_unassigned) and _cheered(raw, text):
            cl = Clause(raw, cl.norm, filler=True)      # "Finish strong!", "let's go!": a cheer asks nothing
        if condition and not cl.intents:    # "if you miss, put it on the pad instead": the condition's consequence
            cl = Clause(raw, cl.norm, intents=[("conditional", raw)])
        condition = any(kind == "conditional" for kind, _ in cl.intents)
        clauses.append(cl)
        numbered = [h.primitive for h in cl.hits if set(h.params) - {"region"}]
        released_gently = any(h.primitive == "gentle_release" and not h.params for h in cl.hits) and \
            bool(re.search(r"\b(?:gently|softly|carefully|slowly)\b", cl.norm))
        if cl.hits:
            prev = [h.primitive for h in cl.hits]
    return asides_marked(clauses, feedback)


_OTHER_QUANTITY_RE = re.compile(r"\b(?:yaw|heading|rotat\w*|spin\w*|orientation|colou?r|temperature|force|torque|weight|mass)\b")


def _cheered(raw: str, text: str) -> bool:
    """``raw`` is a short part of an exclamation in ``text`` ("Full send!", "..., explode up!",
    "Finish strong, leave it all out there!")."""
    if not 0 < len(raw.split()) <= 5:
        return False
    m = re.search(r"(?:^|[.!?,;:\n])\s*" + re.escape(raw.strip()) + r"\b[^.!?\n]*([.!?\n]|$)", text, re.IGNORECASE)
    return bool(m) and m.group(1) == "!"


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


def rescale_stages_under_cap(spec: RewardSpec) -> None:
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
        spec.notes.append(f"stage weights divided by {over:.3g} to keep them under their cap")


def _check_heights(spec: RewardSpec) -> str | None:
    lo, hi = spec.param("height_min", "min_height_m"), spec.param("height_max", "max_height_m")
    if lo is not None and hi is not None and lo >= hi:
        return (f"the minimum carry height ({lo * 100:.3g} cm) is not below the maximum height "
                f"({hi * 100:.3g} cm)")
    return None


def _hit_key(h: Hit) -> str:
    return f"keep_out_{h.params.get('region', 'cupboard')}" if h.primitive == "keep_out" else h.primitive


# a rule said earlier and withdrawn by name ("no need to drop it from high" asks for a gentle drop)
_WITHDRAWS_RE = re.compile(r"\b(?:forget (?:about )?the|scratch the|ignore the|never ?mind the|(?:doesn'?t|does not) matter|"
                           r"don'?t care about|get rid of the|drop the|lose the|no need for (?:the|a|any))\b")


def _merged_hits(clauses: list[Clause]) -> list[tuple[Hit, bool]]:
    """One hit per term over all clauses (later numbers win; of repeated comparatives the strongest
    counts once), each with ``solo``: some clause mentioned it as its only primitive."""
    merged: dict[str, Hit] = {}
    solo: dict[str, bool] = {}
    described: set[str] = set()     # keys whose comparative came from a description of what happened
    for cl in clauses:
        n_mentions = sum(1 for x in cl.hits if x.mention)
        for h in cl.hits:
            if _allowance(cl, h):
                if _WITHDRAWS_RE.search(cl.norm):
                    merged.pop(_hit_key(h), None)   # "keep it under 0.5 m/s ... forget the speed limit": withdrawn
                continue
            key = _hit_key(h)
            m = merged.get(key)
            if m is None:
                m = merged[key] = Hit(h.primitive, h.phrase, dict(h.params), dict(h.scale), h.mention)
            else:
                # a number said after what happened is the bound asked for, not a comparative to be
                # outdone ("it went way too high, keep it under 20 cm": 20 cm; but "more precisely,
                # within 3 cm" asks for more than 3 cm)
                if key in described:
                    for k in h.params:
                        m.scale.pop(k, None)
                m.params.update(h.params)
                m.mention = m.mention or h.mention
                for k, f in h.scale.items():
                    old = m.scale.get(k, 1.0)
                    m.scale[k] = f if abs(math.log(f)) > abs(math.log(old)) else old
            solo[key] = solo.get(key, False) or (h.mention and n_mentions <= 1)
            if h.scale and describes_what_happened(cl.norm):
                described.add(key)
    return [(h, solo[k]) for k, h in merged.items()]


def _allowance(cl: Clause, h: Hit) -> bool:
    """A constraint a clause only permits ("it's fine if it tilts", "the cube may lean"): no term.
    With a number it bounds what is allowed ("it may tilt up to 40 degrees") and stays a term."""
    return cl.permits and PRIMITIVES[h.primitive].kind == "constraint" and not [k for k in h.params if k != "region"]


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
            if h.mention and not _allowance(cl, h):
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


def _clause_unmapped(cl: Clause, explained: bool = False) -> list[str]:
    """What of a clause nothing reads; ``explained``: a clause another reading explains (the goal's),
    whose unread numbers, requests and words are still reported."""
    out = []
    for intent, phrase in cl.intents:
        if intent == "fast":
            continue                            # handled as a time term below
        out.append(f"{phrase} (not supported: the offline author cannot reward {_INTENT_TEXT[intent]})")
    if cl.numbers_unassigned:
        out.append(f"{cl.text} (could not tell what {', '.join(cl.numbers_unassigned)} refers to)")
    if not cl.hits and not cl.intents and not cl.numbers_unassigned and not cl.filler and not explained:
        out.append(cl.text)
    elif cl.not_understood:
        out.append(_words_not_understood(cl))
    return out


def _words_not_understood(cl: Clause) -> str:
    return f"{cl.text} (no meaning found for {', '.join(repr(w) for w in cl.not_understood)})"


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
    clauses = _analyse_text(feedback, feedback=True)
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
    rescale_stages_under_cap(spec)
    msg = _check_heights(spec)
    if msg:
        unmapped.append(f"feedback: {feedback.strip()} (height limits now conflict: {msg})")
    spec.clamp()
    spec.applied_feedback.append(fp)
    spec.notes.append(f"human feedback {feedback.strip()!r} -> " + spec.describe())
    return spec, unmapped


# public names for the intent compiler
normalize = _normalize
analyse_text = _analyse_text
is_imperative = _is_imperative
hit_key = _hit_key
clause_unmapped = _clause_unmapped


def spec_from_clauses(clauses: list, text: str, clamp: bool = True) -> RewardSpec:
    """The terms the clauses ask for, merged (no contradiction checks, no error when empty).
    ``clamp=False`` keeps the numbers as stated (the intent reports what was asked, bounds or not)."""
    spec = RewardSpec(instruction=text.strip())
    for h, _solo in _merged_hits(clauses):
        _apply_hit(spec, h)
    for cl in clauses:
        for intent, phrase in cl.intents:
            if intent == "fast":
                spec.ensure("time", source=phrase)
    if clamp:
        spec.clamp()
    return spec
