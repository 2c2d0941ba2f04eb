"""What a sentence refers back to in the sentence before it, said as the thing itself: a topic
named alone ("The speed. Halve it." is "Halve the speed."), a place named and then pointed at
("There's a pad on the table. Put the cube there.", "The cupboard is on the left. Don't go more than
40 cm that way.", "Toss the cube into the cupboard. Stay at least 15 cm from it.").
"""
from __future__ import annotations

import re

from prism.personalize.asides import sentences_edited

# a topic alone: "The speed.", "That time limit?", "That boundary on the left." (a determiner, a
# limit's words, no verb and no number), then a sentence that says "it"
_TOPIC_RE = re.compile(r"(?:^|(?<=[.!?]\s))((?:the|that|this|your|its) (?:[\w-]+ ){0,4}?(?:speed|time limit|deadline|limit|cap|"
                       r"boundary|bound|tilt|lift height|lift|height|rule|clock|tolerance|release|angle|clearance)"
                       r"(?: (?:on|for|of) the [\w-]+)?)\s*[.?]\s+([^.?!]*\bit\b[^.?!]*[.?!]?)", re.IGNORECASE)


def topics_carried(text: str) -> str:
    """"The speed. Halve it." as "Halve the speed."; the first "it" of the command is the topic."""
    def carry(m: re.Match) -> str:
        topic, command = m.group(1), m.group(2)
        return re.sub(r"\bit\b", topic[0].lower() + topic[1:], command, count=1, flags=re.IGNORECASE)
    return _TOPIC_RE.sub(carry, text)


# a sentence about a place: its subject ("The pad is the target", "There's a pad on the table", "The
# cupboard is where the cube should end up"), or a side something lies on ("The cables are on the right")
_PLACE_SUBJECT_RE = re.compile(r"^\W*(?:there(?:'s| is) an? |the |our |this )(?:\w+ )?(pad|target|mark|spot|cupboard|cabinet)\b",
                               re.IGNORECASE)
_PLACE_NAMED_RE = re.compile(r"\b(?:into|in|to) the (cupboard|cabinet)\b", re.IGNORECASE)
_SIDE_RE = re.compile(r"\b(?:on|to|along|at) the (left|right)\b(?! half)", re.IGNORECASE)
_PLACE_WORDS = {"pad": "the pad", "target": "the pad", "mark": "the pad", "spot": "the pad", "cupboard": "the cupboard",
                "cabinet": "the cupboard"}


def places_carried(text: str) -> str:
    """Each "there", "onto it", "from it", "that side" and "that way" that points at the place the
    sentence before named, as that place."""
    if not re.search(r"\b(?:there|it|that side|that way)\b", text, re.IGNORECASE):
        return text
    place = side = None
    def carried(sentence: str) -> str:
        nonlocal place, side
        if place:
            where = "into the cupboard" if place == "the cupboard" else "on the pad"
            sentence = re.sub(r"\b(?:in |on |onto |into )?there\b(?!'s|'re| (?:is|are|was|were)\b)", where, sentence, count=1,
                              flags=re.IGNORECASE)
            sentence = re.sub(r"\b(onto|on|into|in|from|of|near|clear of|away from) it\b", rf"\1 {place}", sentence, count=1,
                              flags=re.IGNORECASE)
        if side:
            sentence = re.sub(r"\b(?:(?:over )?(?:to|toward|towards) )?that (?:side|way)\b|\b(?:over )?(?:toward|towards) it\b", f"to the {side}",
                              sentence, count=1, flags=re.IGNORECASE)
        subject = _PLACE_SUBJECT_RE.match(sentence)
        named = _PLACE_NAMED_RE.search(sentence)
        place = _PLACE_WORDS[(subject or named).group(1).lower()] if subject or named else None
        side_m = _SIDE_RE.search(sentence)      # (not "the left half": a goal, not a side things lie on)
        side = side_m.group(1).lower() if side_m else None
        return sentence
    return sentences_edited(text, carried)
