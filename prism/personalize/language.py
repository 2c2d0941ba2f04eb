"""Reading instructions and feedback: clauses, negation, numbers with units, comparatives.

The text is split into clauses, each clause is matched against the vocabulary of
:mod:`prism.personalize.vocabulary` (with negation, numbers with units and comparatives) into
:class:`Hit` s, and the hits of all clauses are merged into a :class:`RewardSpec`
(:func:`parse_instruction`) or applied to one (:func:`apply_feedback`). The success compiler
(:mod:`prism.intent.parse`) reads text through the same functions, so a phrase means the same
thing to the reward and to the measure of success.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

from prism.errors import InstructionError
from prism.personalize.vocabulary import (DEFAULT_INSTRUCTION, FEEDBACK_EMPHASIS, IMPLIED, PRIMITIVES, REGIONS,
                                          WEIGHT_RANGE, RewardSpec, Term)
from prism.tasks.state_api import CONTROL_HZ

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
    "release": re.compile(r"\b(?:releas\w*|let go|lets go|letting go|open the gripper)\b"),
    "precise": re.compile(r"\b(?:precise|precisely|accurate|accurately|exact|exactly|cent(?:er|re)d?|"
                          r"right on|dead on|spot on)\b"),
    "more_precise": re.compile(r"\b(?:more precise(?:ly)?|more accurate(?:ly)?|more exact(?:ly)?|closer|"
                               r"tighter|off the mark|off target|miss|misses|missed|missing|short of|"
                               r"overshoot\w*|undershoot\w*|next to the (?:mark|target|pad|spot)|not on the)\b"),
    # asked for outright (not a complaint that it misses): what tightens the placement goal itself
    "more_precise_stated": re.compile(r"\b(?:more precise(?:ly)?|more accurate(?:ly)?|more exact(?:ly)?|"
                                      r"closer to the (?:centre|center|middle|mark|target))\b"),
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
    "avoid": re.compile(r"\b(?:avoid\w*|away from|clear of|(?:stay|keep|get) (?:\w+ ){0,2}out of|out of the way of|"
                        r"steer clear|hit|hits|hitting|bump\w*|collid\w*|touch\w*|crash\w* into|"
                        r"knock\w* into)\b"),
    "near": re.compile(r"\b(?:near|close to|into|toward|towards|to|enter\w*|go|reach\w*|swing\w*)\b"),
    "left": re.compile(r"\bleft\b(?! (?:of the|alone))"),
    "right": re.compile(r"\bright\b(?! (?:on|away|there|now|above|next))"),
    "stay_side": re.compile(r"\bstay (?:on|to|at) the (left|right)\b"),
    # gripper
    "gripper": re.compile(r"\b(?:gripper|hand|fingers|end effector|eef|wrist|claw|tool|tcp)\b"),
    "down_dir": re.compile(r"\b(?:down|downward\w*|vertical\w*|straight|perpendicular|top down|from above|"
                           r"from the top|pointing|facing the table)\b"),
    # "don't let the gripper tilt", "keep the hand level": the tilt word is about the gripper
    "gripper_tilt": re.compile(r"\b(?:gripper|hand|end effector|eef|wrist|claw|tool|tcp)(?: \w+){0,2} "
                               r"(?:tilt\w*|tip\w*|lean\w*|level|skew\w*|wobbl\w*)\b"),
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


_COMPLAINT_RE = re.compile(r"\b(?:too (?:much|often|far|many)|a lot|so much|still|keeps|again|every time)\b")
_ARM_MOTION_RE = re.compile(r"\b(?:mov\w*|motion\w*|arm|gripper|hand|end effector|travel\w*)\b")


def _about_release(n: str) -> bool:
    """A clause about letting go and not about the arm's motion ("release it slower", "no faster
    than 0.2 m/s when you let go"): its speed is the cube's when let go."""
    return bool(RX["release"].search(n)) and not _ARM_MOTION_RE.search(n)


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
    gripper_ctx = bool(RX["gripper"].search(n) and RX["down_dir"].search(n)) or bool(RX["top_grasp"].search(n)) \
        or bool(RX["gripper_tilt"].search(n))
    # a complaint that it still happens ("it tilts too much", "the hand still tilts a bit") asks
    # for a stricter limit on a constraint the intent has
    complaint = bool(_COMPLAINT_RE.search(n))
    n_plain = re.sub(r"\btoo much\b", "", n)      # a complaint's "too much" is not "much stricter"
    if gripper_ctx:
        hit("gripper_down", scale={"max_angle_deg": _factor(0.67, n_plain)} if complaint and RX["gripper_tilt"].search(n) else {})

    # -- flip / upright
    m_flip = RX["flip"].search(n)
    if m_flip and not _negated_before(n, m_flip.start()) and _is_imperative(n, _FLIP_VERBS):
        cl.intents.append(("flip", raw))
    elif not gripper_ctx:
        m_up = RX["upright"].search(n)
        m_rot = RX["rotate"].search(n)
        if m_up or (m_rot and _negated_before(n, m_rot.start())) or m_flip:   # m_flip: "without flipping it"
            hit("upright")
        if m_up and complaint and re.search(r"\b(?:tilt\w*|lean\w*|wobbl\w*|tip\w*)\b", n) \
                and not _negated_before(n, m_up.start()):
            hit("upright", scale={"max_tilt_deg": _factor(0.67, n_plain), "weight": _factor(1.5, n_plain)})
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
        if _about_release(n) and (RX["slower"].search(n) or fast_neg or RX["slow"].search(n)):
            hit("gentle_release", scale={"weight": _factor(1.5, n), "release_speed_mps": _factor(0.67, n)}
                if RX["slower"].search(n) else {})
        elif RX["slower"].search(n):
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
    m_side = RX["stay_side"].search(n)
    if m_side:
        hit("keep_out", params={"region": "right" if m_side.group(1) == "left" else "left"})
    else:
        neg = bool(_NEG_RE.search(n))
        for region in REGIONS:
            m_reg = RX[region].search(n)
            if not m_reg:
                continue
            avoid = avoided(n, m_reg)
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
    if RX["precise"].search(n) and not RX["more_precise"].search(n) and \
            not re.search(r"\d\s*(?:mm|cm|centimet\w*|millimet\w*|m)\b", n):   # a stated tolerance wins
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
        # a speed about letting go ("release it slower, under 0.05 m/s") is the cube's speed then
        about_release = "gentle_release" in prims and (
            "speed_limit" not in prims or re.search(r"\b(?:releas\w*|drop\w*|let go|land\w*|put|place|set)\b", n))
        if about_release or _about_release(n):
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
        # "don't let go of it from higher than 3 cm", "releasing it at most 2 cm above the table": the
        # height it is let go from, not how high it may be carried
        if (RX["release"].search(n) or RX["drop"].search(n)) and (
                re.search(r"\bfrom\b", before) or re.search(r"^\W*(?:above|over|off) the (?:table|surface)\b", after)):
            get("gentle_release").params["drop_height_m"] = v
            continue
        if any(p == "keep_out" for p in prims):
            for h in [h for h in cl.hits if h.primitive == "keep_out"] or [get("keep_out", "cupboard")]:
                if h.params.get("region", "cupboard") == "cupboard":
                    h.params["radius_m"] = v
                else:
                    h.params["boundary_m"] = v
            continue
        height_ctx = bool(RX["height"].search(n)) and not RX["target"].search(n) \
            or any(p in prims for p in ("height_min", "height_max")) \
            or bool(re.search(r"\b(?:lift\w*|rais\w*|high\w*|elevat\w*)\b(?:\W+\w+){0,3}\W*$", before))   # "raising it above 8 cm"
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
                re.search(r"^\W*(?:tolerance|accuracy|precision|or (?:less|closer|better))\b", after) or \
                re.search(r"\b(?:at most|at the most|or less|or closer|max(?:imum)?)\W*$", n[pos + len(txt):])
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



# public names for the intent compiler
normalize = _normalize
negated_before = _negated_before
analyse_text = _analyse_text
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
