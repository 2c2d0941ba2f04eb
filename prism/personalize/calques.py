"""Non-native English said as the plain words the vocabulary reads: the calques of a French, Spanish or
Portuguese, Dutch, Russian, Italian, German, Chinese and Indian English speaker (*must not pass 10 cm*, *in less of 1 minute 30*,
*must not surpass*, *slower as 0.2*, *one meter in second*, *too much high*, *maximally 10 degrees*, *speed not can exceed 0.2 metre each second*).

One table of (pattern, replacement) per voice, applied as slices of
:data:`prism.personalize.rewrites.PHRASE_REWRITES`, each in the place it has there (a calque's rule
reads what rules before it left, and rules after it read what it leaves); ``CALQUES`` is all of them.
"""
from __future__ import annotations

import re

from prism.personalize.lexicon import DIST_UNITS, NUM

_DIST_NUM = NUM + r"\s*(" + DIST_UNITS + ")"
# a number with no unit after it: a speed said beside its noun alone ("speed can be 0.4")
NO_UNIT_AFTER = (r"(?![\d.a-z]|\s*(?:m\b|met|cm|centimet|mm|millimet|km|kilomet|mph|mile|ft|feet|foot|yard|in\b|inch|%|/|x\b|times|"
                 r"seconds?|s\b))")

FRENCH = (
    # French calques: "must not pass 10 cm", "centimetres by second", "the pince", "the liberation", "elevated of minimum"
    # ("the rule of height" before "of height" is read as "high")
    (r"\bthe (limit|rule|constraint|restriction|cap) of (?:the )?(height|speed|time|tilt|inclination|lift|distance)\b", r"the \2 \1"),
    (r"\bpass(?:es|ed|ing)?\s+(?=\d)", "exceed "), (r"(?<=[a-z]) by second\b", " per second"),
    (r"\buprightness\b", "upright"), (r"\bpince\b", "gripper"), (r"\bliberation\b", "release"), (r"\belevated of (?:minimum|at least)\b", "lifted at least"),
    (r"\brealise the placement of (the cube|it)\b", r"place \1"), (r"\bof height\b", "high"),
    # ("the half of left of the table", "the part of behind", "the side of the front": that side's half)
    (r"\bthe (?:half|part|side|zone|portion) (?:of |at |on )?(?:the )?(left|right|front|back|behind|before|forward|rear|in front)(?: (?:side|half|part))?\b(?! of (?!the table))(?!\s+(?:the|a|an|it|its|you|we)\b)",
     lambda m: "the " + {"behind": "back", "rear": "back", "before": "front", "forward": "front", "in front": "front"}.get(m.group(1).lower(), m.group(1).lower()) + " half"),
    (r"\bthe side of the (?:robot|arm|base)\b", "the side nearest the robot"), (r"\bthe side (?:opposite|opposed) (?:to|of|from) the robot\b", "the side far from the robot"),
    # "30 cm at left of the centre", "at right": to that side
    (r"\bat (?:the )?(left|right) of\b", r"to the \1 of"), (r"(?<=[a-z]) at (left|right)\b(?! half| side| part| angle)", r" to the \1"),
    # "in less of 1 minute 30": ninety seconds
    (r"(?<![\d.])\b(\d+) ?(?:minutes?|mins?|min) (?:and )?([0-5]?\d)(?![\d.])(?:\s*(?:seconds?|secs?|s)\b)?"
     r"(?!\s*(?:,\d|cm|mm|m\b|met|centimet|millimet|inch|in\b|ft\b|feet|foot|degrees?|°|%|/|times|steps?|tries|attempts|x\b))",
     lambda m: f"{int(m.group(1)) * 60 + int(m.group(2))} seconds"),
    # the reflexive verb: "it must not incline itself", "do not approach yourself of the cupboard"
    (r"\b(incline|tilt|lean|approach|move|displace|rise|lower|turn|rotate|tip|stay|hold|hurry|dépêche)(s|es|ed|ing)? (?:itself|yourself|oneself|themselves)\b", r"\1\2"),
    (r"\b(?:do not|don'?t|never|must not|mustn'?t|should not|shall not)\s+(?:\w+\s+)?approach(?:es|ing)?(?:\s+(?:of|to|from))?\s+(the (?:cupboard|cabinet|shelf|closet))"
     r"\s+(?:at |to |by |of )?(?:less|under|nearer|closer) (?:of |than )" + _DIST_NUM, r"stay at least \2 \3 away from \1"),
    (r"\b(?:stay|remain|keep)(?: it)? at (?:more|plus) (?:of|than) " + _DIST_NUM + r" (?:of|from) (the (?:cupboard|cabinet|shelf|closet))", r"stay at least \1 \2 away from \3"),
    # "pointed towards the bottom, at the maximum 15 degrees of gap": pointing down, within 15 degrees
    (r"\b(?:pointed|pointing|points?|turned|oriented|orientated|directed|facing) (?:towards?|to|at|in (?:the )?direction of) the (?:bottom|low|ground)\b(?! of)", "pointing down"),
    (r"\b(\d+(?:\.\d+)?\s*(?:°|degrees?|degs?))\s+of (?:gap|deviation|difference|ecart|écart|offset|divergence|discrepancy)\b", r"\1 off"),
    (r"\bwith (?:a lot of |much |great |some |all the )?(?:softness|gentleness|sweetness|douceur|tenderness|finesse|smoothness)\b", "gently"),
    # "make a photo of it", "make a sound of bip": take one, beep; "and after make": and then
    (r"\bmake (a|an|one|some) (photo|picture|photograph|video|film|snapshot|selfie)", r"take \1 \2"),
    (r"\bmake (?:a |an |one )?(?:(?:sound|noise|signal) of )?(?:bip|beep)\b|\bbip\b", "beep"),
    (r"\b(and|,) after (?=(?:make|take|beep|send|say|tell|show|ring|play|give|do)\b)", r"\1 then "),
    # "it goes too much fast, put it at 0.2": the speed it names, set
    (r"\b(too (?:much )?(?:fast|quick|rapid|slow)|(?:more )?(?:faster|quicker|slower|more fast|more slow))\b([^.;!?]{0,40}?)\b(?:put|set|bring|fix|adjust|pass|lower|reduce|raise|"
     r"increase|descend) (?:it|that|this|her|him) (?:at|to|on|down to|up to) (?=(?:\d*\.\d+|[1-4](?:\.\d+)?)(?:\s*m/s)?" + NO_UNIT_AFTER + ")", r"\1\2 put the speed at "),
    # "give it 5 seconds of more", "2 cm of less": that much more, less
    (r"\b(\d+(?:\.\d+)?\s*(?:seconds?|secs?|s|minutes?|mins?|cm|centimet\w*|mm|millimet\w*|degrees?|°)) of (more|less|plus|extra|supplement\w*)\b",
     lambda m: f"{m.group(1)} {'less' if m.group(2).lower() == 'less' else 'more'}"),
    # "the limit of time serves to nothing, you can suppress it": not needed, remove it
    (r"\b(?:serves?|served|is useful|is good) (?:to|for) nothing\b|\bdoes(?: not|n'?t) serve (?:to |for )?(?:anything|nothing)\b|"
     r"(?<=rule |imit |ined |line |heck |ment | cap )(?:is|are) (?:useless|of no use)\b", "is not needed"),
    (r"\bsuppress(?:es|ed|ing)?\b", "remove"), (r"\bpos(e|es|ed|ing)\b(?= (?:it|the cube|the block|them)\b)", lambda m: {"ing": "putting", "es": "puts"}.get(m.group(1).lower(), "put")),
    # "it suffices to lift it of 3 cm, 5 cm it is too much": just 3 cm; the 5 cm it replaces asks nothing
    (r"\b(?:it )?suffices? (?:to|of|that (?:you|it))\b|\bit is sufficient to\b", "just"),
    (r"\b(lift|rais|elevat|rise)(\w*) (it|the cube|the block) of (?=\d|at least|minimum|a minimum)", r"\1\2 \3 "),
    (r"(\b\d+(?:\.\d+)?\s*(?:cm|mm|m|centimet\w*|millimet\w*|seconds?|s|degrees?|°)[^.;!?\d]{0,40}?)\s*,\s*(?:but |and )?\d+(?:\.\d+)?\s*(?:cm|mm|m|centimet\w*|"
     r"millimet\w*|seconds?|s|degrees?|°)\s+(?:it |that |this )?(?:is|was|'s) (?:too much|too many|excessive|exaggerated|overkill|too strict)\b", r"\1"),
    # "it can go more far to the left, until 50 cm": that far to that side
    (r"\b(?:more far|further|farther|more) (?:to|toward|towards|on|at) (?:the )?(left|right),?\s*(?:until|up to|as far as|till)\s+" + _DIST_NUM, r"up to \2 \3 to the \1"),
    (r"(?:^|(?<=[.;!?] ))finally,?\s+(?=[a-z])", "in the end, "),     # "finally pose it on ...": a change of mind, no last step
    # "I wanted to say to let it go more high, but finally no, leave it like that": the request taken back
    (r"(?:^|(?<=[.;!?] ))[^.;!?]*?\b(?:finally|actually|in fact|in the end|after reflection|on reflection),? no\s*[,.;:!]+\s*"
     r"(?=(?:leave|keep|don'?t change|do not change|change nothing|(?:it|that)'?s? (?:is )?(?:fine|good|ok)|forget it)\b)", ""),
)

SPANISH_PORTUGUESE = (
    # Spanish and Portuguese calques: "must not surpass 10 degrees of inclination", "realize the movement of
    # putting it", "put attention", "is important that", "in the moment of liberate it", "at the final"
    (r"\bsurpass(?:es|ed|ing)?\s+(?:the\s+)?(?=\d)", "exceed "), (r"\bsurpass(?:es|ed|ing)?\b", "exceed"),
    (r"\breali[sz]e the placement\b", "place it"),
    (r"\breali[sz]e (?:the|a) (?:movement|task|action|operation|motion|manoeuvre|maneuver) of (?=\w+ing\b)", ""),
    (r"\bput (?:the |much |special )?attention(?: (?:that|to|on|in))?\b\s*:?\s*", "make sure "),
    (r"\b(?:it )?is (?:very )?important that\b", "make sure"), (r"\bincline(?:s|d)?\b", "tilt"),
    (r"\b(?:in|at) the (?:moment|instant|time|point) (?:of|when|that) (?:(?:liberat|releas)(?:e|ing) (?:it|the cube)|(?:the )?(?:release|liberation))\b",
     "at release"), (r"\b(?:in|at) the (?:moment|instant|time|point) of\b", "at"),
    (r"\bliberat(?:e|es|ing) (it|the cube|the block)\b", r"release \1"), (r"\bat the final\b", "at the end"),
    (r"\b(?:keep|keeping|maintain|maintaining|conserv(?:e|ing)) a distance of (?:minimum |a minimum of |at least |min\.? )?(?=\d)",
     "staying at least "),
)

DUTCH = (
    # Dutch English: "slower as 0.2" (than), "it goes too hard" ("te hard": too fast)
    (r"\b(slower|faster|higher|lower|more|less) as (?=\d|\.\d)", r"\1 than "),
    (r"\b(?:goes|go|going|moves?|moving|drives?|driving) (?:much |way )?too hard\b", "moves too fast"),
)

RUSSIAN = (
    # literal Russian: "one meter in second", "distance to cupboard minimum 20 cm", "from down direction", "when robot release cube"
    (r"(?<=[a-z]) in second\b", " per second"), (r"\bfrom (?:the )?down direction\b", "from straight down"),
    (r"\bdistance to (?:the )?cupboard (?:minimum|at least|min\.?|not less than) (" + _DIST_NUM + r")", r"stay at least \1 away from the cupboard"),
    (r"\bwhen (?:the )?(?:robot|arm|gripper|you) (?:release|releases|let go|lets go)(?: of)?(?: (?:the )?cube| it)?\b,?", "at release"),
)

ITALIAN = (
    # literal Italian: "too much high", "more fast", "until 30 cm", "the half in front", "not more of", "dritto", "piano piano"
    (r"\btoo much (high|low|fast|slow|quick|close|far)\b", r"too \1"),
    (r"\bmore (fast|slow|high|low|quick)\b", lambda m: {"fast": "faster", "slow": "slower", "high": "higher", "low": "lower", "quick": "quicker"}[m.group(1).lower()]),
    (r"\buntil (?=\d+(?:\.\d+)?\s*(?:cm|mm|m\b|centimet|millimet|met|inch|feet|foot|m/s|cm/s|degrees?)\b)", "up to "),
    (r"(?<=[a-z]) for second\b", " per second"), (r"\bnot any ?more (?=the )", "no longer need "),
    (r"\bthe half (?:in )?(front|behind)\b", lambda m: "the front half" if m.group(1).lower() == "front" else "the back half"),
    (r"\bstay (?:at )?(?:maximum|most|max|maximally) " + _DIST_NUM + r" from the (centre|center|middle)\b", r"stay within \1 \2 of the \3"),
    (r"\b(?:the )?part (left|right) of the table\b|\b(?:the )?(left|right) part of the table\b", lambda m: f"the {m.group(1) or m.group(2)} half of the table"),
    (r"\b(?:the )?part (?:in )?(behind|in front|front)(?: of the table)?\b", lambda m: "the back half" if m.group(1).lower() == "behind" else "the front half"),
    # ("the cube lands right on the pad" is no side; "the cube goes in the front half, not the back" already names it)
    (r"\b(?:the )?(?:cube|block) (?:goes|lands|ends up|lives|sits|arrives) (?:(?:on |in |at |to )?the (left|right|front|back)|"
     r"(?:on |in |at |to )?(left|right|front|back) (?:half|side)|(left|right|front|back)(?=\s*(?:[.,;!]|$)))(?: half| side)?(?: of the table)?\b"
     r"(?![^.;!?]*\bnot\b)", lambda m: f"put the cube on the {m.group(1) or m.group(2) or m.group(3)} half"),
    (r"\bthe (limit|rule|restriction|cap|bound|constraint) (?:of|on|for) the (tilt|speed|height|time|lift|release|deadline)\b", r"the \2 \1"),
    (r"\bnot more of\b", "no more than"), (r"\b(faster|higher|slower|lower|more|less|further|closer) of (?=\d|\.\d|one\b|two\b|three\b|five\b|ten\b|half\b)", r"\1 than "),
    (r"\bat least of\b", "at least"), (r"\bmaximum of (?=\d)", "at most "), (r"\bdritto\b", "upright"), (r"\bpiano,? piano\b", "slowly"),
    (r"\bpincers?\b", "gripper"), (r"\b(?:towards|to|toward) the floor\b", "pointing down"), (r"\bwith delicacy\b", "gently"),
    (r"\bwhen you leave it\b", "when you release it"), (r"\bstay (at least " + _DIST_NUM + r") far\b", r"stay \1 away"),
    (r"\b(one|two|three|four|five|\d+) (centimet\w+|millimet\w+|met(?:er|re)s?|seconds?|degrees?|inch\w*) and (?:a )?half\b",
     lambda m: f"{({'one': 1, 'two': 2, 'three': 3, 'four': 4, 'five': 5}.get(m.group(1).lower()) or float(m.group(1))) + 0.5:g} {m.group(2)}"),
    (r"\battention to (the (?:cupboard|cabinet|shelf|table|pad))\b", r"be careful around \1"), (r"\bslow cross\b", "move slowly"),
    (r"\bstay (?:at most|within|no more than|less than|under) " + _DIST_NUM + r" to the (left|right)\b", r"never go more than \1 \2 to the \3"),
    (r"^\W*(?:the )?(?:cube|block) (?:to |on |onto |in )?(?:the )?(left|right|front|back) half\b", r"put the cube on the \1 half"),
    (r"\b(?:everything|all of it|the whole thing)(?= within| in under| in \d)", "finish"),
    (r"\b(?:shall |should |must |will )?(?:become|be|get) (?:ready|done|finished)\b", "finish"),
)

GERMAN = (
    # literal German: "maximally 10 degrees", "becomes placed", "until 1 minute", "shall show downwards"
    (r"\bmaximally\b", "at most"), (r"\bminimally\b", "at least"), (r"\bbecomes? (?=\w+ed\b|laid\b|put\b|set\b|let\b)", "be "),
    (r"\buntil (?=\d+(?:\.\d+)?\s*(?:seconds?|secs?|s|minutes?|mins?)\b)", "within "),
    (r"\b(?:show|shows|showing) (?:also )?(?:downwards?|down)\b", "point down"),
    # the verb last: "on the front half you put it", "higher than 15 cm never you lift it"
    (r"\b((?:on|onto|in|into|to) (?:the )?[\w ]{1,30}?) you (put|place|set|toss|throw|move|carry|bring)(?: it| the cube)?( down)?\b",
     r"\2 it\3 \1"),
    (r"\b((?:higher|lower|faster|slower|further|farther|closer|more|less) than \d+(?:\.\d+)?\s*[a-z/]+) (?:(never|always|not) )?you "
     r"(lift|carry|move|raise|take|bring|put) it\b", lambda m: f"{m.group(2) or ''} {m.group(3)} it {m.group(1)}".strip()),
    # the bound first, the verb and its negation last: "faster than 0.2 never you move", "higher than 10 cm the
    # cube never goes", "to the left more than 20 cm the arm not goes", "to the right past 35 cm you go not"
    (r"^\W*((?:(?:to the (?:left|right)(?: side)?|near the cupboard) )?(?:faster|slower|higher|lower|closer|further|farther|more|less|past)"
     r"(?: than)? \d+(?:\.\d+)?\s*[a-z/ ]*?)\s+(?:the cube |the arm |you |it )?(?:never|not|do not|don'?t) (?:you )?"
     r"(move|go|goes|come|comes|lift|lifts|carry|reach|reaches)(?: not)?\b|"
     r"^\W*((?:to the (?:left|right)(?: side)?) past \d+(?:\.\d+)?\s*[a-z]+) you (go|move) not\b",
     lambda m: f"never {re.sub(r'(?:es|s)$', '', m.group(2) or m.group(4)) if (m.group(2) or m.group(4)) not in ('goes',) else 'go'} "
               f"{m.group(1) or m.group(3)}"),
    # "the cube on the left side you put": the verb first
    (r"^\W*the cube ((?:on|onto|in|into|to) (?:the )?[\w ]{1,30}?) you (put|place|set|toss|bring|move)\b", r"\2 the cube \1"),
)

# a bound's words in the order a literal Chinese-English speaker says them ("not more than", "not over")
_ZH_AT_MOST = (r"(?:must |can |should |need |can't |cannot )?(?:not (?:more than|over|exceed|above|beyond|past|surpass)|no more than|not than|"
               r"less than|under|below|within|at most|max(?:imum)?|only)")
_ZH_NOT = r"(?:not can|cannot|can ?not|can'?t|must not|mustn'?t|don'?t|do not|never|not allow(?:ed)? to|no)"
# (said after its topic, a plain "no" or "never" is English's own: "clear of the left side, no further than 10 in")
_ZH_NOT_CAN = r"(?:not can|cannot|can ?not|can'?t|must not|mustn'?t|not allow(?:ed)? to)"

CHINESE_ENGLISH = (
    # literal Chinese-English: "speed not can exceed 0.2 metre each second", "30 seconds inside finish",
    # "cube must keep straight", "cannot throw", "left side half table put", "the incline rule not need"
    # ("不能": not can is must not; "不能高于": not can higher is never going higher)
    (r"\bnot can (?:be )?(?=(?:higher|lower|faster|slower|further|farther|closer|nearer|more|above|over|beyond|past)\b)", "must not go "),
    (r"\bnot can\b", "must not"),
    # a topic said first, then its verb: "cube put front side half", "cube put to pad on top", "left side half table put"
    (r"\b(?:please )?help (?:me|us) (?=(?:put|place|toss|throw|move|lift|carry|take|bring)\b)", ""),      # "请帮我": please
    (r"(?:^|(?<=[,;.!?] ))\W*(?:the )?(?:cube|block) (?:must |should |please |you |need (?:to )?|needs to |will |to be |is to )?(?:put|place|set|move)(?: (?:down|it))?"
     r"(?: (?:to|on|onto|at|in|into))? (?:the )?(?=(?:(?:left|right|front|back|far|near)(?: side)?(?: half)?\b|pad\b|target\b))", "put the cube on the "),
    (r"(?:^|(?<=[,;.!?] ))\W*(?:to |on |at )?(?:the )?((?:left|right|front|back|far|near)(?: side)? half)(?: (?:of )?(?:the )?table)? "
     r"(?:put|place|set)(?: (?:it|the cube|cube|down))?(?=\s*(?:[,;.!?]|$))", r"put the cube on the \1 of the table"),
    # a place's postposition ("垫子上面", "柜子里面"): "to pad on top", "into cupboard inside", "to cupboard near"
    (r"\b(to|on|onto|at) (?:the )?(pad|target|mark\w*)( (?:center|centre|middle))?(?: (?:on top|top|above|upper side|up side|surface|on it))\b", r"\1 the \2\3"),
    (r"\b(half|table|pad)(?: (?:on top|on|top|above|upper side|surface))(?=\s*(?:[,;.!?]|$))", r"\1"),
    (r"\b(go|come|get|move|reach|approach)(es|ing)? (?:to )?(?:the )?(cupboard|cabinet) (?:near|nearby|beside|side|around|near side)\b", r"\1\2 near the \3"),
    # "keep straight" (保持直立) is the cube kept upright; "keep toward down" is the gripper's
    (r"(?<!gripper )(?<!claw )(?<!hand )(?<!tool )\b(?:keep|keeps|stay|stays|remain|remains|maintain|maintains)(?: (?:it|the cube|cube|the block))? "
     r"(?:straight|vertical|standing|stand up|erect)\b(?!\s*(?:down|toward|to\b|up\b|line|path|forward|ahead))", "keep the cube upright"),
    (r"\bhand ?claws?\b|\bclaw hand\b", "gripper"),
    # "hand claw must face down, angle not more than 15 degree": the gripper's allowance, said after it
    (r"\b(down(?:ward)?s?)(?: direction)?\s*,\s*(?:the )?(?:angle|deviation|offset|error|tilt|incline|slant)(?: (?:error|deviation|difference))? " + _ZH_AT_MOST + r"\s+(?=\d)",
     r"\1 within "),
    # "hand speed every second not over 30 centimetre": a speed said per second before its number
    (r"\b(?:(speed|velocity) (?:each|every|per|one|a) second|(?:each|every|per|one|a) second(?: (?:the )?(?:move |moving |hand |gripper )?(speed|velocity))?) "
     r"(" + _ZH_AT_MOST + r"\s+)(" + _DIST_NUM + r")(?!\s*(?:/|per|each|every|a second))", lambda m: f"{m.group(1) or m.group(2) or 'speed'} {m.group(3)}{m.group(4)} per second"),
    # "distance to pad center not more than 1 centimetre": within that of the pad's centre
    (r"\b(?:the )?(?:distance|error|offset|deviation|gap) (?:to|from|with|and|of|off) (?:the )?(pad|target|mark)(?: (?:center|centre|middle))? "
     + _ZH_AT_MOST + r"\s+(" + _DIST_NUM + r")", r"within \2 of the \1 centre"),
    (r"\b(?:from|to|off|with) (?:the )?(pad|target|mark)(?: (?:center|centre|middle))? (?:the )?(?:distance|error|offset|deviation) " + _ZH_AT_MOST
     + r"\s+(" + _DIST_NUM + r")", r"within \2 of the \1 centre"),
    # "35 degree also ok" (也可以): that value allowed (the "also" would split it from its number)
    (r"(\b\d+(?:\.\d+)?\s*[a-z°/]+(?: per second)?)\s+(?:is\s+)?also\s+(?:is\s+)?(ok|okay|fine|good|acceptable|allowed|can|no problem)\b",
     lambda m: f"{m.group(1)} is {'ok' if m.group(2).lower() == 'can' else m.group(2)}"),
    # "light light put" (轻轻放): a word said twice is that manner; "put down must gently put" is the release
    (r"\b(light|soft|gentle|slow|careful)(?:ly)?[ ,-]+(?:light|soft|gentle|slow|careful)(?:ly)?\b",
     lambda m: {"slow": "slowly", "careful": "carefully"}.get(m.group(1).lower(), "gently")),
    (r"\bput (?:it |the cube )?down(?: (?:time|moment|when))? (?:must |should |need to |please |can )?(gently|slowly|softly|carefully)(?: (?:put|place|release)(?: it)?)?(?:\s*\(\s*\1\s*\)?)?",
     r"release it \1"),
    # "near cupboard 15 cm is forbidden area" (柜子附近15厘米是禁区), "right side more than 30 cm from center line, gripper
    # and cube do not enter": a keep-out said as the place, then that it is not entered
    (r"\b(?:near |around |within )?(?:the )?(cupboard|cabinet)(?: near| around| nearby)? (" + _DIST_NUM + r")(?: inside| within| around| range)?,? (?:is |are )?"
     r"(?:(?:a |the )?(?:forbidden|no[ -]go|restricted|prohibited)(?: area| zone| region)?|" + _ZH_NOT + r" (?:go|enter|come|approach)\w*)\b",
     r"stay at least \2 away from the \1"),
    (r"(?:^|(?<=[,;.!?] ))\W*(?:the )?(left|right) side(?: of (?:the )?table)? (?:more than|beyond|over|past|further than) " + _DIST_NUM +
     r" (?:from|of) (?:the )?(?:center|centre|middle)(?:[ -]?line)?,?\s*(?:(?:the )?(?:gripper|hand|arm|cube|robot)(?: (?:and|&) (?:the )?(?:gripper|hand|arm|cube))?\s+)?"
     + _ZH_NOT + r" (?:enter|go(?: in| there| into it)?|come in)\b", r"never go more than \2 \3 to the \1"),
    (r"(?:^|(?<=[,;.!?] ))\W*(?:do )?(?:the )?(?:cube|block) (?:placing|placement)(?=\s*(?:[,.;!?]|$))", "place the cube"),
    # "whole process" (整个过程): the whole time
    (r"\b(?:the )?whole (?:process|course|journey|moving|procedure)\b", "the whole time"),
    # "keep 25 centimetre distance", "with cupboard keep 20 centimetre distance": that far away
    (r"\b(?:with|and|from|to) (?:the )?(cupboard|cabinet) (?:keep|maintain|hold|stay)s? (?:at least )?(" + _DIST_NUM + r") (?:distance|far|away|gap)\b",
     r"stay at least \2 away from the \1"),
    (r"\b(keep|maintain|hold|stay)s? (?:a )?(" + _DIST_NUM + r") (?:of )?(?:distance|far)\b(?! (?:from|to|with|of)\b)", r"\1 \2 away"),
    # "not can go left side more than 20 centimetre", "left side not can go over 30 centimetre": how far to that side
    (r"\b" + _ZH_NOT + r"\s+(?:go|move|reach|walk|run|pass)\s+(?:to\s+)?(?:the\s+)?(left|right)(?: side| half| direction| edge)?\s+"
     r"(?:more than|over|exceed\w*|beyond|past|further than|farther than)\s+" + _DIST_NUM, r"never go more than \2 \3 to the \1"),
    (r"(?:^|(?<=[,;.!?] ))\W*(?:the )?(left|right)(?: side| direction)?,?(?: also| too| still)? " + _ZH_NOT_CAN + r"\s+(?:go |move |reach )?(?:more than|over|exceed\w*|beyond|past|further than)\s+"
     + _DIST_NUM, r"never go more than \2 \3 to the \1"),
    # "left side can go more far, 50 centimetre also ok": that side allowed out to it
    (r"\b(?:the )?(left|right)(?: side| direction)? (?:can|may|could) (?:go |move |reach )?(?:more far|further|farther|more|wider|more out)\b,?\s*"
     r"(?:to |until |up to )?" + _DIST_NUM + r"(?: (?:also|is|then|too))?(?: (?:ok|okay|fine|can|no problem|good|allowed))?", r"it can go up to \2 \3 to the \1"),
    # "too fast, slow a little, 0.2 is ok": the speed named, with no unit, after a complaint about it
    (r"\b((?:too (?:fast|quick|slow)|slow(?:er)?|fast(?:er)?|quick(?:er)?|speed)\b[^.;!?]{0,40}?[ ,])(\d*\.\d+|[1-4](?:\.\d+)?)" + NO_UNIT_AFTER +
     r" (?:is |also |then |be )?(?:ok|okay|fine|good|enough|can|no problem)\b", r"\1speed at most \2 m/s"),
    # "time give more 5 second" (时间再给5秒), "time reduce 3 second": that much more, less
    (r"\b(?:the )?(?:time|deadline)(?: limit)?,? (?:(?:can )?(?:give|add)s?(?: it)? )?(?:more|again|another|extra|plus)(?: give| add)? (\d+(?:\.\d+)?)\s*"
     r"(seconds?|secs?|s|minutes?|mins?)\b(?: more)?", r"give it \1 more \2"),
    (r"\bgive (?:it |me )?more (\d+(?:\.\d+)?)\s*(seconds?|secs?|s|minutes?|mins?)\b", r"give it \1 more \2"),
    (r"\b(?:the )?(?:time|deadline)(?: limit)?,? (?:reduce|cut|less|minus|decrease|shorten|fewer)(?: give)? (\d+(?:\.\d+)?)\s*(seconds?|secs?|s|minutes?|mins?)\b",
     r"make the deadline \1 \2 shorter"),
    # "the incline rule not need" (不需要): not needed
    (r"\b(rule|limit|restriction|constraint|requirement|check|cap)s? (?:also |now |already |then )?(?:not need(?:ed)?|no need|not necessary|not required|"
     r"not want(?:ed)?)(?: (?:anymore|any more|again|already))?\b(?! (?:to )?change)", r"\1 is not needed"),
)

_IN_QUANTITY = r"(?:tilt|tilting|upright\w*|speed|velocity|height|lift|lifting|time|deadline|gripper(?: angle)?|angle|cupboard|left(?: side)?|right(?: side)?|toss\w*|throw\w*|release|distance)"

INDIAN_ENGLISH = (
    # Indian English office idiom: "kindly do the needful", "prepone the deadline", "kept in the left side half itself",
    # "reduce the speed to 0.2 only", "please revert if any issues", "remove the same", "too less"
    (r"\b(?:please |kindly )*do the needful\b\s*(?:and |:|,|-|\u2014)?\s*", ""), (r"\btoo less\b", "too little"),
    # a reason given for a rule ("it may get damaged only"), a courtesy ("please revert if any issues", "no issues"): no request
    (r",?\s*\b(?:as |because |since |else |otherwise )?(?:it|the cube|cube) (?:may|might|can|could|will) (?:get |be )?(?:damaged|broken|break|spoil(?:ed)?|scratched|dented)(?: only)?\b", ""),
    (r",?\s*\b(?:please |kindly )*revert(?: back)?(?: to me)?(?: (?:if|in case of|for) any (?:issues?|quer(?:y|ies)|doubts?|problems?|concerns?|clarifications?))?\b", ""),
    (r",?\s*\bno issues?\b(?=\s*(?:[,.;!?]|$))", ""),
    # "only", "itself" at a clause's end are emphasis, not a limit ("0.2 only", "in the left side half itself")
    (r"(?<=[\w%/°]) +(?:only|itself)(?= *(?:[,.;:!?)]|$| is\b| also\b| and\b| please\b))", ""),
    # "prepone" is to move earlier: a deadline made shorter, by or to a number
    (r"\bprepone (?:the |my |our )?(deadline|time(?: limit)?|timing|task|work) by (\d+(?:\.\d+)?)\s*(seconds?|secs?|s|minutes?|mins?)\b", r"make the deadline \2 \3 shorter"),
    (r"\bprepone (?:it|the deadline|the time(?: limit)?|the timing|the task) to\b", "make the deadline"), (r"\bprepone (?:the |this )?(?:task|work|job)\b\s*:?\s*", ""),
    # "the tilt condition is not required, please remove the same": that rule removed; "remove the same": remove it
    (r"\b(" + _IN_QUANTITY + r") condition\b", r"\1 limit"),
    (r"\bnot (?:required|needed|necessary|wanted)(?! to\b)(?: now| anymore)?(?:,?\s*(?:so )?(?:please |kindly )*(?:remove|delete|drop|cancel) (?:the same|it|that)\b)?", "not needed"),
    (r"\b(remove|delete|drop|cancel|do) the same\b", r"\1 it"),
    # "the left side restriction you may kindly remove": the rule named first, then what is done to it
    (r"\bthe ((?:[\w-]+ ){0,2}?" + _IN_QUANTITY + r" (?:limit|rule|constraint|cap|restriction|condition))(?: also)? (?:you |we )?(?:may |can |could |please |kindly |should |pl(?:s|z) )*(remove|delete|drop|relax|cancel|increase|reduce|tighten)\b",
     r"\2 the \1"),
    # "shift the placing to the left side": the goal moved there
    (r"\bshift (?:the )?(?:placing|placement|position|location|place|cube|block|it)(?: of (?:the )?(?:cube|block))? (?:to|into|in) (?:the )?", "put it on the "),
    # "5 cm is too less" after the number asked for: the reason for it, no request of its own
    (r"(\d[^,.;!?]*?),\s*\d+(?:\.\d+)?\s*[a-z/°]+ (?:is|was) (?:too|very|much too) (?:little|less|low|small|short|much|high|fast|slow|long)\b", r"\1"),
    # "maintain 25 cm distance from it": that far away; "near to robot": near it
    (r"\b(?:maintain|keep|give)s? (?:a )?(?:minimum |min |at least )?(" + _DIST_NUM + r") (?:of )?(?:distance|gap|clearance) (?:from|to|with)\b", r"stay at least \1 away from"),
    (r"\bnear to (?=(?:the )?(?:robot|cupboard|cabinet|arm|base|pad)\b)", "near "),
    # "tilt should not be more than 10 degrees", "tilt also should be within 20 degrees": the article left out, "also" said early
    (r"(?:^|(?<=[,;.!?] ))\s*(?:and )?(tilt|speed|height|gripper angle)( also)? (should|must|can|shall)\b", r" the \1 \3"),
)

CALQUES = FRENCH + SPANISH_PORTUGUESE + DUTCH + RUSSIAN + ITALIAN + GERMAN + CHINESE_ENGLISH + INDIAN_ENGLISH
