"""Logic-programming and specification-language notation said as the plain English the reader reads.

A person versed in logic writes the intent as clauses: Prolog / Datalog facts (``goal(on(cube, pad)).
max_tilt(10). deadline(minutes(2)). gentle_release.``), denials and ASP constraints (``:- tossed(cube).``,
``:- height(cube, H), H > 0.1.``: the body must never hold), rules whose head names a violation
(``unsafe :- speed(gripper, V), V > 0.2.``); OCL invariants and pre/post conditions (``context Task inv:
self.speed <= 0.2 and self.goal = #right``); Alloy facts, predicates and assertions (``fact { all t: Time |
tilt[t] < 15 }``, ``fact { no t: Time | tossed[t] }``, ``one sig Run { goal: Region }`` a declaration); and
edits them the same way (*"retract(max_tilt(10)). assert(deadline(20))."*, *"replace deadline(15) with
deadline(10)"*, *"inv: self.speed <= 0.15 (was 0.25)"*). Read here:

- each clause, invariant or fact body is turned into the S-expression planning_language.py reads, so that
  its predicates and functions are named by the words in their names (camelCase and paths split:
  ``self.gripper.angleFromDownDeg`` is the angle from down of the gripper, in degrees);
- a fact's name gives its bound's direction (max / limit / deadline / tolerance: an upper bound; min /
  at_least / lift: a lower one), ``keep_out(cupboard, 0.2)`` a clearance, ``keep_out(left, 0.3)`` a side;
  a unit wraps its number (``cm(1)``, ``cm_per_s(12)``, ``radius_m(0.2)``, ``minutes(2)``), else SI;
- a denial's body says what must not happen: its bindings (``height(cube, H)``) name the quantity its
  comparison bounds, flipped; ``\\+`` / ``not`` inside it a goal;
- ``retract`` / ``assert`` are said as *remove* / *add* (one retracted and one asserted of the same kind as a
  change), and temporal_logic.py's ``edits_as_words`` says the edits; ``(was ...)`` glosses are dropped.

Prose in parentheses (a space before them, words inside) and program code (``robot.run(goal="pad")``,
``.setMaxTiltDeg(10)``) are left alone.
"""
from __future__ import annotations

import re

from prism.personalize.planning_language import _UNITS, _place, _quantity, _read
from prism.personalize.temporal_logic import _closing, _keys, edits_as_words

_UNIT_DEFAULTS = {"angle": "°"}      # a bare angle is in degrees
_MAX = {"max", "maximum", "upper", "limit", "most", "cap", "ceiling", "under", "below"}
_MIN = {"min", "minimum", "lower", "least", "floor", "above", "over"}
_FILLER = {"at", "allowed", "permitted", "bound", "value", "the", "of", "self"}
_GOAL_HEADS = {"goal", "target", "objective", "task", "achieve", "aim", "want", "end_state", "final_state", "holds_at_end"}
_BAD_HEADS = r"violation|violated|bad|unsafe|error|forbidden|fail\w*|invalid|illegal|false|inconsistent|alarm"
_TERM_START = re.compile(r"(?<![\w.#$@'\"=/\\>])(?<!def )(?<!function )(?<!new )([a-z][a-z0-9_]*)\(")
_TOKEN = re.compile(r"\s*(-?\d*\.?\d+(?:e-?\d+)?[a-z/°]*|[A-Za-z_][\w]*|[(),\[\]])")
_CMP = r"=<|<=|>=|=>|\\=|!=|<>|=:=|==|=|<|>"
_OPS = {"=<": "<=", "<=": "<=", ">=": ">=", "=>": ">=", "<": "<", ">": ">", "=": "=", "==": "=", "=:=": "="}


def _snake(name: str) -> str:
    return re.sub(r"(?<=[a-z0-9])(?=[A-Z])", "-", name).lower().replace("_", "-")


# -- Prolog terms ---------------------------------------------------------------------------------------
def _parse_term(s: str):
    """A Prolog term as (name, [args]), a number as a str, a variable as "$V"; None if ``s`` is not one."""
    toks, pos = [], 0
    while pos < len(s.rstrip()):
        m = _TOKEN.match(s, pos)
        if not m:
            return None
        toks.append(m.group(1))
        pos = m.end()

    def term(i):
        if i >= len(toks):
            raise ValueError
        t = toks[i]
        if re.match(r"-?\d|\.\d", t):
            return t, i + 1
        if t[0].isupper() or t[0] == "_":
            return "$" + t, i + 1
        if not re.match(r"[a-z]", t):
            raise ValueError
        if i + 1 < len(toks) and toks[i + 1] == "(":
            args, i = [], i + 2
            while True:
                a, i = term(i)
                args.append(a)
                if toks[i] == ")":
                    return (t, args), i + 1
                if toks[i] != ",":
                    raise ValueError
                i += 1
        return (t, []), i + 1
    try:
        node, end = term(0)
    except (ValueError, IndexError):
        return None
    return node if end == len(toks) else None


def _unit(name: str) -> str:
    """The unit a wrapping term names: cm, cm_per_s, radius_m, minutes (its own name when none is known)."""
    toks = name.split("_")
    if "per" in toks:
        i = toks.index("per")
        return f"{_UNITS.get(toks[i - 1], toks[i - 1])}/{_UNITS.get(toks[i + 1], toks[i + 1]) if i + 1 < len(toks) else ''}"
    return next((t for t in reversed(toks) if t in _UNITS), name)


def _value(t) -> list | None:
    """A number, or a number in a unit term, as planning_language's value atoms."""
    if isinstance(t, str):
        return [t] if not t.startswith("$") else None
    name, args = t
    if len(args) == 1 and isinstance(args[0], str) and not args[0].startswith("$"):
        return [args[0], _unit(name)]
    return None


def _words_of(t) -> list[str]:
    if isinstance(t, str):
        return [] if t.startswith("$") else [t]
    return [_snake(t[0])] + [w for a in t[1] for w in _words_of(a)]


def _fn(head: str, args: list[str], default: str | None = None) -> tuple[list, str | None]:
    """A function's name said as planning_language's (``max_speed`` its speed, an upper bound), and the bound's
    direction its name gives."""
    toks = [t for t in re.split(r"[-_]", _snake(head)) if t]
    d = "<" if set(toks) & _MAX else ">" if set(toks) & _MIN else default
    toks = [t for t in toks if t not in _MAX | _MIN | _FILLER] or toks
    words = " ".join(toks + args)
    if re.search(r"deadline|timeout|\bdue\b|\btime\b|within|finish|duration|elapsed|makespan", words):
        return ["-".join(["time"] + [t for t in toks if t in _UNITS and len(t) > 1])], d or "<"
    if re.search(r"toleran|accura|precis|error", words):
        return ["distance", "pad"], "<"
    if re.search(r"keep.?out|avoid|away|clearance|exclu|forbid|stay.?out|no.?go", words):
        side = next((w for w in ("cupboard", "pad", "left", "right") if w in words), None)
        if side in ("left", "right"):
            return [f"{side}-of-centre"], "<"
        return ["distance", side or "cupboard"], ">"
    if re.search(r"vertical|plumb", words) and not re.search(r"angle|tilt", words):
        toks = ["angle"] + toks
    return ["-".join(toks)] + args, d


def _bound_node(op: str, lhs_head: str, lhs_args: list[str], value: list) -> list:
    fn, d = _fn(lhs_head, lhs_args)
    op = _OPS.get(op, op)
    if op == "=":
        op = {"<": "<=", ">": ">="}.get(d or "", "=")
    return [op, fn] + value


def _fact_node(t, ctx: str = "") -> list:
    """A Prolog fact as the S-expression it says."""
    name, args = t
    if name in _GOAL_HEADS and len(args) == 1 and not isinstance(args[0], str):
        return ["sometime", _fact_node(args[0], "goal")]
    if re.fullmatch(r"not|neg|never|no|forbid\w*|avoid|prohibit\w*", name) and len(args) == 1 and not isinstance(args[0], str):
        return ["not", _fact_node(args[0])]
    values = [v for a in args if (v := _value(a))]
    others = [w for a in args if not _value(a) for w in _words_of(a)]
    if values and len(values) == 1:
        fn, d = _fn(name, others, "<")
        return [{"<": "<=", ">": ">="}[d or "<"], fn] + values[0]
    m = re.match(r"(?:no|not|never|avoid|forbid)_(\w+)$", name)
    if m and not values:
        return ["not", [m.group(1).replace("_", "-")] + others]
    return [_snake(name)] + [w for a in args for w in (_words_of(a) if not _value(a) else _value(a))]


def _body_node(body: str):
    """A denial's body, what must never hold, as the S-expression of what must hold instead."""
    lits = [p.strip() for p in _split_top(body, ",") if p.strip()]
    bound, cmps, conds, negs = {}, [], [], []
    for lit in lits:
        if m := re.fullmatch(rf"(\S.*?)\s*({_CMP})\s*(\S.*)", lit):
            cmps.append((m.group(1), m.group(2), m.group(3)))
            continue
        neg = re.match(r"(?:\\\+|not\s+|¬)\s*", lit)
        t = _parse_term(lit[neg.end():] if neg else lit)
        if t is None:
            return None
        if isinstance(t, tuple) and t[1] and isinstance(t[1][-1], str) and t[1][-1].startswith("$") and not neg:
            bound[t[1][-1]] = (t[0], [w for a in t[1][:-1] for w in _words_of(a)])
        else:
            (negs if neg else conds).append(_fact_node(t) if isinstance(t, tuple) else None)
    if None in conds or None in negs:
        return None
    nodes = []
    for lhs, op, rhs in cmps:
        sides = [_side(lhs, bound), _side(rhs, bound)]
        if None in sides:
            return None
        if isinstance(sides[0], list) and sides[0] and sides[0][0] == "$num":      # 0.1 < H: H > 0.1
            sides, op = sides[::-1], {"<": ">", ">": "<", "=<": ">=", "<=": ">=", ">=": "<=", "=>": "<="}.get(op, op)
        (head, args), value = sides
        nodes.append(["not", _bound_node(op, head, args, value[1:])])
    if not cmps and not negs and len(conds) == 1:
        nodes.append(["not", conds[0]])
        conds = []
    nodes += [["sometime", n] for n in negs]      # :- not on(cube, pad): it must end on the pad
    if len(nodes) != 1:
        return None if not nodes else ["and"] + nodes if not conds else None
    return ["imply", conds[0], nodes[0]] if len(conds) == 1 else nodes[0] if not conds else None


def _side(s: str, bound: dict):
    s = s.strip()
    if s.startswith(("$", "_")) or re.match(r"[A-Z]\w*$", s):
        return bound.get("$" + s)
    t = _parse_term(s)
    if isinstance(t, str):
        return ["$num", t] if not t.startswith("$") else bound.get(t)
    if t and (v := _value(t)) and t[0] in _UNITS or (t and _unit(t[0]) != t[0]):
        return ["$num"] + (v or [])
    return (t[0], [w for a in t[1] for w in _words_of(a)]) if t else None


# -- OCL and Alloy formulas -------------------------------------------------------------------------------
def _formula(s: str):
    """An OCL or Alloy formula as an S-expression (None: not one)."""
    s = s.strip()
    while s.startswith("(") and s.endswith(")") and _balanced(s[1:-1]):
        s = s[1:-1].strip()
    for sep, head in ((r"\s+(?:implies|=>)\s+", "imply"), (r"\s+(?:and)\s+|\s*&&\s*", "and"), (r"\s+(?:or)\s+|\s*\|\|\s*", "or")):
        parts = _split_top(s, sep)
        if len(parts) > 1:
            nodes = [_formula(p) for p in parts]
            return None if None in nodes else [head] + nodes
    if m := re.match(r"(all|no|some|one|lone)\s+[\w,\s]+:\s*[\w.]+\s*\|\s*(.+)$", s, re.S):
        inner = _formula(m.group(2))
        return inner and {"all": ["always", inner], "no": ["always", ["not", inner]]}.get(m.group(1), ["sometime", inner])
    if m := re.match(r"(not|!|always|eventually|after|finally|historically)\b\s*(.+)$", s, re.S):
        inner = _formula(m.group(2))
        return inner and {"not": ["not", inner], "!": ["not", inner], "always": ["always", inner], "historically": ["always", inner]}.get(
            m.group(1), ["sometime", inner])
    if m := re.fullmatch(r"(.+?)\s*(<=|>=|=<|<>|!=|=|<|>)\s*(.+)", s, re.S):
        lhs, op, rhs = _operand(m.group(1)), m.group(2), _operand(m.group(3))
        if lhs is None or rhs is None:
            return None
        if lhs[0] in ("num", "lit") and rhs[0] == "fn":
            lhs, rhs, op = rhs, lhs, {"<": ">", ">": "<", "<=": ">=", ">=": "<=", "=<": ">="}.get(op, op)
        if lhs[0] != "fn":
            return None
        head, args = lhs[1]
        if rhs[0] == "num":
            return _bound_node(op, head, args, rhs[1])
        if rhs[0] == "lit" and op == "=":
            if rhs[1] in ("true", "false"):
                node = [_snake(head)] + args
                return node if rhs[1] == "true" else ["not", node]
            if _place(rhs[1]):
                return ["sometime", ["on", "cube", rhs[1]]]
        return [_snake(head)] + args + ["is", rhs[1][1] if rhs[0] == "fn" else rhs[1]]
    o = _operand(s)
    return [_snake(o[1][0])] + o[1][1] if o and o[0] == "fn" else None


def _operand(s: str):
    """("num", value atoms), ("lit", word) or ("fn", (head, args)) for one side of a comparison."""
    s = s.strip()
    if m := re.fullmatch(r"(-?\d*\.?\d+)\s*([a-z/°]+)?", s):
        return "num", [m.group(1)] + ([m.group(2)] if m.group(2) else [])
    if m := re.fullmatch(r"(?:#|\w+::|')?([A-Za-z]\w*)'?", s):
        if s[0] in "#'" or "::" in s or s[0].isupper() or s in ("true", "false"):
            return "lit", m.group(1).lower()
    if not re.fullmatch(r"[\w.\[\]()\s,]+", s):
        return None
    brackets = re.findall(r"[\[(]([^\])]*)[\])]", s)
    args = [_snake(a) for b in brackets for a in re.split(r"\s*,\s*", b) if len(a) > 1 and not re.fullmatch(r"[A-Z]|\d+", a)]
    path = [p for p in re.sub(r"[\[(][^\])]*[\])]", "", s).split(".") if p and p.strip() != "self"]
    if not path or not all(re.fullmatch(r"\s*[A-Za-z_]\w*\s*", p) for p in path):
        return None
    return "fn", (path[-1].strip(), [_snake(p.strip()) for p in path[:-1]] + args)


def _balanced(s: str) -> bool:
    depth = 0
    for ch in s:
        depth += (ch == "(") - (ch == ")")
        if depth < 0:
            return False
    return depth == 0


def _split_top(s: str, sep: str) -> list[str]:
    parts, start, depth = [], 0, 0
    for m in re.finditer(rf"[()\[\]{{}}]|{sep}", s):
        if m.group(0) in "([{":
            depth += 1
        elif m.group(0) in ")]}":
            depth -= 1
        elif depth == 0:
            parts.append(s[start:m.start()])
            start = m.end()
    return parts + [s[start:]]


# -- the text -----------------------------------------------------------------------------------------------
_OCL_RE = re.compile(r"(?:\bcontext\s+[\w:]+(?:\([^()]*\))?\s*)?\b(?:inv|pre|post)\b\s*\w*\s*:(?!-)\s*(.+?)"
                     r"(?=\s*(?:\bcontext\s+\w+|\b(?:inv|pre|post)\b\s*\w*\s*:)|\n|$)", re.S)
_ALLOY_RE = re.compile(r"\b(?:(?:one|lone|some|abstract)\s+)?sig\s+[\w, ]+(?:\s+(?:extends|in)\s+\w+)?\s*\{[^{}]*\}|"
                       r"\b(?:fact|pred|assert)\b\s*(?:\w+\s*)?(?:\[[^\]]*\]\s*)?\{([^{}]*)\}")
# what follows a clause: its full stop, the end, the next clause, or an edit's "with" / "to"
_FOLLOWS_RE = re.compile(r"\s*(?:\.(?=\s|$)|$|,(?=\s)|\s+(?:with|to|by|into|for|instead|and|then)\b)")
_DENIAL_RE = re.compile(r"(?:(?<![\w)])([a-z]\w*(?:\([^()]*\))?)\s*)?(?<![\w)]):[-~]\s*(.+?)\s*\.(?=\s|$)", re.S)


def logic_as_words(text: str) -> str:
    """``text`` with its Prolog / Datalog clauses, OCL constraints and Alloy facts as sentences; unchanged when
    it holds none."""
    if re.search(r"[□◇∧∨∀∃‖¬]", text):
        return text      # temporal logic, read by temporal_logic.py
    readings: list[dict] = []

    def hold(node) -> str | None:
        if node is None:
            return None
        readings.append(_zero_side(node) or _read(node, "", _UNIT_DEFAULTS))
        return f"\ue000{len(readings) - 1}\ue001"

    def alloy(m: re.Match) -> str:
        if m.group(1) is None:
            return ""      # a signature: a declaration, not a request
        nodes = [_formula(p) for p in re.split(r"\n|(?<=\])\s+(?=[a-z])", m.group(1)) if p.strip()]
        return "; ".join(h or m.group(0) for h in map(hold, nodes)) + "; " if nodes else ""

    def ocl(m: re.Match) -> str:
        held = hold(_formula(re.sub(r"\s*\(was\s+[^()]*\)", "", m.group(1))))
        return (held + " ") if held else m.group(0)

    def denial(m: re.Match) -> str:
        head = m.group(1)
        if head and not re.search(_BAD_HEADS, head):
            return m.group(0)
        return (held + ".") if (held := hold(_body_node(m.group(2)))) else m.group(0)

    s = _ALLOY_RE.sub(alloy, text) if re.search(r"\b(?:fact|sig|pred|assert)\b[^{}]*\{", text) else text
    s = _OCL_RE.sub(ocl, s)
    s = _DENIAL_RE.sub(denial, s)
    out, i = [], 0
    for m in _TERM_START.finditer(s):
        if m.start() < i:
            continue
        end = _closing(s, m.end() - 1) + 1
        t = _parse_term(s[m.start():end]) if end > 0 else None
        if t is None or not _FOLLOWS_RE.match(s, end) or (m.start() and not re.match(r"[\s,;]", s[m.start() - 1])) or re.search(r"\b(?:return|def|yield|await|lambda|print|if|while)\s*$", s[:m.start()]) or (
                not re.match(r"retract|assert", t[0]) and all(isinstance(a, tuple) and not a[1] and len(a[0]) == 1 for a in t[1])):
            continue      # prose (cube(s)), maths (tilt(t) < 10), code (a call's keyword arguments, a method chained on)
        if t[0] in ("retract", "retractall", "assert", "asserta", "assertz") and len(t[1]) == 1 and isinstance(t[1][0], tuple):
            held = ("remove " if t[0].startswith("retract") else "add ") + hold(_fact_node(t[1][0]))
        else:
            held = hold(_fact_node(t))
        out.append(s[i:m.start()] + held)
        i = end
    s = "".join(out) + s[i:]
    if readings and re.search(r"\ue001\s*\.", s):      # a bare atom among the facts is a flag: gentle_release.
        s = re.sub(r"(?:(?<=^)|(?<=\.\s)|(?<=\ue001\s))([a-z][a-z0-9]*(?:_[a-z0-9]+)+|[a-z]+)\s*\.(?=\s|$)",
                   lambda m: (hold(_fact_node((m.group(1), []))) or m.group(0)) + ".", s)
    if not readings:
        return text
    # retract X ... assert Y of the same kind: X changed to Y
    s = re.sub(r"\bremove (\ue000(\d+)\ue001)\s*[.,;]?\s*(?:and\s+)?add (\ue000(\d+)\ue001)",
               lambda m: f"change {m.group(1)} to {m.group(3)}" if _keys(readings[int(m.group(2))]) == _keys(readings[int(m.group(4))])
               else m.group(0), s)
    s = re.sub(r"(\ue001)\s*\.(?=\s|$)", r"\1.", s)
    return edits_as_words(s, readings)


def _zero_side(node) -> dict | None:
    """y kept at or below 0 (``:- pos_y(cube, Y), Y > 0.``): the whole left side kept out of (left is +y)."""
    while isinstance(node, list) and node and node[0] in ("always", "and") and len(node) == 2:
        node = node[1]
    flip = isinstance(node, list) and len(node) == 2 and node[0] == "not"
    cmp = node[1] if flip else node
    if not (isinstance(cmp, list) and len(cmp) == 3 and cmp[0] in ("<", "<=", ">", ">=") and isinstance(cmp[1], list)
            and re.fullmatch(r"-?0*\.?0+", str(cmp[2])) and _quantity(cmp[1]) == ("y", "y")):
        return None
    side = "left" if (cmp[0][0] == "<") != flip else "right"
    return {"items": [(f"keep_out_{side}", f"never go more than 0 m to the {side} of the centre line")]}
