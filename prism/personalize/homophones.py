"""What speech-to-text writes for what was said: English words that sound like the word meant.

A dictated request arrives with its units and numbers split or misheard (*"two sent a meters"*,
*"ten degrease"*, *"at least ate centimeters"*, *"for tea five seconds"*, *"point to meters per
second"*) and its nouns and verbs swapped for their sound-alikes (*"the cup bored"*, *"the right
have of the table"*, *"keep the grip her pointing down"*, *"don't through it"*). Each is an English
word, so the spelling corrector (:mod:`prism.personalize.spelling`) leaves it alone; here each is
undone only where the sound-alike cannot be meant: beside a number, a unit or the phrase it belongs
to. Applied to the text before its numbers are read.
"""
from __future__ import annotations

import re

_UNIT_AHEAD = r"(?=\s+(?:centimet|millimet|met(?:er|re)|cm\b|mm\b|seconds?\b|secs?\b|degrees?\b|minutes?\b|inch))"
_HOMOPHONES = tuple((re.compile(p, re.IGNORECASE), r) for p, r in (
    # units split into words: "sent a meters", "senti meters", "mil a meters", "sec in"
    (r"\b(?:sent[ -]?(?:a|the|i|e)?[ -]?|senti[ -]|centa[ -]|centi[ -])met(?:er|re)s\b", "centimetres"),
    (r"\b(?:mil[ -]?(?:a|i|e|li)?[ -]|milli[ -])met(?:er|re)s\b", "millimetres"),
    (r"\b(per )sec in\b", r"\1second"),
    (r"\bdegrease\b", "degrees"),
    # numbers heard as words: "ate centimeters", "for tea five seconds" (45), "point to", "point won five"
    (r"\bate" + _UNIT_AHEAD, "eight"),
    (r"\bfor[ -]?tea(?= (?:one|two|three|four|five|six|seven|eight|nine)\b)", "forty"),
    (r"\bfor[ -]?tea\b" + r"(?=\s+(?:centimet|millimet|met|cm|mm|seconds?|degrees?))", "forty"),
    (r"\bpoint (?:to|too)\b", "point two"),
    (r"\bpoint won\b", "point one"),
    (r"\bpoint for\b", "point four"),
    (r"\b(?:at least|at most|under|within|over|above|below|than) (?:to|too)" + _UNIT_AHEAD, lambda m: m.group(0).rsplit(" ", 1)[0] + " two"),
    # "slow down two point one five meters per second": "to" heard as "two" before a decimal said aloud
    (r"\b((?:slow(?: it)? down|speed(?: it)? up|reduce(?: it)?|lower(?: it)?|raise(?: it)?|set(?: it)?|make(?: it)?|bring(?: it)?(?: down)?)) "
     r"two point\b", r"\1 to point"),
    # nouns and verbs
    (r"\bcup(?:[ -](?:bored|board|boored)|bored|boored)\b", "cupboard"),
    (r"\b(left|right|front|back) (?:have|halve|harf)\b", r"\1 half"),
    (r"\brite (half|side)\b", r"right \1"),
    (r"\bgrip(?:[ -]?(?:her|per|pur|ur))\b", "gripper"),
    (r"\bup right\b", "upright"),
    (r"\b(?:less|more|higher|lower|faster|slower|further|farther) then\b", lambda m: m.group(0)[:-4] + "than"),
    (r"\bhire (then|than)\b", "higher than"),
    (r"\bgo hire\b", "go higher"),
    (r"\bat lease\b", "at least"),
    (r"\bwith in\b(?= (?:\d|a |one|two|three|four|five|six|seven|eight|nine|ten|fifteen|twenty|thirty|forty|fifty|sixty))", "within"),
    (r"\bin stead\b", "instead"),
    (r"\b(don'?t|do not|never|no) through (it|the cube)\b", r"\1 throw \2"),
    (r"\bleft (it|the cube) (?=(?:at least|up|higher|\d))", r"lift \1 "),
    (r"\b(on|onto|to) the pat\b", r"\1 the pad"),
    (r"\bad (a|an|the)\b", r"add \1"),
    (r"\ban (?=(?:keep|put|place|lift|set|don'?t|stay|toss|move)\b)", "and "),
))


def homophones_undone(text: str) -> str:
    """``text`` with each sound-alike speech-to-text wrote, where it cannot be meant, as the word said."""
    for rx, replacement in _HOMOPHONES:
        text = rx.sub(replacement, text)
    return text
