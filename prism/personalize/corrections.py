"""What a speaker takes back as they talk: a number, a place, a verb or a whole clause said and
then corrected or withdrawn.

Said aloud (or dictated), a request carries its own edits: *"30 seconds, I mean 40"*, *"on the
left, no wait, the right half"*, *"drop it off, I mean place it"*, *"don't toss it... actually
tossing is fine"*, *"keep it under 20 cm, scratch that"*. Only the final meaning is asked for, so
each correction is applied to the text before it is split into clauses: what was taken back is
gone, and what replaced it stands where it was said.
"""
from __future__ import annotations

import re

from prism.personalize.lexicon import NUMBER_WORDS

# a number taken back for another: "0.3 m/s, er, I mean 0.2", "at least 10 - sorry, 15 centimetres"
# (said aloud, the taking back can run on: "3 cm, no, make that 2 cm", "0.5 m/s, actually no, let's
# be conservative, 0.3", "10 cm up, sorry, 10 is too much, let's do 7 cm", "40 cm, or, hmm, 50 cm";
# "5 cm, or 8 if you can" keeps both: the second is a preference)
_UNIT_WORD = (r"\s*(?:(?:centi|milli)?met(?:er|re)s?(?:\s+(?:a|per)\s+second)?|[cm]?m/s|mm/s|[cm]?m|inch(?:es)?|in|ft|feet|"
              r"foot|s|secs?|seconds?|min(?:ute)?s?|deg(?:rees?)?|°)(?![\w/])")
_TAKE_BACK = (r"(?:i mean|i meant|sorry|no|nope|make that|make it|or rather|rather|correction|actually(?: no)?|or|maybe|scratch that|"
              r"let'?s (?:say|do|make it|go with|use)|let'?s be \w+|\d+(?:\.\d+)? is too (?:much|little|high|low|strict|"
              r"tight|loose|long|short|fast|slow)|er+|um+|uh+|erm|hmm+)")
_NUMBER_CORRECTED_RE = re.compile(r"(\d+(?:\.\d+)?)(" + _UNIT_WORD + r")?(\s+(?:up|high|away|off|long|wide))?"
                                  r"\s*(?:,|-+|\.{2,}|[\u2014\u2013])\s*(?:" + _TAKE_BACK + r"\s*[,:]?\s*)+"
                                  r"(\d+(?:\.\d+)?)(?!\s*is too)(?!(?:" + _UNIT_WORD + r")?\s*(?:if|at (?:the )?(?:most|outside|best|"
                                  r"worst|a push)|tops)\b)(" + _UNIT_WORD + r")?", re.IGNORECASE)
# "within 2 centimetres of the centre, actually 1": a number taken back past the words that said what
# it bounds (only for a marker that can mean nothing else)
_STRONG_TAKE_BACK = r"(?:i mean|i meant|sorry|make that|scratch that|strike that|correction:?|or rather|no,? wait|wait|actually)"
_NUMBER_CORRECTED_AFTER_WORDS_RE = re.compile(r"(\d+(?:\.\d+)?)(" + _UNIT_WORD + r")?((?:\s+[a-z']+){0,4}?)\s*(?:,|\.{1,3}|[\u2014\u2013]|-+)\s*"
                                              r"(?:no,?\s*)?(?:" + _STRONG_TAKE_BACK + r"\s*[,:]?\s*)+(\d+(?:\.\d+)?)(" + _UNIT_WORD +
                                              r")?(?=\s*(?:[,.;!?]|$))(?!\s*(?:,|\.{1,3})\s*(?:no|nope|sorry|i mean|actually|wait)\b)", re.IGNORECASE)


def numbers_taken_back(text: str) -> str:
    """Each number taken back replaced by the one said after it, in turn ("12 seconds, or 15, let's
    be generous, 15")."""
    # ("30 seconds, I mean forty": the number that replaces one in digits, in digits)
    text = _WORDS_AFTER_TAKE_BACK_RE.sub(lambda m: f"{m.group(1)}{NUMBER_WORDS[m.group(2).lower()]:g}", text)
    text = _WORDS_BEFORE_TAKE_BACK_RE.sub(lambda m: f"{NUMBER_WORDS[m.group(1).lower()]:g}{m.group(2)}", text)     # "ten, no, 12 s"
    for _ in range(3):
        text = _NUMBER_CORRECTED_RE.sub(_corrected_number, text)
    return _NUMBER_CORRECTED_AFTER_WORDS_RE.sub(lambda m: f"{m.group(4)}{m.group(5) or m.group(2) or ''}{m.group(3)}", text)


_WORDS_AFTER_TAKE_BACK_RE = re.compile(r"(\d(?:" + _UNIT_WORD + r")?\s*(?:,|\.{1,3}|-+|[\u2014\u2013])\s*(?:" + _TAKE_BACK +
                                       r"\s*[,:]?\s*)+)(" + "|".join(sorted(NUMBER_WORDS, key=len, reverse=True)) + r")\b",
                                       re.IGNORECASE)


_WORDS_BEFORE_TAKE_BACK_RE = re.compile(r"\b(" + "|".join(sorted(NUMBER_WORDS, key=len, reverse=True)) + r")(\s*(?:,|\.{1,3}|-+|[\u2014\u2013])"
                                        r"\s*(?:" + _TAKE_BACK + r"\s*[,:]?\s*)+\d)", re.IGNORECASE)


def _corrected_number(m: re.Match) -> str:
    unit = m.group(5) or m.group(2) or ""
    return f"{m.group(4)}{unit}{m.group(3) or ''}"


_BOUNDARY = r"(?:[,.;!?\u2014\u2026]|\.{3}|\s-+\s)"
# a destination or a side said again in its place: "on the left, no wait, the right half", "30 cm to
# the left, I mean to the right", "on the pad, actually no, the left half"
_PLACE = r"(?:the\s+)?(?:(?:left|right|front|back)(?:[ -]hand)?(?:\s+(?:half|side))?|pad|cupboard|target)"
_PLACE_CORRECTED_RE = re.compile(r"\b(" + _PLACE + r")\b([^,.;!?\n]{0,30}?)\s*" + _BOUNDARY + r"+\s*"
                                 r"(?:(?:no|wait|sorry|actually|oh|hmm|oops)[,!]?\s+)*(?:i mean|i meant|or rather|rather|make that|no|"
                                 r"wait|actually|sorry)[,!]?\s+(?:(?:to|on|in|into|onto)\s+)?(" + _PLACE + r")\b(?=\s*(?:[,.;!?]|$))",
                                 re.IGNORECASE)
# a verb said again in its place: "then drop it off, I mean place it, on the left half"
_MOTION_VERB = r"(?:drop|put|place|set|lay|toss|throw|fling|move|bring|take|carry|lift|push|slide|pose|deposit|plate)"
_VERB_CORRECTED_RE = re.compile(r"(?:(?<=^)|(?<=[,.;!?]))(\s*(?:then |and |just )?)" + _MOTION_VERB + r"\w* (?:it|the cube|the block)"
                                r"(?: \w+)?\s*,\s*(?:i mean|i meant|or rather|rather|sorry|no wait|wait|no)\s*,?\s*"
                                r"(?=" + _MOTION_VERB + r"\w*\b)", re.IGNORECASE)
# a clause withdrawn: "keep it under 20 cm, scratch that", "drop the tilt rule. Actually, no, leave it"
_WITHDRAWN_RE = re.compile(r"([^,.;!?\n\u2014\u2026]*?)" + _BOUNDARY + r"+\s*(?:no,?\s+)?(?:actually,?\s+)?"
                           r"(?:scratch that|strike that|never ?mind(?: that)?|forget (?:that|i said that)|ignore that|"
                           r"cancel that|disregard that|delete that|take that back|actually,? no|no,? actually|no,? no,? no)"
                           r"(?:\s+(?:part|bit|one|last (?:bit|part)))?\s*(?:" + _BOUNDARY + r"+|$|\s+(?=[a-z]))", re.IGNORECASE)
# "don't toss it... actually tossing is fine": the clause after *actually* says again what the one
# before was about, and replaces it
_TOPICS = (r"toss|throw|fling|flick|lob", r"speed|fast|slow|quick|m/s", r"tilt|upright|lean|level|flat", r"high|height|lift|low",
           r"seconds?|minutes?|time|deadline|quick", r"gripper|claw|hand", r"cupboard|pad|left|right|front|back")
_ACTUALLY_RE = re.compile(r"([^,.;!?\n\u2014\u2026]+?)\s*" + _BOUNDARY + r"+\s*actually,?\s+(?!no\b|\d)([^,.;!?\n]+)", re.IGNORECASE)


def _actually_replaces(m: re.Match) -> str:
    before, after = m.group(1), m.group(2)
    place = r"\b(?:pad|cupboard|half|side|left|right|front|back)\b"
    if re.match(r"(?:make|let'?s|say|go with)\b", after, re.IGNORECASE) or \
            re.search(place, before, re.IGNORECASE) and not re.search(place, after, re.IGNORECASE):
        return m.group(0)       # ("put it on the pad within a minute. Actually make it two": a number's change)
    shared = any(re.search(r"\b(?:" + t + r")", before, re.IGNORECASE) and re.search(r"\b(?:" + t + r")", after, re.IGNORECASE)
                 for t in _TOPICS)
    return f" {after}" if shared else m.group(0)


def _place_replaced(m: re.Match) -> str:
    return f"{m.group(3)}{m.group(2)}"


def clauses_taken_back(text: str, feedback: bool = False) -> str:
    """``text`` with each place, verb and clause the speaker took back replaced by what they said
    instead, or gone when they said nothing instead (numbers: :func:`numbers_taken_back`). In
    ``feedback`` a withdrawn clause stays, its marker said as one clause ("actually no"): the
    intent editor takes back what that clause asked, and keeps what the clause after it keeps."""
    text = _PLACE_CORRECTED_RE.sub(_place_replaced, text)
    text = _VERB_CORRECTED_RE.sub(r"\1", text)
    if feedback:
        # (a marker that opens a sentence takes back the sentence before: "drop the tilt rule. Actually, no, leave it")
        text = re.sub(r"(?<!\.)[.!?](?!\.)\s+(actually,?\s+no|scratch that|never ?mind)\b", r", \1", text, flags=re.IGNORECASE)
        return re.sub(r"\bactually,\s+no\b", "actually no", text, flags=re.IGNORECASE)
    text = _ACTUALLY_RE.sub(_actually_replaces, text)
    for _ in range(3):
        m = _WITHDRAWN_RE.search(text)
        if not m:
            break
        # (what is withdrawn is the clause before the marker, from its "and" or "but" on: "put it on the
        # pad and keep it below 15 cm, scratch that" keeps the pad)
        joins = list(re.finditer(r"\s(?:and|but|then|plus)\s", m.group(1)))
        start = m.start(1) + joins[-1].start() if joins else m.start()
        text = text[:start] + " " + text[m.end():]
    return re.sub(r"[ \t]{2,}", " ", text).strip()
