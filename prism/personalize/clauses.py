"""From raw text to the clauses :mod:`prism.personalize.language` reads: the text normalized (lower
case, typos read as the words they stand for, possessives, asides, number words and fractions as
digits, approximation words dropped, a bound after its number and a range as the bounds they state),
split into clauses, and the pronouns a clause borrows from the one before resolved (*"it went over
the right half, stay off it"*, *"the gripper twists, keep it pointing down"*).
"""
from __future__ import annotations

import re

from prism.personalize import spelling
from prism.personalize.lexicon import (APPROX_RE, BOUND_CMP, BOUND_CMP_RE, CONTRACTED_S, DIST_RE, GIVE_OR_TAKE_RE,
                                       HEDGE_RE, NUMBER_WORDS, NUMWORD_RE, ONE_UNIT_RE, OR_BOUND_MAX, OR_BOUND_RE,
                                       RANGE_AND_RE, RANGE_HEIGHT_CUE_RE, RANGE_RE, RX, SPLIT_RE)
from prism.personalize.vocabulary import REGIONS


def normalize(text: str) -> str:
    s = text.lower().replace("\u2019", "'").replace("\u2018", "'").replace("º", "°")
    s = re.sub(r"(?<=[a-z])-(?=[a-z])", " ", s)
    s = re.sub(r"\s+", " ", s).strip()
    s = spelling.correct(s)
    # "the cube's tilt": the cube's is the cube ("it's", "that's" stay what they are)
    s = re.sub(r"\b([a-z]+)'s\b", lambda m: m.group(0) if m.group(1) in CONTRACTED_S else m.group(1), s)
    s = HEDGE_RE.sub(" ", s)
    s = re.sub(r"\s+", " ", s).strip()
    s = NUMWORD_RE.sub(lambda m: str(NUMBER_WORDS[m.group(1)]), s)
    s = ONE_UNIT_RE.sub("1", s)
    s = re.sub(r"(\d)\s*,\s*(\d)", r"\1.\2", s)  # 1,5 cm
    s = APPROX_RE.sub("", s)
    s = GIVE_OR_TAKE_RE.sub("within ", s)
    s = OR_BOUND_RE.sub(_or_bound, s)
    s = RANGE_RE.sub(_range_as_bounds, s)
    # "height < 8 cm", "tilt <= 10°": the symbols as the words they stand for
    s = re.sub(r"\s*(?:<=|=<|≤)\s*", " at most ", s)
    s = re.sub(r"\s*(?:>=|=>|≥)\s*", " at least ", s)
    s = re.sub(r"\s*<\s*", " under ", s)
    s = re.sub(r"\s*>\s*", " over ", s)
    # a comparative with a number states the bound itself: "slower than 0.5 m/s" is a limit of
    # 0.5 m/s, not "slower" (a relative change of a default) plus a number
    s = BOUND_CMP_RE.sub(lambda m: BOUND_CMP[m.group(1)] + " ", s)
    # "speed up to 0.8 m/s" is a limit, not a request to hurry
    s = re.sub(r"\bspeed(?:s|ing)? up to (?=\d|\.\d)", "speed at most ", s)
    return s


def _or_bound(m: re.Match) -> str:
    """"20 cm or lower": no higher than 20 cm; "5 cm or higher": at least 5 cm high; "2 s or less":
    at most 2 s."""
    value, unit, word = m.group(1), m.group(2), m.group(3)
    if word == "lower":
        return f"no higher than {value} {unit}"
    if word == "higher":
        return f"at least {value} {unit} high"
    return f"{'at most' if word in OR_BOUND_MAX else 'at least'} {value} {unit}"


def _range_as_bounds(m: re.Match) -> str:
    """A range as the bounds it states: both ends of a height ("between 5 and 8 cm high": at least
    5 cm and at most 8 cm high), the upper end of anything else ("2 to 3 seconds": at most 3)."""
    low, high, unit, cue = m.group(1) or m.group(2), m.group(3), m.group(4), m.group(5)
    before = m.string[:m.start()]
    is_height = DIST_RE.fullmatch(f"1 {unit}") and (cue or RANGE_HEIGHT_CUE_RE.search(before[-40:]))
    if is_height:
        return f"at least {low} {unit}{cue} and at most {high} {unit}{cue}"
    return f"at most {high} {unit}{cue}"


def split_clauses(text: str) -> list[str]:
    text = RANGE_AND_RE.sub(r"\1 to ", text)     # "between 5 and 8 cm" is one range, not two clauses
    parts = [p.strip(" \t-*:\"'()") for p in SPLIT_RE.split(text.replace("\u2019", "'"))]
    return [p for p in parts if p and p.strip()]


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


def clause_texts(text: str) -> list[str]:
    """The clauses of ``text``, each with the pronouns it borrows from the clauses before resolved
    (a resolved clause is given normalized)."""
    out = []
    region = None
    gripper_said = False
    for raw in split_clauses(text):
        norm = normalize(raw)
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
