"""Text rewritten into the plain words the vocabulary reads, before a clause is matched.

Three tables of (pattern, replacement), applied in order by :func:`prism.personalize.clauses.normalize`:
``SHORTHAND`` (a spec's and a chat's notations: labels, schema names, abbreviations), ``COMPARISONS``
(what a comparison with the robot's current behaviour says: *twice as fast*, *20 % slower*) and
``PHRASE_REWRITES`` (idioms and registers said as the words the patterns of
:mod:`prism.personalize.lexicon` read: *give the cupboard a wide berth*, *don't put it anywhere but
the left half*, *a tad slower than usual*; a non-native speaker's calques are
:mod:`prism.personalize.calques`' tables, spliced in). ``PHRASE_REWRITES`` also run on the raw text before it
is split into clauses, so that an idiom's commas and *and* do not split it.
"""
from __future__ import annotations

import re

from prism.personalize.calques import CHINESE_ENGLISH, DUTCH, FRENCH, GERMAN, INDIAN_ENGLISH, ITALIAN, NO_UNIT_AFTER as _NO_UNIT_AFTER, RUSSIAN, SPANISH_PORTUGUESE
from prism.personalize.lexicon import DIST_UNITS, NUM

_DIST_NUM = NUM + r"\s*(" + DIST_UNITS + ")"
# a number said next, in digits or in words ("Ceiling, fifteen centimetres")
_NUMBER_AHEAD = (r"(?=\d|(?:half|a|one|two|three|four|five|six|seven|eight|nine|ten|eleven|twelve|fifteen|twenty|thirty|forty|fifty|"
                 r"sixty|ninety)\b)")
# a radio call's call sign: one or two capitalized words that name no task thing ("Arm", "Robot One", "Tower")
_TASK_WORD = (r"(?:cube|block|part|pad|target|left|right|front|back|far|near|cupboard|cabinet|table|half|side|toss|throw|place|put|keep|lift|move|"
              r"set|go|stay|speed|tilt|height|limit|deadline|time|gripper|max|min|goal|task|then|and|no|not|don't|never)\b")
_CALL_SIGN = r"(?!" + _TASK_WORD + r")(?-i:[A-Z])[\w-]*(?: (?!" + _TASK_WORD + r")(?-i:[A-Z0-9])[\w-]*)?"
_FORBIDDEN = r"(?:a )?(?:no[ -]go|no[ -]no|off limits|out of bounds|forbidden|not allowed|not permitted|prohibited|banned|restricted)(?: zone| area| region| place)?"


# a quantity's comparatives, (up, down): what a scale factor is said with ("slower factor800")
_COMPARATIVE = {"speed": ("faster", "slower"), "height": ("higher", "lower"), "lift": ("higher", "lower"),
                "tilt": ("more tilt", "more upright"), "time": ("more time", "less time"), "deadline": ("more time", "less time")}


def _scaled(quantity: str, down: bool, scale: float) -> str:
    """*slower factor500*: the comparative of the quantity ``quantity`` names, and the scale."""
    noun = next(k for k in _COMPARATIVE if k in quantity)
    word = _COMPARATIVE[noun][1 if down else 0]
    return f"{'release ' if 'release' in quantity else ''}{word} factor{round(scale * 1000)}"


def _percent(m: re.Match) -> str:
    """"20% slower" as *slower factor800*; "50% more height" as *higher factor1500*."""
    p = float(m.group(1)) / 100.0
    word, noun = m.group(2), m.group(3)
    up = word in ("faster", "quicker", "higher", "longer", "more")
    if noun:
        word = _COMPARATIVE[noun][0 if up else 1]
    return f"{word} factor{round((1 + p if up else max(1 - p, 0.05)) * 1000)}"


def _by_factor(m: re.Match) -> str:
    """"reduce the speed by a factor of 2" as *slower factor500*."""
    down = m.group(1).lower() in ("reduc", "decreas", "lower", "cut", "shrink", "divid", "slow")
    f = max(float(m.group(3)), 1e-3)
    return _scaled(m.group(2).lower(), down, 1 / f if down else f)


def _by_percent(m: re.Match) -> str:
    """"cut the speed by 20%" as *slower factor800*."""
    down = m.group(1).lower() in ("reduc", "decreas", "lower", "cut", "trim", "shrink")
    p = min(float(m.group(3)) / 100.0, 0.95)
    return _scaled(m.group(2).lower(), down, 1 - p if down else 1 + p)


# comparisons with what it does now: "twice as fast", "half that speed", "twice as high", "twice as long"
COMPARISONS = tuple((re.compile(pattern, re.IGNORECASE), replacement) for pattern, replacement in (
    # (the factor said is kept as a word the reader scales by: "doubled", "halved")
    (r"\b(?:twice|two times|double) as (?:fast|quick\w*)\b|\bdouble (?:the|its|that) speed\b", "much faster doubled"),
    (r"\bhalve (?:the|that|its|your|this) (?:release|drop|landing|letting go|set[ -]?down) speed\b", "release it at half the speed"),
    (r"\b(?:twice|two times) as slow\w*\b|\bhalf (?:the|that|its|this|as much) (?:(?:top|max(?:imum)?|peak|current|allowed) )?speed\b|\bhalf as fast\b|"
     r"\bhalve (?:the|its|that|your) speed\b|\bslow (?:it )?down by half\b", "much slower halved"),
    # "reduce v_max by a factor of 2", "increase the deadline by a factor of 1.5": the bound scaled by it
    (r"\b(reduc|decreas|lower|cut|shrink|divid|slow|increas|rais|grow|extend|multipl)\w*\s+(?:the |its |that |your )?"
     r"((?:(?:max(?:imum)?|min(?:imum)?|top|peak|lift|carry|release) )*(?:speed|height|time limit|time|deadline|tilt|lift|release speed)"
     r"(?: limit| cap| bound| ceiling)?)"
     r"\s+by a factor (?:of )?(\d+(?:\.\d+)?)\b", _by_factor),
    # "cut the speed allowance by 20%", "increase the time allocation by 50%": the bound scaled by it
    (r"\b(reduc|decreas|lower|cut|trim|shrink|increas|rais|extend|grow)\w*\s+(?:the |its |that |your )?"
     r"((?:(?:max(?:imum)?|min(?:imum)?|lift|carry|release) )*(?:speed|height|time|deadline|tilt|lift))(?: limit| cap| allowance| allocation| budget| bound)?"
     r"\s+by (\d+(?:\.\d+)?)\s*(?:%|percent|per cent)", _by_percent),
    # "that was too fast; halve it", "the boundary is cramped, double it": the bound named before
    (r"\b(?:halve|cut (?:it|that|this) in half)\b", "halved"),
    # "stay 5 cm further away from the cupboard": 5 cm more than now
    (r"\b" + _DIST_NUM + r" (?:further|farther|more) (?:away )?(?:from|off) (the (?:cupboard|cabinet|shelf|closet))\b", r"an extra \1 \2 away from \3"),
    # "cap the cube's height at 30 cm": at most that
    (r"\b(?:cap|limit|bound) (the |its |your )?((?:cube'?s? |arm'?s? |gripper'?s? )?(?:height|speed|velocity|tilt))\s+at\b", r"keep \1\2 no more than"),
    # "get it up at least 15 cm before the throw", "reckon 12 cm before it lets fly": the lift
    (r"\bget (it|(?:the|that|this) (?:cube|block)) up\b", r"lift \1"),
    (r"^\W*(?:(?:reckon|say|maybe|about|around|like|at least|ok|okay|and)\W+)*(\d+(?:\.\d+)?\s*(?:cm|mm|m|in|inch\w*|centimet\w*|millimet\w*|met(?:er|re)s?)) "
     r"(?:up |high )?(?=before (?:the (?:throw|toss|release)|throwing|tossing|it (?:lets fly|throws|tosses|lets go|releases)|letting (?:fly|go)|release))",
     r"lift it \1 "),
    # "finish in half the time", "half that lift height is plenty", "cut the time limit in half"
    (r"\b(?:in )?half (?:the|that|its|this) ((?:lift |carry |lifting )?height|lift|time(?: limit)?|deadline)\b", r"\1 halved"),
    (r"\bcut (the (?:time limit|deadline|time|lift|lift height|height|speed(?: limit)?)) in half\b", r"\1 halved"),
    (r"\bdouble (?:it|that|this)\b", "doubled"),
    (r"\b(?:twice|two times|double) the (?:tilt|lean|wobble)\b", "more tilt doubled"),
    (r"\b(?:twice|two times|double) as high\b|\bdouble (?:the|its|that|this) (?:lift |carry |lifting )?height\b", "much higher doubled"),
    # "stay twice as far from the cupboard as now"
    (r"\b(?:twice|two times|double) as far (?:away )?from (the (?:cupboard|cabinet|shelf|closet))(?: as (?:now|before|it does|it is))?",
     r"further away from \1 doubled"),
    # "cut the gripper angle allowance in half": halve it
    (r"\bcut (the [\w ]{1,40}?) in half\b", r"\1 halved"),
    (r"\bhalf (?:the|that|its|this) height\b|\bhalf as high\b", "much lower halved"),
    (r"\bhalf (?:the|that|its|this) (?:tilt|lean|wobble)\b", "more upright halved"),
    # "20% slower", "50% more height than now": the factor said
    (r"\b(\d+(?:\.\d+)?)\s*(?:%|percent|per cent) (slower|faster|quicker|higher|lower|longer|shorter|more|less)"
     r"(?: (height|speed|time|tilt))?\b", lambda m: _percent(m)),
    (r"\b(?:take|takes|taking) (?:twice|two times|double) as long\b|\b(?:twice|double) the time\b", "take more time doubled"),
    # "the deadline can be twice as long", "Deadline: twice as long", "Gripper angle: half that": the bound named before it
    (r"\b(deadline|time limit|time)\s*(?::|can be|may be|could be|should be|is)?\s*(?:twice|two times|double) as long\b", r"\1 doubled"),
    (r"\b((?:gripper |tilt |wrist )?angle|tilt|lean|height(?: limit| cap)?|speed(?: limit| cap)?|deadline|time limit)\s*(?::|can be|should be)?\s*"
     r"(?:half (?:that|of that|of it|it)|halve (?:it|that))\b", r"\1 halved"),
))


# idioms said as the words the vocabulary reads (number words are digits by then)
# the shorthand of a spec ("ht <= 20 cm", "dl 4 s", "EE down", "v_max 0.1 m/s"): its words
SHORTHAND = tuple((re.compile(pattern, re.IGNORECASE), replacement) for pattern, replacement in (
    # text-speak: "w/o lifting it", "can u move cube 2 left half pls"
    (r"\bw/o\b", "without"), (r"\bw/(?=\s)", "with"), (r"\bu\b", "you"), (r"\bur\b", "your"), (r"\bb4\b", "before"),
    (r"\bnd\b", "and"), (r"\btho\b", "though"), (r"\bupon\b", "on"), (r"\bgonna\b", "going to"),
    (r"\bgotta\b", "has to"), (r"\bmaximal\b", "maximum"), (r"\bminimal\b", "minimum"),
    # "80 mil", "a tenth of a mil": a shop floor's millimetres
    (r"(?<=\d)\s*mils?\b", " mm"), (r"(?<=\d)\s*(c|m)?mps\b", r" \1m/s"), (r"\bobj\b", "cube"), (r"\bs\.t\.(?=\s)|\bsuch that\b", ","), (r"\bh(?=\s*(?:>=|<=|>|<|≥|≤))", "height"), (r"\bm\s*s\s*\^?\s*-\s*1\b|\bm\s*·\s*s\s*(?:\^-1|⁻¹)", "m/s"), (r"\binclination\b", "tilt"),
    # port and starboard are the left and the right
    (r"\bstarboard\b", "right"), (r"\bport(?= (?:half|side|waters|edge|end)\b)", "left"), (r"\bto port\b", "to the left"),
    # a methods section's anatomy of the table: posterior / distal is the back half, anterior / proximal the front
    (r"\b(?:posterior|distal)(?= (?:half|side|part)\b)", "back"), (r"\b(?:anterior|proximal)(?= (?:half|side|part)\b)", "front"), (r"\bwanna\b", "want to"), (r"\btime ?out\b", "time limit"), (r"\b(?:yo|lol|rn|pls)\b", ""),
    # "pi/18 rad": the number
    (r"\b(?:pi|π)\s*/\s*(\d+(?:\.\d+)?)", lambda m: f"{3.141592653589793 / float(m.group(1)):.6g}"),
    # "peak cube height 0.1 m", "total time no more than 1.5 min": the quantity's bound
    (r"\bpeak (?=(?:cube |gripper |tcp |hand )?(?:height|speed)\b)", "max "),
    # "grip_vertical_tol_deg: 25": the gripper kept pointing down
    (r"\bgrip(?:per)? (?:vertical\w*|down)(?: tol(?:erance)?)?(?: deg(?:rees?)?)? (?=\d|\.\d)", "gripper pointing down within "),
    (r"\btotal (?=time\b)", ""),
    (r"\bhorizontal (?=tolerance\b)", ""),
    # "don't miss the centre of the pad by more than 1.5 cm": a tolerance
    (r"\b(?:don'?t|do not|never) miss (the [\w' ]+?) by more than\b", r"within at most of \1,"),
    (r"\b(?:pls|plz|pleas)\b", "please"), (r"\b(?:thx|thanx|ty|tnx)\b", "thanks"),
    (r"(?<=[a-z] )2(?= (?:the |a )?(?:left|right|front|back|far|near|pad|cupboard|cabinet|target|mark\w*|spot|bin)\b)", "to"),
    # "higher than that", "faster than now": a comparison with what it did, no bound
    (r"\b(higher|lower|faster|slower|quicker)\s+than\s+(?:that|now|before|this|it does|it is|it did)\b", r"\1"),
    # "not higher 5 cm", "tilt not more 10 degree": the "than" left out
    (r"\b(higher|lower|faster|slower|more|less|further|closer|quicker)\s+(?=\d|\.\d)", r"\1 than "),
    (r"\s*(?:->|→|=>)\s*", " to "),
    (r"\b(\d+(?:\.\d+)?\s*[a-z/°]+),? tops\b", r"at most \1"),        # "0.3 m/s tops", "20 seconds, tops"
    # which video it was: "in the 3rd clip", "in clip 5", "on the second attempt" (its number is no bound)
    (r"^\W*(?:in|on|during) (?:the )?(?:\w+ )?(?:clip|video|attempt|run|try|take|episode|rollout|demo)s?(?: (?:number |no\.? |#)?\d+)?\W*",
     ""),
    (r"\b(?:drop|release|landing|let go) (?:speed|velocity) (?:is |was )?(?:too|2) (?:high|fast)\b", "it releases it too fast"),
    # a chat's "2": "2 high", "2 close 2 the cupboard"
    (r"\b2 (?=(?:high|low|fast|slow|much|close|far|quick|hard|rough|long|tight|strict|many|often|near)\b)", "too "),
    (r"(?<=too close )2 |(?<=too near )2 ", "to "),
    (r"\b(?:cupbd|cpbd|cupbrd|cbd)\b", "cupboard"), (r"\bfrm\b", "from"),
    # a chat's run-together words: "atleast 5cm", "w/in 8 secs"
    (r"\batleast\b", "at least"), (r"\batmost\b", "at most"), (r"\bw/in\b", "within"), (r"\b(?:plz|thx)\b", ""),
    # "5 seconds or 7 at the outside": the outer bound
    (r"\b\d+(?:\.\d+)?\s*([a-z]+)? or (\d+(?:\.\d+)?)\s*(?:[a-z]+\s*)?(?:at the outside|at the most|at most|max(?:imum)?|tops)\b",
     lambda m: f"at most {m.group(2)} {m.group(1) or ''}".rstrip()),
    # "in under ten seconds, ideally five": the hard bound holds; what is ideal asks for nothing
    # (after a number: "ideally within 2 cm" alone is the bound asked for)
    (r"(\b(?:\d+(?:\.\d+)?|one|two|three|four|five|six|seven|eight|nine|ten|twelve|fifteen|twenty|thirty)(?:\s*[a-z/°]+)?)"
     r"\s*,?\s*\b(?:ideally|preferably|hopefully)\s+(?:about |around |under |below |within )?(?:\d+(?:\.\d+)?|one|two|three|four|"
     r"five|six|seven|eight|nine|ten|twelve|fifteen|twenty|thirty)(?:\s*[a-z/°]+)?(?=\s*(?:,|;|\.(?!\d)|$| but| and))",
     r"\1"),
    (r"\bnothing (faster|quicker|higher|more|longer|further|farther) than\b", r"no \1 than"),
    # "cube tilt unconstrained", "the speed is left unbounded": any is fine ("EE speed is unbounded"
    # says what is so now)
    (r"\b(tilt|speed|velocity|height|angle|time|deadline)s? (?:(?:is |are )?left )?(?:unconstrained|unbounded|unrestricted|unlimited|"
     r"not (?:constrained|bounded|restricted|limited))\b", r"any \1 is fine"),
    # "end-effector speed capped at the default limit": a limit on it
    (r"\b(speed|velocity|height|tilt) (?:is |are )?(?:capped|bounded|restricted)\b(?! at \d)", r"\1 limit"),
    (r"^\W*(?:goal|new goal|change (?:of|the) goal|goal change|target|task|todo|ticket|note|nb|fyi|spec|req(?:uirement)?s?|destination|done means|success means|"
     r"horizon|post[- ]?condition|pre[- ]?condition|constraints?|(?:final|end) (?:picture|result|scene)|the end result|"
     r"(?:final|end|target|goal) (?:position|location|state|spot|place))\s*(?:[:=\]]|\bis\b(?=\s+the\s+(?:pad|cupboard|cabinet|left|right|front|back)\b))\s*", ""),   # a label
    (r"^\W*\[\w+\]\s*", ""),
    (r"^\W*constraints?\s*[:=]\s*(?:none|-)?\W*$", ""),
    # a heading alone: "## Constraints", "Rules:", "Steps"
    (r"^\W*(?:constraints?|rules?|steps?|requirements?|restrictions?|limits?|notes?|details|instructions?|task|"
     r"spec(?:ification)?s?|conditions?|success criteri(?:on|a)|procedure|plan)\W*$", ""),
    (r"\bv_?rel\b", "release speed"),
    (r"\b(?:v_?max|vmax|spd|vel|velocity)\b", "speed"),
    (r"\bv(?=\s*(?:<|≤|<=|=|:))", "speed"),
    (r"\b(?:t_?max|dl|ddl)\b", "deadline"),
    (r"\bht\b", "height"),
    (r"\btol(?:erance)?\s*=\s*(0?\.\d+)(?!\s*[a-z])", r"within \1 m"),     # "tol=0.04": the schema's metres
    (r"\btol\b", "tolerance"),
    (r"\b(?:ee|eef)\b", "gripper"),
    (r"\b(l|r)(?= half\b| side\b)", lambda m: "left" if m.group(1).lower() == "l" else "right"),
    # the schema's own names: "goal=place_in_region region=front", "toss_into_cupboard"
    (r"\bplace[_ ]in[_ ]region\W+region\s*[=:]\s*(\w+)", r"place it on the \1 half"),
    (r"\bplace_on_pad\b", "place it on the pad"),
    (r"\btoss_into_cupboard\b", "toss it into the cupboard"),
    # "max_height_m=0.08": a schema field and its SI unit
    (r"\b([a-z]+(?:_[a-z]+)*?)_(m|mps|s|deg)\s*[=:]\s*(\d+(?:\.\d+)?|\.\d+)",
     lambda m: f"{m.group(1).replace('_', ' ')} {m.group(3)} {dict(m='m', mps='m/s', s='s', deg='degrees')[m.group(2)]}"),
    # a spec's keys: "max_speed: 0.2 m/s", "max_tilt: 8 deg"
    (r"(?<=[a-z])_(?=[a-z])", " "),
    # "no cupboard", "no left side": a region kept out of
    (r"^\W*no (?:the )?(cupboard|cabinet|left (?:side|half)|right (?:side|half))\b", r"stay out of the \1"),
))
# (also run on the raw text before it is split into clauses: "between everything and the cupboard"
# and "nice and slow" are not two clauses)
PHRASE_REWRITES = tuple((re.compile(pattern, re.IGNORECASE), replacement) for pattern, replacement in (
    # a surgeon's "Ceiling, fifteen centimetres.", "Pad, five millimetres.", "Tilt, sixty degrees maximum.": a label and its value
    (r"(?:^|(?<=[.;!?] ))(ceiling|peak height|max(?:imum)? height|carry height|lift|hand speed|speed|tilt|deadline|time limit|tolerance|pad|"
     r"clearance)\s*[,:]\s+" + _NUMBER_AHEAD, r"\1 "),
    (r"(?:^|(?<=[.;!?:] ))ceiling " + _NUMBER_AHEAD, "max height "),
    (r"\bpad (?=\d+(?:\.\d+)?\s*(?:mm|cm|millimet|centimet|inch))", "pad within "),
    # "Cupboard clear by ten centimetres", "Cupboard: stay clear, 15 cm": a keep-out
    (r"\b(?:the )?(cupboard|cabinet|shelf)\s*[:,]?\s*(?:stay |keep )?clear(?: of it)?,?\s*(?:by )?" + _NUMBER_AHEAD +
     r"(.*?)(\s*(?:cm|mm|m|centimet\w*|millimet\w*|met(?:er|re)s?|inch\w*))\b",
     r"stay at least \2\3 away from the \1"),
    # plain English: "capping its height at 8 cm", "no greater than 1.2 m/s", "nowhere near the
    # cupboard", "never let it fly free", "don't lift it less than 12 cm", "the small box", "the top
    # face up", "the zone of the cupboard, radius 25 cm"
    (r"\bcapp(?:ing|ed)\b(?= (?:its|the|their|it|his|her)\b)", "cap"),
    (r"\b(no|not|never) (?:greater|larger|bigger)\b(?= than)", r"\1 more"),
    (r"\bnowhere near\b", "away from"),
    (r"\b(?:don'?t|do not|never) (lift|carry|raise|hold) (it|the cube|the block) (?:less|lower) than\b", r"\1 \2 at least"),
    (r"\b(?:small|little|tiny) (?=(?:cube|block|box|object)\b)", ""),
    (r"\b(?:the |its )?top (?:face|side) (?:up|upwards?|facing up)\b", "upright"),
    (r",?\s*\b(?:with )?(?:a )?radius(?: of)?\s+(?=\d)", " "),
    (r"\bneedn'?t\b", "doesn't need to"), (r"\bnot (?:a hair|a whisker|one bit|a jot|an inch) (over|above|more than|past|beyond)\b", r"not \1"),
    (r"\bat the very (most|least)\b", r"at \1"), (r"\bin transit\b", "while carrying"),
    (r"\b(?:it |the (?:cube|block) )?(?:can|may) (?:lean|tilt|tip)\w* (?:however|as much as|any way|whichever way) (?:it |you )?(?:wants?|likes?|pleases?)\b",
     "tilting doesn't matter"),
    (r"\b(?:it |the (?:gripper|hand|claw) )?(?:can|may) (?:angle|orient|point|rotate)\w* (?:however|as much as|any way|whichever way) (?:it |you )?"
     r"(?:wants?|likes?|pleases?)\b", "the gripper angle doesn't matter"),
    (r"\bbump (.{1,30}?) up to\b", r"raise \1 to"), (r"\b(\d+(?:\.\d+)?) more (cm|mm|centimet\w*|millimet\w*|inch\w*|degrees?|seconds?)\b", r"\1 \2 more"),
    (r"\b(?:in|at) the (?:moment|instant|time) (?:you|it|the (?:gripper|robot|arm)) (?:opens?|releases?|lets? go)(?: (?:of )?(?:the gripper|it|the cube))?\b", "at release"),
    *FRENCH, *SPANISH_PORTUGUESE, *DUTCH,
    # an American's units and idioms: "half a mile an hour", "ballpark 30 seconds", "top speed", "so it clears everything"
    (r"\bmiles? (?:an|per|a|each) hour\b", "mph"), (r"\bballpark\b", "about"), (r"\btop speed\b", "max speed"),
    (r",?\s*\bso (?:that )?it clears (?:everything|the table|the clutter|stuff|things|it all|the (?:lip|rim|edge))\b", ""),
    # a coach's drills: "Pad rep.", "Drill one:", "Form check:", "the entire rep", "on the carry"
    (r"^\W*(?:drill|rep|set|round|form check|warm[ -]?up)(?: (?:one|two|three|\d+))?\s*:\s*", ""),
    (r"\b(pad|cupboard|left|right|front|back)(?: half)? (?:rep|drill|set|round)\b", r"\1"),
    (r"\b(?:the )?(?:entire|whole|full) (?:rep|set|drill|movement|motion)\b", "the whole time"),
    (r"\bon the carry\b", "while carrying it"),
    # a speed with no unit beside its noun: "speed can be 0.4", "speed allowance up to 0.35", "loosen the speed a hair, say 0.35"
    (r"\b(speed|velocity)(?: limit| cap| allowance| max)?(?:\s+a (?:hair|touch|bit|notch|tad))?,?\s*(?:can be|could be|to|up to|down to|of|at|"
     r"should be|is|=|say|maybe)\s+(\d*\.\d+|[1-4](?:\.\d+)?)" + _NO_UNIT_AFTER,
     r"\1 limit at most \2 m/s"),
    (r"\bsoften (?:the|that|its|your) (?:release|landing|drop|set[- ]?down)\b", "release it more gently"),
    (r"\b(slower|faster) than (\d*\.\d+|[1-4](?:\.\d+)?)" + _NO_UNIT_AFTER,
     r"\1 than \2 m/s"),
    (r"\blet (?:the )?(height|tilt|speed|time limit|deadline)(?: limit| cap)? out to\b", r"raise the \1 limit to"),
    (r"\b(bump|raise|set|up|move) the minimum to\b", r"\1 the minimum lift to"),
    # a hedged affirmative and a doubled negative said plainly: "I would not object to the cube being tossed
    # into the cupboard", "it is not unacceptable to place it", "under no circumstances should it not end up on
    # the pad", "it is not permissible for the cube to tilt beyond 5 degrees, for the gripper to exceed ..."
    (r",?\s*\bto which (?:i|we) (?:do not|don't|would not|wouldn't) object,?", ""),
    # (only where what is not objected to is the task itself: "I don't mind if it tilts" permits, and asks nothing)
    (r"\b(?:i|we) (?:would|will|do|does|shall|could)?\s*(?:not|n't),?(?: however,)? (?:object|be opposed|be against) to"
     r"(?: (the cube|it|the robot) (?:being|moving)\b| (a toss)\b|(?= (?:placing|putting|moving|tossing|throwing)\b))",
     lambda m: f"I want {m.group(1) or m.group(2) or ''}".rstrip() + (" to move" if (m.group(1) or "").lower() == "the robot" else "")),
    (r"\b(?:i cannot say )?it (?:is|would be|would not be|'s) (?:not |hardly )?(?:unacceptable|inappropriate|unreasonable|objectionable|"
     r"out of the question)(?: for (the cube|it))? to(?: be)?\b", lambda m: f"I want {m.group(1) or 'you'} to" if m.group(1) else "please"),
    (r"\bunder no circumstances (?:should|shall|must|is|may) (the \w+|it) (?:not|fail to|be allowed to fail to)\b", r"\1 must"),
    (r"\bunder no circumstances (?:is|should|shall) (the \w+|it) to fail to\b", r"\1 must"),
    (r"\b(?:it is|it's|nor is it) not (?:acceptable|permissible|permitted|allowed|admissible) for (the \w+|it) to\b", r"\1 must not"),
    (r"\bnor is it (?:acceptable|permissible|permitted|allowed) for (the \w+|it) to\b", r"\1 must not"),
    (r"(?<=[a-z0-9]),?\s*(?:or |nor )?for (the (?:cube|gripper|arm|hand|robot|job|task)) to (?=[a-z]+ (?:beyond|above|over|more|exceed|faster|higher|longer)\b|exceed\b|rise\b|take\b)",
     r", or \1 must not "),
    (r"\b(?:i|we) (?:would|will|do)?\s*not,?(?: however,)? be (?:comfortable|happy|ok|okay|content) with (it|the cube) being\b", r"\1 must not be"),
    (r"\b(?:i|we) would object,?(?: however,)? to (the \w+) being\b", r"\1 must not be"),
    (r"(?:,\s*)?\bor to (the \w+) not being\b", r", and \1 must be"),
    (r"\b(?:is|are) never not\b", "is always"), (r"\bis not disregarded\b", "is kept"),
    (r"\b(?:must|should|shall) not be (let go|released|set down|put down) in any (?:manner|way|fashion) that is not (?:gentle|gentl\w*)\b",
     r"must be \1 gently"),
    # a director's blocking: "Stage left, and set it down", "Downstage with the cube", "hit your mark", "on the cross", "ten beats"
    (r"(?:^|(?<=[.!?;] ))\W*(?:cross |go |move )?(?:to )?stage[ -](left|right)\b(?=\s*(?:[.,;]|with\b|and\b))(?: with (?:the cube|it))?",
     r"put the cube on the \1 half"),
    (r"(?:^|(?<=[.!?;] ))\W*(?:cross |go |move )?(upstage|downstage)\b(?=\s*(?:[.,;]|with\b|and\b))(?: with (?:the cube|it))?",
     lambda m: f"put the cube on the {'back' if m.group(1).lower() == 'upstage' else 'front'} half"),
    (r"\bhit your mark\b", "place it on the pad"), (r"\b(?:to )?your mark\b", "to the pad"),
    (r"\b(?:on|during|in) the cross\b", "while carrying it"), (r"\b(\d+(?:\.\d+)?|a few|one|two|three|four|five|six|seven|eight|nine|ten|eleven|twelve|fifteen|twenty|"
     r"thirty|forty|fifty|sixty) beats?\b", r"\1 seconds"),
    # a quest log and a briefing: labels, a fail condition, a forbidden zone, a time on target, sign-offs
    # (a quest's title, in capitals, names no task: "Quest: Cupboard Slam Dunk", "New quest unlocked: Back Row.")
    (r"(?m)^\W*(?:side quest|main quest|quest|boss fight|new quest unlocked|level|chapter)\s*:\s*(?:(?-i:The) )?(?:(?-i:[A-Z])[\w'-]*[ \t]*){1,4}(?=[.\n]|$)", ""),
    (r"(?m)^\W*(?:quest log|mission log|briefing|sitrep|mission brief)\W*$", ""),
    (r"(?:^|(?<=[.!?\n]))\s*(?:flash traffic|be advised|listen up|urgent)\s*[.!:]", " "),
    (r"^\W*(?:side quest|main quest|quest|new quest unlocked|boss fight|mission|(?:primary |main |bonus )?objective|(?:priority )?tasking|"
     r"opord|warno|frago|flash traffic|roe|rules of engagement|approach vector|hard mode)\s*:?\s*(?=\w)", ""),
    (r"^\W*(?:fail(?:ure)? (?:condition|state)|lose condition|game over)\s*:\s*|\bfail (?:if|when)\b", "never let "),
    (r"^([^,\n:;=]{3,60}?)\s*=\s*fail(?:ure)?\b", r"never \1"),
    (r"\b(?:forbidden zone|avoid grid|no[- ]go (?:zone|grid)|restricted (?:zone|grid))\s*:\s*(?:anything |everything )?(?:the )?"
     r"(left|right)(?: side)?(?: of (?:the )?(?:centre|center)[- ]?line)?,? (?:beyond|past) " + _DIST_NUM,
     r"never go more than \2 \3 to the \1"),
    (r"\b(?:forbidden zone|avoid grid|no[- ]go (?:zone|grid)|restricted (?:zone|grid))\s*:\s*(?:anything |everything )?(?:beyond |past )?"
     + _DIST_NUM + r" (?:to the )?(left|right) of (?:the )?(?:centre|center)[- ]?line", r"never go more than \1 \2 to the \3"),
    (r"\b(?:forbidden zone|avoid grid|no[- ]go (?:zone|grid)|restricted (?:zone|grid))\s*:\s*(?:the )?", "stay out of the "),
    (r"\btime on target\s*:?\s*|\btimer\s*:\s*", "finish within "), (r"\b(\d+(?:\.\d+)?\s*(?:s|sec|seconds?|min|minutes?)) timer\b", r"finish within \1"),
    (r"\bstandoff (?:from|to) (?:the )?cupboard\s*:?\s*(" + _DIST_NUM + r")\s*(?:minimum|min|at least)?", r"stay at least \1 away from the cupboard"),
    (r"\baltitude ceiling\b", "max height"), (r"\baltitude\b", "height"), (r"\b(gripper|hand) attitude\b", r"\1 angle"),
    (r"(?:^|(?<=[.!?\n]))\s*(?:confirm|acknowledge|execute|roger|wilco|copy that|over and out)\s*[.!]", " "),
    (r"\bexecute (?=within|in under|in \d)", "finish "), (r"\binsert (the cube|it) into\b", r"put \1 into"),
    (r"\bpackage \((?:the )?cube\)|\bthe package\b", "the cube"), (r"\b(front|back|left|right) sector\b", r"\1 half"),
    (r"\bextract (the cube|cube|it) and\b", r"pick up \1 and"),
    # a pilot's radio phraseology: a clearance is the goal ("cleared to the pad", "cleared for the toss into the
    # cupboard", "descend and land on the back half"), a "negative" forbids, a hold short keeps away, the wings
    # level and a bank are the cube's tilt, a touchdown is the release, a climb the lift, a readback asks nothing
    (r"\bcleared (?:direct(?:ly)? )?(?:to|for) (?:the |a )?(?:(?:cupboard|cabinet) )?(?:toss|throw)\b(?: (?:into|to|in) (?:the )?(?:cupboard|cabinet))?", "toss it into the cupboard"),
    (r"\bcleared (?:direct(?:ly)? )?(?:to|for) (?=(?:toss|throw|place|put|land|set|lower|drop|move|bring|take|deliver|carry)\w*\b)", ""),
    (r"\bcleared (?:direct(?:ly)? )?(?:(?:to|for) (?:land(?:ing)?|touch ?down|(?:the )?approach|(?:the )?final|descen[dt])\s+)?(?:on(?:to)?|to|at|for|into)\s+(?:the\s+)?"
     r"(?=(?:[\w-]+\s+){0,3}?(?:pad|half|side|spot|mark|target)\b)", "put the cube on the "),
    (r"(?:^|(?<=[,.;:!?] ))\W*(?:proceed(?:s|ing)? (?:direct(?:ly)? )?to|descend(?:ing)?(?: and land)? (?:on(?:to)?|to|at)|land (?:on(?:to)?|at)) (?:the )?"
     r"(?=(?:[\w-]+\s+){0,3}?(?:pad|half|side|spot|mark|target)\b)", "put the cube on the "),
    (r",?\s*\b(?:approved|clearance (?:approved|granted)|you are cleared|cleared as (?:filed|requested))\b(?=\s*(?:[,.;!]|$))", ""),
    (r"\bnegative (?:on (?:the )?)?(?:toss\w*|throw\w*|fling\w*|lob\w*)\b", "no tossing"), (r",?\s*\bi say again\b,?", ","),
    (r"\bhold(?:ing)? short of (the (?:cupboard|cabinet|shelf))(?: by)? (?:at least )?" + _DIST_NUM, r"stay at least \2 \3 away from \1"),
    (r"\bhold(?:ing)? short of (the (?:cupboard|cabinet|shelf))\b", r"stay clear of \1"),
    (r"\b(?:maintain |keep |hold )?(?:the )?wings level\b", "keep the cube upright"),
    (r"\b(\d+(?:\.\d+)?\s*(?:°|degrees?|degs?)) (?:of |angle of )?bank\b", r"\1 of tilt"), (r"\b(?:angle of bank|bank(?:ing)? angle|bank)(?= (?:limit|restriction|not|no|max|at most|below|under|within|less|of|to)\b|\s*[:\d])", "tilt"),
    (r"\b(?:soft|gentle|smooth|light|feather(?:ed)?|greased?) (?:touch ?down|landing)\b", "release it gently"),
    (r"\btouch ?down (?=within\b)", "place it "), (r"\b(?:on|at|upon|after) touch ?down\b", "at release"), (r"\btouch ?down\b", "release"),
    (r",?\s*\b(?:on |short )?final(?: approach)?\b(?=\s*(?:[,.;!]|$))", ""),
    (r"\bclimb(?:ing)?(?: and (?:maintain|hold)| to)?(?: at least| not below| no lower than| minimum| at or above| above)?\s+(?=\d)", "lift it at least "),
    (r"\bdescend(?:ing)? and (?=maintain|place|put|set|lower|release|drop)", ""),
    (r"\b(?:request(?:ing)?\s+)?(?:an? |the )?(?:straight[- ]in |visual |precision |direct |final )?approach (?:to|for|into) (?:the )?"
     r"(?=(?:[\w-]+\s+){0,3}?(?:pad|half|side|spot|mark|target)\b)", "put the cube on the "),
    (r",?\s*\b(?:straight[- ]in|visual|precision|instrument) approach\b(?=\s*(?:[,.;!]|$))", ""),
    # the cube's attitude is its tilt (level: upright), the gripper's nose down is it pointing down, an airspeed a speed
    (r"\b(?:the )?(cube|block)'?s? attitude (?:level|flat|wings level)\b(?!\s*(?:within|to|at|no|not|under|below|less|max))", r"keep the \1 upright"),
    (r"\b(?:the )?(cube|block)'?s? attitude(?: level| flat)?\b", r"the \1 tilt"),
    (r"\bnose[ -]?down\b", "pointing down"), (r"\bairspeed\b", "speed"), (r"\b(?:the )?(?:whole|entire) flight\b", "the whole time"),
    (r"\bcruis(?:e|ing)(?: altitude)?(?: at)?\b", "carry it at"),
    (r"\b(?:avoid|stay out of|keep out of|remain clear of)\s+(?:the\s+)?(?:restricted|prohibited|controlled|no[- ]fly)\s+(?:airspace|zone|area)\s*[:,]?\s*"
     r"(?:the\s+)?(cupboard|cabinet)\s*,?\s*(?:by\s+)?(?:a\s+)?" + _DIST_NUM + r"(?:\s+radius)?", r"stay at least \2 \3 away from the \1"),
    (r"\b(gripper|hand|claw)( \w+)? heading\b", r"\1\2 pointing"), (r"\bplus or minus\b", "within"),
    (r"(?:^|(?<=[,.;:!?] ))\s*(?:roger(?: that)?|wilco|copy(?: that)?|affirm(?:ative)?|read ?back(?: correct)?)\b\s*(?:[,.;!]|$)|,?\s*\b(?:roger|wilco)\W*$", " "),
    (r"(?:^|(?<=[,.;:!?] ))\s*affirm(?:ative)? on (?=[a-z])", ""),     # "affirmative on pad placement": yes to it
    # a call's call signs ("Arm, this is Base.", "Base to Arm,", "Arm, Base.") and its procedure words ("how copy?",
    # "radio check", "read you loud and clear", "nothing further", "copy all"): no request (call signs are capitalized)
    (r"(?:^|(?<=[.!?\n] ))\s*" + _CALL_SIGN + r"(?:,? this is " + _CALL_SIGN + r"\s*[.,:]| to " + _CALL_SIGN + r"\s*[.,:]|, " + _CALL_SIGN + r"\s*[.:])\s*", " "),
    (r"(?:^|(?<=[,.;:!?] ))\s*(?:how (?:do you )?copy|radio check|(?:i )?read you [\w ]{0,20}|nothing further|copy all|over and out|over|out)\s*(?:[,.;!?]|$)", " "),
    (r"\bnegative (?:on )?(?:any )?(?:movement|motion|travel|going|excursion)\b(?= (?:to the )?(?:left|right) of)", "never move"),
    # "negative on the tilt limit": that rule off; "say again current speed limit?": a question, no request
    (r"\bnegative (?:on )?(?:the |that |any )?((?:(?:speed|tilt|bank|height|altitude|time|deadline|lift|carry|gripper|angle|release|boundary|keep[ -]?out|"
     r"upright\w*|left|right|cupboard) ){1,2}(?:limit|restriction|rule|constraint|requirement|cap|ceiling))\b", r"remove the \1"),
    (r"(?:^|(?<=[.!?] ))\s*(?<!i )say again\b[^.!?]*\?", " "),
    # a ship's orders: the cube is "she", port and starboard are left and right, heel and list are tilt, an even keel
    # upright, the hoist the lift; "belay that" takes back the order before, "belay"/"strike"/"ease" an order drop or relax it
    (r"\bshe(?='s|'ll| is| goes| will| must| should| can)\b", "it"),
    (r"\b(let|lob|hoist|keep|give|bring|set|lift|heave|heaving|take|carry|lower|land|stow|put|get|lay|ease|steady|have|release|drop|place|"
     r"throw|toss|hold|move) (?:her|him)\b(?! (?:own|hand|left|right)\b)", r"\1 it"),
    (r"\b(release|drop|put|set|place|lower|land) it soft\b", r"\1 it softly"),
    (r"\b(?:(?:the )?robot'?s )?(?:port|larboard)(?: hand| side)?\b(?= of (?:the )?cent(?:re|er) ?line)", "the left"), (r"\b(?:(?:the )?robot'?s )?starboard(?: hand| side)?\b(?= of (?:the )?cent(?:re|er) ?line)", "the right"),
    (r"[,;—–-]*\s*\bthe robot'?s (?:port|starboard|larboard)(?: hand| side)?\s*[,;—–-]*(?=\s*(?:[,.;!?—–-]|and\b|$))", ""),
    (r"\b(?:port|larboard)(?= half| side)", "left"), (r"\bstarboard(?= half| side)", "right"),
    (r"\bnothing (?:is )?to (?:go|stray|pass|wander)\b", "never go"),
    (r"\bnothing (?:ever )?(?:swings?|goes|moves|strays|wanders|drifts|reaches|gets)(?: out| over)? (?=(?:more|further|farther) than|beyond|past)", "never go "), (r"\b(?:on )?an even keel\b", "upright"),
    (r"\b(heel|list)(?:s|ing)?\b(?= (?:no more|not more|more than|under|below|less|over|beyond|past|within|at most|to|of|limit|order)\b|\s*\d)", "tilt"), (r"\b(?:let|allow) it heel\b", "let it tilt"),
    (r"\bdead slow\b|\bslow ahead\b", "slowly"), (r"\b(take|carry|bring|move|put|get) (the cube|it|the block) ahead to\b", r"\1 \2 to"), (r",?\s*\bsmartly\b,?", ""),
    (r"\bstow (?=(?:the cube|it|the block|the cargo)\b)", "put "), (r"\bheav(e|ing) (?=(?:the cube|it|the block)(?: in(?:to)?\b| through\b))", lambda m: "toss " if m.group(1).lower() == "e" else "tossing "),
    (r"\b(tossing|tossed|toss) it through the air\b", r"\1 it"), (r";?\s*\bit goes by hand(?: the whole way)?\b", ""), (r"\bthe cargo\b", "the cube"), (r"\s*\bover the side\b", ""),
    (r"\bbring (?:it|the cube) (?:round|around|about) to\b", "put it on"),
    (r"(?:^|(?<=[,.;:!?—] ))\W*make (?:for|way to|towards?|straight for) (?:the )?(?=((?:[\w-]+\s+){0,3}?(?:pad|half|side|spot|mark|target|cupboard|cabinet))\b)",
     lambda m: "put the cube " + ("into" if re.search(r"cupboard|cabinet", m.group(1), re.IGNORECASE) else "on") + " the "),
    (r"(?:\bgive (?:it|the arm) )?(?:more )?sea ?room to (port|starboard)\s*[:,—–-]?\s*(?:of )?" + _DIST_NUM + r" (?:off|from|of) (?:the )?cent(?:re|er) ?line",
     lambda m: f"it can go up to {m.group(2)} {m.group(3)} to the {'left' if m.group(1).lower() == 'port' else 'right'} of the centre line"),
    (r"\b(?:keep |with |hold )?(?:plenty of |good )?sea ?room to (port|starboard)\b", lambda m: f"keep clear of the {'left' if m.group(1).lower() == 'port' else 'right'} side"),
    (r"\b(?:belay|strike|scrub|cancel|drop)(?: out)? (?:the |that )?((?:(?:tilt|heel|list|height|hoist|lift|speed|time|deadline|claw|gripper|angle|toss|cupboard|port|starboard|left|right) ){1,2})order\b",
     lambda m: "remove the " + m.group(1).replace("hoist", "lift").replace("heel", "tilt").replace("port", "left").replace("starboard", "right") + "limit"),
    (r"\bease (?:the |that )?((?:tilt|heel|height|hoist|lift|speed|time|deadline|claw|gripper|angle) )order\b", lambda m: "relax the " + m.group(1).replace("hoist", "lift").replace("heel", "tilt") + "limit"),
    (r"\bbelay that(?: last)?(?: order)?\s*(?:[—–:-]+|,(?=\s*\d))\s*", "correction: "), (r"\bbelay (?:that|my last)(?: last)?(?: order)?\b", "scratch that"),
    (r"\bstand by (?:the|for the|on the) (?=\d)", "keep the "), (r"(?:^|(?<=[,.;:!?] ))\s*(?:stand by|aye(?:,? aye)?(?:,? sir)?|make it so|very well)\s*(?:[,.;!]|$)|,?\s*\baye\W*$", " "),
    (r"\bnew standing orders?\s*:\s*", ""), (r"\bthe deck\b", "the table"),
    # a theatre's stage (stage left is the robot's left, upstage the back) and a referee's cards
    (r"\bstage[ -](left|right)\b", r"\1"), (r"\bupstage\b", "the back half"), (r"\bdownstage\b", "the front half"),
    (r"\b(?:yellow|red) card for (?:the )?(?:speed\w*|pace)\b", "too fast"), (r"\b(?:yellow|red) card for (?:the )?height\b", "too high"),
    (r"\b(?:yellow|red) card for (?:the )?(?:tilt\w*|lean\w*)\b", "it tilts too much"),
    *RUSSIAN, *ITALIAN, *GERMAN, *CHINESE_ENGLISH, *INDIAN_ENGLISH,
    # a teenager's texting and an Australian's slang
    (r"\bda\b", "the"), (r"(?<=[a-z] )n(?= [a-z])", "and"), (r"\b(?:fr|ngl|tbh|bro|bruh|mate|righto|lol|lmao)\b,?", ""),
    (r"\bidc (?:about )?(?:how )?(fast|quick|slow|high|long)\b", r"any \1 is fine"), (r"\bidc about anything else\b", ""),
    (r"\bstick (it|the cube|the block)\b", r"put \1"), (r"\bsuper (?=gentl|slow|careful|fast|quick|low|high)", ""),
    (r"\bchuck (it|the cube|the block) (in|into)\b", r"toss \1 \2"), (r"\bflat out(?: like a lizard drinking)?\b", "fast"),
    (r"\barse over (?:tit|head)\b", "tip over"), (r"\ba good (?=\d)", ""),
    (r"\ba good (foot|metre|meter|inch|half)\b", r"a \1"), (r"\ba fair whack\b,?", ""), (r"\bkeep her\b", "keep it"),
    (r"\bgentle as a lamb\b", "gently"), (r"\btake it easy on the (?:gear|gas|arm)\b", "move slowly"),
    (r"\b(\d+(?:\.\d+)?\s*(?:seconds?|secs?|s|minutes?|mins?)) flat\b", r"\1"),     # "done in 10 seconds flat"
    # "let it go farther left, up to 40 cm from the centre line": the side's new distance
    (r"\b(?:let (?:it|the arm|the gripper|the cube)|(?:it|the arm|the gripper|the cube) (?:can|may|could))\s+(?:go|move|swing|reach|drift)\s+"
     r"(?:a (?:bit|little) )?(?:farther|further|more) (?:to the )?(left|right)(?: side)?\s*,?\s*(?:up to|as far as|out to|to)\s+" + _DIST_NUM +
     r"(?:\s+(?:from|of) the (?:centre|center|middle)(?:[ -]?line)?)?", r"never go more than \2 \3 to the \1"),
    # a side's distance allowed: "you can swing out up to 45 cm to the left", "go out to 40 cm on the right"
    (r"\b(?:(?:you|it|the arm|the gripper|the cube)\s+)?(?:can|may|could|are allowed to|is allowed to|get to)\s+(?:\w+\s+){0,3}?(?:out\s+)?"
     r"(?:up to|as far as|out to)\s+" + _DIST_NUM + r"\s+(?:to|on|toward|towards) the (left|right)\b", r"never go more than \1 \2 to the \3"),
    (r"\b(?:allow(?:ed)?|permit(?:ted)?)\s+(?:it\s+)?(?:to\s+\w+\s+)?(?:out\s+)?(?:up to|as far as)\s+" + _DIST_NUM +
     r"\s+(?:to|on|toward|towards) the (left|right)\b", r"never go more than \1 \2 to the \3"),
    (r"\b(?:go|swing|move|reach|venture|travel)\s+out\s+(?:up to|as far as|to)\s+" + _DIST_NUM + r"\s+(?:to|on|toward|towards) the (left|right)\b",
     r"never go more than \1 \2 to the \3"),
    (r"\b(left|right)(?:[ -]hand)? (?:touchline|sideline|wing|flank|touch line|side line)\b", r"\1 side"),
    # a gamer's "respawn it on the left", a coach's "take an extra 5 seconds", "flying about like headless chickens"
    (r"\brespawn\w*\b", "put"), (r"\bbuff(?:s|ed|ing)?\b", "raise"), (r"\bnerf(?:s|ed|ing)?\b", "lower"), (r"\b(?:take|have|get|use) (an extra|another|\d+(?:\.\d+)? (?:more|extra)\b)", r"give it \1"),
    (r"\bfl(?:y|ying|ies|ew) (?:about|around)\b", "moving around"),
    (r"\bnail (?:it|the (?:toss|throw|placement|landing))\b", "do it"),
    (r"\bnothing (?:above|higher than)\b", "never above"),
    (r"\bexclusion (?:zone|area|region)\b", "no go zone"), (r"\bballistic (?:phase|flight|motion|trajectory|arc)\b", "toss"),
    (r"\b(?:ie|eg|viz)\b,?", ""), (r"\bradial (?=tolerance\b)", ""),
    # "more then 20 cm", "further then the middle": the comparison's *than*, mistyped
    (r"\b(more|less|further|farther|faster|slower|higher|lower|other|rather) then\b(?=\s+(?:\d|\.\d|a |an |the |half|one|two|three|four|five|ten|twenty))", r"\1 than"),
    # "the speed, it is not important anymore": the topic said first is the subject
    (r"\b(the (?:speed|height|tilt|lean|deadline|time limit|gripper angle|lift|lifting minimum|boundary)), (?:it|that) (is|was|'s)\b",
     r"\1 \2"),
    # "bring the ceiling down to 18 cm", "turn the speed limit up": the phrasal verb's particle after its object
    (r"\b(?:bring|take|turn|dial|knock|push|pull|crank|ramp|move)\s+(the (?:[\w-]+ ){0,3}?(?:limit|cap|ceiling|deadline|"
     r"threshold|tolerance|radius|height|speed|time|minimum|maximum|clearance))\s+down\b", r"lower \1"),
    (r"\b(?:bring|take|turn|dial|knock|push|pull|crank|ramp|move)\s+(the (?:[\w-]+ ){0,3}?(?:limit|cap|ceiling|deadline|"
     r"threshold|tolerance|radius|height|speed|time|minimum|maximum|clearance))\s+up\b", r"raise \1"),
    # "its to slow", "way to high": the "too" of a complaint, typed as "to"
    (r"\b(it'?s|is|its|was|way|much|far|bit|little|lot|so|all) to (fast|slow|high|low|quick|long|short|close|far|strict|"
     r"tight|loose|rough|hard|jerky|shaky|wobbly|near|big|small|early|late)\b", r"\1 too \2"),
    # "keep it from lifting the cube above 12 cm", "stop the arm from going past 20 cm": never that
    (r"\b(?:keep|stop|prevent)\s+(?:it|him|her|them|the (?:arm|gripper|robot|hand|claw|cube|block)(?: (?:&|and) (?:the )?cube)?)\s+"
     r"from\s+(?=\w+ing\b)", "never "),
    # "why not lift it higher?", "why don't you slow down": a suggestion, not a negation
    (r"\bwhy (?:not|don'?t you|don'?t we|do not you)\b", "please"),
    # "before I count to 5": within that many seconds
    (r"\bbefore (?:i|you|we) (?:can )?count to (\d+(?:\.\d+)?)(?:\s*(?:seconds?|secs?|s)\b)?", r"within \1 seconds"),
    # "the gentle-release rule was overkill, drop it": what is dropped is the rule just named
    # ("The min carry height requirement buys nothing. Kill it.": the next sentence's it too)
    (r"\b((?:the )?((?:(?!but |and |so |or |then )[\w-]+ ){0,3}?)(rule|limit|constraint|requirement|cap|restriction|check)\b"
     r"[^;!?]{0,60}?[,;.]\s*(?:so |just |please )?)"
     r"(drop|remove|scrap|lose|ditch|delete|get rid of|kill|nuke|axe) (?:it|that)\b", r"\1\4 the \2\3"),
    # "keep a 20 cm radius around it clear", "add a 15 cm exclusion radius": a keep-out of the cupboard
    (r"\b(?:keep|leave|hold) (?:a |an )?(\d+(?:\.\d+)?\s*(?:cm|mm|m|centimet\w+|millimet\w+|met(?:er|re)s?|inch\w*)) "
     r"(?:radius|zone|gap|berth|clearance|circle) around (?:it|the cupboard)(?: clear| free| empty)?\b",
     r"stay \1 away from the cupboard"),
    (r"\b(?:add|use|set|want|need|have) (?:a |an )?(\d+(?:\.\d+)?\s*(?:cm|mm|m|centimet\w+|millimet\w+|met(?:er|re)s?|inch\w*)) "
     r"(?:exclusion|keep[ -]?out|safety|no[ -]go) (?:radius|zone|circle|area)\b", r"stay \1 away from the cupboard"),
    # "the limit of speed": the speed limit
    (r"\bthe limit of (speed|height|tilt|time)\b", r"the \1 limit"),
    # "the max height should be 4 inches, not 15 cm": the number it replaces names no bound
    # ("a deadline of 800 milliseconds instead of 8 seconds": the number said first is the new one)
    (r"(?:,\s*not|,\s*rather than|,?\s*instead of) (?:the )?\d+(?:\.\d+)?\s*(?:cm|mm|m|inch(?:es)?|seconds?|s|degrees?|m/s|cm/s)\b", ""),
    # "8 centimetres above the table, no more": at most that
    (r"\b(\d+(?:\.\d+)?\s*(?:cm|mm|m|centimet(?:er|re)s?|millimet(?:er|re)s?|inch(?:es)?)(?: (?:above|over|off) the table)?),?\s+"
     r"(?:and )?no (?:more|higher)\b(?!\s+than)", r"at most \1"),
    # "make it higher by 3 cm": 3 cm higher
    (r"\b(higher|lower|further|farther|faster|slower) by (\d+(?:\.\d+)?\s*(?:cm|mm|m|centimet\w*|degrees?|seconds?|s))\b", r"\2 \1"),
    # "hold it up at least 8 cm while you carry it": lifted
    (r"\bhold (it|the cube|the block) up\b", r"lift \1"),
    # "the cube's headed for the left half": where it goes
    (r"\b(?:headed|heading|heads|bound|aiming|aims|making|makes) for (?=the )", "to "),
    # "give the cupboard a wide berth"
    (r"\bgive (the (?:cupboard|cabinet|shelf|closet|left \w+|right \w+)) (?:(?:a (?:bit|little|lot|touch) )?more (?:of )?(?:a )?"
     r"(?:wide |wider |good |big |clear )?|a (?:wider|bigger|larger|broader) )berth\b", r"stay further away from \1"),
    (r"\bgive (the (?:cupboard|cabinet|shelf|closet|left \w+|right \w+)) (?:a )?(?:wide |wider |good |big |clear )?berth\b",
     r"stay clear of \1"),
    # "needn't be quite so precious about letting go", "so fussy about keeping the gripper down": less strict
    (r"\b(?:it )?(?:needn'?t|doesn'?t need to|does not need to|don'?t need to|no need to) be (?:quite |so |that |as |too )*"
     r"(?:precious|fussy|careful|strict|particular|picky|cautious|obsessive|gentle|nervous) (?:about|with|over|when) "
     r"(?:the )?(?:letting go|release|releasing|the drop|dropping|landing|setting it down)\b", "it can release it less gently"),
    (r"\b(?:it )?(?:needn'?t|doesn'?t need to|does not need to|don'?t need to|no need to) be (?:quite |so |that |as |too )*"
     r"(?:precious|fussy|careful|strict|particular|picky|cautious|obsessive|nervous) (?:about|with|over|when)\b", "it can be less strict about"),
    # a non-native comparative: "more high than 40 cm", "not more far than 2 cm"
    (r"\bmore (high|low|fast|slow|quick|close)\b", lambda m: {"high": "higher", "low": "lower", "fast": "faster",
                                                              "slow": "slower", "quick": "quicker", "close": "closer"}[m.group(1).lower()]),
    (r"\bmore far\b", "further"),
    (r"\bit is (?:forbidden|prohibited|not allowed|not permitted) (?:that|for) ", "never "),
    (r"^\W*(?:cupboard|cabinet) toss\b", "toss it into the cupboard"),
    (r"\bkeep[ -]?out (?:zone |region |area )?(?:on|to) the (left|right)(?: side)?,? (?:starting|beginning|from)(?: at)? (?:y\s*=?\s*)?[+-]?"
     r"(\d+(?:\.\d+)?|\.\d+)\s*(mm|cm|m)?", lambda m: f"never go more than {m.group(2)} {m.group(3) or 'm'} to the {m.group(1)}"),
    # a keep-out named as a thing: "keep-out cupboard r=10cm", "the cupboard keep-out zone shall not be entered"
    (r"\b(?:the )?(cupboard|cabinet|closet|shelf) keep[ -]?out(?: zone| area| region)?\b(?:[^.;\n]*?\b(?:shall|must|should|may|will|is|are)\s+(?:not|never)\s+be\s+entered\b)?",
     r"keep out of the \1"),
    (r"\bkeep[ -]?out(?: zone| area| region)?\s*[:=]?\s*(?=(?:the )?(?:cupboard|cabinet|closet|shelf|y\b|left|right)\b)", "keep out of "),
    # "(default radius)": the default said, which is no number
    (r"\(\s*(?:the )?default(?: radius| r| boundary| value| threshold| limit| tolerance| tol)?\s*\)", ""),
    # "slowing the gripper down": slower, not the gripper pointing down
    (r"\b(slow|slows|slowed|slowing)(?: (?:the |its )?(?:gripper|hand|arm|robot|claw|motion|movement|it|things|everything)) down\b",
     r"\1 down"),
    # "cut the deadline by 4 s": that much shorter
    (r"\b(?:cut|reduce|shorten|trim|decrease|lower|drop|bring down)( (?:the |that |its )?(?:deadline|time limit|time budget|cycle time))"
     r" by (\d+(?:\.\d+)?\s*(?:s|secs?|seconds?|ms|milliseconds?|min|minutes?))\b", r"make\1 \2 shorter"),
    # "halving the tilt tolerance", "doubling the time allowance": a factor said as a gerund
    (r"\bhalving\b", "halve"), (r"\bdoubling\b", "double"), (r"\btripling\b", "triple"),
    (r"\btime allowance\b", "time limit"),
    # "the speed cap is set too low", "the height cap is too low": too strict, not too low down
    (r"\b((?:speed|height|time) (?:cap|limit|ceiling)|ceiling|deadline) (?:is |was |seems |looks )?(?:set )?(?:way |much |a bit |far |a little )?too (?:low|small|short)\b",
     r"\1 is too strict"),
    # "lower the height ceiling by 5 cm", "raise the cap by 3 cm": that much lower or higher
    (r"\b(lower|raise|drop|reduce|increase|bump|push|bring)( (?:the |that |its )?(?:\w+ ){0,2}?(?:ceiling|cap|height limit|max(?:imum)? height|height))"
     r"(?: up| down)? by (\d+(?:\.\d+)?\s*(?:cm|mm|m|centimet\w*|millimet\w*|inch(?:es)?))\b",
     lambda m: f"{m.group(2).strip()} {m.group(3)} {'lower' if m.group(1).lower() in ('lower', 'drop', 'reduce') else 'higher'}"),
    # "half its current speed limit": the limit it has
    (r"\b(?:its|the|your|our) (?:current|present|existing|old) (?=(?:speed|height|time|tilt|gripper|deadline|ceiling|left|right|keep|distance|clearance|tolerance)\b)", "the "),
    # "cut that distance in half": halve it
    (r"\bcut (?:that|the|this|its) ((?:\w+ ){0,2}?\w+) in half\b", r"halve the \1"),
    # "hold always minimum 20 cm distance to it": a keep-out radius
    (r"\b(?:keep|hold|maintain|leave)(?: always)? (?:a |always )?(?:minimum|min|at least|a minimum of) (?:of )?" + _DIST_NUM +
     r" (?:of )?(?:distance|clearance|gap|space|room) (?:to|from) (the (?:cupboard|cabinet|shelf|closet)|it)\b",
     r"stay at least \1 \2 away from \3"),
    # "the speed is too high", "the velocity of the hand is too high": too fast, not too high up
    (r"\b(speed|velocity|pace)( \w+){0,4}? (?:is|was|seems|looks|gets) (?:way |much |a bit |far |a little )?too high\b", r"\1 is too fast"),
    (r"\b(?:speed|velocity) of the (hand|gripper|arm|end effector|robot|tcp|claw)\b", r"\1 speed"),
    # "I've seen you throw it", "we've watched it drop": what was seen, no request
    (r"\b(?:i'?ve|i have|we'?ve|we have) (?:seen|watched|noticed) (?:you|it|the robot|the arm)\b[^.;,!?\n]*", ""),
    # a rhetorical question that asks nothing: "Not so hard, right?", "easy, no?"
    (r"\b(?:not so|not that|that'?s not|isn'?t that|it'?s not) (?:hard|difficult|bad|complicated|tough)\b(?:,? (?:right|is it|eh|no))?\s*\?*", ""),
    (r"\b(?:easy|simple),? (?:no|right|eh)\s*\?", ""),
    # "the default keep-out radius is fine": the default, no number
    (r"\b(?:the )?default (?:keep[ -]?out )?(?:radius|boundary|value|tolerance|threshold|limit|distance) (?:is )?(?:fine|ok|okay|good|enough)\b", ""),
    (r"\bhard (constraints?|limits?|rules?|requirements?)\b", r"\1"),
    # "nothing should go more than 30 cm to the left": never
    (r"\bnothing (?:should|may|must|can|shall|is allowed to|is to|will|ever|goes|gets|moves) ", "never "),
    # ("nothing goes left of centre": never past the centre line on that side)
    (r"\bnever (?:go\w* |move\w* |reach\w* )?(?:to the )?(left|right) of (?:the )?(?:table'?s? )?(?:centre|center|middle|mid)(?:[ -]?line)?\b",
     r"never go more than 0 cm to the \1"),
    # "raise the height cap to 250 mm", "lower the speed limit to 0.2 m/s": the bound set there
    (r"\b(?:raise|increase|lift|bump up|loosen|relax) (?:the )?(?:height |max(?:imum)? height )(?:cap|limit|ceiling|maximum)\b(?: to)?",
     "it may go higher, at most"),
    # ("reduce the height to 18 cm", "bring the height down to 18 cm": the height's cap set there)
    (r"\b(?:lower|decrease|reduce|tighten|cut|bring(?: down)?|drop) (?:the |its )?(?:max(?:imum)? |carry(?:ing)? )?height"
     r"(?: (?:cap|limit|ceiling|maximum))?(?: down)? to\b(?=\s*\d)", "never lift it higher than"),
    (r"\b(?:lower|decrease|reduce|tighten) (?:the )?(?:height |max(?:imum)? height )(?:cap|limit|ceiling|maximum)\b(?: to)?",
     "keep it lower, at most"),
    # "the right side is free now": its keep-out goes
    (r"\bthe (left|right)(?: side| half)? is (?:free|clear|open|available|no longer (?:blocked|off limits))(?: now)?\b",
     r"the \1 side doesn't matter anymore"),
    # "let's try the left half instead": a destination proposed
    (r"\b(let'?s (?:try|go with|go for|do|have)) (the (?:left|right|front|back|far|near)(?:[ -]hand)? (?:half|side)|"
     r"the (?:pad|marked spot|mark|target|spot))\b", r"\1 putting it on \2"),
    (r"\b(let'?s (?:try|go with|go for|do|have)) (the (?:cupboard|cabinet))\b", r"\1 tossing it into \2"),
    # "don't angle the gripper so much"
    (r"\b(angle|tilt|tip|twist|cock)(\w*) the (gripper|hand|claw)\b", r"\3 \1\2"),
    # "everything beyond 30 cm to the right is a no-go zone"
    (r"\b(?:(?:everything|anything|the (?:area|region|zone|space)|all) )?(?:beyond|past|more than|further than) " +
     _DIST_NUM + r" to the (left|right)(?: side)?(?: of (?:the )?(?:table'?s? )?(?:centre|center|middle|mid)(?:[ -]?line)?)? "
     r"(?:is|are) " + _FORBIDDEN, r"never go more than \1 \2 to the \3"),
    # "an exclusion zone of radius 0.18 m is maintained around the cupboard": a keep-out radius
    (r"\b(?:an? |the )?(?:exclusion|keep[ -]?out|safety|no[ -]go|buffer) (?:zone|area|radius|region|sphere)(?: of)?(?: radius)? " +
     _DIST_NUM + r"(?: radius)?(?: (?:is|shall be|must be) (?:maintained|kept|enforced|observed))? around (the (?:cupboard|cabinet|shelf))",
     r"stay at least \1 \2 away from \3"),
    # the table's centre line is y = 0: "never go right of the middle line" (not at all), "8 in to the
    # left of the centreline", "inside 9 in of the centreline on the right side"
    (r"\b(go|move|cross|pass|reach|swing|wander|stray)(\w*) (?:to the |over to the )?(left|right) of (?:the )?(?:table'?s? )?"
     r"(?:centre|center|middle|mid)(?:[ -]?line)?\b", r"\1\2 more than 0 cm to the \3"),
    # "stay on the right side of the centre line", "remain right of the midline": never past it to the other side
    (r"\b(stay|keep|remain)(\w*)(?: \w+){0,4}? (?:on |to )?(?:the )?(left|right)(?:[ -]hand)?(?: side| half)? of (?:the )?(?:table'?s? )?"
     r"(?:centre|center|middle|mid)(?:[ -]?line)?\b",
     lambda m: f"never go more than 0 cm to the {'right' if m.group(3).lower() == 'left' else 'left'}"),
    (r"\b(?:go|move|cross|pass|reach|swing|wander|stray)\w* (?:past|over|across|beyond) (?:the )?(?:table'?s? )?(?:centre|center|middle|mid)(?:[ -]?line)? "
     r"(?:to|on|towards) the (left|right)\b", r"go more than 0 cm to the \1"),
    (r"\b(?:inside|within|inboard of|no (?:further|farther) (?:out )?than) " + _DIST_NUM +
     r" (?:of|from) (?:the )?(?:table'?s? )?(?:centre|center|middle|mid)(?:[ -]?line)? (?:on|to) the (left|right)(?:[ -]hand)?(?: side| half)?",
     r"no more than \1 \2 to the \3"),
    # "inboard of 6 in to the right of centerline", "bound it at 20 cm left"
    (r"\b(?:inside|within|inboard of|(?:bound|cap|limit)(?: it)? at) " + _DIST_NUM + r" (?:to the )?(left|right)\b(?![ -]?(?:hand )?half)",
     r"no more than \1 \2 to the \3"),
    (r"\b(?:to the )?(left|right) of (?:the )?(?:table'?s? )?(?:centre|center|middle|mid)(?:[ -]?line)?\b", r"to the \1"),
    # "when it lets go, the cube should be moving slower than 5 cm/s": the speed at the release
    (r"\b(?:when|as|once|at the moment|the moment) (?:it|you|the robot|the gripper) (?:lets? go(?: of (?:it|the cube|the block))?|"
     r"releases?(?: it| the cube| the block)?|drops?(?: it| the cube| the block)?|opens? (?:the gripper|its fingers))\s*,\s*",
     "at release "),
    # "I'd rather it put the cube on the pad than in the cupboard": the first wanted, the second not
    (r"\b(i'?d|i would) (?:much )?rather (?:(?:it|you|the robot|the arm) )?(.+?) than\b", r"\1 rather \2 rather than"),
    # "a clearance of at least 25 cm from the cupboard", "... from it" (the region said before)
    (r"\b(?:i want |keep |leave |with |need )?(?:a |an )?(?:clearance|distance|gap|margin|buffer|berth|separation) of "
     r"(?:at least |no less than |a minimum of )?" + _DIST_NUM + r" (?:from|to) (the (?:cupboard|cabinet|shelf|closet)|it)\b",
     r"stay at least \1 \2 away from \3"),
    # a simile says how, not what: "slow like a turtle", "like you're carrying an egg" (an egg and
    # glass are read: the gentle release they stand for)
    (r"(?<!i'd )(?<!would )(?<!i )\b(?:just )?like (?:a|an|you'?re|you are|when|putting|carrying|shooting|holding|the way)\b"
     r"(?! egg\b)(?!(?: \w+)? glass\b)(?:(?!\b(?:can|could|would|will) (?:we|you|it)\b)[^,.;:!?\n])*", ""),
    # ("like piping a rosette", "like you'd keep clear of a hot oven door": a simile with no number and no task word)
    (r"(?<!i'd )(?<!would )(?<!i )(?<!feel )\blike (?:you'?d|you would|you do|you'?ll|someone|somebody|it'?s|it is|it were|it was|"
     r"(?![a-z]*thing\b)[a-z]{2,}ing\b)(?![^,.;:!?\n]*(?:\d|\b(?:cupboard|pad|table|half|left|right|centre|center|gripper|cube|block|glass)\b))[^,.;:!?\n]*", ""),
    (r"\bnever,? ever\b", "never"),
    (r"\b(?:it|this|that) (?:must|should|may|can) not be the case that\b|\bunder no circumstances(?: should| must| may| can| is| will)?\b",
     "never"),
    (r"\bnothing (?:gets|is|should be|may be|will be|can be) (thrown|tossed|flung|lobbed|chucked|hurled)\b", r"never \1"),
    (r"\bkeep (it|the cube|the block) square\b", r"keep \1 upright"),
    (r"\b(?:don'?t|do not) not\b", ""),             # "don't not toss it": toss it
    # "don't put it anywhere but the left half", "leave it nowhere but the front half": only there
    (r"\b(?:(?:don'?t|do not|never|shouldn'?t|should not|must not|mustn'?t)\s+(?:\w+\s+){0,3}?anywhere|nowhere)\s+"
     r"(?:on the table\s+)?(?:but|except|other than|apart from|besides|save)\s+(?:on\s+|in\s+)?(?:the\s+)?"
     r"(left|right|front|back|near|far)(?:[ -]hand)?(?:\s+(?:half|side|part))?(?:\s+of the table)?",
     r"put it on the \1 half"),
    (r"\b(?:(?:don'?t|do not|never|shouldn'?t|should not|must not|mustn'?t)\s+(?:\w+\s+){0,3}?anywhere|nowhere)\s+"
     r"(?:on the table\s+)?(?:but|except|other than|apart from|besides|save)\s+(?:on\s+|in\s+)?(?:the\s+)?"
     r"(target pad|pad|marked spot|mark|target|spot)\b", r"put it on the \1"),
    (r"\b(?:don'?t|do not|never) miss (the (?:target pad|pad|marked spot|mark|target|spot))\b(?! by)", r"put it on \1"),
    (r"\b(?:don'?t|do not|never) skip (?:the )?(lift\w*|carry\w*)", r"\1"),
    # a config's "keep out right 15cm", "max excursion left 0.2m": how far to that side it may go
    (r"\b(?:keep[ _]?out|max(?:imum)? (?:excursion|travel|reach|offset|drift|deviation)) (?:to the |of the )?(left|right)(?: side)?"
     r"(?: (?:of|at|beyond|past))? " + _DIST_NUM, r"never go more than \2 \3 to the \1"),
    # "further to the right than 0.35 m from the centre line", "further left than 0.3 m"
    (r"\b(?:further|farther|more) (?:to the )?(left|right) than " + _DIST_NUM +
     r"(?: (?:from|of) (?:the )?(?:table'?s? )?(?:centre|center|middle|mid)(?:[ -]?line)?)?",
     r"more than \2 \3 to the \1"),
    # "give the cupboard 30 cm of space": that much room around it
    (r"\bgive (the (?:cupboard|cabinet|shelf|closet)) (?:at least )?" + _DIST_NUM + r" (?:of )?(?:space|room|clearance|distance|berth)\b",
     r"stay at least \2 \3 away from \1"),
    # "keep a dozen centimetres between the arm and the cupboard"
    (r"\bkeep (?:a |an |at least )?" + _DIST_NUM + r" between (?:[\w&]+ ){1,4}and (the (?:cupboard|cabinet|shelf|closet))",
     r"stay at least \1 \2 away from \3"),
    # "clear the jig by at least 12 cm": a lift
    (r"\bclear (?:the )?(?:\w+ )?by (?:at least |a minimum of )?" + _DIST_NUM, r"lift it at least \1 \2"),
    # a chef's words: "plate it on the pad", "serve it on", "fold it onto", "we're plating on the right half", "have it
    # out in under 30 s", "a good hard toss", "flipping it through the air", "no throwing in my kitchen", "the tongs"
    # (a recipe's labels and its setting out, "Mise en place: cube on the table.", ask nothing; a bake time is a time limit)
    (r"(?:^|(?<=[.;!?\n] ))\W*(?:mise en place\s*:[^.;!?\n]*[.;!?]?|(?:recipe(?: for [^:.;\n]{1,40})?|method|directions|to serve|plating)\s*:)\s*", ""),
    (r"\b(?:bake|baking|cook|cooking|prep|oven) time\b", "time limit"), (r"\b(?:the |your |my )?(?:kitchen )?tongs\b", "the gripper"),
    (r"(?<!the )(?<!a )(?<!my )(?<!your )(?<!this )\b(plat|serv)(e|es|ed|ing)\b(?=\s+(?:it|the cube|the block|them|on|onto|up)\b)", r"plac\2"),
    (r"\bfold(?:s|ed|ing)? (it|the cube|the block) (on|onto|in|into)\b", r"put \1 \2"), (r"\bwhip(?:s|ped|ping)? (it|the cube) (?:a?round|about)\b", r"move \1 fast"),
    (r"\b(?:we'?re|we are|we'?ll be|we will be) (?:plat|plac|serv)ing(?: (?:it|the cube|this one|this|the dish))?(?= (?:on|onto|in|into|up on)\b)", "put it"),
    (r"\b(?:have|get) (it|the cube) (?:out|plated|served)(?= (?:on|onto|into|in the)\b)", r"put \1"),
    (r"\b(?:have|get) (?:it|the cube|the dish|that|this|everything) (?:out|done|plated|served|on the pass|up on the pass)(?= (?:in|within|under|before|by)\b)", "finish"),
    (r"\bgive (?:it|the cube|the block) (?:a|one) ((?:(?:real|good|proper|big|nice|hard|strong|solid|quick|fast|little|short) )*)(?:flick|toss|throw|fling|lob|heave)\b|"
     r"\b(?:a|one) ((?:(?:real|good|proper|big|nice|hard|strong|solid|quick|fast|little|short) )+)(?:flick|toss|throw|fling|lob|heave)\b",
     lambda m: "toss it" + (" hard" if re.search(r"real|good|proper|big|hard|strong|solid", (m.group(1) or "") + (m.group(2) or "")) else "")),
    (r"\b(?:flip|send|fling|sail|launch|fly)(s|ped|ed|ping|ing)? (it|the cube|the block) (?:through|into|across|in) the air\b",
     lambda m: ("tossing " if (m.group(1) or "").endswith("ing") else "toss ") + m.group(2)),
    (r"\s*\b(?:in|on|at) (?:my|our|this) (?:kitchen|restaurant|bistro|pass)\b", ""),
    # "quick as a flambé", "smooth as butter": the manner, not the thing; "Low and steady, ...": kept low
    (r"(?:^|(?<=[,;:(] ))(quick|fast|slow|gentle|soft|smooth|steady|light|low|flat|level|straight|careful|calm|cool|easy|still|neat|clean|swift|firm|"
     r"gently|softly|slowly|quickly|smoothly|carefully|steadily|lightly)"
     r" as (?:a |an |the )?(?!(?:[\w']+ ){0,3}?(?:half|side|pad|cupboard|table|gripper|cube|block)\b)[^\d,.;:!?()]{1,30}?(?=\s*(?:[,.;:!?)]|$))", r"\1"),
    (r"(?:^|(?<=[.;!?] ))(low|level|flat)(?: and (?:steady|slow|smooth|gentle|easy|careful))?(?=\s*(?:[,;]|:(?!\s*\d)))|^\W*(low|level|flat)\W*$",
     lambda m: f"keep it {m.group(1) or m.group(2)}"),
    # a shop floor's words: "the left station", "the front of the bench", "cycle time 3 s", "the part"
    (r"\b(?:work ?)?bench\b|\bworktop\b|\bwork surface\b|\bkitchen counter(?:top)?s?\b|"
     r"(?:(?<=\bthe )|(?<=\bmy )|(?<=\bour )|(?<=\bthis )|(?<=\byour ))counter(?:top)?s?\b(?! ?clockwise)", "table"),     # (and a kitchen's)
    (r"\b(left|right|front|back|far|near)(?:[ -]hand)? (?:station|bay|cell|lane|end)\b", r"\1 half"),
    (r"\bthe (front|back|far|near) of the table\b", r"the \1 half of the table"),
    (r"\bcycle time\b", "deadline"),
    (r"\b(the|this|that|each|every|a|my) parts?\b(?! of\b)", r"\1 cube"),
    (r"^\W*parts?\b(?! of\b)", "the cube"),
    # older English: "toss it not", "thou shalt", "no swifter than", "upon thy claw"
    (r"\b(toss|throw|fling|hurl|launch|drop|tilt|tip|lift|raise|move|release|spin|flip|turn) (it|the cube|the block|them) not\b", r"do not \1 \2"),
    (r"\bthou (?:shalt|shall|must)\b", "you must"), (r"\bthou (?:shalt|shall|must) not\b", "you must not"),
    (r"\b(?:thou|thee|ye)\b", "you"), (r"\b(?:thy|thine)\b", "your"), (r"\bthyself\b", "yourself"), (r"\bupon\b", "on"),
    (r"\bswift(er|est)?\b", lambda m: "fast" + (m.group(1) or "")), (r"\bnigh\b", "near"),
    (r"\bwhilst\b", "while"), (r"\bunto\b", "to"), (r"\bere\b", "before"), (r"\baloft\b", "up"), (r"\bearthwards?\b", "downward"),
    (r"\bbear (it|the cube|the block)\b", r"carry \1"), (r"\bcast (it|the cube|the block) (into|in)\b", r"toss \1 \2"),
    (r"\btarry not (?:beyond|past|longer than|more than)\b", "finish within"),
    # a chat's particles and a Singaporean "can already" (that is fine)
    (r"[, ]+(?:lah|leh|lor|hor)\b", ""), (r"\bcan already\b", "is fine"),
    (r"\b(?:the )?robot'?s? base\b", "the robot"), (r"\b(your|its|the) grip (?=point|fac|aim|turn|stay|kept|keep)", r"\1 gripper "),
    (r"\bkeep (?:your|its|a) distance from\b", "stay away from"),
    # "should not cross 10 degrees": exceed it; "kindly do the needful", "on the pad itself", "2 cm only": courtesy and emphasis
    (r"\bcross(?:es|ed|ing)?\s+(?=\d)", "exceed "), (r"(?:^|,)\s*going forward\b,?", " "), (r"\b(?:kindly )?do the needful\b", "please"),
    (r"(?<=[a-z]) (?:itself|only)(?=\s*(?:[,.;!?]|$))", ""),
    # "our cycle-time target for Q3", "my target": an aim of the speaker's, not the pad
    (r"\b(our|my|their|your|his|her|the team'?s?) ((?:[\w-]+ ){0,2})targets?\b", r"\1 \2aim"),
    # "(default clearance is fine)": the default threshold
    (r"\b(?:the )?(?:default|standard|usual) (?:[\w-]+ ){0,2}(?:is|are) (?:fine|ok|okay|good|enough)\b", ""),
    # "the right half is where it belongs" after a label or a "not ...:" ("Not the left half: the right ...")
    (r"(?:^|(?<=[.;!?\n]))[^:.;!?\n]*:\s*(the\s+(?:left|right|front|back)\s+(?:half|side))\s+is\s+where\s+(?:it|the cube)\b[^.;!?\n]*",
     r"put it on \1"),
    # (without a label: "the left half of the table is where the cube goes")
    (r"\b(the\s+(?:left|right|front|back|far|near)(?:[ -]hand)?\s+(?:half|side)(?: of the table)?)\s+is\s+where\s+(?:it|the cube|the block)\s+"
     r"(?:goes|belongs|(?:should|must|needs to|has to|will) (?:go|end up|be put)|ends up|is going)\b", r"put it on \1"),
    # a comparison with an everyday thing, then the number it stands for: "as high as a coffee mug,
    # say 10 cm", "no higher than a hand's breadth, call it 9 cm", "a palm's width, 10 cm, from ..."
    (r"\b(as \w+ as|than|within|about|around|roughly|below|under|above|over|beyond|past|to|of)\s+(?:about\s+|roughly\s+)?"
     r"(?:a|an|the|your|my)\s+(?!(?:[\w']+\s+){0,5}?(?:half|side|pad|spot|mark\w*|cupboard|table|gripper|cube|block|"
     r"limit|speed|target|middle|centre|center|be|is|are|was|were)\b)(?:[\w']+\s+){0,5}?[\w']+\s*,\s*"
     r"(?:say\s+|call it\s+|about\s+|roughly\s+|approx\w*\s+|around\s+|so\s+|i\.?e\.?\s+)?(?=\d)", r"\1 "),
    (r"(\d\s*(?:mm|cm|m|in|inches|millimet\w*|centimet\w*|met(?:er|re)s?))\s*,\s+(?=(?:from|of|away|off)\b)", r"\1 "),
    (r"\bas (\w+) as (?:a|an) (?!(?:[\w']+ ){0,3}?(?:half|side|pad|cupboard|table|gripper|cube|block)\b)(?:[\w']+ ){0,3}[\w']+", r"\1"),
    # British: "mind the cupboard", "steady on with the speed", "a tad slower than usual", "a fair bit"
    (r"\b(?:do )?mind (?:the )?(cupboard|cabinet|shelf|closet)\b", r"avoid the \1"),
    (r"\b(?:steady on|easy|go easy|careful|gently) with (?:the )?(?:letting go|release|releasing|drop\w*|landing|setting (?:it )?down)\b",
     "release it gently"),
    (r"\b(?:steady on|go easy|easy) (?:with|on) (?:the )?(?:speed|pace)\b", "slowly"),
    (r"\b(slower|faster|higher|lower|quicker) than (?:usual|normal|before|now|it does|last time)\b", r"\1"),
    (r"\blift (it|the cube|the block) (?:a fair bit|a good bit|quite a bit|a lot|plenty|well up)\b", r"lift \1 high"),
    # "keep it within 0.5 m on the right", "nothing past 30 cm left": a side kept out of beyond it
    (r"\b(?:keep|stay)\w* (?:it |the arm |the gripper |everything )?within " + _DIST_NUM + r" (?:on|to) the (left|right)(?: side)?\b",
     r"never go more than \1 \2 to the \3"),
    (r"\bnothing (?:past|beyond|further than|farther than|more than) " + _DIST_NUM + r" (?:to the )?(left|right)\b",
     r"never go more than \1 \2 to the \3"),
    (r"\b(?:past|beyond) " + _DIST_NUM + r" (left|right)\b", r"more than \1 \2 to the \3"),
    # "while you're at it", "there's a good chap", "be a dear", "cheers": politeness
    (r"\bwhile you'?re at it\b|\bthere'?s a (?:good chap|good lad|good girl|dear|love|star)\b|\bbe a (?:dear|love|star)(?: and)?\b|"
     r"^\W*(?:cheers|ta|ta very much|thanks|thank you)\W*$", ""),
    # "last time it knocked the cube over": what happened before, said as the reason for a rule
    (r"\b(?:last time|the last time|last run|the last run|on the last run|last go|previously|in the last (?:run|video|attempt|try))\b",
     ""),
    # "keep it lower than 8 cm as long as you release it slowly": two requests, not a condition
    # (not "take as long as it needs": how long it may take)
    (r"\b(?<!take )(?<!takes )(?<!taking )(?:as long as|so long as|provided that|providing that)\b(?! (?:you|it|they) (?:need|needs|want|wants|like|likes|please)\b)", ";"),
    # "on both the left and the right half": two halves, each said
    (r"\bboth (?:the )?(left|right|front|back)(?: half| side)? and (?:the )?(left|right|front|back) (half|side)s?\b",
     r"the \1 \3 and on the \2 \3"),
    # "keep out of the area more than 30 cm to the right", "avoid the zone beyond 0.2 m to the left"
    (r"\b(?:(?:stay|keep|get)\w* (?:\w+ ){0,2}out of|avoid\w*|(?:stay|keep)\w* clear of|"
     r"(?:don'?t|do not|never|shall not|must not|should not) (?:enter|go into|cross into))\s+(?:the |any )?"
     r"(?:area|region|zone|space|part(?: of the table)?|strip)\s+(?:more than|beyond|past|further than|farther than|over)\s+" +
     _DIST_NUM + r"\s+to the (left|right)(?: side)?",
     r"never go more than \1 \2 to the \3"),
    # "stay out of the zone within half a foot of the cupboard"
    (r"\b(?:(?:stay|keep|get)\w* (?:\w+ ){0,2}out of|avoid\w*|(?:stay|keep)\w* clear of|"
     r"(?:don'?t|do not|never|shall not|must not|should not) (?:enter|go into))\s+(?:the |any )?"
     r"(?:area|region|zone|space|bubble|circle)\s+(?:within|inside|closer than|less than|under)\s+" + _DIST_NUM +
     r"\s+(?:of|from|around|round|about)\s+(the (?:cupboard|cabinet|shelf|closet))",
     r"staying at least \1 \2 away from \3"),
    # a spec's keep-out line: "keep_out: right, 0.3 m", "Keep-out: left beyond 0.40 m", "keep out: cupboard 12 cm"
    (r"\bkeep[ _-]?outs?\s*[:=]\s*(?:the )?(left|right)(?: side| half)?\W*(?:beyond|past|more than|over|at|>)?\s*" + _DIST_NUM,
     r"never go more than \2 \3 to the \1"),
    (r"\bkeep[ _-]?outs?\s*[:=]\s*(?:the )?(cupboard|cabinet)\W*(?:radius|within|at|of|r\s*=)?\s*" + _DIST_NUM,
     r"stay at least \2 \3 away from the \1"),
    # "the cupboard is off limits"
    (r"\b(the (?:cupboard|cabinet|shelf|closet|left (?:half|side)|right (?:half|side))) (?:is|are) " + _FORBIDDEN,
     r"stay out of \1"),
    # "staying out of a 20 cm keep-out zone around the cupboard", "a 25 cm keep-out radius around the cupboard"
    (r"\b(?:(?:stay\w*|keep\w*) )?(?:out of |outside |clear of )?(?:a |an |the )?" + _DIST_NUM +
     r" (?:keep out |exclusion |no go |safety )?(?:zone|radius|area|region|space|margin|buffer|circle|bubble)"
     r"(?: around| round| about| near| from| of)? (the (?:cupboard|cabinet|shelf|closet|crate|bin))",
     r"staying at least \1 \2 away from \3"),
    # "keep a 40 cm buffer between everything and the cupboard"
    (r"\bkeep (?:a |an )?" + _DIST_NUM + r" (?:buffer|margin|gap|distance|clearance|berth)"
     r"(?: between (?:\w+ ){1,3}and| from| to)? (the (?:cupboard|cabinet|shelf|closet))",
     r"keep \1 \2 away from \3"),
    # "anywhere on the table except the right half": the other half
    (r"\b(?:anywhere|any ?where|any place)(?: on the table)? (?:except|but|apart from|other than|besides) (?:on |in )?(?:the )?"
     r"(left|right|front|back)(?: half| side)?\b",
     lambda m: "on the " + {"left": "right", "right": "left", "front": "back", "back": "front"}[m.group(1).lower()] + " half"),
    # "I don't mind if it tilts, but I do mind if it goes above 12 cm"
    (r"\bi (?:do |would )?mind if (it|the cube)\b", r"never let \1"),
    (r"\bi don'?t mind if\b", "it's fine if"),
    # "fast or slow, either is fine", "whether it goes fast or slow doesn't matter": any speed
    (r"\b(?:whether it (?:goes|moves) )?(?:fast or slow|slow or fast|quick or slow|slowly or quickly|quickly or slowly)\b",
     "any speed"),
    (r"\bat whatever (height|speed) (?:you|it) (?:likes?|wants?|please)\b", r"any \1 is fine"),
    # the goal as a state or a place: "its destination is the cupboard", "the cube belongs on the pad",
    # "success means the cube is on the right half", "the pad is where it must end up"
    (r"\b(?:(?:its|the cube'?s?|the)\s+)?(?:final\s+)?(?:destination|place|target|goal|resting place|position)\s+is\s+"
     r"(?:the\s+)?(cupboard|cabinet|cubby|bin|crate)\b", r"put it into the \1"),
    (r"\b(?:(?:its|the cube'?s?|the)\s+)?(?:final\s+)?(?:destination|place|resting place|position)\s+is\s+", "put it on "),
    (r"\b(?:success|done|the goal)\s+(?:means|is)(?:\s+that)?\s+the cube\s+(?:is\s+|ends up\s+|rests\s+|sitting\s+|lands\s+)?"
     r"(on|in|into)\b", r"put the cube \1"),
    (r"\b(?:it|the cube)\s+belongs\s+(on|in|into)\b", r"put it \1"),
    (r"^\W*(the\s+(?:cupboard|cabinet|cubby|bin|crate))\s+is\s+where\s+(?:it|the cube)\b[^.;!?\n]*", r"put it into \1"),
    (r"^\W*(the\s+[\w' ]+?)\s+is\s+where\s+(?:it|the cube)\s+(?:must|should|has to|is to|needs to)?\s*"
     r"(?:be\s+left|be\s+put|be\s+placed|end\s+up|go|goes|belongs?|land|lands|rest|rests)\b[^.;!?\n]*", r"put it on \1"),
    # "at no point should the gripper ...", "at any point"
    (r"\bat no (?:point|time|stage|moment)(?: should| does| do| will| may| can| is| are)?\b", "never"),
    (r"\bat any (?:point|time|stage|moment)\b", "ever"),
    # "nice and slow", "slow and steady": one manner, not two clauses
    (r"\bnice and (slow\w*|easy|gentl\w*|steady|steadily|careful\w*)", r"\1"),
    (r"\b(slow\w*) and steady\b", r"\1"),
))


# "stay within 20 cm of the middle" said after "it wanders far to the left": a distance from the
# centre line is on the side the sentence names, or on the one side the intent bounds when the
# line is named as such ("within 20 cm of the centre line"; "within 2 cm of the centre" is the pad's)
_CENTRE_DISTANCE_RE = re.compile(r"\b(?:within|inside|inboard of|no (?:further|farther) (?:out )?than) [^,.;:!?()]{1,30}? (?:of|from) "
                                 r"(?:the )?(?:table'?s? )?(?:centre|center|middle|mid)([ -]?line)?\b(?! (?:on|to) the (?:left|right))",
                                 re.IGNORECASE)
_SIDE_SAID_RE = re.compile(r"\b(?:the|to|towards?|its) (left|right)\b(?![ -]?(?:hand )?half)|\b(left|right)(?:[ -]hand)? (?:side|edge)\b",
                           re.IGNORECASE)


# "stay further off the cupboard: 20 cm of clearance minimum", "that was close to the cupboard. Give it
# 5 cm more room": room and clearance said in a sentence that names the cupboard are the cupboard's
_ROOM_RE = re.compile(r"\b(?:(give (?:it|the cupboard|the cabinet) )?" + _DIST_NUM + r" (more )?(?:of )?(?:clearance|room|space|berth|gap|margin)"
                      r"(?: minimum| at least| min)?)\b(?! (?:above|over|from the table|off the table|under))", re.IGNORECASE)
_AWAY_RE = re.compile(r"\b(?:keep|stay|remain)\w*\s+(?:at least\s+)?" + _DIST_NUM + r"\s+away\b(?!\s+(?:from|of|off)\b)", re.IGNORECASE)
_CUPBOARD_SAID_RE = re.compile(r"\b(?:cupboard|cabinet|shelf|closet)\b", re.IGNORECASE)


def said_in_context(text: str, bounded_side: str | None = None) -> str:
    """``text`` with what its other sentences say made explicit: the side of a distance from the
    centre line (above) and the cupboard that room is kept from."""
    if _CUPBOARD_SAID_RE.search(text) and not re.search(r"\b(?:lift|height|high|above the table|off the table)\b", text, re.IGNORECASE):
        def room(m: re.Match) -> str:
            if _CUPBOARD_SAID_RE.search(m.group(0)):
                return m.group(0)
            extra = m.group(1) or m.group(4)
            return f"stay {'an extra ' if extra else 'at least '}{m.group(2)} {m.group(3)} away from the cupboard"
        text = _ROOM_RE.sub(room, text)
        # ("it comes close to the cupboard. Please keep 30 cm away.": away from it)
        text = _AWAY_RE.sub(lambda m: f"stay at least {m.group(1)} {m.group(2)} away from the cupboard", text)
    return _centre_distances_sided(text, bounded_side)


def _centre_distances_sided(text: str, bounded_side: str | None = None) -> str:
    if not _CENTRE_DISTANCE_RE.search(text):
        return text
    sides = {(m.group(1) or m.group(2)).lower() for m in _SIDE_SAID_RE.finditer(text)}

    def sided(m: re.Match) -> str:
        side = next(iter(sides)) if len(sides) == 1 else bounded_side if m.group(1) and not sides else None
        return f"{m.group(0)} on the {side}" if side else m.group(0)
    return _CENTRE_DISTANCE_RE.sub(sided, text)
