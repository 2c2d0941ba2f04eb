"""The words the instruction reader knows: numbers with units, negation, filler, the vocabulary's
patterns, and what each pattern can mean.

:mod:`prism.personalize.language` reads a clause with these; keeping them apart keeps the reading
logic short and the vocabulary in one place. A pattern's entry in :data:`RX_MEANS` names the terms
it can stand for, so a word whose pattern led to none of them is reported instead of dropped.
"""
from __future__ import annotations

import re

from prism.tasks.state_api import CUBE_HALF

NUMBER_WORDS = {
    "zero": 0, "one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "seven": 7, "eight": 8,
    "nine": 9, "ten": 10, "eleven": 11, "twelve": 12, "fifteen": 15, "twenty": 20, "thirty": 30,
    "forty": 40, "forty five": 45, "fifty": 50, "sixty": 60, "ninety": 90, "half a": 0.5, "half an": 0.5, "half": 0.5,
    "a couple of": 2, "a couple": 2, "couple of": 2, "a few": 3,
    "a quarter of a": 0.25, "quarter of a": 0.25, "a quarter": 0.25, "quarter": 0.25,
    "three quarters of a": 0.75, "three quarters": 0.75, "a tenth of a": 0.1, "tenth of a": 0.1,
    "a tenth": 0.1, "a fifth of a": 0.2, "a fifth": 0.2, "a third of a": 0.333, "a third": 0.333,
    "thirteen": 13, "fourteen": 14, "sixteen": 16, "seventeen": 17, "eighteen": 18, "nineteen": 19,
    "seventy": 70, "eighty": 80, "a hundred": 100, "one hundred": 100, "a dozen": 12, "dozen": 12,
}
# "twenty five" (and "twenty-five", its hyphen a space by then): one number
NUMBER_WORDS.update({f"{tens} {unit}": NUMBER_WORDS[tens] + NUMBER_WORDS[unit]
                     for tens in ("twenty", "thirty", "forty", "fifty", "sixty", "seventy", "eighty", "ninety")
                     for unit in ("one", "two", "three", "four", "five", "six", "seven", "eight", "nine")})
UNIT_AHEAD = (r"(?=\s*(?:mm\b|cm\b|dm\b|m\b|m/s|millimet|centimet|decimet|met(?:er|re)|inch|feet\b|foot\b|ft\b|deg|°|rad|"
              r"sec|s\b|ms\b|minute|step))")
# "an inch", "a second": one of a unit named right after it (not the "a" of "half a metre a second")
# "give it a couple more seconds": the number before the unit, the change after it ("2 seconds more")
MORE_UNITS_RE = re.compile(r"\b((?:a )?couple(?: of)?|a few|\d+(?:\.\d+)?|\w+) (more|extra|fewer|less) "
                           r"(seconds?|secs?|minutes?|mins?)\b")
# the factor a comparison said ("half as fast", "20% slower": factor800), which scales the bound it is about
FACTOR_WORDS = {"halved": 0.5, "doubled": 2.0}
FACTOR_RE = re.compile(r"\b(halved|doubled|factor\d+)\b")


def factor_of(word: str) -> float:
    return FACTOR_WORDS[word] if word in FACTOR_WORDS else int(word[len("factor"):]) / 1000.0
# "speed is fine", "the height looks good now": satisfied, so kept as it is (not "faster is fine")
SATISFIED_RE = re.compile(r"^\W*(?:the |its |your )?(?:speed|pace|height|tilt|angle|timing|time|release|placement|"
                          r"accuracy|orientation|lift|gripper angle|gripper)(?: limit| spec| rule| constraint| requirement| cap| bound| now)? "
                          r"(?:is|looks|seems|was|feels) "
                          r"(?:fine|ok|okay|good|great|perfect|right|spot on|about right|alright)(?: now| as it is| already)?\W*$")
# the gripper coming at the cube from the side, seen: not pointing down
SIDE_APPROACH_RE = re.compile(r"\b(?:gripper|hand|claw|it|arm)\b(?: \w+){0,5} from the side\b|\bside(?:ways)? (?:grasp|grip|approach)\b")
# a bound named by its noun: "the left boundary", "the keep-out on the right", "the cupboard clearance"
NAMED_KEEP_OUT_RE = re.compile(r"\b(left|right|cupboard)(?: side| hand| half)? (?:boundary|limit|bound|border|fence|keep ?out|"
                               r"zone|rule|margin|clearance|buffer|restriction|line|gap|radius|distance|wall|envelope)\b|\b(?:boundary|limit|bound|border|fence|"
                               r"keep ?out|restriction) (?:on|to|at|of|near) the (left|right|cupboard)\b|"
                               # "the distance it keeps from the cupboard", "the clearance to the cupboard"
                               r"\b(?:distance|clearance|gap|margin|berth|space)(?: \w+){0,3}? (?:from|to|around) the (cupboard)\b")
NAMED_HEIGHT_RE = re.compile(r"\b(?:height|z|lift\w*|carry(?:ing)? height) (?:requirement|limit|rule|constraint|bound|thing|"
                             r"restriction|cap|ceiling|floor|minimum)\b|\b(?:minimum|min) (?:lift|height|carry height)\b")
# the other constraints by their nouns: "drop the release constraint", "the upright rule"
NAMED_RELEASE_RE = re.compile(r"\b(?:gentle[ -])?release (?:constraint|rule|requirement|limit|spec|condition|check|note)\b")
NAMED_GRIPPER_RE = re.compile(r"\b(?:straight[ -]down|pointing[ -]down|gripper(?: angle| orientation)?|top[ -]down) "
                              r"(?:requirement|rule|constraint|limit|check|spec|note)\b")
# feedback that it is slow, said without "too": "bit slow getting there", "it's giving slow"
SLOW_COMPLAINT_RE = re.compile(r"\b(?:still|a bit|a little|bit|rather|quite|pretty|kind of|kinda|way|really|very|a tad|tad|a touch|"
                               r"giving|painfully|awfully|super|running|going|moving)(?: too)? slow\b|\bslow (?:getting|to get|going|to finish|to arrive)\b")
# the deadline by its noun: "the time limit", "the timer", "the time box"
NAMED_DEADLINE_RE = re.compile(r"\b(?:deadline|time ?limit|time ?box|time budget|timer|cycle time|clock|time)\b")
# the height cap by its noun: "the ceiling", "the height limit", "the max height"
CEILING_RE = re.compile(r"\b(?:ceiling|(?:height|z) (?:limit|cap|bound)|max(?:imum)? (?:height|z))\b")
MIN_LIFT_RE = re.compile(r"\b(?:minimum|min|least) (?:lift\w*|height|carry height)\b|\blift\w* (?:requirement|minimum|floor)\b|"
                         r"\bthe lift\b")
# where the arm or the cube went: "right off the left edge", "out over the right side"
OFF_SIDE_RE = re.compile(r"\b(?:off|over|past|beyond|across|out over|out to|out past|out across) (?:to )?the (?:far )?(left|right)"
                         r"(?:[ -]hand)? (?:edge|side|half|end)\b|"
                         # "it swings way out to the right": out to a side, as far as it goes
                         r"\b(?:swing\w*|swung|veer\w*|stray\w*|drift\w*|wander\w*) (?:\w+ )?out (?:to|towards?) the (left|right)\b")
# what happened, said in passing: "the arm swung out over the right edge", "it took forever"
# (not the present passive of a specification: "the cube is placed on the back half", "is to be moved")
PAST_DESCRIPTION_RE = re.compile(r"^\W*(?:and |but |so )?(?:it|the (?:arm|gripper|robot|hand|cube|block))\s+"
                                 r"(?!(?:is|are|be|shall|must|should|will|gets?|has|needs?|ought)\b)(?:\w+ )?"
                                 r"(?:\w+ed|went|shot|came|took|got|was|were|swung|threw|flung|hit|ran|spun|flew|fell|"
                                 r"crept|slid|bent|stuck|dealt|struck|left)\b")
# a report that the run met its spec ("test passed", "all requirements met", "no issues found")
PASSED_RE = re.compile(r"\b(?:tests? passed|(?:run|trial|episode|check)s? passed|all (?:requirements|constraints|checks|"
                       r"criteria|limits|specs?) (?:met|satisfied|passed|held|ok)|no (?:issues|problems|defects|violations|"
                       r"failures)(?: found| seen| observed| detected)?|within (?:spec|all limits)|meets? (?:the )?spec|"
                       # "No changes.", "leave it exactly like this": what was seen is reported, nothing asked
                       r"no changes?(?: needed| required| necessary| please)?|change nothing|(?:don'?t|do not) change (?:a thing|anything)|"
                       r"leave (?:it|everything) (?:exactly |just )?(?:like (?:this|that)|as (?:it is|is)|alone))\b")
# a number measured, not asked for: "max speed recorded 0.27 m/s", "clocked 6.2 s"
MEASURED_RE = re.compile(r"\b(?:recorded|measured|observed|logged|clocked|registered|landed (?:\w+ ){0,3}at|"
                         r"costs? (?:\w+ ){0,2}\d+(?:\.\d+)? ?\w* per (?:episode|run|trial|rollout)|"
                         # a statistic of the episodes seen: "time median 9.1 s", "in 25% of episodes"
                         r"median|mean|average|avg|std|percentile|p(?:50|90|95|99)|"
                         r"\d+(?:\.\d+)? ?(?:%|percent) of (?:the )?(?:episodes|runs|trials|rollouts|attempts))\b")
# words that ask for something: an imperative, a modal of need, a comparative
ASKS_RE = re.compile(r"^\W*(?:please |now |so |then )*(?:keep|make|stay|go|move|put|place|lift|lower|raise|reduce|increase|"
                     r"cut|add|remove|drop|slow|speed|tighten|loosen|relax|change|set|use|try|give|let|don'?t|do not|"
                     r"never|stop|avoid)\b|\b(?:should|must|needs? to|has to|have to|ought to|want|wants|expected|"
                     r"too|faster|slower|higher|lower|tighter|looser|more|less|instead)\b")
# a sign-off that asks nothing more: "that's all I want", "that's the whole spec", "no further conditions apply"
CLOSING_RE = re.compile(r"^\W*(?:(?:and|so|ok|okay|right|well)\W+)*(?:"
                        r"(?:that'?s|that is|this is|those are|it'?s) (?:all|it|everything|about it|"
                        r"the (?:whole|entire|full) (?:\w+ )?(?:spec\w*|thing|task|play|job|list|request|brief)|"
                        r"the (?:rules?|deal)(?: (?:of|for) (?:the |this |today'?s? )?\w+)?)"
                        r"(?: (?:i want|i need|i ask|i'?m asking|for now|for today|there is|folks|really|today))*"
                        r"|nothing (?:else|more|further|fancy)(?: \w+){0,3}"
                        r"|no (?:other|further|more|extra|additional|special) (?:rules|conditions|constraints|requirements|ac|criteria|"
                        r"restrictions|limits)(?: \w+){0,3}"
                        r"|(?:just )?keep it simple)\W*$")
# what an instruction says around its requests that asks nothing of the robot (a clause with
# nothing read in it is not reported when it is one of these):
# - a question that asks nothing: "why make it harder than it needs to be?", "isn't that easy?"
#   (a suggestion asks: "why not lift it higher", "how about 5 cm", "what I want is ...")
_RHETORICAL = (r"(?!why not\b|how about\b|what about\b|what if\b|how (?:high|fast|low|long|far|slow)\b|"
               r"what (?:i|we) (?:want|need|'?d like|would like)\b)"
               r"(?:why|what|how|isn'?t|aren'?t|wasn'?t|weren'?t|doesn'?t|didn'?t|hasn'?t|haven'?t|ain'?t|"
               r"(?:is|was) (?:that|this|it|there)|(?:do|did|can|could|would) (?:you|we|they) (?:see|think|get|agree|"
               r"know|believe|imagine|tell)|see how|right|eh|huh|innit)\b")
# - a greeting, praise, a cheer or a sign-off, with nothing else in the clause
_EXCLAMATION = (r"(?:(?:(?:good )?(?:morning|afternoon|evening)|hello|hi|hey|hiya|greetings|cheers|thanks?(?: you)?|many thanks|"
                r"thank you (?:ever so much|kindly|very much|so much)|much obliged|roger(?: that)?|wilco|copy(?: that)?|"
                r"over(?: and out)?|out|ahoy|aye(?: aye)?|matey|folks|everyone|everybody|guys|class|wow|whoa|boom|voila|"
                r"bravo|nice|great|beautiful|lovely|magnificent|superb|brilliant|awesome|amazing|incredible|textbook|silky|"
                r"splendid|marvell?ous|simple|easy|ready|go|here we go|off we go|let'?s go|good luck|have fun|no pressure|"
                r"lol|haha|lmao|ngl|tbh|fyi|btw|what an? \w+(?: \w+)?|how (?:nice|lovely|easy|simple)|(?:isn'?t|ain'?t) (?:it|that|this)|"
                r"right|no|eh|yes|yeah|yep|ok|okay|alright|cool|franka|panda|robot|buddy|mate|pal|"
                r"(?:do )?(?:excuse|pardon|forgive) (?:my|me)(?: \w+)?|funnily enough|you understand|you see|you know|"
                r"bless (?:him|her|them|you)|probably fine|no problem|no worries|that'?s (?:another|a different|a long) story|"
                r"(?:hello|hi|hey) (?:there|all|everyone|folks)|(?:for )?(?:this|the) (?:next |fun |last |first |easy |hard )?one|"
                r"finally|lastly|first(?:ly)?|next|secondly|thirdly|then|"
                # an apology, thanks, a hope or a wish: what a polite message says around its request
                r"(?:so |very |really )?sorry(?: to bother you| for (?:the|all the|this) [\w ]{1,30}| if [\w' ]{1,40}| about [\w ]{1,30})?|"
                r"apologies(?: in advance| for [\w ]{1,30}| if [\w' ]{1,40})?|my apologies|pardon me|"
                r"thanks?(?: you)?(?: so+ much| a (?:lot|million|bunch|ton)| in advance| again)?|much appreciated|"
                r"(?:i )?hope (?:that|this|it) (?:makes sense|helps|is clear|is ok)|does (?:that|this) make sense|"
                r"(?:i )?hope you'?re having a [\w ]{1,20}|have a (?:great|good|nice|lovely) [\w ]{1,15}|"
                r"you'?re (?:a |the )?(?:lifesaver|star|legend|best)|new (?:user|here)(?: here)?|quick question|just wondering|"
                r"i know (?:that'?s|this is|it'?s) a lot|(?:that'?s|this is|it'?s) (?:a lot|too much) (?:to ask|i know)|"
                # a broadcast's cheers and its audience
                r"chat|y'?all|let'?s go+|gg|ez(?: clap)?|no cap|pog\w*|sheesh|w|"
                # the robot addressed: "brave arm!", "steadfast arm", "noble servant of steel", "good arm"
                r"(?:(?:o|oh|my|good|dear|brave|noble|gallant|steadfast|swift|trusty|faithful|mighty|little|valiant|hark)\W+)+"
                r"(?:arm|robot|bot|machine|servant(?: of \w+)?|champion)|(?:arm|servant|robot) of (?:\w+ ){0,2}\w+|good morrow|hark|hear me|"
                # a speaker interrupted: "hang on", "start again"
                r"hang on|hold on|one (?:sec|second|moment)|just a (?:sec|second|moment)|start (?:again|over)|where was i)\W*)+$")
# - a statement about the people or the situation around the task: "there's a bloke standing
#   there", "we've got a bus to catch", "my wife says I spend too long at this", "this is just a
#   baseline run" (not "we have to ...", which asks)
_SITUATION = (r"(?:there'?s|there (?:is|are|was|were|will be)|we'?ve(?! got to)|we (?:have|had|got)(?! to\b)|"
              r"we (?:were|did|ran|saw|tried|spent|used to)|"
              r"i (?:bet|think|guess|suppose|hope|believe|reckon|know|spent|learned|learnt|used to|was|had(?! to\b)|"
              r"can'?t remember|love|hate|have(?! to\b)|got(?! to\b))|i'?d (?:hate|love) (?:for|it if)|i'?ve|"
              r"i'?m (?:blessed|sure|afraid|told|not giving)|"
              r"i (?:once|did|\w+ed)\b|(?:it|that|this) reminds? me|back in (?:my|the|our)\b|"
              r"(?:my|our|his|their) |(?:in|at|during) (?:the|my|our) (?:navy|army|war|old days|past)|"
              r"(?:the )?(?:operators?|personnel|staff|humans?|inspectors?|visitors?|people) (?:may|can|will|are|is|stands?)\b|"
              r"(?:this|it|that) (?:is|was|'?s) (?:just|only|a|an|the|my|our) (?!rule|limit|requirement|constraint|must)|"
              r"(?:investors|customers|people|the crowd|the audience|the class|everyone|nobody|the boss)\b)")
# - a remark to an audience: "note that these two are different things", "as you'll see in the plots"
_REMARK = r"(?:note (?:that|how)|as you(?:'ll| will| can)? see|as (?:we|i) (?:said|mentioned))\b"
# in an instruction, what asks nothing whatever words it has: a remark to an audience ("note how the
# zone is a circle", "you'll see why in a minute"), a definition ("'above' refers to height over the
# table", "tilt is measured on the cube's up axis"), a limit said to be absent ("this document
# imposes no time limit", "no restriction is placed on speed")
SAYS_NOTHING_RE = re.compile(r"^\W*(?:(?:and|so|but|now|well|ok|okay)\W+)*(?:note how|you'?ll see|you will see|as you'?ll see)\b|"
                             r"\brefers? to\b|\b(?:is|being) (?:defined|measured|computed|taken) (?:as|on|at|from|in|over|relative)\b|"
                             r"\bby [\w' ]{1,20} (?:i|we) mean\b|"
                             r"\b(?:imposes?|places?|sets?|puts?|there'?s|there is|with) no (?:[\w-]+ ){0,2}(?:limits?|caps?|"
                             r"restrictions?|constraints?|requirements?|rules?)\b|"
                             r"\bno (?:[\w-]+ ){0,2}(?:restrictions?|limits?|caps?|constraints?) (?:is |are )?(?:placed|imposed|set|"
                             r"applied|given)\b")
ASKS_NOTHING_RE = re.compile(r"^\W*(?:(?:and|so|but|also|now|well|ok|okay|anyway)\W+)*(?:" + _RHETORICAL + "|" + _EXCLAMATION +
                             "|" + _SITUATION + "|" + _REMARK + ")")
# the words that frame a request and add nothing to it: "remember, ...", "note that ...", "as you
# can see", "basically"
DISCOURSE_RE = re.compile(r"\b(?:remember(?: that| to)?|note(?: that| this)?|notice(?: that)?|mind you|recall that|"
                          r"keep in mind(?: that)?|basically|essentially|obviously|of course|as you (?:can )?see|as you know|"
                          r"as usual|fyi|btw|by the way|ngl|tbh|imo|title|don'?t forget(?: to| that)?|"
                          r"for the avoidance of doubt|subject to the (?:conditions|terms) (?:herein|below|above)|"
                          r"(?:the )?whole point|to be safe|to be sure|to be on the safe side|"
                          # a specification's words for keeping within a bound, which add nothing to the bound
                          r"maintain\w*|deviat\w*|locat(?:ed|ion)|period|duration|commencement|constrain\w*|employ\w*|"
                          r"limited|pass(?:es)?|appl(?:y|ies)|authori[sz]ed)\b")
# a fact about something other than the task ("the rig is slower than we thought", "our cameras are
# on the right"): what the subject is, not what the robot is to do
# a specification's passive is a requirement: "a report of each run is emailed to me", "the approach
# axis is oriented within 12 degrees"
SPEC_PASSIVE = r"\b(?:is|are|be|gets?|been)\s+(?:\w+ly\s+)?(?:\w+ed|sent|done|made|taken|given|shown|kept|written|drawn|put|set)\b"
# the words a clause's subject starts with when it speaks of the task itself (its things, its
# quantities, the person), not of something else in the room
OWN_SUBJECT_WORDS = (r"cube|block|box|brick|it|object|"
                     r"max|maximum|min|minimum|top|peak|part|specimen|sample|workpiece|payload|item|agent|policy|system|controller|manipulator|"
                     r"end effector|eef|tcp|claw|arm|gripper|robot|hand|speed|pace|height|tilt|upright|lean|angle|deadline|rule|constraint|"
                     r"time|limit|boundary|border|tolerance|release|lift|motion|movement|goal|you|we|i|this|that|"
                     r"there|here|what|which|everything|nothing|whole|entire|same|next|last|first|so|and|but|then|"
                     r"just|now|please|no|not|any|none|never|every|all|each|only|why|how|what|when|where|who|"
                     r"does|do|did")
FACT_OF_OTHER_RE = re.compile(r"^\W*(?:(?:the|our|my|your|a|an|some) )?(?!(?:the |a |an |our |my |your )?(?:" + OWN_SUBJECT_WORDS + r")s?\b)"
                              r"(?![a-z]+ing\b)(?!(?:carry|lift|release|travel) (?:height|speed|angle|limit|clearance)s?\b)"
                              r"[a-z]+(?: [a-z]+)? "      # ("tilting is allowed", "the carry height is 6 cm": a rule)
                              r"(?:is|are|was|were|sits?|stands?|works?|working|lives?|will be|is standing|are standing|"
                              r"are working|is working|are sitting|is sitting|are placed|is placed|are mounted|is mounted)\b"
                              # (a specification's passive is a requirement: "the run is logged to the spreadsheet")
                              r"(?!\s+(?:to be\s+)?(?:\w+ly\s+)?(?:logged|emailed|sent|saved|recorded|stored|written|"
                              r"exported|uploaded|printed|reported|photographed|filmed|notified|announced|displayed)\b)")
# a clause that says why: "because the shelf is low", "since we switched fixtures"
REASON_WORDS = r"(?:because|since|given that|seeing as|now that|lest)\b"
BECAUSE_RE = re.compile(r"^\W*(?:and |but )?(?:" + REASON_WORDS + r"|'?cause\b|cos\b)")
# in an instruction, a story of the speaker's told beside the request, whatever words it uses: "I
# learned the hard way what tipping things does", "so I do appreciate a bit of precision"
ANECDOTE_RE = re.compile(r"^\W*(?:and |but )?(?:i (?:once|did|spent|had|was|learned|learnt|used to)\b|"
                         r"i (?!(?:wanted|asked|needed|meant|said|specified|requested|proceed)\b)\w{3,}ed\b|"
                         r"so (?:i|we)(?! (?:want|need|would|'d|must|have to|ask|require|expect|really need))\b|"
                         r"(?:my|our) \w+(?: \w+)? (?:kept|had|was|were|used to|says?|said)\b|back in (?:my|the|our)\b)")
# a clause that gives a reason or an aside ("which is all the time we have", "that's where the
# operator stands", "since the shelves are fragile")
REASON_RE = re.compile(r"^\W*(?:which|so that|so it|that'?s (?:where|why|because|what|how|your|my|our)|because|since|"
                       r"as that|who|for the sake of|otherwise|or else|we'?re|i'?m|it'?s for|this is for)\b")
# a clause that only says the one before again: "Never ever!", "no more", "don't"
EMPHASIS_ONLY_RE = re.compile(r"^\W*(?:(?:never|ever|at all|no more|no less|not at all|okay|ok|please|got it|understood|"
                              r"max|tops|at most|at the most|or less|don'?t|do not|not again|never again|don'?t do that)\W*)+$")
# a clause that only takes back the one before: "no", "no wait", "sorry", "I mean"
SELF_CORRECTION_RE = re.compile(r"^\W*(?:(?:no|nope|sorry|wait|oops|i mean|correction|scratch that|or rather|erm|um|uh)\W*)+$")
# "no rush", "there's no hurry": no time pressure, which asks for no slower arm
NO_RUSH_RE = re.compile(r"\b(?:there'?s |there is )?(?:no (?:hurry|rush)|not in a hurry|no need to (?:rush|hurry))\b")
# a question is a request: "could it keep the cube upright too?", not a permission
QUESTION_RE = re.compile(r"^\W*(?:(?:so|and|but|maybe|perhaps|also|please|hmm|ok|okay|then)\W+)*"
                         r"(?:(?:is there (?:any |a )?way|is it possible(?: for (?:it|the (?:robot|arm)))?)\s+(?:that\s+|to\s+)?|"
                         r"(?:could|can|would|will|might|shall)\s+(?:it|you|we|the (?:robot|arm|gripper))\b(?:\s+(?:maybe|please|just))?)")
# "there's no hurry", "take more time": the deadline may be longer
NO_HURRY_RE = re.compile(r"\b(?:no hurry|no rush|no need to (?:hurry|rush)|not in a hurry|take (?:more|your) time|more time|take as long as|"
                         r"(?:don'?t|do not|not|never) (?:want (?:it|you) )?(?:to )?(?:be )?rush\w*|without rushing)\b")
# what went wrong, said: "the cube ended up tilted", "it brushed the cupboard", "it let the cube fall"
VIOLATION_SAID_RE = re.compile(r"\b(?:ended up|ends up|end up|came out|tilted|tipped|leaning|leaned|wobbl\w*|crooked|"
                               r"(?:much |way |far |well )?(?:faster|quicker|higher) than|(?:way|well|went|goes|going) (?:past|over)|"
                               r"brush\w*|clipped|bumped|hit|touched|grazed|fell|let (?:it|the (?:cube|block)) fall|thud|"
                               r"slammed|banged|dropped|too (?:much|far|high|low|fast|close)|barely|only just|hardly)\b")
# "the last few centimetres", "the first 5 cm": a stretch of the motion, no bound
STRETCH_BEFORE_RE = re.compile(r"\bthe (?:last|final|first)\s*$")
A_FULL_RE = re.compile(r"\b(?:a|one) full (?=(?:second|minute)\b)")
ONE_UNIT_RE = re.compile(r"(?<!\bper )(?<!metre )(?<!meter )(?<!metres )(?<!meters )(?<!\bcm )(?<!\bmm )"
                         r"(?<!inch )(?<!inches )(?<!feet )(?<!foot )"
                         r"\b(?:a|an)\b(?=\s+(?:inch|foot|centimet|millimet|met(?:er|re)|second|minute|degree)\w*\b)")
# "two and a half seconds", "1 and a quarter cm": a whole number and a fraction of a unit
AND_A_FRACTION_RE = re.compile(r"\b(\d+|" + "|".join(k for k, v in NUMBER_WORDS.items() if float(v).is_integer()) +
                               r") and (?:a )?(half|quarter|third)\b", re.IGNORECASE)
FRACTION_VALUES = {"half": 0.5, "quarter": 0.25, "third": 1 / 3}
# "a second and a half", "a metre and a half": one and a half of the unit
UNIT_AND_A_HALF_RE = re.compile(r"\b(?:a|an|one|1) (second|minute|met(?:er|re)|centimet(?:er|re)|inch|foot) and a half\b",
                                re.IGNORECASE)
# "1.5e-1 m/s": a number in scientific notation
SCIENTIFIC_RE = re.compile(r"\b(\d+(?:\.\d+)?)e([+-]?\d+)\b")
NUMWORD_RE = re.compile(r"\b(" + "|".join(sorted(NUMBER_WORDS, key=len, reverse=True)) + r")\b" + UNIT_AHEAD)

NUM = r"(\d+(?:\.\d+)?|\.\d+)"
# the units a number can carry, each alternative ending at its word's end
SPEED_UNITS = (r"km/h|kph|mph|(?:m|cm|mm|dm|in|ft)/s(?![\^²2\w])|(?:met(?:er|re)s?|centimet(?:er|re)s?|millimet(?:er|re)s?|"
               r"decimet(?:er|re)s?|inch(?:es)?|feet|foot|ft|cm|mm|dm|m)(?:\s*/\s*|\s+(?:per|every|each)\s+)(?:second|sec|s)\b(?![\^²]| squared)|"
               r"(?:met(?:er|re)s?|centimet(?:er|re)s?|millimet(?:er|re)s?|decimet(?:er|re)s?|inch(?:es)?|feet|foot|ft|cm|mm|m)\s+a\s+(?:second|sec)\b")
ANGLE_UNITS = r"°|degrees?\b|degs?\b|radians?\b|rads?\b"
# ("6 in" is six inches; "in" before a word that makes it a preposition is not)
DIST_UNITS = (r"(?:mm|millimet(?:er|re)s?|cm|centimet(?:er|re)s?|dm|decimet(?:er|re)s?|m|met(?:er|re)s?|inch(?:es)?|feet|foot|ft|"
              r"in(?!\s+(?:the|a|an|front|place|time|that|this|which|my|your|its|it|one|half|total|all|case|order|"
              r"between|line|mid|\d)\b))\b(?!/)")
TIME_UNITS = r"milliseconds?\b|msecs?\b|ms\b|seconds?\b|secs?\b|s\b|minutes?\b|mins?\b|(?:control )?steps?\b"
SPEED_RE = re.compile(NUM + r"\s*(" + SPEED_UNITS + ")")
ANGLE_RE = re.compile(NUM + r"\s*(" + ANGLE_UNITS + ")")
DIST_RE = re.compile(NUM + r"\s*(" + DIST_UNITS + ")")
TIME_RE = re.compile(NUM + r"\s*(" + TIME_UNITS + ")")


def metres_per(unit: str) -> float:
    """Metres in one ``unit`` of a length or speed (*cm*, *millimetres*, *in/s*, *feet per second*)."""
    u = unit.strip()
    if u in ("km/h", "kph"):
        return 1000.0 / 3600.0
    if u.startswith(("mm", "milli")):
        return 0.001
    if u.startswith(("cm", "centi")):
        return 0.01
    if u.startswith(("dm", "deci")):
        return 0.1
    if u == "mph":
        return 0.44704
    if u == "in" or u.startswith(("inch", "in/")):
        return 0.0254
    if u.startswith(("ft", "feet", "foot")):
        return 0.3048
    return 1.0


# asides that ask for nothing: "if you can", "whatever you do, don't drop it"
HEDGE_RE = re.compile(r"\b(?:if (?:you|it) (?:can|could)(?!'| not\b)(?: (?:manage|do) (?:it|that|so)| manage)?|"
                      # politeness said as a condition: "if it's not too much trouble", "if at all possible"
                      r"if (?:it'?s|it is) not too much (?:trouble|bother|to ask)|if it (?:isn'?t|is not) too much (?:trouble|bother|to ask)|"
                      r"if you'?d be so kind|if you (?:would|could|will) be so kind|if at all possible|if (?:it'?s|it is) possible|"
                      r"if (?:you|it) (?:would|will)(?= *[,.;]|$)|if you please|if you get the chance|"
                      r"if (?:that'?s|that is) (?:ok|okay|alright|all right|possible|fine)|(?:where|when|whenever) possible|"
                      r"if possible|if you don'?t mind|"
                      r"(?:it|that) (?:would|'d) be (?:great|lovely|nice|wonderful|ideal|good|perfect|brilliant|awesome) if|"
                      r"i'?d (?:love|like|appreciate) it if|i would (?:love|like|appreciate) it if|"
                      # "I was wondering whether it could ...", "would it be too much to ask for the cube to ..."
                      r"i (?:was|am|'m) (?:just )?wondering (?:whether|if)|i wonder (?:whether|if)|"
                      r"(?:would|will) it be (?:too much|possible|ok|okay|alright) (?:to ask )?(?:for|to|that|if)|"
                      r"(?:is|would) (?:it|that) (?:be )?too much to ask (?:for|that)|"
                      r"i'?d (?:much )?rather(?= (?:you|it|the|we|that)\b)|i would (?:much )?rather(?= (?:you|it|the|we|that)\b)|"
                      r"whatever (?:else )?you do|as best (?:as )?you can|at all costs|no matter what|"
                      r"(?:don'?t|do not) forget(?: to)?|remember to|be sure to|before anything else|"
                      r"first of all|above all|most importantly|when you have a (?:moment|minute|second|chance)|"
                      r"(?:would|could) you be so kind as to|if you (?:would|could) be so kind|"
                      r"i'?d (?:really |much |rather )?prefer (?:it )?if|i would (?:really |much |rather )?prefer (?:it )?if|"
                      r"i'?d (?:really |much |rather )?prefer|i would (?:really |much |rather )?prefer|"
                      r"however you (?:like|want|can|please)|given that|"
                      r"using (?:the|its|your) (?:claw|gripper|hand|fingers|arm|robot|end effector)|"
                      r"anything goes|there are no (?:other )?(?:rules|constraints|limits)|no other (?:rules|constraints)|"
                      r"except for|apart from|other than that)\b")
# requests no term can reward, read as such so that they are reported rather than taken for the
# nearest term: a minimum speed or time, staying near the cupboard, a spot beside the pad, the
# table's centre, shaking the cube, a gripper that points other than down, tilting the cube on purpose
MIN_SPEED_BEFORE_RE = re.compile(r"\b(?:at least|no less than|not less than|minimum(?: of)?|min|faster than|"
                                 r"quicker than)\W*$")
MIN_TIME_BEFORE_RE = re.compile(r"\b(?:at least|no less than|not less than|minimum(?: of)?|min|longer than|"
                                r"more than|over|for)\W*$")     # ("hold it there for 3 s": a duration)
UNSUPPORTED_RE = {
    "near_cupboard": re.compile(r"\b(?:stay\w*|keep\w*|remain\w*|be|go|move\w*)\b(?: \w+)? (?:close to|near|next to|"
                                r"by|beside|right by|against) (?:the )?(?:cupboard|cabinet|shelf|closet)\b"),
    "beside_pad": re.compile(r"\b(?:next to|beside|behind|in front of|to the (?:left|right) of|(?:left|right|far|near|"
                             r"front|back) (?:edge|side|corner|half) of|(?:edge|corner|rim|border) of|around|outside|"
                             r"halfway between) (?:the )?(?:pad|target|mark|marker|spot|goal|circle|cross|dot)\b"),
    "table_centre": re.compile(r"\b(?:centre|center|middle) of the table\b"),
    "shake": re.compile(r"^(?:shake|wiggle|jiggle|twirl|bounce)\b"),
    "gripper_other": re.compile(r"\bpoint\w* (?:straight )?(?:up|upward\w*|sideways|horizontal\w*|outward\w*|to the side)\b|"
                                r"\b(?:grasp\w*|grab\w*|pick\w*|approach\w*)\b(?: \w+){0,3} from the side\b|"
                                r"\b(?:gripper|hand)\b(?: \w+){0,2} (?:horizontal\w*|sideways|upside down)\b"),
    "tilt": re.compile(r"^(?:tilt|lean|incline|tip)\b(?!.*\b(?:at most|no more than|not more than|within|up to|exceed\w*|over|above|"
                       r"less than|under|below|max\w*|limit\w*|never)\b)"),
    # "if you drop it, pick it up again", "either below 10 cm or slower than 0.1 m/s": conditions and
    # choices, which an intent cannot hold
    # ("if the gripper could stay pointed down", "if you would": a request said politely, no condition)
    "conditional": re.compile(r"^(?:if(?! (?:\w+ ){1,3}(?:could|would|might)\b)|unless|in case|should it|whenever)\b"),
    "choice": re.compile(r"\beither\b.+\bor\b|\bwhichever\b"),
    # "keep holding it there, don't let go of it": the goal lets go of the cube
    "hold_on": re.compile(r"\bkeep (?:on )?holding\b|^hold (?:the (?:cube|block) |it )?(?:[\d.]+ \w+ )?(?:above|over|in the air|up)\b(?! high)|\bhold (?:it|the (?:cube|block)|on to it) (?:there|in place|still|up|forever)\b(?! high)|"
                          r"\b(?:don'?t|do not|never) (?:let (?:it |the (?:cube|block) )?go|release)(?: of)?(?: it| the (?:cube|block))?\W*$"),
    "avoid_pad": re.compile(r"\b(?:avoid\w*|away from|stay\w* off|keep\w* off|clear of) (?:the )?(?:pad|target|mark|"
                            r"marker|spot|circle)\b"),
    # how hard the fingers squeeze: "squeeze it more softly", "don't crush it", "less grip force"
    "grip_force": re.compile(r"\b(?:squeez\w*|clamp\w*|pinch\w*|crush\w*)\b|\b(?:grip\w*|squeez\w*|grasp\w*|hold\w*)\b"
                             r"(?: \w+){0,3} (?:force|strength|pressure)\b|\bhold\w* (?:it |the (?:cube|block) )?(?:more |less )?"
                             r"(?:loosely|tightly|firmly|tighter|looser)\b"),
}
# a number with a unit, for the rewrites below (after number words became digits)
_NUM_UNIT = NUM + r"\s*(" + "|".join((SPEED_UNITS, TIME_UNITS, ANGLE_UNITS, DIST_UNITS)) + ")"
NUM_UNIT_RE = re.compile(_NUM_UNIT)
# "about 2 seconds", "roughly 5 cm": the number as stated (an approximation word is no request)
# (said aloud, "like" is one: "slower, like 0.2", "it can go higher, like 30 centimetres")
APPROX_RE = re.compile(r"\b(?:roughly|approximately|approx|around|circa|some|~|(?<![a-z] )like,?)\s*(?=\d|\.\d)")
# "20 cm or lower", "5 cm or more": the bound that follows the number
OR_BOUND_RE = re.compile(_NUM_UNIT + r"\s+or\s+(lower|less|below|under|fewer|smaller|slower|"
                         r"higher|more|above|over|greater|larger|longer)\b(?!\s+than\b)")
OR_BOUND_MAX = frozenset({"lower", "less", "below", "under", "fewer", "smaller", "slower"})
# "give or take 4 cm", "plus or minus 2 cm", "± 1 cm": a tolerance
GIVE_OR_TAKE_RE = re.compile(r"(?:\bgive or take|\bplus or minus|±|\+/-)\s*(?=\d|\.\d)")
# "between 5 and 8 cm high", "3 to 4 inches off the table", "from 2 to 3 s": a range
RANGE_AND_RE = re.compile(r"(\bbetween\s+[\w.]+)\s+and\s+", re.IGNORECASE)
RANGE_RE = re.compile(r"(?:\bbetween\s+(\d+(?:\.\d+)?)\s*(?:and|to|-|–)|(?:\bfrom\s+)?\b(\d+(?:\.\d+)?)\s*(?:to|-|–))\s*"
                      + _NUM_UNIT + r"((?:\s+(?:high|tall|up|(?:above|over|off) the (?:table|tabletop|surface)))?)")
# a range of heights bounds both ways; of anything else, its upper end is the limit
RANGE_HEIGHT_CUE_RE = re.compile(r"\b(?:high|tall|up|above|over|off|height|lift\w*|carr\w*|rais\w*|hold\w*|"
                                 r"keep\w*)\b")
# "'s" that is "is" or "us", not a possessive
CONTRACTED_S = frozenset({"it", "that", "there", "here", "what", "who", "where", "let", "he", "she"})
FILLER_RE = re.compile(r"^(?:(?:please|now|just|then|and|also|so|ok|okay|but|actually|perhaps|maybe|try to|make sure to|"
                       # a request said as a wish: "I'd be grateful if ...", "would you be good enough to ..."
                       r"i'?d be (?:most |very |so )?(?:grateful|glad|obliged|delighted|happy|pleased) if|"
                       r"i (?:would|should) be (?:most |very |so )?(?:grateful|glad|obliged|delighted|happy|pleased) if|"
                       r"would you be (?:good|kind) enough to|would you kindly|"
                       r"ngl|tbh|fyi|btw|lol|honestly|frankly|basically|remember|note|meh|nah|welp|hmm|definitely|absolutely|"
                       r"(?:ask|tell|get) (?:it|the robot|the arm|the policy) to|have (?:it|the robot|the arm)|"
                       # a demonstrator's first person plural: "let's toss it in", "we'll give it 20 seconds"
                       r"let'?s|let us|(?:i think |i guess )?(?:we'?ll|we will|we'?re going to|we are going to|we'?re gonna|i'?ll)|"
                       r"i want you to|i'd like you to|i need you to|you should|could you|can you|would you mind|"
                       r"would you|will you|is it possible to|kindly|always|instead|"
                       r"first|finally|next|afterwards|after that|later|and then)\s+)*")
NEG_RE = re.compile(r"\b(?:don'?t|do not|does not|doesn'?t|didn'?t|did not|never|no|not|neither|without|avoid\w*|stop\w*|ceas\w*|"
                    r"instead of|rather than|nor|shouldn'?t|mustn'?t|can'?t|cannot|won'?t|isn'?t|wouldn'?t|couldn'?t|aren'?t|"
                    r"prevent\w*|refrain\w*|less)\b")

STOPWORDS = frozenset("""
please the a an it its it's this that these those cube block object box item thing robot arm you your
i we me my to of on in at and then also just now so do make sure whole time all always way again thanks
thank ok okay good great nice close almost nearly better well looks look still but is be are was were
getting there yes fine perfect cool hmm try could can would should let keep very much more bit little
one same like as too really quite pretty up for with from by while when every step steps entire whole
episode whole-time throughout task job can't going go lot getting getting doing does did done keeps
kept stays stay something some any i'd i'm i'll we'd we'll you've you'll got yet though brick die dice wooden
wood using either only both that's none
um umm uh uhh er erm hmm yeah yep yup hey oh okay alright know mean wait sorry thats it'd you'd
agent policy objective criterion criteria subject shall remain remains remaining occur occurs occur terminate
terminates defined define default bounded peak manipulator workspace appreciate lovely love wonderful kindly
fussy trouble mind preferably possibly manage completion complete completed transport specification lateral
excursion deposit relocate grab pop robot's robots tiny whatsoever entirely rush hurry
lies lying sits sitting actually constraint axis use closest held given accept being dare unacceptable
acceptable further farther later sweetie honey buddy little fixture jig cycle bench workbench worktop
seat load walk line snag clear clearance circumstances case anything things today tonight behind parts operator
you're we're they're it'll that'll this'll whatever took bit say call usual normal
hard ooh wow cool camera cameras trial trials see demo session run rollout render frame
investor investors deck personnel our standard proper
firstly secondly thirdly lastly afterwards herein hereby thereof specimen sample workpiece payload
""".split())

ANY = r"(?:\w+ ){0,3}"
# "doesn't matter", "no need to": what a person says to drop a constraint (the intent editor removes
# it; in an instruction it permits what it names)
REMOVE_WORDS = (r"(?:doesn'?t matter|does not matter|don'?t care|do not care|not care about|stop caring|never ?mind|forget about|"
                r"stop worrying about|(?:rule|limit|requirement|constraint|cap)(?:'s| is) gone\b|no longer need (?:the|a|any|that)\b|"
                r"write off (?:the|that|this)\b|(?:can|may|could|should|must) go away\b|"
                r"discontinu\w* (?:the )?(?:\w+ ){0,3}(?:limit|rule|requirement|constraint|restriction|order|cap|check)\b|"
                r"(?:is|are|be|been) waived\b|waive (?:the|that|this)\b|cut (?:the|that|this) (?:\w+ ){0,3}(?:restriction|rule|requirement)\b|"
                r"(?:kill|nuke|axe|bin|ditch) (?:it|that|this|the (?:\w+ ){0,3}(?:limit|rule|requirement|constraint|cap))\b|"
                r"scratch the (?:\w+ ){0,2}(?:thing|part|bit|limit|rule|requirement|constraint|cap)\b|"
                r"forget (?:the|that)|no need to(?! (?:hurry|rush))|not important|ignore|(?:doesn'?t|does not|needn'?t) "
                r"(?:need|have) to|pointless|unnecessary|needless|not needed|(?:isn'?t|is not|aren'?t|are not) needed|"
                r"no point in|get rid of|no longer (?:needed|necessary|required|relevant|matters?|applies|an issue)|"
                r"not important any ?more|take away|abolish\w*|(?:limit|rule|ban|requirement) (?:\w+ )?remove|"
                r"no longer (?:must|has to|needs to|should)|is (?:freed|lifted|broken|over)\b(?! (?:budget|the|a|an|\d))|"
                r"(?:don'?t|do not|won'?t) need to|(?:don'?t|do not|doesn'?t|does not) need (?:the|a|any|that|this)\b|"
                r"(?:remove|delete|scrap) (?:it|that|this|them)\b|"
                r"(?:don'?t|do not) bother (?:with|about)|"
                r"(?:drop\w*|lose|losing|scrap\w*|remov\w*|delet\w*|get(?:ting)? rid of|tak(?:e|ing) off|descop\w*) (?:the )?(?:\w+ ){0,3}(?:limit|rule|requirement|constraint|"
                r"restriction|deadline|cap|ceiling|keep ?out|boundary|bound|check|note|timer|clock)\b|descope (?:it|that|this)\b|"
                r"(?:give|gave|giving) up on (?:the )?\w+|"
                # a contract's and a pilot's words: "clause 2 is struck", "restrictions cancelled", "at your discretion"
                r"(?:is|are) (?:hereby )?(?:struck|rescinded|waived|revoked|void)\b|struck (?:out|in its entirety)|cancel(?:l?ed|s)?\b|"
                r"at (?:your|its|the robot'?s) (?:own )?discretion|"
                r"no (?:\w+ )?(?:limit|restriction|cap|deadline|time limit)s? (?:from here on|from now on|any ?more|at all)\b|"
                r"no need for (?:the|that|this|a|any)\b|"
                r"(?:limit|rule|requirement|constraint|restriction) (?:can|could) go\b(?! (?:up|down|to|higher|faster|as|\d))|"
                # "the rule about keeping away from it can be dropped"
                r"(?:limit|rule|requirement|constraint|restriction)\b(?: \w+){0,6}? (?:can|could|should|may) be (?:dropped|removed|scrapped|lifted|deleted|ignored)\b|"
                # "the rule about staying away from it you can take off": the rule said first
                r"(?:limit|rule|requirement|constraint|restriction)\b(?: \w+){0,8}? (?:you|we) (?:can|could|may) (?:take off|drop|remove|scrap|lose|forget)\b|"
                r"forget (?:it|about it)|skip (?:it|that)|"
                r"(?:(?:don'?t|do not) (?:need to |have to )?|no need to |needn'?t )worry (?:about|over)|"
                r"not bothered (?:about|with|by)|"
                r"any (?:way|direction|angle|speed|height|orientation) (?:it|you|they) (?:likes?|wants?|please)|"
                r"any (?:speed|height)(?: is fine)?|either (?:is fine|way)|no need for (?:the )?\w+ to|" + r"as (?:high|fast|quick\w*|low|long|slow\w*) as (?:you|it|they) "
                r"(?:need|needs|want|wants|like|likes|please|can|could))")
# "as high as you need", "as fast as you like": the bound the quantity stands for is dropped
AS_MUCH_AS_RE = re.compile(r"\bas (high|fast|quick\w*|low|long|slow\w*) as (?:you|it|they) "
                           r"(?:need|needs|want|wants|like|likes|please|can|could)\b")
AS_MUCH_AS_BOUND = {"high": "height_max", "low": "height_min", "fast": "speed_limit", "quick": "speed_limit",
                    "long": "time", "slow": "time"}
# "it doesn't have to be perfectly vertical": less strict, not dropped
NOT_PERFECTLY_RE = re.compile(r"\b(?:doesn'?t|does not|needn'?t|don'?t|do not) (?:need|have) to (?:\w+ ){0,2}"
                              r"(?:perfectly|exactly|completely|totally|fully|precisely|absolutely|strictly|dead|100|"
                              r"that|so|quite|this)\b|"
                              # "it doesn't have to point straight down the whole time": not always, so looser
                              r"\b(?:doesn'?t|does not|needn'?t|don'?t|do not) (?:need|have) to (?:\w+ ){1,5}?"
                              r"(?:the (?:whole|entire) (?:time|way)|all the time|at all times|every (?:single )?time|throughout)\b")
# "same speed as before is fine": what it did is what is wanted, nothing to change
AS_BEFORE_RE = re.compile(r"\b(?:same \w+ as (?:before|now|last time|it is)|as (?:it is|is|before|last time)|"
                          r"like (?:before|last time)|where it is|(?:fine|ok|okay|good|gentle|great) now|"
                          r"leave (?:that|it|them)(?: alone)?|keep (?:it|that|the \w+) (?:at|where|as) |"
                          # "the gripper rule stays", "the deadline remains"
                          r"(?:rule|limit|constraint|requirement|cap|deadline|check)s? (?:stays?|remains?|is kept|(?:is )?unchanged)\b)")
# "actually no", "scratch that", "never mind": the clause before is taken back
TAKEN_BACK_RE = re.compile(r"\b(?:never ?mind|scratch that|belay that(?! last)|forget (?:that|what i said)|ignore that|disregard(?: that)?|actually,? no|hmm,? no|no,? wait|"
                           r"on second thought|on reflection|no,? (?:leave|keep))\b")
# "it went a bit slowly": what happened, said of the robot, not a request
DESCRIBED_RE = re.compile(r"\b(?:it|that|this|the (?:arm|robot|gripper|hand|motion))(?:'s|\s+(?:went|was|moved|is|seems|"
                          r"seemed|looked|looks|felt|feels|goes|moves|ran|runs))\b(?:\s+\w+){0,3}\s*$")
# feedback on a toss that falls short: a speed limit holds the throw back
TOSS_HARDER_RE = re.compile(r"\b(?:harder|more force\w*|more power\w*|stronger|more oomph|fall\w* short|fell short|"
                            r"short of the (?:cupboard|cabinet|shelf)|not far enough|doesn'?t reach|never reach\w*)\b")
# "tilting is allowed", "some lean is fine": a permission in the passive, unless a negation governs it
# ("no tilting is allowed")
# (a form's "tossing allowed" says it without the verb)
PASSIVE_PERMIT = r"(?:(?:is|are) )?(?:allowed|permitted)\b(?! to\b| if\b)|(?:is|are) (?:acceptable|tolerated|fine|ok|okay)\b(?! to\b| if\b)"
PASSIVE_PERMIT_RE = re.compile(r"\b" + PASSIVE_PERMIT)
REMOVE_RE = re.compile(r"\b" + REMOVE_WORDS + r"\b")
RX = {
    # placement
    # ("reach the goal within 15 s": the task's goal, whatever it is, not a mark to place on)
    "target": re.compile(r"\b(?:target\w*|mark|marks|marked|marker\w*|marking\w*|spot|pad|"
                         r"(?<!reach the )(?<!reaches the )(?<!reached the )(?<!achieve the )(?<!meet the )(?<!no )goal(?! is reached| comes? later| yet| to come| tbd)|cross|dot|placement|"
                         r"sticker|the x|tape|destination|circle|disc|disk|square|tile|mat|bull'?s ?eye|landing (?:spot|zone|area))\b"),
    "place_verb": re.compile(r"\b(?:place|places|placed|placing|put|puts|putting|set|sets|setting|lay|lays|"
                             r"laid|laying|position\w*|deposit\w*|rest|leave|leaves|leaving|bring\w*|transfer\w*|"
                             r"brought|deliver\w*|land|lands|landing|stack\w*|release\w*|let go|lets go|"
                             r"letting go|drop (?:it |the (?:cube|block) )?off|stand|stands|pop|pops|popping|shift\w*|relocat\w*|"
                             r"plonk\w*|plop\w*|stash\w*|stuff|stuffs|stuffed|stuffing|park|parks|parked|parking|plant\w*)\b"),
    "on_table": re.compile(r"\b(?:on|onto|on to|at) the table\b"),
    "put_down": re.compile(r"\b(?:put|puts|putting|set|sets|setting|place|places|placing|lay|lays|lower|"
                           r"lowers|lowering)\b " + ANY + r"down\b"),
    # ("don't let it go over 40 cm" is about height, not letting go)
    "release": re.compile(r"\b(?:releas\w*|let go|lets go|letting go|open the gripper|(?:leaves|leaving|leave) (?:your|the|its|my) (?:grasp|grip|hand|gripper|fingers|claw)|"
                          r"(?:let|lets|letting) (?:it|the \w+) go(?! (?:over|above|higher|past|beyond|faster|quicker|near|into|"
                          r"too|so|up)\b))\b"),
    "precise": re.compile(r"\b(?:precise|precisely|accurate|accurately|exact|exactly|cent(?:er|re)d?|"
                          r"right on|dead on|spot on|dead cent(?:er|re)|accuracy|precision)\b"),
    "more_precise": re.compile(r"\b(?:more precise(?:ly)?|more accurate(?:ly)?|more exact(?:ly)?|"
                               r"closer(?! to (?:the )?(?:cupboard|cabinet|shelf|closet|left|right))|sloppy|sloppily|"
                               r"imprecise\w*|inaccurate\w*|"
                               r"tighter|off the mark|off target|miss|misses|missed|missing|short of|"
                               r"overshoot\w*|undershoot\w*|next to the (?:mark|target|pad|spot)|not on the)\b"),
    # asked for outright (not a complaint that it misses): what tightens the placement goal itself
    "more_precise_stated": re.compile(r"\b(?:more precise(?:ly)?|more accurate(?:ly)?|more exact(?:ly)?|"
                                      r"closer to the (?:centre|center|middle|mark|target))\b"),
    "less_precise": re.compile(r"\b(?:less precise(?:ly)?|looser|loosely|roughly|approximately|"
                               r"more tolerance|less strict)\b"),
    # orientation
    "upright": re.compile(r"\b(?:upright|uprightness|(?:cube|block|box)'?s? angle|angle of the (?:cube|block|box)|vertical\w*(?! axis)|level|straight up|up straight|flat(?! faces?\b| side\b| sides\b| table\b| surface\b| floor\b| ground\b| tabletop\b)|tilt\w*|lean\w*|"
                          r"wobbl\w*|orientation|tip\w*|toppl\w*|tumbl\w*|fall\w* over|fell over|falls? on its side|"
                          r"on its side|knock\w* (?:it|them|(?:the |that |this )?(?:cube|block|box)) over|roll\w* " + ANY + r"over)\b"),
    "rotate": re.compile(r"\b(?:rotat\w*|spin\w*|turn\w*|yaw\w*|heading)\b"),
    "flip": re.compile(r"\b(?:flip\w*|invert\w*|upside down|turn\w* " + ANY + r"over|tip\w* " + ANY +
                       r"over|knock\w* (?:it|them|(?:the |that |this )?(?:cube|block|box)) over|toppl\w*|tumbl\w*|on its side)\b"),
    "more_upright": re.compile(r"\b(?:more upright|more vertical|straighter|more level|less tilt\w*|"
                               r"tilt\w* less(?! than)|tighter tilt)\b"),      # ("tilt less than 12 degrees" is the bound)
    # tossing / dropping
    "toss": re.compile(r"\b(?:toss\w*|throw\w*|threw|fling\w*|flung|hurl\w*|lob|lobs|lobbing|lobbed|"
                       r"chuck\w*|launch\w*|yeet\w*|flick\w*|pitch(?:es|ed|ing)?(?= (?:it|the|this|that)\b))\b"),
    "airborne": re.compile(r"\b(?:fly|flies|flying|flew|airborne|in the air|mid air|midair|free flight|in flight|ballistic|flight phase)\b"),
    "cupboard": re.compile(r"\b(?:cupboard|cabinet|shelf(?: unit)?|shelves|closet|cubby|bin|crate|open box)\b"),
    "drop": re.compile(r"\bdrop(?:s|ped|ping)?\b(?! (?:it|the (?:cube|block)|them) off| off)"),
    "gentle": re.compile(r"\b(?:gentle|gently|softly|soft|careful|carefully|delicate\w*|cautious\w*|slam\w*|"
                         r"bang\w*|crash\w*|thud\w*|bounce\w*|rough(?!ly)\w*|hard|lower it|lower the (?:cube|block|object|box)|"
                         r"lowers it|let (?:it|the (?:cube|block)) fall(?! over)|with care|fragile|how (?:it|the (?:cube|block)) lands|(?:soft|hard|gentle|rough) landing|eas(?:e|es|ing) (?:it |the (?:cube|block) )?down|like an egg|(?:like|as if) (?:it'?s|it is|it were|it was) "
                         r"(?:made of )?glass|easy on the (?:release|drop|landing|cube|block)|go easy|easy does it|"
                         r"(?:down|land\w*|releas\w*|set\w*|put\w*)(?: \w+){0,3} (?:with|without) (?:a |any )?(?:bump|jolt|thump|jar))\b"),
    "gentler": re.compile(r"\b(?:gentler|more gentl\w*|more careful\w*|softer|more soft\w*|too rough\w*|heavy handed|"
                          r"less rough\w*|less force\w*|too hard)\b"),
    # speed
    "slow": re.compile(r"\b(?:slow|slowly|slower|slowed|take (?:your|its|their) time|no rush|gradual\w*|"
                       r"leisurely|calm\w*|crawl\w*|snail'?s pace|limit (?:the |its |your )?speed|speed limit|max(?:imum)? speed|"
                       r"reduce (?:the |its |your )?speed|lower (?:the |its |your )?speed|"
                       r"keep (?:the |its |your )?(?:speed|pace)s? (?:down|low)|(?:at )?(?:a )?low speed|"
                       r"(?:speed|pace)s? (?:are |is )?(?:to be |should be |must be )?(?:kept )?(?:low|down))\b"),
    "slower": re.compile(r"\b(?:slower|more slowly|slow down|less fast|reduce (?:the |its |your )?speed|"
                         r"lower (?:the |its |your )?speed|too fast|too quick\w*|so fast)\b"),
    "fast": re.compile(r"\b(?:fast|faster|quick|quickly|quicker|rapid|rapidly|swift\w*|hurry|speed up|"
                       r"rush|rushes|rushing)\b"),
    "faster": re.compile(r"\b(?:faster|quicker|more quickly|speed up|hurry up)\b"),
    "too_slow": re.compile(r"\b(?:too slow\w*|so slow\w*|too long|takes? (?:so |too |forever)?long|take so long|"
                           r"(?:for|like) a (?:snail|tortoise|turtle|sloth|glacier)|"
                           r"takes forever|dawdl\w*|t(?:ook|akes?) ages)\b"),
    "finish": re.compile(r"\b(?:finish\w*|complet\w*|done|task|job|sooner|soon|in time|asap|"
                         r"as soon as possible|efficient\w*|promptly|deadline)\b"),
    "move": re.compile(r"\b(?:move|moves|moved|moving|movement\w*|motion\w*|go|goes|went|gone|carry|carries|carrying|swing\w*|"
                       r"travel\w*|drive|arm|stray\w*|wander\w*|ventur\w*)\b"),
    # smoothness
    "smooth": re.compile(r"\b(?:smooth\w*|jerk\w*|shak\w*|jitter\w*|twitch\w*|abrupt\w*|sudden\w*|"
                         r"oscillat\w*|vibrat\w*|steady|steadily|fluid\w*)\b"),
    "smoother": re.compile(r"\b(?:smoother|more smoothly|less jerk\w*|too jerk\w*|so jerk\w*)\b"),
    # height
    "height": re.compile(r"\b(?:high|higher|height|low|lower|lift\w*|rais\w*|clearance|altitude|elevat\w*|hover\w*|"
                         r"climb\w*|hoist\w*|"
                         r"ris(?:e|es|ing)|rose|above the table|off the table|below|under|above|over the table)\b"),
    "keep_low": re.compile(r"\b(?:keep|kept|carry|carried|hold|held|stay|move)\w* " + ANY + r"low\b|\bclose to the table\b|"
                           r"\bnear the table\b|\bdon'?t (?:lift|go|carry|raise) " + ANY + r"(?:high|much)\b|"
                           r"\b(?:too|so|sky|really|very|that) high\b|\bskim\w*|\bhug\w* the table\b"),
    # (not "keep it under 100 mm high", "stay max 12 cm high": a bound on how high)
    "keep_high": re.compile(r"\b(?:keep|carry|hold|stay|lift|raise|move)\w* "
                            r"(?:(?!under|below|beneath|max\w*|at|no|not|less|lower)\w+ ){0,3}high\b|\btoo low\b|"
                            r"\b(?:barely|only just|hardly) (?:clears?|left|leaves|lifted|rose|got off)\b|"
                            r"\bclear (?:of )?the table\b|\bdrag\w*\b|"
                            r"\b(?:lift|rais|hoist)\w* (?:\w+ ){0,3}(?:well|way|high) (?:up|above|off|clear)\b"),
    # "slide the cube to the mark", "push it onto the pad": moved along the table, not lifted
    "slide": re.compile(r"\b(?:slide|slides|sliding|slid|push|pushes|pushing|shove\w*|nudge\w*)\b"),
    "higher": re.compile(r"\bhigher\b"),
    "lower_cmp": re.compile(r"\blower\b(?! (?:it|the|them)\b)(?! (?:its |your )?speed)"),
    "max_words": re.compile(r"\b(?:below|under|beneath|lower than|at most|no higher than|not higher than|"
                            r"exceed\w*|past|beyond|no more than|not more than|max(?:imum)?|up to|less than|"
                            r"never above|never higher|cap|caps|capped|ceiling|topping|tops? out)\b"),
    "min_words": re.compile(r"\b(?:above|over|higher than|at least|more than|min(?:imum)?|clearance of|"
                            r"no lower than|not lower than|no less than|not less than)\b"),
    # "keep its speed under 0.2 m/s": the word a speed term stands on
    "speed_word": re.compile(r"\b(?:speed|speeds|velocity|velocities|pace)\b"),
    # "it's fine if it tilts", "tilting is allowed", "the cube may lean", "no need to keep it upright":
    # a permission, not a request (a bare "could" is not one: "could you place the cube ...")
    "permit": re.compile(r"\b(?:(?:it|the (?:cube|block|gripper|hand|arm|robot)|you) (?:may|can|could)"
                         r"(?!\s*not\b|n'?t\b|')|(?:it|the (?:cube|block|gripper|hand|arm|robot)|you) "
                         r"(?:is|are) allowed to|(?:it|the (?:cube|block|gripper|hand|arm|robot)) "
                         r"(?:doesn'?t|does not|needn'?t) (?:need to|have to|be)|"
                         r"(?:it'?s|that'?s|it is|that is) (?:ok|okay|fine|alright|acceptable|allowed)|" +
                         PASSIVE_PERMIT + "|" + REMOVE_WORDS + r"|don'?t (?:need|have) to|not (?:necessary|needed))\b"),
    # keep-out
    "avoid": re.compile(r"\b(?:avoid\w*|away from|clear of|further from|farther from|far from|(?:too|so) close to|brush\w*|graz\w*|"
                        r"clip\w*|"
                        r"(?:stay\w*|keep\w*|get\w*) (?:(?:\w+|&) ){0,6}?out of|"
                        r"(?:stay\w*|keep\w*) (?:it |the (?:cube|block|gripper|arm|hand) |them )?off|"
                        r"out of the way of|steer clear|hit|hits|hitting|bump\w*|collid\w*|touch\w*|crash\w* into|"
                        r"knock\w* into)\b"),
    "near": re.compile(r"\b(?:near|close to|into|toward|towards|to|enter\w*|go|come|comes|coming|reach\w*|swing\w*|"
                       r"wander\w*|stray\w*|drift\w*|ventur\w*)\b"),
    "left": re.compile(r"\bleft\b(?! (?:of the|alone))"),
    # ("brushed right past the cupboard": an intensifier)
    "right": re.compile(r"\bright\b(?! (?:on|away|there|now|above|next|past|by|into|through|up|behind|below|under|over|"
                        r"onto|across|along|beside|against|in front|at the|at that|at this|at first|at once|at last|"
                        r"before|after|off|then|here|when|as|to the end|"
                        r"the first time|again|first|down|in the middle))"),
    "stay_side": re.compile(r"\bstay (?:on|to|at) the (left|right)\b"),
    # gripper
    "gripper": re.compile(r"\b(?:gripper|(?<!left )(?<!right )hand|fingers|fingertips|end effector|eef|wrist|claw|"
                          r"jaws?|pincers?|grabber|tool|tcp)\b"),
    "down_dir": re.compile(r"\b(?:down|downward\w*|vertical\w*|straight|straighter|perpendicular|top down|from above|aim\w*|"
                           r"from the top|(?<!any )(?<!a )(?<!no )(?<!the )(?<!one )(?<!some )(?<!every )point\w*|facing the table|fac\w* down\w*|(?:at|to|toward|towards) the (?:floor|ground))\b"),
    # "don't let the gripper tilt", "keep the hand level": the tilt word is about the gripper
    "gripper_tilt": re.compile(r"\bgripper (?:angle )?(?:limit|tolerance|allowance)\b|"
                               r"\b(?:gripper|(?<!left )(?<!right )hand|end effector|eef|wrist|claw|jaws?|tool|tcp)(?: \w+){0,3} "
                               r"(?:tilt\w*|tip\w*|lean\w*|level|skew\w*|wobbl\w*|angl\w*|twist\w*|orient\w*|direction|"
                               r"swivel\w*|flip\w*|crooked|askew|sideways)\b|"
                               # "keep it pointing down", "point straight down": only the gripper points
                               r"\bpoint\w* (?:\w+ ){0,2}(?:down|downward\w*|at the (?:floor|ground|table))\b|"
                               r"\b(?:tilt\w*|tip\w*|lean\w*|skew\w*) (?:the |your |its )?"
                               r"(?:gripper|hand|end effector|eef|wrist|claw|tool|tcp)\b"),
    "top_grasp": re.compile(r"\b(?:top down grasp\w*|(?:grasp|grab|pick|approach|reach|come)\w*(?: \w+){0,3} "
                            r"from (?:directly |straight )?(?:above|the top|overhead))\b"),
    # stages
    "grasp": re.compile(r"\b(?:pick\w*(?: \w+){0,2} up|pick|picks|grasp\w*|grab\w*|grip|grips|gripping|"
                        r"hold|holds|holding|lift|lifts|lifting|raise|raises|raising|hoist\w*|firm\w*)\b"),
    "reach": re.compile(r"\b(?:reach\w*|approach\w*)\b"),
    "carry": re.compile(r"\b(?:carry|carries|carrying|carried|transport\w*|bring\w*|move it)\b"),
    # intensity
    "strong": re.compile(r"\b(?:much|a lot|way|significantly|considerably|really|far(?! from| away| off| too))\b"),
    "mild": re.compile(r"\b(?:a bit|a little|slightly|somewhat|a tad|bit)\b"),
}

FLIP_VERBS = ("flip", "invert", "turn", "tip", "topple", "knock", "roll", "put", "place", "set", "lay",
              "leave", "make", "tilt", "stand", "rotate", "spin")
SLIDE_VERBS = ("slide", "push", "shove", "nudge", "drag", "scoot")
TOSS_VERBS = ("toss", "throw", "fling", "hurl", "lob", "chuck", "launch", "yeet", "flick", "pitch")

SPLIT_RE = re.compile(r"[;!?\n|]|(?<!\d),|,(?!\d)|(?<!\d)\.|\.(?!\d)|\b(?:and|but|then|also|plus)\b|(?=\binstead of\b)|"
                      # (dictation runs a request on after what it saw: "it goes way up can we keep it under 12 cm")
                      r"(?<=[a-z] )(?=(?:can|could|would) (?:we|you) (?!not\b))|"
                      r"(?<=[a-z%°)])\s+[-\u2013\u2014]+\s+(?=[a-z(])(?!(?:wait|scratch|sorry|i mean|i meant|no\b|make that|correction|"
                      r"actually|or rather|rather|er\b|erm|um|uh|oops|hang on|hold on|"
                      # ("the release - slower than 5 cm/s": the bound of what the dash follows)
                      r"slower|faster|higher|lower|no more|no less|not more|not over|at most|at least|under|below|above|"
                      r"over|within|max|min|less|more|up to|between)\b)|"
                      r"(?=\brather than\b)|"
                      # "cap the height at 30 cm so it never clips the shelf": the purpose, a clause of its own
                      r"(?<=[a-z0-9] )(?=so (?:that )?(?:it|the cube|the block|the arm|the robot) (?:never|doesn'?t|won'?t|can'?t|does not|"
                      r"will not|cannot|isn'?t|wouldn'?t)\b)", re.IGNORECASE)
# the purpose of the request before it, said as what it prevents: "so it never clips the shelf"
PURPOSE_RE = re.compile(r"^\W*so (?:that )?(?:it|the cube|the block|the arm|the robot) (?:never|doesn'?t|won'?t|can'?t|does not|will not|cannot|"
                        r"isn'?t|wouldn'?t)\b")
# feedback that it moves fast: "still a bit fast", "rather quick" (a request in an instruction)
FAST_COMPLAINT_RE = re.compile(r"\b(?:still|a bit|a little|bit|rather|quite|pretty|kind of|way|much|a tad|tad|a touch)(?: too)? "
                               r"(?:fast|quick)\b|"
                               # what it did, said: "the arm was moving really fast", "it went very fast"
                               r"\b(?:it|the (?:arm|robot|gripper|hand))\s+(?:was|were|went|moved|kept)\s+(?:\w+ing\s+)?(?:around\s+|about\s+)?"
                               r"(?:really|very|so|super|awfully|incredibly|extremely)\s+(?:fast|quick\w*)\b"
                               r"(?![^.;!?]*\b(?:great|good|nice|perfect|love\w*|excellent|well done|brilliant|awesome|impressive)\b)")
# praise is not a complaint: "great toss", "nice throw"
PRAISE_BEFORE_RE = re.compile(r"\b(?:great|nice|good|perfect|lovely|excellent|beautiful|clean|solid|neat)\s+$")
# "the height limit is too strict": a limit that is too strict asks to relax it
TOO_STRICT_RE = re.compile(r"\b(?:too|overly|a bit|very) (?:strict|tight|harsh|restrictive|conservative)\b")
# a limit named by its quantity: "the height limit", "the speed cap"
HEIGHT_LIMIT_RE = re.compile(r"\bheight (?:limit|cap|restriction|constraint|bound|ceiling|rule|requirement)\b")
COMPLAINT_RE = re.compile(r"\b(?:too (?:much|often|far|many)|a lot|so much|still|keeps|again|every time)\b")
ARM_MOTION_RE = re.compile(r"\b(?:mov\w*|motion\w*|arm|gripper|(?<!left )(?<!right )hand|end effector|travel\w*)\b")

# comparative + "than" + a number -> the bound word it means
# (the words it stands for: a mention of what it bounds, if any, and the bound)
BOUND_CMP = {"slower": ("slowly, ", "at most"), "closer": ("", "within")}
BOUND_CMP_RE = re.compile(r"\b(" + "|".join(sorted(BOUND_CMP, key=len, reverse=True)) +
                          r") than (?=\d|\.\d)")

HEIGHT_CUE_RE = re.compile(r"\b(?:lift\w*|rais\w*|high\w*|height|elevat\w*|clearance|ris(?:e|es|ing)|rose|climb\w*|"
                           r"hoist\w*|hover\w*)\b")

# Which way a height number bounds, from the bound phrase just before it: (pattern, direction,
# whether a negation before the phrase turns it round). "at most" and "no lower than" say it
# themselves; "above 5 cm" is a minimum, but "don't lift it higher than 5 cm" a maximum.
HEIGHT_BOUNDS = (
    (re.compile(r"\b(?:at most|no more than|not more than|no higher than|not higher than|no taller than|"
                r"max(?:imum)?|up to|never (?:\w+ )?(?:above|higher|over)|exceed\w*|past|beyond|ceiling(?: of)?|cap of|"
                r"capped at|topping|tops? out at|cap (?:\w+ ){0,2}at|"
                # "limit the cube's height to 50 cm", "keep the height limited to 20 cm"
                r"limit\w* (?:\w+ ){0,3}to|restrict\w* (?:\w+ ){0,3}to|"
                # said of what happened: "it went up above my 10 cm line again" is over a maximum
                r"(?:went|got|rose|climbed|came|was|were)(?: up| way)? (?:above|over|higher than|past|beyond))\b"), "max", False),
    (re.compile(r"\b(?:at least|min(?:imum)?|clearance of|no lower than|not lower than|no less than|"
                r"not less than|never (?:\w+ )?(?:below|lower|under))\b"), "min", False),
    (re.compile(r"\b(?:below|under|beneath|lower than|less than)\b"), "max", True),
    # (not "above the table", the height's reference: "maximum elevation above the table surface: 100 mm")
    (re.compile(r"\b(?:(?:above|over)(?! the (?:table|tabletop|surface|ground|floor)\b)|higher than|more than|taller than)\b"),
     "min", True),
)
NEG_REACH_WORDS = 4     # "don't lift the cube higher than": a negation governs a bound this many words on
# a vertical word right before a distance makes it a height even beside the target ("place it on the
# mark, the cube never going over 9 cm"); "under 2 cm from the mark" is still a distance to the mark
VERTICAL_BOUND_RE = re.compile(r"\b(?:above|over|below|beneath|higher than|lower than|taller than|"
                               r"ris(?:e|es|ing)|rose)(?: (?:more|less) than)?\W*$|"
                               # "carry it at about 10 cm": the height it is carried at
                               r"\b(?:carr\w*|hold\w*) (?:it |the (?:cube|block) )?at(?: about| around| roughly)?\W*$|"
                               # "carry >= 8 in", "lift min 4 in": a spec's carry height
                               r"\b(?:carr\w*|lift\w*)(?: it| the (?:cube|block))?(?: height)? (?:at least|min(?:imum)?)\W*$")
# a vertical word right after a distance makes it a height too ("at least 10 cm up", "8 cm above the table")
VERTICAL_AFTER_RE = re.compile(r"\W*(?:(?:above|over|off) the (?:table|tabletop|surface|ground)|up|high|in the air)\b")
# "not too fast", "don't go too high": a negated *too* asks for moderation, the plain bound, where an
# unnegated one complains that a bound is too loose ("it goes too fast": tighten it)
# ("don't have the arm whip round too fast": up to five words between, none of them a conjunction that
# starts a new statement, "it isn't slow but moves too fast")
NOT_TOO_RE = re.compile(r"(\bnot|\bnever|\bnor|n't)((?: (?!(?:but|and|or|yet|though|although|so)\b)\w+){0,5}) "
                        r"(?:too|overly) (?=\w)")
PLACE_CUE_RE = re.compile(r"\b(?:within|tolerance|accura\w*|precis\w*|from the (?:centre|center|middle))\b")

# "without lifting it", "never raise the cube" (a number after it bounds the height instead)
# (not "don't lift it so much", "never raise it higher than 8 cm": those bound how high)
NOT_LIFT_RE = re.compile(r"\b(?:without|don'?t|do not|never|not|no)\s+(?:\w+\s+)?(?:lift\w*|rais\w*)\b"
                         r"(?!(?:\s+\w+){0,2}?\s+(?:so|too|that|as|very|much|higher|more|above|over|beyond|past|high|"
                         r"enough|far)\b)")
# a complaint that the cube went too high: the bound it asks for is tighter
TOO_HIGH_RE = re.compile(r"\b(?:too|so) (?:high|much)\b")
# a keep-out asked wider: "stay further from the cupboard", "it got too close to the cupboard"
FURTHER_RE = re.compile(r"\b(?:further|farther|more distance|(?:too|so) close|closer)\b")
# "without ever letting it leave the table": the same, said of the table
LEAVE_TABLE_RE = re.compile(r"\b(?:leav\w*|left|los\w*) (?:the )?(?:table|tabletop|surface)\b")
# "lifting it just enough to clear the table": a small lift, not a carry height to reach
JUST_ENOUGH_RE = re.compile(r"\b(?:just enough|barely|only just|only slightly|slightly)\b")
NOT_LIFTED_M = CUBE_HALF + 0.015     # the cube centre's height when its bottom is 1.5 cm off the table

# Which vocabulary patterns explain a word, by the terms a clause came out with: a word explains
# the clause only if what it could mean is among them ("from high up" in a placement explains
# nothing: no height term came of it). None: a function word, or a destination the goal reads.
RX_MEANS: dict[str, frozenset | None] = {
    **{k: frozenset({"place"}) for k in ("target", "on_table", "release", "precise",
                                          "more_precise", "more_precise_stated", "less_precise")},
    **{k: frozenset({"upright", "flip"}) for k in ("upright", "rotate", "flip", "more_upright")},
    "toss": frozenset({"toss", "no_toss"}), "airborne": frozenset({"no_toss"}), "cupboard": None,
    "drop": frozenset({"place", "gentle_release", "no_toss"}),
    **{k: frozenset({"gentle_release"}) for k in ("gentle", "gentler")},
    **{k: frozenset({"speed_limit", "time", "fast", "gentle_release"})
       for k in ("slow", "slower", "fast", "faster", "too_slow")},
    "move": None, "place_verb": None, "put_down": None,
    "finish": None,         # "it never finishes" is a complaint that it fails
    **{k: frozenset({"smooth"}) for k in ("smooth", "smoother")},
    **{k: frozenset({"height_max", "height_min", "gentle_release"})
       for k in ("height", "keep_low", "keep_high", "higher", "lower_cmp", "slide")},
    "speed_word": frozenset({"speed_limit", "time", "fast", "gentle_release", "no_toss"}),
    "permit": None,
    "max_words": None, "min_words": None, "near": None, "left": None, "right": None, "stay_side": None,
    "avoid": frozenset({"keep_out"}),
    "gripper": None,    # the subject of a speed, a keep-out or an orientation
    **{k: frozenset({"gripper_down"}) for k in ("down_dir", "gripper_tilt", "top_grasp")},
    "grasp": frozenset({"grasp", "height_min", "height_max"}), "reach": frozenset({"reach"}),
    "carry": frozenset({"carry"}), "strong": None, "mild": None,
}
# words that carry no request of their own: destinations the goal reads, and plain nouns of the scene
NEUTRAL_RE = re.compile(r"\b(?:table|surface|location|position|place|spot|area|centre|center|middle|front|back|"
                        r"far|near|rear|half|side|part|portion|edge|end|hand|left|right|each|mark\w*|region|zone|section|"
                        r"green|(?:colou?red|red|blue|yellow|orange|white|black|purple|pink|gr[ae]y)"
                        r"(?= (?:square|tile|pad|spot|mark\w*|circle|dot|cross|sticker|target|zone|area|dis[ck]|tape|x)\b)|"
                        r"without|with|within|into|onto|towards?|there|here|somewhere|anywhere|away|around|across|"
                        r"over|off|down|keeping|along|alongside|"
                        r"instead|rather|than|must|need|needs|want|wants|has|have|make|makes|making|ensuring|let|lets|"
                        r"get|gets|take|takes|put|puts|give|gives|giving|while|whilst|until|before|after|during|once|"
                        r"cm|mm|m|s|degrees?|seconds?|centimet\w*|millimet\w*|met(?:er|re)s?|"
                        # what a complaint or an aside says around its request
                        r"even|first|few|may|might|longer|ends?|fail\w*|tolerance|error|limit|success\w*|rest\w*|or|times|"
                        r"letting|staying|taking|about|ideally|if|ever|passed|arriv\w*|care|ensure|possible|inside|"
                        # where a half of the table lies, said of the robot ("the half away from the robot")
                        # a rule's words: "tilting beyond 15 degrees is not allowed", "counts as a failure"
                        r"allowed|permitted|forbidden|prohibited|required|mandatory|necessary|rules?|violation|failure|"
                        r"counts?|success|means?|done|what|how|happen\w*|final|sitting|resting|deviation|having|been|"
                        r"(?:away from|nearest|nearer|closest|closer|farthest|furthest|further|farther|by)(?: to| from)? "
                        r"(?:the robot(?: base)?|the base)|where)\b")
# the words around a request that frame it, by where they stand: a label before the clause's colon
# ("Caution:", "FIXME:", "Procedure:"), the subject of its modal ("the Party shall", "the operator
# must"), a hedge ("I think", "I read that"), a verb that frames what is checked ("verify that",
# "ensure that") and a contract's connectives ("hereinafter", "provided further that")
FRAMING_RE = re.compile(r"^[^:]{1,25}:|^\W*(?:the |a |an )?(?:[\w'-]+ ){0,2}(?=(?:shall|must|may|should|will|is to|are to)\b)|"
                        r"\b(?:i|we) (?:think|guess|believe|suppose|reckon|feel|expect|assume|read|heard|know)(?: that)?\b|"
                        r"\b(?:verify|ensure|check|confirm|make certain|see to it|ascertain|undertakes? to)(?: that)?\b|"
                        r"\b(?:hereinafter|hereby|herein|thereof|therein|notwithstanding|provided(?: further| always)?(?: that)?|"
                        r"such that|(?:the )?party|parties)\b|"
                        # someone else's wish, which the request then states: "the client wants the cube on the pad"
                        r"\b(?:the |our |my |your )?(?:client|customer|boss|manager|supervisor|professor|team|lab|company|user)s? "
                        r"(?:wants?|needs?|would like|asked for|asks for|requires?|expects?)\b|"
                        # a business message's framing: "per our call", "following up on our call", "as discussed"
                        r"\b(?:(?:as )?per (?:our|my|your|the) (?:call|conversation|chat|meeting|discussion|email)(?: this \w+| yesterday| today)?|"
                        r"following up on (?:our|my|the) (?:call|conversation|meeting|email)|as discussed|as agreed|going forward)\b|"
                        # a default named as such: "at the default thresholds", "default tilt bound"
                        r"\b(?:the |its |at the |with the )?(?:default|standard|usual|customary) (?:\w+ )?(?:bounds?|thresholds?|limits?|values?|"
                        r"settings?|radius|clearance|tolerance|manner|way)\b")
EXPLAINED_ALWAYS = (NEG_RE, FILLER_RE, NEUTRAL_RE, DISCOURSE_RE, FRAMING_RE, SPEED_RE, ANGLE_RE, DIST_RE, TIME_RE,
                    re.compile(r"\d+(?:\.\d+)?|\.\d+"))
