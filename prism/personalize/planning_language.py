"""AI-planning notation (PDDL / PDDL3 goals and trajectory constraints) said as the plain English the reader reads.

A planning person writes the intent as S-expressions: ``(:goal (and (on cube pad) (forall (?t) (< (tilt cube ?t)
10))))``, ``(:constraints (always (< (speed gripper) 0.2)) (within 30 (in cube cupboard)))``, a whole
``(define (problem p) ... )``, often with a short gloss after a ``;``; and edits the problem file the same way
(*"change (within 15 (on cube pad)) to (within 10 (on cube pad))"*, *"remove (always ...) from :constraints"*,
*"add (always (not (tossed cube)))"*). Read here:

- each balanced S-expression is parsed into nested lists (``;`` comments skipped inside); one headed by a
  section (``:goal``, ``:constraints``, ``define``) or an operator with a nested list is planning language, a
  flat one (``(on cube pad)``) only when it names a goal place: prose in parentheses is left alone;
- operators: ``and``; ``always`` (a rule throughout); ``sometime`` / ``at end`` / ``:goal`` (the goal);
  ``within T`` (a deadline); ``forall`` / ``exists`` / ``preference`` / ``hold-during`` (their body);
  ``imply`` / ``when`` / ``at-release`` / ``sometime-after`` (a body while carrying or at the release);
  ``not`` (a comparison flipped, a toss forbidden); ``or`` (a choice, reported);
- predicates and functions by the words in their names, the way temporal_logic.py maps atoms: on / in / at a
  place (pad, cupboard, a half), tossed-into; tossed / thrown / airborne; upright; pointing-down; gentle;
  tilt / angle / incline (of the gripper: its angle from straight down), speed / velocity, height / z /
  carry-height, y / left-of-centre / lateral offset, the distance to the cupboard or the pad, the total time;
- numbers are SI (m, m/s, s, degrees for angles) unless a unit is glued on (``25cm``), follows (``25 cm``),
  is in the function's name (``height-cm``) or is the whole gloss after a ``;`` (``; cm``);
- the problem file's sections named in an edit (*from :constraints*, *change :goal X to Y*) are dropped, and
  the edit's own forms are said as temporal_logic.py says them.
"""
from __future__ import annotations

import re

from prism.personalize.temporal_logic import _NO_TOSS_RE, _REGION_RE, _bound, _merged as _merged_readings, _seconds, _sentence, edits_as_words

# each operator and the arguments it takes (a: an atom, L: a list); a list that keeps to them is planning language
_SHAPES = {"and": r"L+", "or": r"L+", "not": "L", "always": "L", "globally": "L", "sometime": "L", "eventually": "L",
           "at-end": "L", "at-most-once": "L", "within": "aa?L", "hold-after": "aL", "hold-during": "aaL", "always-within": "aLL",
           "forall": "LL", "exists": "LL", "imply": "LL", "when": "LL", "sometime-after": "LL", "sometime-before": "LL",
           "preference": "a?L", "at": "aL"}
_COMPARE = {"<": "<", "<=": "<", "=<": "<", "≤": "<", ">": ">", ">=": ">", "=>": ">", "≥": ">"}
_ATOM_RE = re.compile(r"^(?:[a-z?:_][\w?:\-./°]*|-?\d*\.?\d+[a-z/°]*|[<>=≤≥]+|[-+*/])$")
_PROSE = {"the", "a", "an", "it", "is", "are", "to", "of", "see", "about", "e.g.", "i.e.", "fig", "fig.", "eg", "ie",
          "i", "you", "we", "my", "your", "this", "that", "was", "be", "for", "with", "approx", "roughly"}
_SKIPPED = {"problem", "domain", ":domain", ":objects", ":init", ":requirements", ":types", ":predicates", ":functions",
            ":metric", ":situation", ":length"}      # the problem's frame, not what is asked
_UNITS = {"m": "m", "metre": "m", "metres": "m", "meter": "m", "meters": "m", "cm": "cm", "centimetre": "cm",
          "centimetres": "cm", "centimeters": "cm", "mm": "mm", "millimetres": "mm", "millimeters": "mm", "m/s": "m/s",
          "mps": "m/s", "cm/s": "cm/s", "mm/s": "mm/s", "deg": "°", "degs": "°", "degree": "°", "degrees": "°", "°": "°",
          "rad": "rad", "rads": "rad", "radian": "rad", "radians": "rad", "s": "s", "sec": "s", "secs": "s",
          "second": "s", "seconds": "s", "ms": "ms", "min": "min", "mins": "min", "minute": "min", "minutes": "min"}
_KIND = {"m": "length", "cm": "length", "mm": "length", "m/s": "speed", "cm/s": "speed", "mm/s": "speed", "°": "angle",
         "rad": "angle", "s": "time", "ms": "time", "min": "time"}
_VALUE_RE = re.compile(r"^(-?\d*\.?\d+)\s*([a-z/°]+)?$")
# the quantity a function's name is; the first match wins, its name before its arguments
_QUANTITIES = (("time", r"time|duration|makespan|elapsed|clock"), ("speed", r"speed|veloc|\bvel\b|\bv\b"),
               ("height", r"height|\bz\b|elevation|altitude|\blift"),
               ("tilt", r"tilt|angle|incline|slant|lean|orient|pitch|roll|deviation"),
               ("y", r"\by\b|left|right|lateral|sideways|offset"), ("distance", r"dist|separation|gap|clearance|proximity"))
_OBJECT_RE = re.compile(r"(?:^|\s)(?:cube|block|box|obj|object|item|part|\?[a-z]\w*)(?:\s|$)")
_GRIPPER = r"grip|hand|tool|\bee\b|eef|effector|approach|wrist|tcp"


def _lists(text: str) -> list[tuple[int, int]]:
    """The (start, end) of each outermost balanced parenthesis in ``text``."""
    spans, start, depth = [], None, 0
    for i, ch in enumerate(text):
        if ch == "(":
            start, depth = (i if depth == 0 else start), depth + 1
        elif ch == ")" and depth:
            depth -= 1
            if depth == 0:
                spans.append((start, i + 1))
    return spans


def _parse(span: str) -> list:
    stack: list[list] = [[]]
    for tok in re.findall(r";[^\n]*|[()]|[^\s();]+", span):
        if tok == "(":
            stack.append([])
        elif tok == ")" and len(stack) > 1:
            node = stack.pop()
            stack[-1].append(node)
        elif not tok.startswith(";"):
            stack[-1].append(tok.lower())
    return stack[-1][0] if stack[-1] and isinstance(stack[-1][0], list) else []


def _atoms(node) -> list[str]:
    return [node] if isinstance(node, str) else [a for x in node for a in _atoms(x)]


def _is_planning(node) -> bool:
    """Whether a parsed list is well-formed planning language: each operator with the arguments it takes."""
    if not isinstance(node, list) or not node:
        return False
    head, args = (node[0], node[1:]) if isinstance(node[0], str) else ("", node)
    lists = [x for x in args if isinstance(x, list)]
    kinds = "".join("L" if isinstance(x, list) else "a" for x in args)
    if re.fullmatch(r":[a-z][\w-]*|define", head):
        return head in _SKIPPED or head == "define" or (bool(lists) and all(map(_is_planning, lists)))
    if not all(_ATOM_RE.match(a) and a not in _PROSE for a in _atoms(node)):
        return False
    if (head in _SHAPES or re.match(r"(?:at|on|during|while)-", head)) and lists:
        body = lists[1:] if head in ("forall", "exists") else lists
        return bool(re.fullmatch(_SHAPES.get(head, "L"), kinds)) and all(map(_is_planning, body))
    if head in _COMPARE or head == "=" or (len(node) == 3 and node[1] in _COMPARE):
        return len(node) in (3, 4)      # its terms may nest: (< (abs (y cube)) 0.3)
    return bool(re.match(r"[a-z]", head)) and not lists      # a predicate or a function: (on cube pad), (speed gripper)


def _words(node) -> str:
    return " ".join(a for a in _atoms(node) if not a.startswith("?")).replace("-", " ").replace("_", " ")


def _value(atoms: list, units: dict, kind: str) -> tuple[str, str] | None:
    """A number and its unit: glued on, following it, or the default of its kind (SI, or the gloss's)."""
    m = _VALUE_RE.match(" ".join(a for a in atoms if isinstance(a, str))) if all(isinstance(a, str) for a in atoms) else None
    if not m or (m.group(2) and m.group(2) not in _UNITS):
        return None
    return m.group(1), _UNITS.get(m.group(2) or "", "") or units.get(kind, "")


def _quantity(fn) -> tuple[str | None, str]:
    """What a function (``(tilt cube ?t)``, ``(distance gripper cupboard)``) measures, and the canonical name
    temporal_logic.py bounds it by."""
    head, words = _words(fn[:1] if isinstance(fn, list) else fn), _words(fn)
    q = next((q for q, rx in _QUANTITIES if re.search(rx, head)), None) or next((q for q, rx in _QUANTITIES if re.search(rx, words)), None)
    if q == "tilt" and (re.search(_GRIPPER, words) or ("down" in words.split() and "cube" not in words)):
        return "grip", "θ_grip"
    if q == "distance" or (q is None and re.search(r"cupboard|pad|target", words)):
        return next(((k, n) for k, rx, n in (("cupboard", "cupboard|cabinet", "dist_cupboard"), ("pad", "pad|target|goal", "dist_pad"),
                                           ("y", "centre|center|midline", "|y|")) if re.search(rx, words)), (None, ""))
    if q == "y":      # left is +y: a distance to the left an upper bound on y, one to the right a lower bound
        return "y", ("left" if "left" in words else "right" if "right" in words else "|y|" if re.search("lateral|offset|abs", words) else "y")
    return q, {"tilt": "tilt", "speed": "v", "height": "z", "time": "t"}.get(q or "", "")


def _unread(node, ctx: str, when: str = "") -> dict:
    """A goal or rule that names nothing the reader knows, said so that it is reported."""
    said = {"<": "is below", "<=": "is at most", ">": "is above", ">=": "is at least", "=": "equals"}
    words = (f"{_words(node[1])} {said[node[0]]} {_words(node[2:])}" if isinstance(node, list) and len(node) > 2
             and node[0] in said else _words(node))
    return {"items": [("unread", f"make sure that {words} {'holds throughout' if ctx == 'rule' else 'happens'}{when}")]}


def _place(node) -> str | None:
    words = _words(node)
    if re.search(r"\b(?:toss\w*|throw\w*|thrown|fling\w*|lob\w*) into\b", words) and not re.search(r"\bpad\b|half|side", words):
        return "cupboard"
    if re.search(r"cupboard|cabinet|closet", words):
        return "cupboard"
    if re.search(r"\bpad\b|target|goal", words):
        return "pad"
    r = _REGION_RE.search(words.replace(" half", "_half"))
    return r and {"near": "front", "far": "back"}.get(r.group(1), r.group(1))


def _comparison(node: list, ctx: str, units: dict) -> dict:
    op, args = node[0], node[1:]
    if len(args) >= 2 and not isinstance(args[0], list) and isinstance(args[-1], list):
        op, args = {"<": ">", "<=": ">=", ">": "<", ">=": "<="}.get(op, op), [args[-1]] + args[:-1]      # (> 0.05 (height cube))
    fn, rest = args[0], args[1:]
    q, name = _quantity(fn)
    value = _value(rest, units, {"tilt": "angle", "grip": "angle", "speed": "speed", "time": "time"}.get(q or "", "length"))
    hint = next((_UNITS[p] for p in re.split(r"[-_]", fn[0] if isinstance(fn, list) else fn) if p in _UNITS and len(p) > 1), None)
    if value and hint and not re.search(r"[a-z°]", " ".join(map(str, rest))):
        value = (value[0], hint)      # (height-cm cube): the unit in the function's name
    if op not in _COMPARE or not value or not name:
        return _unread(node, ctx)
    num, unit = value
    direction = _COMPARE[op]
    if name in ("left", "right"):      # left-of-centre < 0.3: y below 0.3; right-of-centre < 0.3: y above -0.3
        name, direction, num = "y", "<" if name == "left" else ">", num if name == "left" else "-" + num.lstrip("-")
    if name == "t":
        return {"items": [], "deadline": _seconds(num, unit or "s")} if direction == "<" else _unread(node, ctx)
    release = ctx == "release" or re.search(r"releas|\bdrop|landing|impact|let go", _words(fn))
    items = _bound(name, direction, num, unit, "release" if release else "")
    return {"items": items} if items else _unread(node, ctx)


def _context(words: str, ctx: str) -> str:
    return ("release" if re.search(r"releas|\bdrop|let go|land|place", words) else "carry" if re.search(r"carr|grasp|hold|lift|transport", words)
            else "goal" if re.search(r"\bend\b|final|goal", words) else ctx)


def _merged(readings: list[dict]) -> dict:
    r = _merged_readings(readings)      # (one item said twice, for the gripper and the cube, said once)
    return dict(r, items=list(dict.fromkeys(r["items"])))


def _read(node, ctx: str, units: dict) -> dict:
    """What one S-expression asks: {"goal", "deadline", "items": [(constraint, sentence)]}, as temporal_logic.py's."""
    if not isinstance(node, list) or not node:
        return {"items": []}
    head, args = (node[0], node[1:]) if isinstance(node[0], str) else ("", node)
    if len(node) == 3 and isinstance(node[1], str) and node[1] in _COMPARE and not isinstance(node[2], list):
        return _comparison([node[1], node[0], node[2]], ctx, units)      # infix: ((speed gripper) < 0.2)
    lists = [x for x in args if isinstance(x, list)]
    if head in _SKIPPED:
        return {"items": []}
    if head in ("and", "define", ":constraints", ":goal", "") or head.startswith(":"):
        inner = "rule" if head == ":constraints" else "goal" if head == ":goal" else ctx
        return _merged([_read(x, inner, units) for x in lists]) if lists else {"items": []}
    if head == "or":
        choices = [_sentence(_read(x, ctx, units)) for x in lists]
        return {"items": [("unread", "either " + " or ".join(choices))]}
    if head == "not" and lists:
        inner = lists[0]
        if inner and inner[0] in ("<", "<=", ">", ">="):      # not (x > v): x at most v
            return _comparison([{"<": ">=", "<=": ">", ">": "<=", ">=": "<"}[inner[0]]] + inner[1:], ctx, units)
        if _NO_TOSS_RE.match("¬" + _words(inner[:1]).replace(" ", "_")) or re.search(r"\b(?:toss|throw|thrown|airborne|flight|fling)", _words(inner)):
            return {"items": [("no_toss", "never toss it")]}
        return _unread(node, ctx)
    if head == "within" and lists:
        value = _value(args[:-1], units, "time")
        r = _read(lists[-1], "goal", units)
        if not value:
            return _unread(node, ctx)
        when = _seconds(value[0], value[1] or "s")
        return dict(r, deadline=when) if r.get("goal") or not any(k == "unread" for k, _ in r["items"]) else _unread(lists[-1], "goal", " within " + when)
    if head in ("always", "globally", "hold-during", "hold-after", "forall", "exists", "preference") and lists:
        return _read(lists[-1], "rule" if head != "exists" else ctx, units)
    if head in ("sometime", "eventually", "at-end") and lists:
        return _read(lists[-1], "goal", units)
    if head in ("imply", "when", "sometime-after") and len(lists) == 2:
        inner = _context(_words(lists[0]), "")
        return _read(lists[1], inner, units) if inner else _unread(node, ctx)
    if head in _COMPARE or head == "=":
        return _comparison(node, ctx, units)
    if head == "at-most-once" and lists:
        return {"items": [("unread", f"make sure that {_words(lists[0])} happens at most once")]}
    if lists and len(lists) == 1 and (head == "at" or re.match(r"(?:at|on|during|while)-", head)):
        return _read(lists[0], _context(_words(node[:-1]), ctx), units)      # (at end ...), (at-release ...)
    if lists:
        return _unread(node, ctx)
    return _fact(node, ctx)


def _fact(node: list, ctx: str) -> dict:
    """A predicate: a goal place, or a state the reader names (upright, pointing down, gentle)."""
    words = _words(node)
    if _NO_TOSS_RE.match("¬" + "".join(words.split()[:1])) and len(words.split()) <= 2 and ctx == "rule":
        return _unread(node, ctx)      # (always (tossed cube)): not what anyone asks
    if place := _place(node):
        return {"goal": place, "items": []}
    if re.search(r"\b(?:down|downward|vertical)\b", words) and re.search(_GRIPPER, words):
        return {"items": [("gripper_down", "keep the gripper pointing straight down")]}
    if re.search(r"\b(?:upright|level|flat|untilted)\b", words):
        return {"items": [("upright", "keep it upright")]}
    if re.search(r"\b(?:gentl|soft|careful)", words) and (ctx == "release" or re.search(r"releas|land|drop|set", words)):
        return {"items": [("gentle_release", "release it gently")]}
    return _unread(node, ctx)


def _gloss_units(comment: str) -> dict | None:
    """``; cm``, ``; units: metres, seconds``: the units its bare numbers are in (None: a gloss in words)."""
    words = re.findall(r"[a-z/°]+", comment.lower())
    if not words or any(w not in _UNITS and w not in ("in", "units", "unit", "all", "and", "are", "lengths", "distances",
                                                       "angles", "speeds", "times", "si") for w in words):
        return None
    units = {_KIND[_UNITS[w]]: _UNITS[w] for w in words if w in _UNITS}
    if "length" in units and "speed" not in units:
        units["speed"] = units["length"] + "/s"
    return units


def pddl_as_words(text: str) -> str:
    """``text`` with its PDDL goals and constraints as sentences; unchanged when it holds none."""
    if "(" not in text:
        return text
    units: dict = {"angle": "°"}      # a bare angle is in degrees (temporal_logic.py's state is in radians)
    original = text
    for m in re.finditer(r";([^;\n]*)$", original, flags=re.M):      # the units a gloss gives: read first, then dropped
        if (u := _gloss_units(m.group(1))) is not None:
            units, text = {**units, **u}, text.replace(m.group(0), "")
    spans = [(a, b, node) for a, b in _lists(text) if (node := _parse(text[a:b]))]
    readings: list[dict] = []
    out, i, pending = [], 0, None
    for a, b, node in spans:
        flat = not any(isinstance(x, list) for x in node)
        if not _is_planning(node) or (flat and (not _OBJECT_RE.search(" ".join(node[1:])) or (r := _fact(node, "goal")).get("goal") is None)):
            continue      # prose in parentheses, or a flat list that is no predicate of the cube's place: (left side)
        if not flat:
            r = _read(node, "", units)
        if pending is not None and not text[i:a].strip():      # (:goal ...) (:constraints ...): one request
            readings[pending] = _merged([readings[pending], r])
        else:
            out.append(text[i:a] + f"\ue000{len(readings)}\ue001")
            pending = len(readings)
            readings.append(r)
        i = b
    if not readings:
        return original
    s = "".join(out) + text[i:]
    # the problem file's sections an edit names: "from :constraints", "change :goal X to Y"
    s = re.sub(r"\s*\b(?:from|to|in|into|under|of)\s+(?:the\s+)?:(?:constraints|goal)\b(?:\s+(?:section|block|list|part))?", "", s)
    s = re.sub(r":(?:goal|constraints)\b\s*(?=\ue000)", "", s)
    s = re.sub(r":(goal|constraints)\b", r"\1", s)
    # "remove X and Y", "add X, Y": the verb said again before each
    s = re.sub(r"\b(remove|drop|delete|omit|strike|add|append|include|conjoin)(\s+(?:the\s+)?\ue000\d+\ue001)((?:\s*(?:,|,?\s*and)\s*\ue000\d+\ue001)+)",
               lambda m: m.group(1) + m.group(2) + m.group(3).replace("\ue000", m.group(1) + " \ue000"), s)
    return edits_as_words(s, readings)
