"""Edits read from a feedback sentence as a whole, beside the clause-by-clause reading of
:func:`prism.intent.parse.edit_intent`: a threshold the person says they stated differently (*"I said
8 cm, not 10"*) and a constraint named with a direction and no number (*"tighten the deadline"*);
and the setters both share, which report a value the schema refuses instead of raising."""
from __future__ import annotations

import math
import re

from pydantic import ValidationError

from prism.intent.schema import Intent, IntentEdit
from prism.personalize import language as L
from prism.personalize.lexicon import NUM


# "no, I said 8 cm, not 10", "I meant 0.4, not 0.6": a threshold put right
_CORRECTION_RE = re.compile(r"\bi (?:said|meant|asked for|wanted|told you)\s+" + NUM + r"\s*([a-z/°]+)?\W+"
                            r"(?:not|rather than|instead of)\s+" + NUM + r"\s*([a-z/°]+)?")
# the units a threshold's field may be said in, by the field's suffix: (unit words, scale to SI)
_FIELD_UNITS = {"_m": ((("mm", "millimet"), 0.001), (("cm", "centimet"), 0.01), (("m", "met"), 1.0)),
                "_mps": ((("mm/s",), 0.001), (("cm/s",), 0.01), (("m/s",), 1.0)),
                "_deg": ((("deg", "°"), 1.0),), "_s": ((("ms", "millisec"), 0.001), (("s", "sec"), 1.0),
                                                     (("min",), 60.0))}


def field_scale(field: str, unit: str | None) -> list[float]:
    """The SI scale of a number said in ``unit`` for ``field`` (every scale the field's units have,
    when no unit was said; none when the unit is not one of the field's)."""
    suffix = next(k for k in sorted(_FIELD_UNITS, key=len, reverse=True) if field.endswith(k))
    scales = _FIELD_UNITS[suffix]
    if not unit:
        return [sc for _, sc in scales]
    return [sc for words, sc in scales if any(unit == w or len(w) > 2 and unit.startswith(w) for w in words)][:1]


def correction_edits(new: Intent, sentence: str, iteration: int | None, done: set[str]) -> list[IntentEdit]:
    """A threshold the person says they stated differently: the constraint whose threshold is the
    number they say it is *not* (in the units either number was said in) is set to the one they said."""
    m = _CORRECTION_RE.search(L.normalize(sentence))
    if not m:
        return []
    said, said_unit, wrong, wrong_unit = float(m.group(1)), m.group(2), float(m.group(3)), m.group(4)
    for c in new.constraints:
        field = c.threshold_field
        if not field or c.name in done or not any(field.endswith(k) for k in _FIELD_UNITS):
            continue
        before = float(getattr(c, field))
        for scale in field_scale(field, wrong_unit or said_unit):
            if not math.isclose(wrong * scale, before, rel_tol=1e-3):
                continue
            said_scales = field_scale(field, said_unit) if said_unit else [scale]
            if not said_scales:
                return []
            after = said * said_scales[0]
            try:
                setattr(c, field, after)
            except ValueError:
                return []
            stricter = (after - before) * c.stricter > 0
            return [IntentEdit(sentence=sentence.strip(), change="tightened" if stricter else "relaxed", item=c.name,
                               before=round(before, 6), after=round(after, 6), iteration=iteration)]
    return []


# a constraint named by its noun, for "tighten the deadline", "make the speed limit stricter",
# "the ceiling can be higher" (the longer names first: "time limit" before "time")
_CONSTRAINT_NOUNS = (
    ("min_carry_height", r"minimum lift|min(?:imum)? (?:carry |lift )?height|lift (?:requirement|height|minimum)|carry height"),
    ("max_height", r"height (?:limit|cap|ceiling|bound)|ceiling|max(?:imum)? height"),
    ("speed_limit", r"speed (?:limit|cap|bound)|max(?:imum)? speed|velocity limit"),
    ("deadline", r"deadline|time (?:limit|budget|window|constraint)|cycle time|timeout"),
    ("upright", r"tilt (?:limit|tolerance|bound)|max(?:imum)? tilt|upright (?:rule|constraint|limit|requirement)"),
    ("gripper_down", r"gripper (?:angle|tolerance|rule|constraint|limit)|angle (?:limit|tolerance) (?:of|on) the gripper"),
    ("keep_out_cupboard", r"keep out (?:zone|radius|distance|area)|cupboard (?:zone|radius|clearance|distance|keep out)|clearance|"
                          r"(?:distance|zone|radius|gap) (?:around|from|to) the cupboard"),
    ("keep_out_left", r"left (?:boundary|limit|bound|border|keep out)"),
    ("keep_out_right", r"right (?:boundary|limit|bound|border|keep out)"),
    ("speed_limit", r"speed"), ("max_height", r"height"), ("deadline", r"time"), ("upright", r"tilt"))
_STRICTER_WORDS = r"tighten\w*|tighter|stricter|more strict|harder|less (?:lenient|generous)|too (?:loose|lenient|generous|lax)"
# ("ease the deadline" relaxes it; "ease off the speed" takes the speed down, as "back off", "dial down")
_LOOSER_WORDS = (r"relax\w*|loosen\w*|looser|less strict|more (?:lenient|generous|forgiving)|ease(?! (?:off|up|back))|"
                 r"too (?:strict|tight|harsh)")
_UP_WORDS = r"raise|increase|higher|bigger|larger|longer|extend|widen|wider|more|(?:turn|dial|crank|bump|ramp) up|buff"
_DOWN_WORDS = (r"lower|reduce|decrease|smaller|shorter|shorten|narrow|cut|less|ease (?:off|up|back)|back off|nerf|shrink|"
               r"(?:dial|tone|turn|wind|throttle) (?:back|down)")
_DIRECTION_RE = re.compile(rf"\b(?:({_STRICTER_WORDS})|({_LOOSER_WORDS})|({_UP_WORDS})|({_DOWN_WORDS}))\b")
# "one more thing: ease off the speed": a more that counts remarks, not the constraint
_ASIDE_MORE_RE = re.compile(r"\b(?:one|another|a few|two) more things?\b|\bone more\b")
_MILD_RE = re.compile(r"\b(?:a bit|a little|slightly|a touch|somewhat|a tad|a smidge)\b")


def named_direction_edits(new: Intent, clauses, sentence: str, iteration: int | None, done: set[str]) -> list[IntentEdit]:
    """A constraint named by its noun with a direction and no number: *"tighten the deadline"*,
    *"the speed limit can be a bit higher"* (looser for an upper bound), *"raise the minimum lift"*
    (stricter for a lower bound). The step is the reader's usual factor of 1.5 (its root for *a bit*);
    only a constraint the intent has, and only one no other reading of the sentence changed."""
    out = []
    for cl in clauses:
        if cl.filler or re.search(r"(?<![\w.])(?:\d+(?:\.\d+)?|\.\d+)", cl.norm):
            continue                # a number said is the change, read elsewhere
        for name, nouns in _CONSTRAINT_NOUNS:
            m_noun = re.search(rf"\b(?:{nouns})\b", cl.norm)
            c = new.get(name) if m_noun else None
            if c is None or name in done or not c.threshold_field:
                continue
            m_dir = _DIRECTION_RE.search(_ASIDE_MORE_RE.sub(lambda m: " " * len(m.group(0)), cl.norm))
            if not m_dir or L.negated_within(cl.norm, m_dir.start(), 3):
                break
            stricter, _looser, up, down = (bool(g) for g in m_dir.groups())    # (looser: neither of the others)
            tighten = stricter or (up and c.stricter > 0) or (down and c.stricter < 0)
            factor = 1.5 ** (0.5 if _MILD_RE.search(cl.norm) else 1.0)
            before = float(c.threshold)
            after = before * factor if tighten == (c.stricter > 0) else before / factor
            if not set_field(c, c.threshold_field, after, cl.text, []):
                break
            done.add(name)
            out.append(IntentEdit(sentence=sentence.strip(), change="tightened" if tighten else "relaxed", item=name,
                                  before=round(before, 6), after=round(after, 6), iteration=iteration))
            break
    return out


def set_field(constraint, field: str, value: float, clause_text: str, unused: list[str]) -> bool:
    """Set one field of a constraint; a value its schema refuses is reported in ``unused``."""
    try:
        setattr(constraint, field, value)
    except ValueError as exc:
        unused.append(f"{clause_text} (ignored: {out_of_range(exc, field, value)})")
        return False
    return True


def out_of_range(exc: ValueError, field: str | None = None, value=None) -> str:
    """"max_height_m=3 is out of range (Input should be less than or equal to 1)": one line of a
    schema's validation error."""
    errs = exc.errors() if isinstance(exc, ValidationError) else []
    if errs:
        field = field or ".".join(str(x) for x in errs[0].get("loc", ())) or "value"
        value = errs[0].get("input") if value is None else value
        why = errs[0].get("msg", "invalid")
    else:
        why = str(exc)
    shown = f"{value:g}" if isinstance(value, (int, float)) else repr(value)
    return f"{field}={shown} is out of range ({why})"


def one_edit_per_item(edits: list[IntentEdit]) -> list[IntentEdit]:
    """Two changes of one threshold read from one sentence as the one change they make together
    ("raise the height limit to 30 cm": a relaxing comparative and the value said are one edit)."""
    out: list[IntentEdit] = []
    for e in edits:
        prev = next((p for p in out if p.item == e.item), None)
        if prev is None or prev.change not in ("tightened", "relaxed") or e.change not in ("tightened", "relaxed") \
                or not isinstance(prev.before, float) or not isinstance(e.after, float):
            out.append(e)
            continue
        lower_is_stricter = (prev.change == "tightened") == (prev.after < prev.before)
        change = "tightened" if (e.after < prev.before) == lower_is_stricter else "relaxed"
        out[out.index(prev)] = prev.model_copy(update={"after": e.after, "change": change})
    return [e for e in out if e.change not in ("tightened", "relaxed") or e.before is None or e.before != e.after]
