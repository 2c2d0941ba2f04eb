"""Requests said in few words, as the forms the clause reader reads: a quantity and its number
alone ("speed 0.1", "deadline 20 s"), a removal ("left limit off", "no deadline"), a range with its
unit said at both ends ("10 cm to 15 cm", "half a second to a second"), and an angle said as part
of a turn ("a quarter of a right angle").
"""
from __future__ import annotations

import re

from prism.personalize.lexicon import NUMBER_WORDS

_SENTENCE_START = r"(?:^|(?<=[.;,!?]\s)|(?<=\n))"

# "speed 0.1", "tilt 5", "deadline 20 s": read as "speed: 0.1"
_TERSE_VALUE_RE = re.compile(r"(?:^|(?<=[.;,!?/]\s)|(?<=\n))\s*((?:max(?:imum)? |min(?:imum)? )?(?:speed|tilt|deadline|time limit|height|"
                             r"lift height|carry height|carry|lift|tolerance|pad tol(?:erance)?|tol|release speed|grip(?:per)? down|ht|speed (?:limit|cap)|"
                             r"tilt (?:limit|cap)|"
                             r"(?:left|right)(?: side)? (?:limit|keep[- ]?out|boundary)|cupboard clearance))\s+(\d+(?:\.\d+)?"
                             r"(?:\s*[a-z/°]+)?)(?=\s*(?:[;,!?/]|\.(?!\d)|$))", re.IGNORECASE)
# the terse key as the words the reader takes it by ("tilt 8" is a bound on the tilt, not a tilt asked for)
_TERSE_KEYS = ((r"^(?:max(?:imum)? )?tilt(?: limit| cap)?$", "max tilt"), (r"^(?:max(?:imum)? )?speed(?: limit| cap)?$", "max speed"), (r"^(?:min(?:imum)? )?carry$", "carry height"),
               (r"^grip(?:per)? down$", "gripper down"), (r"^(?:max(?:imum)? )?ht$", "max height"),
               (r"^(left|right)(?: side)? (?:limit|keep[- ]?out|boundary)$", r"\1 limit"))
# a goal said as one word opening a note: "front, tilt 20", "right. max ht 20 cm"
# ("Right, for this next one, ..." is a discourse marker: after a comma, a note must follow)
_ONE_WORD_GOAL_RE = re.compile(r"^\W*(front|back|left|right)(?=\s*(?:[.;/]|$)|\s*,\s*(?:\d|max|min|no |tilt|speed|carry|lift|grip|tol|"
                               r"deadline|keep|stay|cupboard|gentle|under|within|[a-z]+ \d))", re.IGNORECASE)


# a bare number's unit where the key leaves one reading (a distance's "20" could be cm or m: none)
_BARE_UNITS = {"max tilt": "{v} degrees", "max speed": "{v} m/s", "gripper down": "within {v} degrees of straight down",
               "deadline": "{v} seconds", "time limit": "{v} seconds"}


def _terse_note(m: re.Match) -> str:
    key, value = m.group(1), m.group(2)
    for pattern, words in _TERSE_KEYS:
        if re.match(pattern, key, re.IGNORECASE):
            key = re.sub(pattern, words, key, flags=re.IGNORECASE)
            break
    said = _BARE_UNITS.get(key.lower())
    if said and re.fullmatch(r"\d+(?:\.\d+)?", value):
        return f"{'gripper' if key.lower() == 'gripper down' else key} {said.format(v=value)}"
    return f"{key}: {value}"
# "left limit off", "no deadline", said alone
_LIMIT_NAME = (r"(?:(?:left|right|side|height|speed|time|tilt|gripper|angle|cupboard|lift)[\w -]{0,15}?(?:limit|cap|rule|constraint|"
               r"bound|boundary|clearance)|deadline|time limit|speed limit|height cap|tilt limit|clock)")
_TERSE_REMOVAL_RE = re.compile(_SENTENCE_START + r"\s*(?:the )?(" + _LIMIT_NAME + r")\s+off\b(?=\s*(?:[.;,!?]|$))|"
                               + _SENTENCE_START + r"\s*no (" + _LIMIT_NAME + r")(?: this time| today| at all| needed)?(?=\s*(?:[.;,!?]|$))",
                               re.IGNORECASE)


# a bound's number said without its unit after a quantity whose unit leaves one reading: "keep the
# speed under 0.2" (m/s, up to 2), "the tilt under 10" (degrees), "a deadline of 20" (seconds); a
# distance's bare number (cm or m?) stays bare
_BARE_AFTER_KEY_RE = re.compile(r"\b(speed|velocity|tilt|lean|angle|deadline|time limit)\b((?:\s+(?:limit|cap|at|to|under|below|of|is|"
                                r"no more than|not above|not over|at most|max(?:imum)?|less than|lower than|within|=|:))+)\s*"
                                r"(\d+(?:\.\d+)?)(?!\s*(?:[a-z°%/\"']|\.\d|\d))", re.IGNORECASE)


def _bare_unit(m: re.Match) -> str:
    key, value = m.group(1).lower(), float(m.group(3))
    unit = {"speed": "m/s" if value <= 2 else None, "velocity": "m/s" if value <= 2 else None, "tilt": "degrees", "lean": "degrees",
            "angle": "degrees", "deadline": "seconds", "time limit": "seconds"}[key]
    return f"{m.group(1)}{m.group(2)} {m.group(3)} {unit}" if unit else m.group(0)


def terse_notes_as_words(text: str) -> str:
    text = _BARE_AFTER_KEY_RE.sub(_bare_unit, text)
    # ("min carry 10cm": the carry height)
    text = _ONE_WORD_GOAL_RE.sub(r"\1 half", text)
    text = _TERSE_VALUE_RE.sub(_terse_note, text)
    return _TERSE_REMOVAL_RE.sub(lambda m: f"remove the {m.group(1) or m.group(2)}", text)


# "in 10-15 seconds, tops": a range, then its bound's word
RANGE_THEN_BOUND_RE = re.compile(r"(\d+(?:\.\d+)?\s*(?:-|–|to)\s*\d+(?:\.\d+)?\s*[a-z/]+),?\s+(?:tops|at (?:the )?most)\b",
                                 re.IGNORECASE)
_RANGE_UNIT_TWICE_RE = re.compile(r"(?<!from )(\bbetween\s+)?\b(\d+(?:\.\d+)?)\s*([a-z/]+)\s*(-|–|to|and)\s*(\d+(?:\.\d+)?|an?\b|one\b)\s*"
                                  r"([a-z/]+)\b", re.IGNORECASE)


def _range_unit_once(m: re.Match) -> str:
    between, low, unit, sep, high, unit2 = m.groups()
    same = unit.lower().rstrip("s") == unit2.lower().rstrip("s")
    if not same or (sep.lower() == "and" and not between):
        return m.group(0)
    high = "1" if high.lower() in ("a", "an", "one") else high     # "half a second to a second"
    return f"{between or ''}{low} {sep} {high} {unit2}"


_BETWEEN_WORD_RE = re.compile(r"\bbetween (" + "|".join(sorted((w for w in NUMBER_WORDS if " " not in w), key=len, reverse=True))
                              + r") (and|to)\b", re.IGNORECASE)


def range_units_once(text: str) -> str:
    """"10 cm to 15 cm", "between 5 cm and 8 cm" as "10 to 15 cm", "between 5 and 8 cm" (the form
    the range rules read), and a bound said after the range. Two different units stay, and so does
    "from 20 cm to 30 cm" (a change from one bound to another)."""
    # ("between ten and twenty centimetres": the range's first number in words, its unit said once)
    text = _BETWEEN_WORD_RE.sub(lambda m: f"between {NUMBER_WORDS[m.group(1).lower()]:g} {m.group(2)}", text)
    return RANGE_THEN_BOUND_RE.sub(r"at most \1", _RANGE_UNIT_TWICE_RE.sub(_range_unit_once, text))


# "within 5% of a metre": that part of the unit; an angle as part of a turn, after a bound's words
# only ("give it a quarter turn" asks for a rotation, no bound)
_PERCENT_OF_UNIT_RE = re.compile(r"\b(\d+(?:\.\d+)?)\s*(?:%|per ?cent) of (?:a|an|one) (met(?:er|re)|second|minute|degree)\b", re.IGNORECASE)
_TURN_PART_RE = re.compile(r"(?:(?<=as much as )|(?<=than )|(?<=under )|(?<=within )|(?<=at most )|(?<=up to )|(?<=beyond )|(?<=past )|"
                           r"(?<=over ))(?:(a quarter|half|a third) of a |(half) a |a )?(?:quarter turn|right angle)\b", re.IGNORECASE)


def parts_of_units_as_numbers(text: str) -> str:
    text = _PERCENT_OF_UNIT_RE.sub(lambda m: f"{float(m.group(1)) / 100:g} {m.group(2)}", text)
    return _TURN_PART_RE.sub(turn_part_as_degrees, text)


def turn_part_as_degrees(m: re.Match) -> str:
    """"a quarter turn" and "a right angle" as 90 degrees, "a quarter of a right angle" as 22.5,
    "half a right angle" as 45 (groups: the part said before "of a", the "half" before "a")."""
    part = (m.group(1) or m.group(2) or "").lower()
    return f"{90 * {'a quarter': 0.25, 'half': 0.5, 'a third': 1 / 3}.get(part, 1.0):g} degrees"
