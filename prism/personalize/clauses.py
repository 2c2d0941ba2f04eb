"""From raw text to the clauses :mod:`prism.personalize.language` reads: the text normalized (lower
case, typos read as the words they stand for, possessives, asides, number words and fractions as
digits, approximation words dropped, a bound after its number and a range as the bounds they state),
split into clauses, and the pronouns a clause borrows from the one before resolved (*"it went over
the right half, stay off it"*, *"the gripper twists, keep it pointing down"*).
"""
from __future__ import annotations

import functools
import re
from dataclasses import dataclass, field

from prism.personalize import spelling
from prism.personalize.asides import bracketed_context_removed, illustrations_removed, past_reports_removed, purposes_removed, quoted_rules_unwrapped
from prism.personalize.homophones import homophones_undone
from prism.personalize.lexicon import (REASON_WORDS, SPEC_PASSIVE, A_FULL_RE, AND_A_FRACTION_RE, MORE_UNITS_RE, APPROX_RE, BOUND_CMP, BOUND_CMP_RE, CONTRACTED_S, DIST_RE,
                                       FRACTION_VALUES, GIVE_OR_TAKE_RE, UNIT_AND_A_HALF_RE, HEDGE_RE, NEG_RE, NEG_REACH_WORDS, NUM_UNIT_RE, NUMBER_WORDS, NUMWORD_RE, PAST_DESCRIPTION_RE,
                                       ONE_UNIT_RE, OR_BOUND_MAX, OR_BOUND_RE, RANGE_AND_RE, RANGE_HEIGHT_CUE_RE,
                                       RANGE_RE, RX, SCIENTIFIC_RE, SPLIT_RE, STOPWORDS, FILLER_RE)
from prism.personalize.notation import (bare_bounds_in_key_units, code_as_words, form_fields_as_lines, key_unit, key_without_unit,
                                        notation_as_words, scaffolding_as_lines, tables_as_lines)
from prism.personalize.defaults_said import defaults_as_numbers
from prism.personalize.feedback_forms import feedback_forms_as_words
from prism.personalize.corrections import chat_edits_applied, clauses_taken_back, numbers_taken_back, unit_kind
from prism.personalize.rewrites import COMPARISONS, PHRASE_REWRITES, SHORTHAND
from prism.personalize.source_code import program_code_as_words
from prism.personalize.structured import structured_as_lines
from prism.personalize.logic_programs import logic_as_words
from prism.personalize.planning_language import pddl_as_words
from prism.personalize.temporal_logic import temporal_logic_as_words
from prism.personalize.references import places_carried, topics_carried
from prism.personalize.terse import RANGE_THEN_BOUND_RE, parts_of_units_as_numbers, range_units_once, terse_notes_as_words
from prism.personalize.vocabulary import REGIONS


def normalize(text: str) -> str:
    s = text.lower().replace("\u2019", "'").replace("\u2018", "'").replace("º", "°")
    s = re.sub(r"(?<=[a-z])-(?=[a-z])", " ", s)
    s = re.sub(r"(?<=\d)-(?=[a-z°])", " ", s)      # "a 5-second deadline", "a 3-cm tolerance"
    s = re.sub(r"(?<=\d)\s*(?:\"|\u201d|\u2033|'')", " inches", s)     # 5" is five inches
    s = re.sub(r"\s+", " ", s).strip()
    # "1/2 m/s": a fraction (not the "/" of a unit, which has letters on both sides)
    s = re.sub(r"(?<![\w.])(\d+)\s*/\s*(\d+)(?![\w.])", lambda m: f"{int(m.group(1)) / max(int(m.group(2)), 1):.6g}", s)
    for rx, replacement in SHORTHAND:
        s = rx.sub(replacement, s)
    s = spelling.correct(s)
    # "the cube's tilt": the cube's is the cube ("it's", "that's" stay what they are)
    s = re.sub(r"\b([a-z]+)'s\b", lambda m: m.group(0) if m.group(1) in CONTRACTED_S else m.group(1), s)
    s = HEDGE_RE.sub(" ", s)
    s = re.sub(r"\s+", " ", s).strip()
    s = SCIENTIFIC_RE.sub(lambda m: f"{float(m.group(1)) * 10.0 ** int(m.group(2)):.12g}", s)
    s = _fractions_as_numbers(s)
    for rx, replacement in COMPARISONS:
        s = rx.sub(replacement, s)
    s = A_FULL_RE.sub("a ", s)      # "a full minute"
    s = MORE_UNITS_RE.sub(r"\1 \3 \2", s)
    s = NUMWORD_RE.sub(lambda m: str(NUMBER_WORDS[m.group(1)]), s)
    # a decimal said aloud: "point four" (0.4), "one point five" (1.5), "zero point one five" (0.15)
    s = _SPOKEN_DECIMAL_RE.sub(lambda m: f"{m.group(1) or '0'}.{m.group(2).replace(' ', '')}", s)
    s = ONE_UNIT_RE.sub("1", s)
    s = re.sub(r"(\d)\s*,\s*(\d)", r"\1.\2", s)  # 1,5 cm
    s = APPROX_RE.sub("", s)
    s = GIVE_OR_TAKE_RE.sub("within ", s)
    s = OR_BOUND_RE.sub(_or_bound, s)
    s = RANGE_RE.sub(_range_as_bounds, s)
    s = _coordinate_bounds(s)
    for rx, replacement in PHRASE_REWRITES:
        s = rx.sub(replacement, s)
    # "height < 8 cm", "tilt <= 10°": the symbols as the words they stand for
    s = re.sub(r"\s*(?:<=|=<|≤)\s*", " at most ", s)
    s = re.sub(r"\s*(?:>=|=>|≥)\s*", " at least ", s)
    s = re.sub(r"\s*<\s*", " under ", s)
    s = re.sub(r"\s*>\s*", " over ", s)
    # a comparative with a number states the bound itself: "slower than 0.5 m/s" is a limit of
    # 0.5 m/s, not "slower" (a relative change of a default) plus a number
    # (opening a clause, "..., slower than 8 cm/s" bounds what the clause before was about: the bound alone)
    s = BOUND_CMP_RE.sub(_bound_of_comparison, s)
    # "speed up to 0.8 m/s" is a limit, not a request to hurry
    s = re.sub(r"\bspeed(?:s|ing)? up to (?=\d|\.\d)", "speed at most ", s)
    return s


def _bound_of_comparison(m: re.Match) -> str:
    mention, bound = BOUND_CMP[m.group(1)]
    return (mention if m.start() > 0 else "") + bound + " "


NUMWORD_I_RE = re.compile(NUMWORD_RE.pattern, re.IGNORECASE)
# the schema's constraint names, said with a bare value ("deadline 8"): in the unit the key names (key_unit)
_SCHEMA_NAMES = ("speed_limit", "deadline", "max_height", "min_carry_height", "upright", "gripper_down", "keep_out_cupboard",
                 "keep_out_left", "keep_out_right", "gentle_release", "tolerance_m")
_SCHEMA_VALUE_RE = re.compile(r"\b(" + "|".join(_SCHEMA_NAMES) + r")\s*[:=]?\s*(\d+(?:\.\d+)?)(?![\d.]|\s*[a-z°/%\"'])", re.IGNORECASE)
# ("no lower than 5 cm nor higher than 12", "within 15 seconds, now within 12": the 12 in the unit said before it)
_UNIT_SAID_BEFORE_RE = re.compile(r"(\d+(?:\.\d+)?\s*((?:cm|mm|centimet(?:er|re)s?|millimet(?:er|re)s?|met(?:er|re)s?|inch(?:es)?)"
                                  r"(?:\s+(?:a|per) second\b|/s)?|degrees?|seconds?)\b"
                                  r"[^.;!?\d]{1,60}?\b(?:than|within|above|below|beyond) )(\d+(?:\.\d+)?)(?=\s*(?:[;!?)]|[.,](?!\d)|$))", re.IGNORECASE)
_BARE_NUMWORD_RE = re.compile(r"(?:(?<=\bbetween )|(?<=\bthan )|(?<=\babove )|(?<=\bbelow )|(?<=\bunder )|(?<=\bover )|(?<=\bpast )|(?<=\bat most )|(?<=\bat least ))(" + "|".join(sorted((w for w in NUMBER_WORDS if " " not in w), key=len, reverse=True)) +
                              r")(?=\s*(?:[,.;!?)]|$))", re.IGNORECASE)
_FROM_MIDDLE_RE = re.compile(r"\d\s*[a-z]+ (?:from|off|of) the (?:middle|centre|center)(?:[ -]?line)?\b")
_SPOKEN_DECIMAL_RE = re.compile(r"(?<![\d.])(?:\b(\d+) |\b(?:oh|nought) )?\bpoint ((?:\d )*\d)\b(?![.\d])")
# a bound on the y coordinate (+y is the robot's left): "stay at y <= 0.1 m", "the region y > 0.35 m"
# (or crossing it: "goes past y = +0.35 on the left", "never go over y 0.3 on the left side")
_Y_BOUND_RE = re.compile(r"\b(?:(over|past|beyond|cross(?:es|ing)?)\s+)?y\s*(<=|=<|≤|<|>=|=>|≥|>|=)?\s*([+-]?)\s*"
                         r"(\d+(?:\.\d+)?|\.\d+)\s*(mm|cm|m)?\b(?:\s+on the (left|right)(?: side)?\b)?")
_STAY_BEFORE_RE = re.compile(r"\b(?:keep\w*|stay\w*|remain\w*)\b(?:\s+\S+){0,4}?\s+(?:at|to|in|within|inside|where)\s*$")


def _coordinate_bounds(s: str) -> str:
    """A bound on y as the side it keeps out of: the allowed side ("keep everything at y <= +10 cm")
    as *never go more than 10 cm to the left*, the forbidden one ("not enter the region y > 0.35 m")
    as *more than 0.35 m to the left*. The number's sign names the side, whichever way the bound
    is said; a bound at y = 0 is the middle, which names no side by itself and is left as it is."""
    out, last = [], 0
    for m in _Y_BOUND_RE.finditer(s):
        crossed, op, sign, value, unit, said_side = m.groups()
        unit = unit or "m"
        side_after = re.match(r"\s+to the (left|right)\b", s[m.end():])
        if float(value) == 0.0 and crossed and side_after:
            # "beyond y = 0 m to the left": past the centre line, on that side
            out.append(s[last:m.start()] + "go more than 0 m")
            last = m.end()
            continue
        if float(value) == 0.0 or not (op or crossed):
            continue
        side = said_side or ("right" if sign == "-" else "left")
        allowed = not crossed and (op in ("<=", "=<", "≤", "<")) == (side == "left") and op != "="
        start = m.start()
        if crossed:
            out.append(s[last:start] + f"go more than {value} {unit} to the {side}")
        elif allowed:
            stay = _STAY_BEFORE_RE.search(s, last, m.start())
            start = stay.start() if stay else start
            out.append(s[last:start] + f"never go more than {value} {unit} to the {side}")
        else:       # the forbidden side as a region: "keep out of y > 0.3 m" keeps out of the region beyond
            region = "" if re.search(r"\b(?:region|zone|area|space|side|part)\s*$", s[last:start]) else "the region "
            out.append(s[last:start] + f"{region}more than {value} {unit} to the {side}")
        last = m.end()
    return "".join(out) + s[last:]


def _or_bound(m: re.Match) -> str:
    """"20 cm or lower": no higher than 20 cm; "5 cm or higher": at least 5 cm high; "2 s or less":
    at most 2 s."""
    value, unit, word = m.group(1), m.group(2), m.group(3)
    if word == "lower":
        return f"no higher than {value} {unit}"
    if word == "higher":
        return f"at least {value} {unit} high"
    return f"{'at most' if word in OR_BOUND_MAX else 'at least'} {value} {unit}"


_UPPER_BOUND_BEFORE_RE = re.compile(r"\b(?:above|below|under|over|within|at most|max(?:imum)?(?: \w+)?(?: of)?|"
                                    r"(?:don'?t|never|not|no)\b(?:\s+\w+){0,3}\s+more than|"
                                    r"less than|up to|(?:not |never )?exceed\w*|cap\w* (?:\w+ )?at|limit\w* (?:\w+ )?(?:at|to))\s*$")
_LOWER_BOUND_BEFORE_RE = re.compile(r"\b(?:at least|min(?:imum)?(?: \w+)?(?: of)?|(?:no|not) less than|more than|no lower than)\s*$")


def _range_as_bounds(m: re.Match) -> str:
    """A range as the bounds it states: both ends of a height ("between 5 and 8 cm high": at least
    5 cm and at most 8 cm high), the upper end of anything else ("2 to 3 seconds": at most 3)."""
    low, high, unit, cue = m.group(1) or m.group(2), m.group(3), m.group(4), m.group(5)
    before = m.string[:m.start()]
    # a range after its bound's word is one bound, its stricter end: "never above 10-15 cm" is at most
    # 10 cm, "a minimum height of 8-10 cm" at least 10
    # ("at most from 20 to 30 cm": a change from one bound to another)
    a_change = re.match(r"from\b", m.group(0), re.IGNORECASE)
    if not a_change and _UPPER_BOUND_BEFORE_RE.search(before[-40:]):
        return f"{low} {unit}{cue}"
    if not a_change and _LOWER_BOUND_BEFORE_RE.search(before[-40:]):
        return f"{high} {unit}{cue}"
    is_height = DIST_RE.fullmatch(f"1 {unit}") and (cue or RANGE_HEIGHT_CUE_RE.search(before[-40:]))
    if is_height:
        return f"at least {low} {unit}{cue} and at most {high} {unit}{cue}"
    return f"at most {high} {unit}{cue}"


_PLURAL_UNIT = {"foot": "feet", "inch": "inches"}
# "three quarters of an inch", "half a metre", "eight tenths of a single second", "a twentieth part of
# a metre": that part of one unit
_DENOMINATORS = {"half": 2, "halve": 2, "third": 3, "quarter": 4, "fourth": 4, "fifth": 5, "sixth": 6, "seventh": 7,
                 "eighth": 8, "ninth": 9, "tenth": 10, "twelfth": 12, "sixteenth": 16, "twentieth": 20,
                 "fiftieth": 50, "hundredth": 100, "thousandth": 1000}
_FRACTION_OF_UNIT_RE = re.compile(r"\b(?:(a|an|one|two|three|four|five|six|seven|eight|nine|ten|\d+)[ -])?(" + "|".join(_DENOMINATORS) +
                                  r")s?(?: part)?(?: of)? (?:(?:a|an|one)(?: single)? )?"
                                  r"(second|minute|met(?:er|re)|centimet(?:er|re)|millimet(?:er|re)|inch|foot|degree|mph|miles? (?:an|per|a) hour)\b",
                                  re.IGNORECASE)


def _fraction_of_unit(m: re.Match) -> str:
    count = m.group(1).lower() if m.group(1) else "a"
    count = 1.0 if count in ("a", "an") else float(NUMBER_WORDS.get(count, count))
    return f"{count / _DENOMINATORS[m.group(2).lower()]:g} {m.group(3)}"


def _fractions_as_numbers(text: str) -> str:
    """"two and a half seconds" as 2.5 seconds, "a second and a half" as 1.5 seconds: one number,
    whose "and" does not split a clause."""
    text = UNIT_AND_A_HALF_RE.sub(lambda m: f"1.5 {_PLURAL_UNIT.get(m.group(1).lower(), m.group(1) + 's')}", text)
    # "three quarters of an inch", "half a metre", "a third of a second": that part of one unit
    text = _FRACTION_OF_UNIT_RE.sub(_fraction_of_unit, text)
    return AND_A_FRACTION_RE.sub(lambda m: f"{float(NUMBER_WORDS.get(m.group(1).lower(), m.group(1))) + FRACTION_VALUES[m.group(2).lower()]:g}",
                                 text)


# the start of a list item or a heading ("1.", "2)", "-", "*", "##") and an enumerator inside a
# sentence ("subject to: (i) ..., (ii) ...")
LIST_MARKER_RE = re.compile(r"(?m)^[ \t]*(?:#{1,6}[ \t]*|[-*\u2022+][ \t]+|\(?\d{1,2}[.)](?=[ \t]+[A-Za-z])[ \t]+|"
                            r"\(?[ivx]{1,4}\)[ \t]*)")
INLINE_ENUMERATOR_RE = re.compile(r"\((?:[ivx]{1,4}|[a-h])\)[ \t]*")
# a list's number inside a paragraph: "Acceptance criteria: 1. The cube ends ... 2. Its tilt ..."
INLINE_LIST_NUMBER_RE = re.compile(r"(?<=[.:;!?])([ \t]+)\(?\d{1,2}[.)](?=[ \t]+[A-Za-z])")
# markdown emphasis and code marks: "**left half**", "_gently_", "`tol=1cm`"
_MARKUP_RE = re.compile(r"\*\*|__|`|(?<![\w*])[*_](?=\S)|(?<=\S)[*_](?![\w*])")
# a document's labels, which structure the request and ask nothing: "REQ-01:", "User story:",
# "Acceptance criteria:", "As an operator, I want"
_DOCUMENT_LABEL_RE = re.compile(r"(?m)(^|[.!?;\n]\s*)(?:(?:req|ac)[ -]?\d{1,3}[a-z]?\s*[:.)-]"
                                r"|(?:\d{1,2}:\d{2}(?::\d{2})?\s+)?(?:ep(?:isode)?|run|trial|seed|rollout|iter(?:ation)?)\s*#?\d{1,6}\s*[:)-]"
                                r"|\d{1,2}:\d{2}(?::\d{2})?\s*[-:]\s"
                                r"|(?:user story|story|acceptance criteria|ac|requirements|specification|summary|description|definition of done|"
                                r"expected (?:behaviou?r|result|outcome)|steps(?: to reproduce)?)\s*:"
                                r"|as an? [a-z][\w -]{0,30}?,?\s+(?=i want|i need|i'd like|we want|we need))\s*", re.IGNORECASE)
# a bug report's "Current behaviour: <what happens> (should not happen[, <request>])": a
# prohibition of what happens, or the request said beside it; without the note, only what was seen
_CURRENT_BEHAVIOUR_RE = re.compile(r"\b(?:current|actual|observed) behaviou?r\s*:\s*((?:[^.;\n()]|\.(?=\d))*?)\s*"
                                   r"(?:\(\s*should(?:n'?t| not) happen(?:\s*[,;:]\s*([^)]*))?\)|(?=[.;\n]|$))", re.IGNORECASE)


def _current_behaviour(m: re.Match) -> str:
    said, request = m.group(1), m.group(2)
    if request:
        # ("passes within 5 cm of the cupboard (should not happen, keep at least 25 cm away)": from it)
        thing = re.search(r"\b(the (?:cupboard|cabinet|shelf|closet))\b", said, re.IGNORECASE)
        if thing and re.search(r"\baway\b", request) and not re.search(r"\b(?:from|of)\b", request):
            request = f"{request} from {thing.group(1)}"
        return request
    # (only a bound said with its number reads as one: "moves faster than 60 cm/s"; "rolls to about
    # 60 degrees" says what was seen, which the expected behaviour bounds)
    bound = re.search(r"\b(?:faster|slower|more|less|higher|lower|further|farther|closer|beyond|above|below|over|under|"
                      r"past|within)\b(?: than)?\s+\d", said, re.IGNORECASE)
    return f"never {said}" if "(" in m.group(0) and bound else " "


# what a document says is not asked, or why: "Out of scope: cycle time.", "Rationale: the hinge is a pinch point."
_NOT_ASKED_SPAN_RE = re.compile(r"\b(?:out of scope|not in scope|non[ -]?goals?|rationale|environment|hardware|platform|"
                                r"background|context|stakeholders?|priority|severity|assignee|labels?|justification|motivation|"
                                r"business(?: value| case| reason| context)?|why)\s*:"
                                r"(?:[^\n.;!?]|\.(?=\d))*",
                                re.IGNORECASE)
# a label that numbers what follows: "Step two: throw it", "Condition 1: the tilt shall not ...", "First, ..."
ENUMERATED_LABEL_RE = re.compile(r"(?m)(^|[.!?;:\n(]\s*)(?:(?:step|condition|rule|item|point|requirement|clause|part|stage|phase) "
                                 r"(?:\d{1,2}|one|two|three|four|five|six|seven|eight|nine|ten|[ivx]{1,4}|[a-h])\s*[:.)-]"
                                 r"|(?:first(?:ly)?|second(?:ly)?|third(?:ly)?|then|next|finally|lastly|after that|afterwards)"
                                 r"\s*[,:])\s*", re.IGNORECASE)
# a number in words with its digits in brackets, a drafter's habit: "two (2) centimetres", "twenty-five (25)"
_WORDS_THEN_DIGITS_RE = re.compile(r"\b(?:(?:" + "|".join(sorted({w for k in NUMBER_WORDS for w in k.split()}, key=len, reverse=True))
                                   + r"|and|one[ -]half|hundred)[ -]*)+\((\d+(?:\.\d+)?)\)", re.IGNORECASE)
# a number said digit by digit, a radio habit: "one-five centimetres" (15), "two-five-zero", "niner" (9)
_DIGIT_OF = {"zero": "0", "one": "1", "two": "2", "three": "3", "four": "4", "five": "5", "six": "6", "seven": "7",
             "eight": "8", "nine": "9", "niner": "9"}
_DIGIT_ALT = "|".join(_DIGIT_OF)
# (said with spaces, "three zero seconds", "two zero degrees", the digits run up to a unit; "zero
# decimal three metres" is 0.3)
_DIGIT_WORDS_RE = re.compile(r"\b(?:" + _DIGIT_ALT + r")(?:-(?:" + _DIGIT_ALT + r"))+\b|\bniner\b|"
                             r"\b(?:" + _DIGIT_ALT + r")(?: (?:" + _DIGIT_ALT + r"))+(?= (?:centimet|millimet|met(?:er|re)|cm\b|mm\b|m\b|"
                             r"seconds?\b|secs?\b|s\b|degrees?\b|deg\b|minutes?\b|inch))", re.IGNORECASE)
_DECIMAL_SAID_RE = re.compile(r"\b(" + _DIGIT_ALT + r") decimal (?=(?:" + _DIGIT_ALT + r")\b)", re.IGNORECASE)
# a number in words with hundreds or thousands: "two hundred and fifty" (250), "eight thousand" (8000)
_SMALL_NUMBERS = {w: int(v) for w, v in NUMBER_WORDS.items() if " " not in w and float(v).is_integer() and v < 100 and w != "dozen"}
_COMPOUND_NUMBER_RE = re.compile(r"\b(?:(?:a|" + "|".join(sorted(_SMALL_NUMBERS, key=len, reverse=True)) + r")[ -]+)*?"
                                 r"(?:a|" + "|".join(_SMALL_NUMBERS) + r")[ -]+(?:hundred|thousand)\b"
                                 r"(?:[ -]+(?:and[ -]+)?(?:" + "|".join(sorted(_SMALL_NUMBERS, key=len, reverse=True)) +
                                 r"|hundred|thousand)\b)*", re.IGNORECASE)


def _compound_number(m: re.Match) -> str:
    total = current = 0
    for word in re.split(r"[ -]+", m.group(0).lower()):
        if word == "hundred":
            current = (current or 1) * 100
        elif word == "thousand":
            total, current = total + (current or 1) * 1000, 0
        elif word in _SMALL_NUMBERS:
            current += _SMALL_NUMBERS[word]
        elif word == "a":
            current += 1
    return str(total + current)


# a decimal said in words: "one point five metres a second", "point three" (0.3)
_DIGIT_WORD_ALT = "zero|oh|nought|one|two|three|four|five|six|seven|eight|nine"
_SPOKEN_DECIMAL_WORDS_RE = re.compile(r"\b(?:(" + "|".join(sorted(_SMALL_NUMBERS, key=len, reverse=True)) + r"|oh|nought) )?point"
                                      r"((?: (?:" + _DIGIT_WORD_ALT + r"))+)\b", re.IGNORECASE)


def _spoken_decimal(m: re.Match) -> str:
    whole = m.group(1).lower() if m.group(1) else "zero"
    digits = "".join(_DIGIT_OF.get(w, "0") for w in m.group(2).lower().split())
    return f"{_SMALL_NUMBERS.get(whole, 0)}.{digits}"


# a number word heard as its homophone before a unit: "within too centimetres", "in for seconds"
_HOMOPHONE_NUMBER_RE = re.compile(r"\b(within|under|below|than|about|around|at most|at least|in|by|max|maximum|minimum|of) "
                                  r"(too|to|for)(?= (?:centimet|millimet|met(?:er|re)|cm\b|mm\b|inch|seconds?\b|degrees?\b|minutes?\b))",
                                  re.IGNORECASE)


# "shall not, at any time, be raised": the aside between a negated verb and what it negates is not a clause break
_NEGATION_ASIDE_RE = re.compile(r"\b((?:shall|must|should|may|will|can|is|are|does|do)(?: not|n't)),\s*"
                                r"(at any (?:time|point|moment)|ever|at all|under any circumstances?|in any case|"
                                r"whilst grasped|while (?:grasped|held|carried))\s*,\s*", re.IGNORECASE)
# "upon release, its speed shall not exceed 5 cm/s": when it is let go is part of what follows
_RELEASE_LEAD_RE = re.compile(r"\b(?:(?:up)?on|at|during|when|after) (release|releasing|letting go|let go|drop(?:ping)?|"
                              r"(?:it is|it's) (?:released|let go))\s*,\s*", re.IGNORECASE)
# a reason, to the end of its sentence
_REASON_SPAN_RE = re.compile(r"\b" + REASON_WORDS + r"[^.;!?\n]*", re.IGNORECASE)
# a word or phrase said twice over a comma: "to, to put", "on the, on the marked pad", "at least, at least 8 cm"
_STUTTER_RE = re.compile(r"\b((?:[\w']+\s+){0,3}[\w']+),\s+\1\b", re.IGNORECASE)
# an interjection between commas: "don't go past, oh, thirty centimetres", "no faster than, let me see, 0.2 m/s"
_INTERJECTION_RE = re.compile(r",\s*(?:oh|ooh|um+|uh+|er+m?|ah+|hmm+|let me see|let me think|let's see|you know|say|let's say|what|like|"
                              r"mind you|dear|love|folks|mate)\s*,", re.IGNORECASE)
_CLAUSE_LEAD_RE = re.compile(r"\s*(?:no|not|never|don'?t|and|but|then|so|actually|wait|keep|also|just|yeah|yes|okay|ok)\b",
                             re.IGNORECASE)
# a hesitation sound anywhere, as speech-to-text writes it: "keep it under uh twelve centimetres"
_FILLER_RE = re.compile(r"(?<![\w'])(?:um+|uh+|uhm+|erm+|er|hmm+)(?![\w'])\s*,?", re.IGNORECASE)
# two to four words said twice with no comma between, as dictation runs on: "it takes it takes forever"
_DICTATED_STUTTER_RE = re.compile(r"\b((?:[a-z']+\s+){1,3}[a-z']+)\s+\1\b", re.IGNORECASE)
# one short word said twice: "that's that's fine", "it it went up"
_DICTATED_WORD_TWICE_RE = re.compile(r"\b(it's|that's|it|the|we|you|can|i|is|to|and|so|a|uh)\s+\1\b", re.IGNORECASE)
# abbreviations whose dot ends no sentence ("approx. 20 s", "e.g. 5 cm")
# (and a unit's: "6 in. to the right", "3 ft. up", where the sentence goes on in lower case)
_ABBREVIATION_DOT_RE = re.compile(r"\b(approx|ca|circa|vs|esp|incl|e\.g|i\.e|(?<=\d )(?:in|ft|sec|min|deg)(?=\.(?-i: [a-z])))\.",
                                  re.IGNORECASE)


# a paper's cross-references, which hold section and figure numbers, not thresholds: "(cf. Sec. 3.1)",
# "(see Fig. 4b)", "[12]", "(Smith et al., 2020)"
_CITATION_RE = re.compile(r"\(\s*(?:cf\.?|see|e\.g\.,?|as in)?\s*(?:(?:sec(?:tion)?|fig(?:ure)?|ref|eq(?:uation)?|table|app(?:endix)?|"
                          r"alg(?:orithm)?|chap(?:ter)?)s?\.?\s*[\[(]?[\w.]+[\])]?(?:\s*(?:,|and|&)\s*[\[(]?[\w.]+[\])]?)*|"
                          r"[A-Z][a-z]+(?: et al\.?| and [A-Z][a-z]+)?,? (?:19|20)\d\d[a-z]?)\s*\)|\[\d+(?:\s*[,-]\s*\d+)*\]|"
                          r"\b(?:cf\.?|see|in) (?:sec(?:tion)?|fig(?:ure)?|ref|eq|table|app(?:endix)?)s?\.?\s*\[?\d[\w.]*\]?", re.IGNORECASE)
# emoji and pictographs carry tone, not requests
_EMOJI_RE = re.compile("[\U0001F000-\U0001FAFF\u2600-\u27BF\u2B00-\u2BFF\uFE0F\u200D]+")
# "25 cm-ish", "down-ish": about that
_ISH_RE = re.compile(r"(?<=[\w°])-ish\b|(?<=\d)ish\b", re.IGNORECASE)
# a sentence said to someone else by name, about nothing of the task: "Mia, shoes on please.",
# "Sam, put that down!" (said to the robot, or of the scene, it stays: "Franka, put the cube down")
_VOCATIVE_RE = re.compile(r"(?:^|(?<=[.!?]))(\s*)([A-Z][a-z]{1,15})\s*[,!]\s*([^.!?\n]*[.!?]*)")
TASK_WORD_RE = re.compile(r"\b(?:cube|block|box|object|gripper|claw|hand|fingers|arm|robot|pad|cupboard|table|spot|mark|"
                           r"speed|fast|slow|high|low|height|tilt|upright|drop|throw|toss|place|put it|lift|carry|"
                           r"degrees?|cm|mm|seconds?|inch\w*|feet|foot|(?:centi|milli)?met(?:er|re)s?)\b|\d", re.IGNORECASE)
_NOT_A_NAME = frozenset("ok okay please yes no well now so hey hi hello right alright oh also then first next finally "
                        "sorry thanks great good nice look listen wait actually basically chat guys folks remember note "
                        "again and but or".split())


_ADDRESSEES = frozenset("team all everyone everybody folks guys boss sir madam".split())


def _said_to_someone_else(m: re.Match) -> str:
    name, rest = m.group(2), m.group(3)
    if name.lower() not in _ADDRESSEES and (name.lower() in _NOT_A_NAME or name.lower() in spelling.vocabulary()):
        return m.group(0)
    # ("Priya, put the cube on the pad": the person the request is addressed to)
    return m.group(1) + rest if TASK_WORD_RE.search(rest) else m.group(1)


# a message's greeting and signature: "Hi Carlos,", "Hello all!", "Thanks, Sarah", "Best regards, Will"
_GREETING_RE = re.compile(r"(?:^|(?<=[.!?\n]))\s*(?:hi|hello|hey|hiya|dear|greetings|good (?:morning|afternoon|evening)|morning)"
                          r"(?: there)?\s+(?:[A-Z][a-z]{1,15}|all|team|everyone|folks|guys|sir|madam)\s*[,!:]", re.IGNORECASE)
_SIGNATURE_RE = re.compile(r"(?<=[,.!?;\n])\s*(?:many thanks|thanks(?: again)?|thank you|cheers|best(?: regards| wishes)?|(?:kind |warm )?regards|"
                           r"sincerely|yours(?: truly| sincerely)?)\s*[,!.]?\s*(?-i:[A-Z][a-z]{1,15}(?: [A-Z][a-z]{1,15})?)?\s*[.!]?\s*$",
                           re.IGNORECASE)


# a phrase broken off and said again: "no more than— Sam, put that down! —no more than ten degrees"
_INTERRUPTED_RE = re.compile(r"\b((?:\w+ ){0,3}\w+)\s*[\u2014\u2013]\s*[^\u2014\u2013]{1,80}?[\u2014\u2013]\s*\1\b", re.IGNORECASE)
# "SLOW. IT. DOWN.": one sentence said a word at a time
_WORD_BY_WORD_RE = re.compile(r"(?:(?<![\w.])[A-Za-z']+[.!]+[ \t]+){2,}[A-Za-z']+(?=[.!]|\s*$)")


# a paper's LaTeX ("$\\leq$ \\SI{0.2}{m/s}", "$10^\\circ$", "$\\pm$1.5\\,cm"): the symbols and units it typesets
_LATEX = ((r"\\(?:SI|qty)\s*\{([^{}]*)\}\s*\{([^{}]*)\}", r"\1 \2"), (r"\\(?:num|text|textrm|mathrm|mbox|emph|textit|textbf)\s*\{([^{}]*)\}", r"\1"),
          (r"\^\s*\{?\s*\\circ\s*\}?|\\(?:degree|textdegree)\b(?:\{\})?", "°"), (r"\\(?:leq|le|leqslant)\b", "≤"),
          (r"\\(?:geq|ge|geqslant)\b", "≥"), (r"\\pm\b", "±"), (r"\\(?:times|cdot)\b", "x"), (r"\\%", "%"),
          (r"\\[,;:!]|\\ |~", " "), (r"\$", " "), (r"\\(?:approx|sim)\b", "about"))
_LATEX_RE = re.compile(r"\\[A-Za-z]+|\$|\^\s*\{?\s*\\circ")


def _latex_as_text(text: str) -> str:
    if not _LATEX_RE.search(text):
        return text
    for pattern, replacement in _LATEX:
        text = re.sub(pattern, replacement, text)
    return re.sub(r"[ \t]+", " ", text)


# a duration in two units, "1 minute 30 seconds", and a clock's "1:30" after a time word: its seconds
_DURATION_RE = re.compile(r"\b(\d+(?:\.\d+)?)\s*(?:minutes?|mins?)\s*(?:and\s+)?(\d+(?:\.\d+)?)\s*(?:seconds?|secs?|s)\b", re.IGNORECASE)
_CLOCK_TIME_RE = re.compile(r"\b((?:within|in|under|finish within|timer|time limit|deadline|limit|clock)\s*:?\s*)(\d{1,2}):([0-5]\d)\b"
                            r"(?!\s*(?:am|pm|h\b|o'?clock))", re.IGNORECASE)


def split_clauses(text: str, feedback: bool = False) -> list[str]:
    # (a pasted YAML block or JSON object parsed, client code said as its fields)
    text = bracketed_context_removed(program_code_as_words(structured_as_lines(homophones_undone(chat_edits_applied(text)))))
    text = places_carried(topics_carried(quoted_rules_unwrapped(text)))
    text = feedback_forms_as_words(text) if feedback else text
    text = text if feedback else illustrations_removed(past_reports_removed(text))
    text = bare_bounds_in_key_units(notation_as_words(code_as_words(tables_as_lines(form_fields_as_lines(scaffolding_as_lines(
        pddl_as_words(logic_as_words(temporal_logic_as_words(_latex_as_text(text))))))))))
    text = _ABBREVIATION_DOT_RE.sub(lambda m: m.group(1).replace(".", ""), text)
    text = _WORD_BY_WORD_RE.sub(lambda m: re.sub(r"[.!]+", "", m.group(0)), text)
    text = _ISH_RE.sub("", _EMOJI_RE.sub(" ", _CITATION_RE.sub(" ", text)))
    text = _INTERRUPTED_RE.sub(r"\1", text)
    text = _SIGNATURE_RE.sub("", _GREETING_RE.sub(" ", text))
    text = _VOCATIVE_RE.sub(_said_to_someone_else, text)
    # a list's markers and a heading's hashes are layout, not numbers: "2. Lift it to 12 cm", "(ii) ..."
    text = _CURRENT_BEHAVIOUR_RE.sub(_current_behaviour, text)
    text = _MARKUP_RE.sub("", text)
    text = LIST_MARKER_RE.sub("", text)
    text = INLINE_ENUMERATOR_RE.sub("", text)
    text = INLINE_LIST_NUMBER_RE.sub(r"\1", text)
    text = _DOCUMENT_LABEL_RE.sub(r"\1", text)
    text = _NOT_ASKED_SPAN_RE.sub(" ", text)
    text = _WORDS_THEN_DIGITS_RE.sub(r"\1", text)
    text = _SPOKEN_DECIMAL_WORDS_RE.sub(_spoken_decimal, _DECIMAL_SAID_RE.sub(r"\1 point ", text))
    text = _COMPOUND_NUMBER_RE.sub(_compound_number, text)
    text = _HOMOPHONE_NUMBER_RE.sub(lambda m: f"{m.group(1)} {'4' if m.group(2).lower() == 'for' else '2'}", text)
    text = _DIGIT_WORDS_RE.sub(lambda m: "".join(_DIGIT_OF[d.lower()] for d in re.split(r"[- ]", m.group(0))), text)
    text = numbers_taken_back(text)
    # (before what starts a clause of its own the comma stays: "no tossing, uh, no, actually, keep it")
    text = _INTERJECTION_RE.sub(lambda m: ", " if _CLAUSE_LEAD_RE.match(text, m.end()) else " ", text)
    text = re.sub(r"[ \t]{2,}", " ", _FILLER_RE.sub(" ", text))
    for _ in range(3):      # "what I want, what I want, what I want is"; dictated: "can we can we cap it"
        text = _STUTTER_RE.sub(r"\1", text)
        text = _DICTATED_STUTTER_RE.sub(r"\1", text)
        text = _DICTATED_WORD_TWICE_RE.sub(r"\1", text)
    text = clauses_taken_back(text, feedback)
    # "in 10-15 seconds, tops": the range's bound said after it
    text = RANGE_THEN_BOUND_RE.sub(r"at most \1", text)
    # "and tilt, max twenty degrees": a quantity named, then its bound
    text = re.sub(r"\b(tilt|speed|height|lift|deadline|time limit|time)\s*,\s*(?=(?:max(?:imum)?|min(?:imum)?|at most|at least|under|"
                  r"below|no more than|up to|tops)\b)", r"\1 ", text, flags=re.IGNORECASE)
    text = ENUMERATED_LABEL_RE.sub(r"\1", text)
    text = _NEGATION_ASIDE_RE.sub(r"\1 \2 ", text)
    text = _RELEASE_LEAD_RE.sub(r"on \1 ", text)
    text = terse_notes_as_words(text)
    text = purposes_removed(key_values_as_words(_flattened_snippet(text)), feedback)
    # a reason runs to the end of its sentence: "because the shelf is low and it nearly hit it" is one clause
    text = _REASON_SPAN_RE.sub(lambda m: re.sub(r",?\s+(?:and|but)\s+|,\s*", " & ", m.group(0)), text)
    # "keep the gripper and the cube away from the cupboard": one subject, not two clauses
    text = re.sub(r"\b((?:the |both )?(?:gripper|hand|claw|arm|robot|fingers|end[ -]effector|manipulator|ee)) and "
                  r"((?:the )?(?:cube|block|object))\b", r"\1 & \2", text, flags=re.IGNORECASE)
    # "add a speed cap + remove the max height": a plus between two requests joins clauses, not a subject
    text = re.sub(r"\s+\+\s+(?=(?:add|remove|drop|make|set|raise|lower|keep|increase|decrease|cut|loosen|tighten|relax|"
                  r"allow|forbid|change|put|lift|slow|speed)\b)", ", and ", text, flags=re.IGNORECASE)
    # "carry it up at least 12 cm": the height it is carried at
    text = re.sub(r"\b((?:carr|lift)\w*) (it|the cube|the block) up (?=at least|at most|to\b|by\b|no |about|around|\d)",
                  r"\1 \2 ", text, flags=re.IGNORECASE)
    # "consistent with clauses 2 and 3": a document's cross-reference, not numbers
    text = re.sub(r"\b(clauses?|sections?|items?|requirements?|paragraphs?) \d+(?:\s*(?:,|and|&|to|-)\s*\d+)*\b", r"\1",
                  text, flags=re.IGNORECASE)
    # "speed_limit 0.25 -> 0.4": the value changed to the one after the arrow
    text = re.sub(r"(?<![\w.])\d+(?:\.\d+)?\s*(?:[a-z/°]+\s*)?(?:->|→|=>)\s*(?=\d)", "", text)
    # "speed_limit 0.4", "deadline: 8": a schema name and its value, in the schema's unit when none is said
    text = _SCHEMA_VALUE_RE.sub(lambda m: f"{m.group(1)}: {m.group(2)} {key_unit(m.group(1).lower().replace('_', ' '))}", text)
    text = re.sub(r"\s*(?:->|→|=>)\s*", " to ", text)
    text = re.sub(r"\b(twenty|thirty|forty|fifty|sixty|seventy|eighty|ninety)-(one|two|three|four|five|six|seven|eight|nine)\b",
                  r"\1 \2", text, flags=re.IGNORECASE)
    text = NUMWORD_I_RE.sub(lambda m: str(NUMBER_WORDS[m.group(1).lower()]),
                            _fractions_as_numbers(text))     # "a dozen centimetres" (after "two and a half")
    # "no lower than five centimetres nor higher than twelve": a bound's number, its unit said before
    text = _BARE_NUMWORD_RE.sub(lambda m: str(NUMBER_WORDS[m.group(1).lower()]), text)
    text = _UNIT_SAID_BEFORE_RE.sub(r"\1\3 \2", text)
    text = numbers_taken_back(text)     # (again, for numbers said in words: "thirty sec- no, forty seconds")
    text = defaults_as_numbers(range_units_once(parts_of_units_as_numbers(text)))      # "10 cm to 15 cm"; "half the default speed"
    for rx, replacement in PHRASE_REWRITES:
        text = rx.sub(replacement, text)
    text = _DURATION_RE.sub(lambda m: f"{float(m.group(1)) * 60 + float(m.group(2)):g} seconds", text)
    text = _CLOCK_TIME_RE.sub(lambda m: f"{m.group(1)}{int(m.group(2)) * 60 + int(m.group(3))} seconds", text)
    text = _fractions_as_numbers(RANGE_AND_RE.sub(r"\1 to ", text))     # "between 5 and 8 cm" is one range, not two clauses
    parts = [p.strip(" \t-*:\"'()") for p in SPLIT_RE.split(text.replace("\u2019", "'"))]
    return [p for p in parts if p and p.strip()]


# a config file's "key: value" or "key=value" (one per line, or split by ";", "|" or ","): its goal
# keys and flags said as words ("region=front": the front half; "upright=true": keep it upright;
# "toss=forbidden": no toss); a key with a number ("max_v: 20cm/s") reads as its words already
_KV_RE = re.compile(r"(?P<lead>^|[\n;|,]|\s{2,})\s*(?P<key>[A-Za-z][\w -]{0,30}?)\s*(?:=|:)\s*(?P<value>(?:[^\n;|,=:.]|\.(?=\d))*?)\s*(?=$|[\n;|,]|\.(?!\d))")
_GOAL_KEYS = re.compile(r"^(?:goal|target|dest(?:ination)?|region|side|place|place region|mode|task|where|"
                        r"table half|half|placement|objective)$", re.IGNORECASE)
_TRUE_VALUES = ("true", "yes", "on", "required", "enabled", "1", "y")
_FALSE_VALUES = ("false", "no", "off", "forbidden", "disabled", "not allowed", "0", "n", "none")
_REMOVED_VALUE_RE = re.compile(r"^\W*(?:\[\s*x?\s*\]\s*)?(?:remove[ds]?|delete[ds]?|drop(?:ped)?|unchecked|not required|not needed|"
                               r"n/?a|\[\s*\])\W*$")
_REMOVE_KEY_RE = re.compile(r"^(?:remove|delete|drop|disable|removed|dropped)$")


def _kv_as_words(m: re.Match) -> str:
    key, value = m.group("key").strip(), m.group("value").strip()
    words = re.sub(r"[_-]+", " ", key).strip().lower()
    v = re.sub(r"[_-]+", " ", value).lower()
    if _GOAL_KEYS.match(words) and len(v.split()) <= 3:     # (a value, not a sentence)
        side = re.search(r"\b(left|right|front|back)\b", v)
        if side:
            return m.group("lead") + f" put it on the {side.group(1)} half of the table "
        if re.search(r"\b(?:cupboard|toss\w*|throw\w*)\b", v):
            return m.group("lead") + " toss it into the cupboard "
        if re.search(r"\b(?:pad|target|spot|mark\w*)\b", v):
            return m.group("lead") + " place it on the pad "
        return m.group(0)
    if re.match(r"^[+-]?(?:\d|\.\d)", v):      # "speed_limit=0.4", "max_excursion_left=0.2m": its words
        if re.fullmatch(r"[+-]?(?:\d+(?:\.\d+)?|\.\d+)", v):
            unit = key_unit(words)     # a bare number in the unit the key names ("timeout_s", "tilt_deg")
            words = key_without_unit(words)
            return m.group("lead") + f" {words} {value}{' ' + unit if unit else ''} "
        return m.group("lead") + f" {words} {value} "
    if v in _TRUE_VALUES:
        return m.group("lead") + f" {words} "
    permission = re.match(r"^(?:allow|permit|enable|can)\s+(.+)$|^(.+?)\s+(?:allowed|ok|permitted|enabled)$", words)
    if permission and (v in _FALSE_VALUES or v in _TRUE_VALUES):      # "allow_toss = false": no tossing
        what = permission.group(1) or permission.group(2)
        return m.group("lead") + (f" {what} is allowed " if v in _TRUE_VALUES else f" no {what} ")
    if v in _FALSE_VALUES or _REMOVED_VALUE_RE.match(v):
        # ("upright: false" in a form, "deadline: remove" in feedback: that rule is not wanted)
        return m.group("lead") + f" the {key_without_unit(words)} rule is not needed "
    if _REMOVE_KEY_RE.match(words):     # "remove: max_height"
        return m.group("lead") + f" the {v} rule is not needed "
    return m.group(0)


# a half-structured snippet inside prose: "keep_out: [left, 30cm]", "{goal: front, upright: 5deg}",
# "keep_out: {cupboard: {radius: 25cm}}", "`speed_limit: 0.05` (m/s)"
_SNIPPET_RE = re.compile(r"\w\s*[:=]\s*[\[{(]|[\[{]\s*\w+\s*[:=]")
_KEEP_OUT_SNIPPET_RE = re.compile(r"\bkeep[_ -]?out\s*[:=]\s*[\[{(]\s*(left|right|cupboard)\s*[,:]\s*(?:[\[{(]\s*)?"
                                  r"(?:(?:r|radius|boundary|dist(?:ance)?|y)\s*[:=]\s*)?(\d+(?:\.\d+)?\s*[a-z]*)\s*[\]})]+", re.IGNORECASE)


def _flattened_snippet(text: str) -> str:
    text = re.sub(r"(\d)\s*\(\s*(m/s|cm/s|mm/s|s|sec|min|cm|mm|m|deg|degrees)\s*\)", r"\1 \2", text)
    # "goal=cupboard (toss it in)": the value without its gloss
    text = re.sub(r"\b(goal|dest(?:ination)?|target)\s*([:=])\s*(\w+(?: half)?)\s*\([^()]{0,40}\)", r"; \1\2 \3", text,
                  flags=re.IGNORECASE)
    if not _SNIPPET_RE.search(text):
        return text
    text = _KEEP_OUT_SNIPPET_RE.sub(lambda m: f"; keep_out_{m.group(1).lower()}: {m.group(2)}", text)
    return re.sub(r"\s*[{}\[\]]+\s*", "; ", text)


def key_values_as_words(text: str) -> str:
    """``text`` with a config-style list's goal keys and flags as the words they stand for; prose,
    which has no such item, unchanged."""
    # "remove: upright, max_height": each item of the list removed
    text = re.sub(r"(?im)^(\s*(?:remove|delete|drop|disable)\s*[:=]\s*)([\w ]+(?:\s*,\s*[\w ]+)+)\s*$",
                  lambda m: "; ".join(f"remove: {item.strip()}" for item in m.group(2).split(",")), text)
    return _KV_RE.sub(_kv_as_words, text)


POINTING_IT_RE = re.compile(r"\b((?:keep|have|make|get|hold)\s+)it(\s+(?:point\w*|facing)\b)")
# "it went over the right half, stay off it": an avoid word's pronoun names the region said before
AVOIDED_PRONOUN_RE = re.compile(r"^\W*(it|that|there|this|them|those)\b")
REGION_WORDS = {"cupboard": "the cupboard", "left": "the left half", "right": "the right half"}


def _last_region(norm: str) -> str | None:
    found = [(m.start(), r) for r in REGIONS for m in RX[r].finditer(norm)]
    return max(found)[1] if found else None


def _resolve_avoided_pronoun(norm: str, region: str | None) -> str | None:
    """``norm`` with the pronoun an avoid word governs ("stay off it", "avoid that") replaced by the
    region named last before it, when the clause names no region of its own (None: nothing to do)."""
    if region is None or _last_region(norm) is not None:
        return None
    for m in RX["avoid"].finditer(norm):
        p = AVOIDED_PRONOUN_RE.match(norm[m.end():])
        if p:
            return norm[:m.end() + p.start(1)] + REGION_WORDS[region] + norm[m.end() + p.end(1):]
    return None


# "20 degrees off is too much, 10 at most": a bare number in a clause of its own, in the unit of the
# number said before it
_BARE_NUMBER_RE = re.compile(r"^(?:(?:but |and )?(?:never |not )?(?:go |going )?(?:at most|at least|no more than|no less than|max(?:imum)?|up to|under|below|"
                             r"over|above|just|only|within|say|make it|give it|allow|try|go with|use|let'?s say|"
                             # "..., and the limit should be 8": the bound of what the clause before was about
                             r"(?:the |its |that )?(?:limit|bound|threshold|cap|maximum|max|allowance|tolerance)"
                             r"(?: should| must| has to| needs to| ought to| could| can)? (?:be|is|at|of|to)(?: at most| at| under)?) )?"
                             r"(\d+(?:\.\d+)?|\.\d+)"
                             r"(?: (?:at most|at least|max(?:imum)?|tops|or less|or more|at the most|then|instead|"
                             r"(?:is|would be|'s|are) (?:fine|ok|okay|enough|plenty|good)))?\W*$")


# a clause that only says a number again, with its unit or without ("Fifteen degrees.", "Eight.")
_ECHO_RE = re.compile(r"^(\d+(?:\.\d+)?|\.\d+)(?:\s*(?:[a-z°/]+)(?:\s+(?:a|per)\s+(?:second|sec))?)?"
                      r"(?:\s+(?:mind|only|then|please|that's all|that is all|remember))?\W*$")


_QUANTITY_WORDS = {"speed": r"slow\w*|fast\w*|quick\w*|speed", "dist": r"high\w*|low\w*|height|lift\w*",
                   "angle": r"tilt\w*|upright|lean\w*|angle", "time": r"time|deadline|longer|shorter|sooner"}


def _names_other_quantity(norm: str, unit: str | None) -> bool:
    """Whether a clause names a quantity, with no number, other than the one ``unit`` measures."""
    if not unit:
        return False
    of_unit = unit_kind(unit)
    named = {q for q, words in _QUANTITY_WORDS.items() if re.search(r"\b(?:" + words + r")\b", norm)}
    return bool(named) and of_unit not in named


def clause_texts(text: str, feedback: bool = False) -> list[str]:
    """The clauses of ``text``, each with the pronouns it borrows from the clauses before resolved
    (a resolved clause is given normalized)."""
    out = []
    region = None
    gripper_said = False
    unit = None
    numbers_said: set[float] = set()
    for raw in split_clauses(text, feedback):
        norm = normalize(raw)
        echo = _ECHO_RE.match(norm)
        word = norm.strip(" .!,")
        if (echo and float(echo.group(1)) in numbers_said) or NUMBER_WORDS.get(word, -1.0) in numbers_said:
            continue                # "no faster than 0.2 metres a second. Point two.": said again
        numbers_said.update(float(x) for x in re.findall(r"(?<![\w.])(\d+(?:\.\d+)?|\.\d+)", norm))
        bare = _BARE_NUMBER_RE.match(norm)
        if bare and unit:
            raw = norm = norm[:bare.end(1)] + f" {unit}" + norm[bare.end(1):]
        said = NUM_UNIT_RE.findall(norm)
        # (a clause that names another quantity without a number ends the unit's reach: "12 seconds,
        # and slower too, like 0.2" is a speed)
        unit = said[-1][1] if said else None if _names_other_quantity(norm, unit) else unit
        # "don't go over to the left side, ..., not past 30 cm from the middle": the side said before
        if region in ("left", "right") and _FROM_MIDDLE_RE.search(norm) and not re.search(r"\b(?:left|right)\b", norm):
            raw = norm = norm + f" to the {region}"
        resolved = _resolve_avoided_pronoun(norm, region)
        if resolved is not None:
            raw = norm = resolved
        region = _last_region(norm) or region
        # "the gripper keeps twisting, keep it pointing down": what points down is the gripper
        if gripper_said and not RX["gripper"].search(norm) and POINTING_IT_RE.search(norm):
            raw = norm = POINTING_IT_RE.sub(r"\1the gripper\2", norm, count=1)
        gripper_said = bool(RX["gripper"].search(norm))
        out.append(raw)
    return out


@dataclass
class Hit:
    """One primitive a clause asks for."""
    primitive: str
    phrase: str
    params: dict = field(default_factory=dict)      # explicit values (override)
    scale: dict = field(default_factory=dict)       # multiplicative factors ("weight" or a param)
    mention: bool = True                            # False: only a number/comparative refined it
    delta: dict = field(default_factory=dict)       # additive changes of the current value ("two more seconds")


@dataclass
class Clause:
    """One clause as read: its text, the terms it asks for, and what of it nothing explains."""
    text: str                # original text
    norm: str                # normalized text
    hits: list[Hit] = field(default_factory=list)
    intents: list[tuple[str, str]] = field(default_factory=list)    # ("flip"|"toss"|"fast", phrase)
    numbers_unassigned: list[str] = field(default_factory=list)
    filler: bool = False
    not_understood: list[str] = field(default_factory=list)   # content words no pattern behind its terms explains
    permits: bool = False    # "it's fine if it tilts": its constraints without a number are allowances


def negated_before(norm: str, pos: int) -> bool:
    """A negation before ``pos`` in its part of the clause ("there are no rules: put it on the left
    half": the negation ends at the colon)."""
    start = max(norm.rfind(":", 0, pos), norm.rfind(" - ", 0, pos)) + 1
    return bool(NEG_RE.search(norm[start:pos]))


def negated_within(norm: str, pos: int, words: int = NEG_REACH_WORDS) -> bool:
    """A negation at most ``words`` words before ``pos`` ("don't lift it higher than", "don't go to
    the right side"): one that governs what stands at ``pos``."""
    negs = list(NEG_RE.finditer(norm, 0, pos))
    if not negs:
        return False
    gap = len(norm[negs[-1].end():pos].split())
    # "don't go faster than 0.15 m/s or higher than 9 cm", "don't lift it above 10 cm or move it
    # faster than 0.2 m/s": the negation governs each item of the "or"
    if re.search(r"\bor\b(?:\s+\S+){0,4}\s*$", norm[negs[-1].end():pos]) and gap <= 3 * words:
        return True
    return gap <= words


def content_words(norm: str) -> list[str]:
    return [w for w in re.findall(r"[a-z][a-z']*", norm) if w not in STOPWORDS and len(w) > 1]


# What a request looks like, whatever it asks for: an imperative (its first word a verb's base
# form: "take a photo", "sing"), a modal or a wish ("the robot must beep", "I'd like a photo", "can
# you wave?"), or a sentence about the task's things or numbers ("the cube glows at the end"). A
# clause with nothing read in it that has none of these forms (a remark about the weather, praise,
# a fragment) asks nothing and is not reported.
_REQUEST_FORM_RE = re.compile(
    r"\b(?:must|mustn'?t|shall|should|shouldn'?t|needs? to|has to|have to|got to|gotta|ought to|"
    r"wants? (?:it|you|the robot|the arm|him|her|them) to|i want|we want|i need|we need|i'?d (?:like|love|want|prefer)|"
    r"i would (?:like|love|prefer)|would be (?:nice|great|good|cool|lovely|ideal|better)|"
    r"(?:can|could|would|will) (?:you|it|the robot|we)\b|make sure|ensure|don'?t|do not|never)\b|"
    # a specification's passive: "a report of each run is emailed to me", "the torques were to be logged"
    + SPEC_PASSIVE + r"|"
    # something done at a point of the task: "a notification goes to the team when complete"
    r"\b(?:when (?:complete|completed|done|finished)|after (?:each|every) (?:run|episode|trial)|at the end of (?:the|each|every) "
    r"(?:run|episode|trial|task))\b|"
    # a configuration's item ("led_color=green") and an activity beside the task ("while also turning the lights off")
    r"\w\s*[=:]\s*\w|^\W*(?:while|and|also|plus|then)\s+(?:also\s+)?\w+ing\b")
# verbs that open a formula rather than a request: "hope that makes sense", "thank you", "watch this"
_VERB_FORMULAE = frozenset("hope thank thanks excuse pardon forgive bless wish guess imagine remember note notice watch "
                           "look listen see mind hang hold wait welcome enjoy cheer love".split())


@functools.lru_cache(maxsize=4096)
def _verb_lemmas(word: str) -> tuple[str, ...] | None:
    """The base forms ``word`` has as a verb (None when the word list is not installed)."""
    try:
        from lemminflect import getAllLemmas
    except ImportError:
        return None
    return getAllLemmas(word).get("VERB", ())


def looks_like_request(norm: str) -> bool:
    """Whether a clause has the form of a request (see above); True when that cannot be told."""
    if _REQUEST_FORM_RE.search(norm) or TASK_WORD_RE.search(norm):
        return True
    m = re.match(r"[a-z']+", FILLER_RE.sub("", norm).strip())
    if not m or m.group(0) in _VERB_FORMULAE:
        return False
    word = m.group(0)
    lemmas = _verb_lemmas(word)
    if lemmas is None:
        return True
    # the verb's base form, or its -ing form leading an activity ("turning the lights off after")
    return word in lemmas or word.endswith("ing") and bool(lemmas) and not set(lemmas) & _VERB_FORMULAE


# What was seen rather than asked for: a clause whose first verb is in the past ("it swung out to
# the right", "cube raised to 31 cm in run 4", "lifted to 40 cm for no reason"), its subject the
# scene's things, or in an instruction anyone ("the TA marked us down"). A modal, a present verb or
# an imperative before it makes it something else; "was supposed to", "wanted" are wishes.
_DETERMINERS = frozenset("the a an this that its my our their his her your".split())
_SUBJECT_WORDS = _DETERMINERS | frozenset("it they i we you he she "
                           "arm gripper robot hand claw cube block box part object ee tcp tip effector end "
                           "fingers policy placement release run episode trial".split())
_AUXILIARIES = frozenset("is are am be been shall must will can should would could may might do does don't doesn't "
                         "has have need needs ought gets get won't can't shouldn't mustn't isn't aren't let's".split())
_PAST_AUXILIARIES = frozenset("was were wasn't weren't had did didn't".split())
_WISH_PAST_RE = re.compile(r"\b(?:was|were) (?:supposed|meant|required|asked|told|to be)\b|\b(?:wanted|hoped|expected)\b")
# forms that are more often something else here: "left half", "it's set", "the cube's bent edge"
_NOT_PAST_HERE = frozenset("left right set cut put let hit read spread shut quit done".split())


@functools.lru_cache(maxsize=4096)
def _past_form(word: str) -> bool:
    """Whether ``word`` is a verb's simple past or past participle ("raised", "swept", "came")."""
    if word in _NOT_PAST_HERE:
        return False
    try:
        from lemminflect import getAllLemmas, getInflection
    except ImportError:
        return False
    return any(word in getInflection(lemma, tag="VBD") or word in getInflection(lemma, tag="VBN")
               for lemma in getAllLemmas(word).get("VERB", ()) if lemma != word)


def describes_what_happened(norm: str, any_subject: bool = False) -> bool:
    """Whether a clause says what happened in a run (see above) rather than asking for something."""
    if _WISH_PAST_RE.search(norm) or any_subject and _REQUEST_FORM_RE.search(norm):
        return False
    if PAST_DESCRIPTION_RE.match(norm):
        return True
    # (after a label: "non-conformance: cube raised to 31 cm", "run 6 - lifted to 40 cm")
    body = re.sub(r"^[^:]{0,30}:\s*(?=\S)", "", norm)
    words = re.findall(r"[a-z][a-z']*|\d+(?:\.\d+)?", FILLER_RE.sub(" ", body))
    while words and words[0] in ("and", "but", "so", "then", "also"):
        words = words[1:]
    for i, w in enumerate(words[:6]):
        if w in _PAST_AUXILIARIES:
            return True
        if w in _AUXILIARIES:
            return False
        if _past_form(w) and not (i and words[i - 1] in _DETERMINERS):     # ("the printed logo faces ...")
            return True
        if w in _SUBJECT_WORDS or w[0].isdigit() or w.endswith("ly") or w in ("still", "just", "already", "only", "even", "then", "again"):
            continue
        lemmas = _verb_lemmas(w)
        # (a word of the subject: "the TA", "iirc the 45s", "several cubes went flying")
        if any_subject and i < 4 and (not (lemmas and (w in lemmas or w.endswith("s"))) or i + 1 < len(words) and _past_form(words[i + 1])):
            continue
        return False
    return False
