"""Temporal-logic specifications (LTL, signal temporal logic) said as the plain English the reader reads.

A verification engineer writes the intent as conjuncts: ``G(tilt < 10°) ∧ F[0,30s](on_pad)``,
``□(‖v_ee‖ ≤ 0.2 m/s) ∧ ◇ in_cupboard``, ``¬toss U placed, where placed := on_pad ∧ ...``, and edits
it the same way (*"strengthen G(v ≤ 0.25) to G(v ≤ 0.1)"*, *"drop the G(tilt ≤ 10°) conjunct"*,
*"conjoin G ¬toss"*). Read here:

- operators: G / □ / always / globally (a rule that holds throughout), F / ◇ / eventually (the goal),
  a bounded F (``F[0,30s]``, ``F_[0,30]``, ``◇≤20s``, ``◇[0, 2 min]``, *eventually within 40 s:*) as a
  deadline, U (the left side a rule, the right side the goal), ∧ / && / ∨ / ¬ / ! / → and their LaTeX;
- ``name := formula`` definitions, inlined where the name is used in a formula; a symbol's gloss in words
  (``θ_grip = angle of the gripper's approach axis``) names the quantity the symbol stands for;
- atoms and bounds: the goal places (``on_pad``, ``in(cupboard)``, ``cube ∈ back_half``), ¬toss, tilt,
  gripper angle, speed, height (an upper bound a max height; a lower one, or one while grasped, a carry
  height), a release's speed, the distance to the cupboard or the pad, and y (left is +y);
- an edit's forms: *X to / by / into / for Y* and *Y instead of X* (Y's value), *drop the X conjunct*,
  *conjoin / add X*.

Each recognized conjunct becomes a sentence (*"never tilt more than 10 degrees"*); one that names
nothing the reader knows becomes *"make sure that ... holds throughout"* and a choice (∨) *"either ...
or ..."*, both of which the reader reports.
"""
from __future__ import annotations

import math
import re

_UNIT = r"(?:(?:mm/s|cm/s|m/s|mps|mm|cm|m|°|deg(?:rees?)?|rad(?:ians?)?|ms|min(?:utes?)?|s(?:ec(?:onds?|s)?)?)(?![\w/]))"
_NUM = r"-?\s*(?:\d*\.?\d+\s*)?π(?:\s*/\s*\d+(?:\.\d+)?)?|-?\d+(?:\.\d+)?"
_VALUE_RE = re.compile(rf"^\s*({_NUM})\s*({_UNIT})?\s*$")
_OP = r"(?<![\w.\\])[GF](?![A-Za-z0-9])|[□◇]"
_INTERVAL = (rf"\s*(?:_?\s*\{{?\s*\[\s*(?:{_NUM})\s*{_UNIT}?\s*,\s*({_NUM})\s*({_UNIT})?\s*\]\s*\}}?"
             rf"|_?\s*\{{?\s*(?:≤|<=|<)\s*({_NUM})\s*({_UNIT})?\s*\}}?)")
_OPS_RE = re.compile(rf"(?:(?:{_OP})(?:{_INTERVAL})?\s*)+")
_TL_RE = re.compile(r"[□◇∧∨¬]|\[\]\s*[(¬]|<>\s*[(¬\w]|\\(?:Box|Diamond|square|lozenge|wedge|land|lor|vee|neg|lnot)(?![A-Za-z])|"
                    r"(?<![\w.])[GF](?:\s*_?\s*[\[{(]|\s*[≤¬!]|\s+(?:¬|!|\(|cube\s*∈|[a-z]+_[a-z]))|\bconjunct\b|"
                    r"\b(?:always|globally|henceforth|eventually|finally)\s*:?\s*(?:[(‖]|[a-zθ]+_[a-z]|[a-z]+\(|within\s+\d[^:]{0,12}:)")
_SYMBOLS = ((r"\\(?:Box|square)(?![A-Za-z])", "□"), (r"\\(?:Diamond|lozenge|diamond)(?![A-Za-z])", "◇"), (r"\\(?:wedge|land)(?![A-Za-z])|&&|/\\", "∧"),
            (r"\\(?:vee|lor)(?![A-Za-z])|(?<=\s)\|\|(?=\s)|\\/", "∨"), (r"\\(?:neg|lnot)(?![A-Za-z])|(?<![\w!)])!(?=\s*[\w(])", "¬"),
            (r"\\(?:rightarrow|to|implies|Rightarrow)\b|->|=>|⇒|⟹", "→"), (r"\\mathcal\s*\{\s*U\s*\}", " U "),
            (r"\\(?:math\w+|operatorname)\s*\{([^{}]*)\}", r"\1"), (r"\\(?:theta|vartheta)\b", "θ"), (r"\\_", "_"), (r"\\pi\b", "π"),
            (r"\\(?:coloneqq|triangleq|equiv)\b|≔|≜|≡", ":="), (r"\\(?:in)\b", "∈"), (r"\\(?:\||Vert)", "‖"),
            (r"\[\]\s*(?=[(¬])", "□"), (r"<>\s*(?=[(¬\w])", "◇"), (r"(?<=\()\s*not\s+|(?<=[□◇GF] )not\s+", "¬"),
            ("\u2212", "-"), ("⩽", "≤"), ("⩾", "≥"), ("∥", "‖"))
_NO_TOSS_RE = re.compile(r"^¬\s*\(?\s*(?:is_?)?(?:toss\w*|thr[eo]w\w*|airborne|in_?(?:free_?)?(?:flight|air)|free_?flight|"
                         r"flying|fling\w*|launch\w*|ballistic)\b(?:\s*\([^()]*\))?\s*\)?$")
_REGION_RE = re.compile(r"\b(left|right|front|back|near|far)(?:_?(?:half|side|region|zone|area|part))?\b")

# the quantity a signal's name (or a gloss of one) is: the first match wins
_QUANTITIES = (("cupboard", r"cupboard"), ("pad", r"pad|target|goal"),
               ("grip", r"grip|approach|∠|θ_?(?:g|ee|eef|hand|tcp)\b|(?:ee|eef|hand|tool)\w*(?:angle|tilt)"),
               ("tilt", r"tilt|θ|ϑ|upright|orient|angle"), ("speed", r"\bv\b|v_|vel|speed|ẋ|\bv\("),
               ("height", r"\bz\b|z_|_z\b|height|\bh\b|h_|elev|lift"), ("y", r"\by\b|y_|_y\b|lateral|sideways"),
               ("time", r"^\s*t\s*$|\btime\b|elapsed|τ"))
_DIRECT = {"≤": "<", "<=": "<", "=<": "<", "<": "<", "≥": ">", ">=": ">", "=>": ">", ">": ">"}
_CMP_RE = re.compile(r"≤|<=|=<|≥|>=|=>|(?<![-=])<(?![=>])|(?<![-=])>(?!=)")


def _quantity(name: str) -> str | None:
    name = name.lower()
    return next((q for q, rx in _QUANTITIES if re.search(rx, name)), None)


def _number(num: str) -> float:
    if "π" not in (num := num.replace(" ", "")):
        return float(num)
    m = re.match(r"(-?)(\d*\.?\d+)?π(?:/(\d+(?:\.\d+)?))?", num)
    return (-1 if m.group(1) else 1) * float(m.group(2) or 1) * math.pi / float(m.group(3) or 1)


def _degrees(num: str, unit: str) -> float:
    value = _number(num)
    if "π" in num or unit.startswith("rad") or (not unit and abs(value) <= math.pi / 2):
        return round(math.degrees(value), 3)      # a bare small angle is in the state's radians
    return value


def _seconds(num: str, unit: str) -> str:
    value = _number(num) / (1000 if unit == "ms" else 1)
    return f"{value:g} minute{'s' * (value != 1)}" if unit.startswith("min") else f"{value:g} seconds"


def _bound(name: str, direction: str, num: str, unit: str, context: str) -> list[tuple[str, str]]:
    """One bound, ``name`` below (``<``) or above (``>``) a value, as (constraint, sentence) pairs."""
    q, value, unit = _quantity(name), _number(num), unit or ""
    if q == "tilt" and direction == "<":
        return [("upright", f"never tilt more than {_degrees(num, unit):g} degrees")]
    if q == "grip" and direction == "<":
        return [("gripper_down", f"keep the gripper within {_degrees(num, unit):g} degrees of straight down")]
    length = f"{abs(value):g} {unit or 'm'}"
    if q == "speed" and direction == "<":
        if context == "release" or re.search(r"release|drop|rel\b", name):
            return [("gentle_release", f"release it at most {abs(value):g} {unit or 'm/s'}")]
        return [("speed_limit", f"never move faster than {abs(value):g} {unit or 'm/s'}")]
    if q == "height":      # an upper bound caps the height; a lower one (it starts on the table) is while carrying
        if direction == "<" and context != "carry":
            return [("max_height", f"never lift it higher than {length}")]
        return [("min_carry_height", f"lift it at least {length} while carrying it")] if direction == ">" else []
    if q == "cupboard" and direction == ">":
        return [("keep_out_cupboard", f"stay at least {length} away from the cupboard")]
    if q == "pad" and direction == "<":
        return [("tolerance", f"within {length} of the pad")]
    if q == "y":      # left is +y: an upper bound keeps it off the left, a lower (negative) one off the right
        side = "left" if direction == "<" and value > 0 else "right" if direction == ">" and value < 0 else None
        if re.search(r"\|\s*y|‖\s*y|abs", name) and direction == "<":
            return [(f"keep_out_{s}", f"never go more than {length} to the {s} of the centre line") for s in ("left", "right")]
        return [(f"keep_out_{side}", f"never go more than {length} to the {side} of the centre line")] if side else []
    if q == "time" and direction == "<":
        return [("deadline", f"finish within {_seconds(num, unit)}")]
    return []


def _split_top(s: str, sep: str) -> list[str]:
    parts, depth, start = [], 0, 0
    for i, ch in enumerate(s):
        depth += ch in "([{" and 1 or (ch in ")]}" and -1 or 0)
        if depth == 0 and s.startswith(sep, i):
            parts.append(s[start:i])
            start = i + len(sep)
    return [p.strip() for p in parts + [s[start:]] if p.strip()]


def _unwrapped(s: str) -> str:
    s = s.strip()
    while s.startswith("(") and s.endswith(")") and _closing(s, 0) == len(s) - 1:
        s = s[1:-1].strip()
    return s


def _closing(s: str, i: int) -> int:
    depth = 0
    for j in range(i, len(s)):
        depth += {"(": 1, "[": 1, "{": 1, ")": -1, "]": -1, "}": -1}.get(s[j], 0)
        if depth == 0:
            return j
    return -1


def _reading(part: str, context: str = "") -> dict | None:
    """What one conjunct says: {"goal": place, "deadline": words, "items": [(constraint, sentence)]}, or None."""
    part = _unwrapped(part)
    m = _OPS_RE.match(part)
    if m and m.end() < len(part):      # a nested operator: G F on_pad, G(grasped → F ...)
        return _applied(m.group(0), part[m.end():], context)
    pieces = _split_top(part, "∧")
    if len(pieces) > 1:
        readings = [_reading(p, "carry" if context != "release" and any(re.search(r"grasp|carr|hold|lift", q) for q in pieces)
                             else context) for p in pieces if not re.fullmatch(r"\w*(?:grasp|carr|hold|lift)\w*(?:\([^()]*\))?", p)]
        return _merged(readings) if readings and None not in readings else None
    if len(_split_top(part, "∨")) > 1:      # a choice: not one request
        return None
    if "→" in part:
        cond, _, then = part.partition("→")
        ctx = ("carry" if re.search(r"grasp|carr|hold|lift|transport", cond)
               else "release" if re.search(r"releas|open|drop|let_?go", cond) else None)
        return _reading(then, ctx) if ctx else None
    if _NO_TOSS_RE.match(part):
        return {"items": [("no_toss", "never toss it")]}
    negated = re.match(r"^¬\s*(\(.*\))$", part)
    sides = _CMP_RE.split(_unwrapped(negated.group(1)) if negated else part)
    cmps = _CMP_RE.findall(_unwrapped(negated.group(1)) if negated else part)
    if cmps:
        if negated:
            cmps = [{"<": "≥", ">": "≤"}[_DIRECT[c]] for c in cmps]
        items = []
        for left, c, right in zip(sides, cmps, sides[1:]):
            d, lv, rv = _DIRECT[c], _VALUE_RE.match(left), _VALUE_RE.match(right)
            if rv and not lv:
                items += _bound(left, d, rv.group(1), rv.group(2), context)
            elif lv and not rv:
                items += _bound(right, "<" if d == ">" else ">", lv.group(1), lv.group(2), context)
        return {"items": items} if items and len(items) >= len(cmps) - 1 else None
    if part.startswith("¬") or re.search(r"\b(?:dist|near|close|touch|grasp|done|buzz|light)", part):
        return None
    place = ("cupboard" if "cupboard" in part else "pad" if re.search(r"pad|target", part)
             else (lambda r: r and {"near": "front", "far": "back"}.get(r.group(1), r.group(1)))(_REGION_RE.search(part)))
    return {"goal": place, "items": []} if place else None


def _merged(readings: list[dict]) -> dict:
    return {"items": [i for r in readings for i in r["items"]], "goal": next((r["goal"] for r in readings if r.get("goal")), None),
            "deadline": next((r["deadline"] for r in readings if r.get("deadline")), None)}


def _applied(ops: str, body: str, context: str = "") -> dict | None:
    if (r := {"items": []} if context == "bare" else _reading(body, context)) is None:
        return None
    for m in re.finditer(rf"[F◇]({_INTERVAL})", ops):      # a bounded eventually: its upper end a deadline (G's is its span)
        num, unit = (m.group(2), m.group(3)) if m.group(2) else (m.group(4), m.group(5))
        r = dict(r, deadline=_seconds(num, unit or "s"))
    return r


def _unread(ops: str, body: str) -> str:
    bounded = _applied(ops, "", "bare") or {}
    when = " within " + bounded["deadline"] if bounded.get("deadline") else ""
    choices = [_reading(p) for p in _split_top(_unwrapped(body), "∨")]
    if len(choices) > 1 and None not in choices:      # "either ... or ...": the reader reports a choice
        return "either " + " or ".join(_sentence(r) for r in choices) + when
    words = re.sub(r"\s+", " ", re.sub(r"[_()]", " ", _unwrapped(body).replace("→", " then ").replace("¬", "not ")
                                        .replace("∨", " or ").replace("∧", " and "))).strip()
    return f"make sure that {words} {'holds throughout' if re.match(r'[G□]', ops) else 'happens'}{when}"


def _sentence(r: dict) -> str:
    goal = {"pad": "put the cube on the target pad", "cupboard": "put the cube in the cupboard", None: ""}.get(
        r.get("goal"), f"put the cube on the {r.get('goal')} half of the table")
    head = (f"{goal} within {r['deadline']}" if goal else f"finish within {r['deadline']}") if r.get("deadline") else goal
    tolerance = [s for k, s in r["items"] if k == "tolerance"]
    rest = [s if k != "tolerance" or goal else "place it " + s for k, s in r["items"] if k != "tolerance" or not goal]
    return "; ".join(([head + (", " + tolerance[0] if tolerance and goal else "")] if head else []) + rest)


_DEFINITION_RE = re.compile(r"(?:,?\s*\b(?:where|with|and)\s+)?(?<![\w])([^\W\d_]\w*)\s*(?::=|:⇔|=)\s*([^;\n]+?)"
                            r"(?=\s*(?:;|\n|\.\s|\.$|$|,\s*(?:where|and|with)\b|,\s*[^\W\d_]\w*\s*(?::=|=)))")


def _definitions(s: str) -> str:
    """``where placed := on_pad ∧ ...``: the formula in place of its name; ``φ := F ...``: the formula itself."""
    pos = 0
    while m := _DEFINITION_RE.search(s, pos):
        name, body, word = m.group(1), m.group(2).strip(), lambda n: rf"(?<![\w]){re.escape(n)}(?![\w])"
        rest = s[:m.start()] + "\0" + s[m.end():]
        pos = m.start()
        if not re.search(r"[∧∨¬□◇→]|_|\b[GF]\s*[(\[]", body) or re.search(r"\b(?:angle|distance|speed|height)\b", body):
            q = _quantity(body) if re.match(r"\s*(?:the\s+)?[a-z]", body) and not re.search(r"\d", body) else None
            if q and name not in ("G", "F", "U"):      # a symbol's gloss: the symbol named by what it is
                canonical = {"grip": "θ_grip", "tilt": "tilt", "speed": "v", "height": "z", "y": "y", "cupboard": "dist_cupboard"}
                s = re.sub(word(name), canonical.get(q, name), rest).replace("\0", "")
            elif re.fullmatch(_NUM + r"\s*" + _UNIT + "?", body) and re.search(rf"(?:≤|<|,)\s*{re.escape(name)}\b", rest):
                s = re.sub(word(name), body, rest).replace("\0", "")      # F≤T, T = 30 s: the bound's value
            else:
                pos = m.end()
        elif re.search(rf"(?:[∧∨¬U→(□◇]|\b[GF])\s*{re.escape(name)}(?![\w])|(?<![\w]){re.escape(name)}\s*[∧∨→U)]", rest):
            s = re.sub(word(name), lambda _: f"({body})", rest).replace("\0", "")      # used in a formula: inlined there
        else:      # stated for itself: the formula here, the name elsewhere "it"
            s = re.sub(word(name), "it", rest).replace("\0", body)
            pos = m.start() + len(body)
    return s


def temporal_logic_as_words(text: str) -> str:
    """``text`` with its temporal-logic formulas as sentences; unchanged when it holds none."""
    if not _TL_RE.search(text) or _planning_language(text):
        return text
    s = text
    for pattern, plain in _SYMBOLS:
        s = re.sub(pattern, plain, s)
    # the operators said in words, before a formula or a bounded "eventually within 40 s:"
    s = re.sub(rf"\b(?:eventually|finally)\s+(?:with)?in\s+({_NUM})\s*({_UNIT})\s*:?", r"F[0,\1 \2] ", s, flags=re.I)
    s = re.sub(r"\b(?:always|globally|henceforth)\s*:?\s*(?=[(¬]|[\w‖|]+\s*(?:≤|<|>|≥|[\w]*_))", "G ", s, flags=re.I)
    s = re.sub(r"\b(?:eventually|finally)\s*:?\s*(?=[(¬]|\w+_\w|\w+\(|cube\s*∈)", "F ", s, flags=re.I)
    s = re.sub(r"\b(?:eventually|finally)\b,?\s*", "", s, flags=re.I)      # in a gloss, the goal says it already
    s = re.sub(r"(?<![\w])(?:[□G]\s*[◇F]|[◇F]\s*[□G])(?![\w])", "F", s)      # G F p, F G p: p is reached
    s = _definitions(s)
    # A U B: A holds until B is reached
    s = re.sub(r"(¬\s*\w+(?:\([^()]*\))?|\([^()]*\)|\w+)\s+(?:U|W|until)\s+(\([^()]*\)|¬?\s*[\w]+(?:\([^()]*\))?)",
               lambda m: f"G({m.group(1)}) ∧ F({m.group(2)})" if re.search(r"[¬_(]", m.group(0)) else m.group(0), s)
    readings: list[dict] = []

    def hold(r: dict) -> str:
        readings.append(r)
        return f"\ue000{len(readings) - 1}\ue001"

    out, i = [], 0
    for m in list(_OPS_RE.finditer(s)):
        if m.start() < i:
            continue
        j = m.end()
        if j < len(s) and s[j] in "([":
            end = _closing(s, j) + 1
        else:      # an atom: ¬toss, on_pad, left_half(cube), cube ∈ back_half, z_cube < 0.25 m
            a = re.match(rf"¬?\s*(?:(?:the\s+)?cube\s*∈\s*)?[\w‖|θ∠]+(?:\([^()]*\))?(?:\s*‖)?(?:\s*(?:≤|<=|<|≥|>=|>)\s*(?:{_NUM})\s*{_UNIT}?)?", s[j:])
            end = j + a.end() if a else -1
        r = _applied(m.group(0), s[j:end]) if end > j else None
        formula = end > j and re.search(r"[_(∈¬≤<>≥→∧‖]", s[j:end])
        if r is None and re.search(rf"[F◇]{_INTERVAL}", m.group(0)) and not formula:
            r, end = _applied(m.group(0), "(on_nothing)", "bare"), j      # "drop the F[0,12] bound": its deadline alone
        if r:
            out.append(s[i:m.start()] + hold(r))
            i = end
        elif formula:      # a conjunct that names nothing the reader knows: said so that it is reported
            out.append(s[i:m.start()] + _unread(m.group(0), s[j:end]))
            i = end
    s = "".join(out) + s[i:]
    # what stands alone outside an operator: ¬toss, a bare goal place
    s = re.sub(r"(?<![\w\ue000])(¬\s*\w+)(?![\w(])", lambda m: hold(r) if (r := _reading(m.group(1))) else m.group(0), s)
    s = re.sub(r"(?:(?:the\s+)?cube\s*∈\s*)?\b\w+_(?:half|side|pad|cupboard)\w*(?:\([^()]*\))?|\b(?:in|on|at)_\w+(?:\([^()]*\))?",
               lambda m: hold(r) if (r := _reading(m.group(0))) and r.get("goal") else m.group(0), s)
    return edits_as_words(s, readings)


def edits_as_words(s: str, readings: list[dict]) -> str:
    """``s`` with each held formula (``\ue000i\ue001``, ``readings[i]`` its reading) said in words, and the
    edits said of them: *X to Y* as Y, *drop X* as dropping X's constraints, *add X* as *also X*."""
    held = r"\ue000(\d+)\ue001"
    # an edit: X to/by/with Y says Y; Y instead of X says Y; drop the X conjunct; conjoin / add X
    verbs = r"strengthen|tighten|relax|weaken|loosen|change|replace|swap|update|modify|revise|turn|make|set|substitute|amend"
    def new_value(m: re.Match) -> str:      # "with", "by", "into" say an edit only after its verb or a "from"
        if not (m.group(1) or m.group(2)) and m.group(4) not in ("to", "becomes", "should become"):
            return m.group(0)
        old, new = readings[int(m.group(3))], readings[int(m.group(5))]
        return f"\ue000{m.group(5)}\ue001" + (" instead" if new.get("goal") not in (None, old.get("goal")) else "")
    s = re.sub(rf"(\b(?:{verbs})\b[^\ue000;.]{{0,40}}?)?(\bfrom\s+)?{held}\s*\b(to|by|with|into|for|becomes|should become)\s*{held}",
               new_value, s)
    s = re.sub(rf"{held}\s*(?:instead of|rather than|in place of)\s*{held}", "\ue000\\1\ue001 instead", s)
    s = re.sub(rf"\b(?:drop|remove|delete|omit|discard|eliminate|get rid of|strike)\s+(?:the\s+)?(?:(?:conjunct|constraint|clause|term)\s+)?{held}"
               rf"(?:\s*(?:conjunct|constraint|clause|term|requirement|bound|rule|part))?",
               lambda m: " and ".join(f"drop the {k} constraint" for k in _keys(readings[int(m.group(1))])) or m.group(0), s)
    s = re.sub(rf"\b(?:conjoin|add|append|include|also require)\s+(?:back\s+)?{held}(?:\s+(?:as\s+(?:a|an)\s+(?:new\s+|extra\s+|another\s+)?"
               rf"(?:conjunct|constraint|clause|term|requirement)|to\s+(?:the\s+)?(?:spec\w*|formula|conjunction|[φψ]\w*)))?",
               "also \ue000\\1\ue001", s)
    # the conjuncts outside any parenthesis are sentences; inside one (a formula not read) they are joined
    s = "; ".join(p.replace("∧", " and ") for p in _split_top(s, "∧"))
    s = re.sub(r"\s*∨\s*", " or ", s)
    s = re.sub(rf"\(\s*({held})\s*\)", r"\1", s)
    s = re.sub(held, lambda m: _sentence(readings[int(m.group(1))]), s)
    s = re.sub(r"^[\s;,]+|[\s;,]+$", "", re.sub(r"(?:\s*[;,])*\s*;", ";", s))      # what a definition left behind
    return re.sub(r"[ \t]{2,}", " ", s)


def _planning_language(text: str) -> bool:
    """A PDDL goal or constraint, ``(always (< (speed gripper) 0.2))``: planning_language.py reads it, after this."""
    from prism.personalize.planning_language import pddl_as_words      # (here: that module imports this one)
    return pddl_as_words(text) != text


def _keys(r: dict) -> list[str]:
    return [k for k, _ in r["items"] if k not in ("tolerance", "unread")] + (["deadline"] if r.get("deadline") else [])
