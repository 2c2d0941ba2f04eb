"""Layouts and notations said as the plain lines the reader reads, before the text is split.

Four families, all ways of writing a request that carry no words of their own:

- a table or a checklist pasted into a message: a markdown table's rows, CSV rows (``goal,pad``,
  ``max_tilt_deg,8``) and checkbox items. Each row becomes a ``key: value`` line, which
  :func:`prism.personalize.clauses.key_values_as_words` then reads like a config file's; a header
  row of generic column names says nothing, and an unticked box (``- [ ] gentle release``) asks for
  nothing;
- acceptance criteria (*Given ..., When ..., Then ..., And ...*) and a user story (*As a tester I
  want ... so that ...*): what is given, when it runs and why are scaffolding;
- a programmer's edits: ``deadline += 5``, ``speed_limit *= 0.5``, ``del max_height``, their SQL
  (``UPDATE limits SET speed = speed * 0.6``, ``DELETE FROM constraints WHERE name = 'tilt'``), and a
  bound with no unit (``tilt <= 5``) in the unit its name has, with a comment after the code (``# was
  too low``, ``-- too far right``) dropped;
- a physicist's notation: superscript exponents and scientific notation (``2×10⁻¹ m/s``), the
  symbols of a bound (``⩽``, ``∀t``, ``h ∈ [5, 15] cm``), and the symbols a methods section names
  the quantities by (``Δt``, ``θ``, ``h_max``, ``v_eef``, ``‖x_cube − x_pad‖``), each as the words
  the vocabulary reads; a coordinate's gloss of a table half (``the left half (y > 0)``) restates
  the half and is dropped.
"""
from __future__ import annotations

import re

# ---------------------------------------------------------------------------- tables and checklists

# a header's column names: words that name the columns, not a request
_HEADER_WORDS = frozenset("constraint constraints value values field fields key keys parameter parameters param params "
                          "setting settings limit limits name names item items rule rules requirement requirements spec "
                          "what goal target unit units bound bounds quantity property threshold notes note".split())
_GOAL_COLUMN = frozenset(("goal", "target", "task"))
_TABLE_SEPARATOR_RE = re.compile(r"^\s*\|?\s*:?-{2,}:?\s*(?:\|\s*:?-{2,}:?\s*)*\|?\s*$")
_CSV_ROW_RE = re.compile(r"^\s*[A-Za-z][\w]*(?:,[^,\n]*[^,\s][^,\n]*){1,3}\s*$")
_UNTICKED_RE = re.compile(r"(?m)^[ \t]*(?:[-*+][ \t]+)?(?:\[ \]|\u2610)[^\n]*(?:\n|$)")
_UNTICKED_BOX_RE = re.compile(r"(?m)^([ \t]*(?:[-*+][ \t]+)?)(?:\[ \]|\u2610)[ \t]*")
_TICKED_RE = re.compile(r"(?m)^([ \t]*(?:[-*+][ \t]+)?)(?:\[[xX\u2713\u2714]\]|[\u2611\u2705\u2714])[ \t]*")


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def _is_header(cells: list[str]) -> bool:
    words = [w for c in cells for w in re.split(r"[\s_/()-]+", c.lower()) if w]
    return bool(words) and all(w in _HEADER_WORDS for w in words)


def _row_as_line(cells: list[str], header: list[str] | None) -> str:
    """One row as ``key: value`` lines: a goal column's cell as the goal, the rest as the key (the
    first cells) and its value (the last)."""
    lines = []
    if header:
        for i, name in enumerate(header):
            if name.lower() in _GOAL_COLUMN and i < len(cells) and cells[i]:
                lines.append(f"goal: {cells[i]}")
        cells = [c for i, c in enumerate(cells) if not (i < len(header) and header[i].lower() in _GOAL_COLUMN)]
    cells = [c for c in cells if c]
    if len(cells) == 1:
        lines.append(cells[0])
    elif cells:
        key = cells[0]
        if key.lower() in _GOAL_COLUMN:     # "goal,region,back": the goal is the rest
            lines.append(f"{key}: {' '.join(cells[1:])}")
        else:
            lines.append(f"{' '.join(cells[:-1])}: {cells[-1]}")
    return "\n".join(lines)


def _table_as_lines(block: list[str], csv: bool) -> list[str]:
    rows = [(line.split(",") if csv else _cells(line)) for line in block if not _TABLE_SEPARATOR_RE.match(line)]
    rows = [[c.strip() for c in r] for r in rows]
    header = None
    if rows and _is_header(rows[0]):
        header, rows = rows[0], rows[1:]
    return [_row_as_line(r, header) for r in rows]


# the line that introduces a list or a table: "Please run with these settings:", "task checklist:"
_LEAD_IN_RE = re.compile(r"(?m)^([^\n]*):[ \t]*\n(?=(?:[ \t]*\n)*[ \t]*(?:[-*+\u2022][ \t]|\||\d{1,2}[.)][ \t]|[A-Za-z]\w*,\S))")
_THESE_ITEMS_RE = re.compile(r"\s*\b(?:(?:with|using|per|under|given)\s+)?(?:these|the following|this|the below|the) "
                             r"(?:limits|settings|constraints|parameters|params|values|rules|specs?|requirements|options|"
                             r"config(?:uration)?|items|conditions)\b(?:\s+please)?", re.IGNORECASE)
_ASKING_WORD_RE = re.compile(r"\d|\b(?:cube|block|pad|cupboard|table|left|right|front|back|toss\w*|throw\w*|place|put|lift\w*|"
                             r"gripper|upright|tilt|speed|height|deadline|slow\w*|fast\w*|gentl\w*|carry|drop)\b", re.IGNORECASE)


def _lead_in(m: re.Match) -> str:
    line = _THESE_ITEMS_RE.sub("", m.group(1)).rstrip(" ,")
    return (line + ".\n") if _ASKING_WORD_RE.search(line) else "\n"


# a web form's fields: "Max speed: [0.2] m/s", "Goal: [Pad]", "Max height (cm): 25", "Field 2 (Keep out right, m): 0.35",
# and a query string "goal=place_on_pad&tolerance_cm=2"
_FORM_BRACKET_RE = re.compile(r"(?m)(^|(?<=\])[ \t]*|(?<=\][ \t]m/s)[ \t]*)([^\n:\[\]]{1,40}):[ \t]*\[([^\[\]\n]*)\]")
_FORM_UNIT_LABEL_RE = re.compile(r"(?m)^(?:field \d+\s*)?\(?([^\n:()]{1,40}?)(?:,\s*|\s*\()(mm|cm|m|s|sec|seconds|deg|degrees|m/s|cm/s|min)\)?\)?:[ \t]*"
                                 r"(-?\d+(?:\.\d+)?)[ \t]*$", re.IGNORECASE)
_FIELD_LABEL_RE = re.compile(r"(?m)^field \d+\s*\(([^\n()]{1,40})\)\s*:", re.IGNORECASE)


def form_fields_as_lines(text: str) -> str:
    """A web form's fields as ``key: value`` lines: the brackets around a value, a unit said in the
    label, a numbered field's name; a query string's ``&`` parts as lines."""
    if re.fullmatch(r"\s*\w+=[^\s&]+(?:&\w+=[^\s&]*)+\s*", text):
        text = text.strip().replace("&", "\n")
    def field(m: re.Match) -> str:
        label, value = m.group(2).strip(), m.group(3).strip()
        if value.lower() in ("x", "✓", "✔", "yes", "on", "true"):
            return f"\n{label}."                      # a ticked field: what its label names
        return "\n" if not value else f"\n{label}: {value}"
    # (a form has fields, or one field holding a number, a tick or an edit; a lone bracketed word list is a snippet's)
    fields = _FORM_BRACKET_RE.findall(text)
    if len(fields) >= 2 or fields and re.fullmatch(r"\s*(?:-?\d+(?:\.\d+)?(?:\s*(?:->|→)\s*-?\d+(?:\.\d+)?)?|x|remove|delete|none)\s*",
                                                  fields[0][2], re.IGNORECASE):
        text = re.sub(r"\[\s*-?\d+(?:\.\d+)?\s*(?:->|→)\s*(-?\d+(?:\.\d+)?)\s*\]", r"[\1]", text)      # "[12 -> 9]": the new value
        text = re.sub(r"(?m)^([^\n:\[\]]{1,40}):[ \t]*\[\s*(?:x\s*\]\s*remove|remove|delete|none)\s*\]?", r"remove the \1", text,
                      flags=re.IGNORECASE)
        text = re.sub(r"(?<=[;|])\s*([^\n:\[\];|]{1,40}):[ \t]*\[\s*(?:remove|delete)\s*\]", r" remove the \1", text, flags=re.IGNORECASE)
        text = re.sub(r"\|?\s*[^|\n:]{1,40}:\s*\[[^\]]*\][^|\n]*\(unchanged\)", "", text)     # a field left as it is
        text = _FORM_BRACKET_RE.sub(field, text)
    text = _FIELD_LABEL_RE.sub(r"\1:", text)
    text = _FORM_UNIT_LABEL_RE.sub(r"\1: \3 \2", text)
    if re.search(r"(?im)^\s*region\s*[:=]", text):      # "Task type: Place in region" then "Region: Left": the region is the goal
        text = re.sub(r"(?im)^[^\n:=]{0,20}[:=]\s*place[ _]in[ _]region\s*$", "", text)
    # ("keep_out=right; boundary_m=0.3": one keep-out and its distance; "keep_out: right, 0.3 m" is read as it is)
    return keep_out_keys_as_one(text, alone_as_rule=False)


def tables_as_lines(text: str) -> str:
    """``text`` with its markdown tables, CSV rows and checkbox items as one ``key: value`` line per
    row, and the line that introduces them (*these settings:*) as what it asks itself; prose unchanged."""
    # unticked boxes beside ticked ones are options not chosen; with none ticked, a to-do list's items
    text = _TICKED_RE.sub(r"\1", _UNTICKED_RE.sub("", text)) if _TICKED_RE.search(text) else _UNTICKED_BOX_RE.sub(r"\1", text)
    text = _LEAD_IN_RE.sub(_lead_in, text)
    if "|" not in text and "," not in text:
        return text
    lines = text.split("\n")
    out: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        kind = "md" if line.strip().startswith("|") and line.count("|") >= 2 else \
            "csv" if _CSV_ROW_RE.match(line) and ", " not in line else None
        if kind is None:
            out.append(line)
            i += 1
            continue
        j = i
        while j < len(lines) and (
                (kind == "md" and lines[j].strip().startswith("|") and lines[j].count("|") >= 2) or
                (kind == "csv" and _CSV_ROW_RE.match(lines[j]) and ", " not in lines[j])):
            j += 1
        block = lines[i:j]
        if kind == "csv" and len(block) == 1 and len(lines) == 1 and not re.match(r"(?i)goal\b", block[0]):
            out.append(line)        # one line of text with commas and no spaces is not a table by itself
        else:
            out.extend(f"{row}." if row and not row.endswith((".", ":")) else row for row in _table_as_lines(block, kind == "csv"))
        i = j
    return "\n".join(out)


# a key's unit, from its suffix or the quantity it names ("speed_limit" in m/s, "max_tilt" in degrees)
_KEY_UNITS = ((r"\brads?$|\bradians?$", "radians"), (r"\bkmh$|\bkph$|\bkm (?:per )?h$", "km/h"), (r"\bcm (?:per )?s(?:ec(?:ond)?s?)?$|\bcm/s$|\bcmps$", "cm/s"), (r"\bmm (?:per )?s$|\bmm/s$", "mm/s"), (r"\bft (?:per )?s$|\bft/s$", "ft/s"),
              (r"(?:^|(?:time|deadline|duration|elapsed|timeout)\w* )(?:min|minutes?)$", "minutes"),
              (r"(?:height|dist\w*|lift|clearance|radius|boundary|tol\w*) (?:in|inch(?:es)?)$", "inches"),
              (r"\bmps$|\bm/s$|speed|veloc|\bv ?max\b|\bvmax\b|^gentle release$", "m/s"),
              (r"\bdeg$|\bdegrees?$|tilt|angle|^upright$|^gripper down$", "degrees"),
              (r"\bms$|\bmsec$", "ms"), (r"\bcm$", "cm"), (r"\bmm$", "mm"), (r"\bs$|\bsecs?$|\bseconds$|time|deadline|timeout|duration|elapsed", "s"),
              (r"\bm$|height|tol|tolerance|radius|clearance|boundary|dist|lift|carry|^keep out (?:cupboard|left|right)$", "m"))


def key_unit(words: str) -> str | None:
    return next((unit for rx, unit in _KEY_UNITS if re.search(rx, words)), None)


_UNIT_SUFFIX_RE = re.compile(r"\s+(?:(?:cm|mm|m|ft) (?:per )?s(?:ec(?:ond)?s?)?|deg|rad|s|secs?|ms|m|cm|mm|mps|cmps|kmh|kph|min|in|ft)$")


def key_without_unit(words: str) -> str:
    """A key's words without the unit suffix ``key_unit`` reads ("max tilt deg": "max tilt")."""
    return _UNIT_SUFFIX_RE.sub("", words)


# acceptance criteria: "Given the cube on the table, When the robot runs, Then the cube rests on the pad,
# And the tilt never exceeds 10°"; a user story's "As a tester, I want ... so that the tests pass"
_GHERKIN_RE = re.compile(r"(?:^|(?<=[\s,.;]))(?:Given|When)\b")
_SCENARIO_LABEL_RE = re.compile(r"(?m)(?:^|(?<=[.\n]))\s*(?:Scenario(?: Outline)?|Feature|Background|User story|Story|Acceptance criteria)\s*:[^.\n]*[.\n]?")
_GIVEN_WHEN_RE = re.compile(r"(?:^|(?<=[\s,.;]))(?:Given|When)\b[^\n]*?(?=,?\s*\b(?:When|Then)\b|\n|$)")
_THEN_AND_RE = re.compile(r"(?:^|(?<=[\s,;]))(?:Then|And|But)\b\s*")
_AS_A_RE = re.compile(r"\b[Aa]s an? (?:[\w-]+ ){0,3}?(?=I (?:want|need|would like)\b)|,?\s*\bso that\b[^.\n]*")


def scaffolding_as_lines(text: str) -> str:
    """``text`` with acceptance criteria's and a user story's scaffolding dropped: the labels, what
    is given, when it runs and why; what *Then* and *And* state is what is asked."""
    if _GHERKIN_RE.search(text) and re.search(r"\bThen\b", text):
        text = _SCENARIO_LABEL_RE.sub(" ", text)
        text = _GIVEN_WHEN_RE.sub("", text)
        text = _THEN_AND_RE.sub("; make sure ", text)     # (each one a requirement, said as one)
    elif re.search(r"\b[Aa]s an? (?:[\w-]+ ){0,3}?I (?:want|need|would like)\b", text):
        text = _AS_A_RE.sub("", re.sub(r"\b(?:User story|Story)\s*:\s*", "", text))
    return text


# ---------------------------------------------------------------------------- a programmer's notation

# "deadline += 5", "speed_limit *= 0.5", "cfg.max_height -= 0.05", "del deadline", and a comment after code
_AUGMENTED_RE = re.compile(r"(?<![\w.])(?:\w+\.|\w+\[['\"])?([A-Za-z]\w*)['\"]?\]?\s*(\+=|-=|\*=|/=)\s*(\d+(?:\.\d+)?|\.\d+)"
                           r"(?:\s*([a-z°/]+))?")
_DEL_RE = re.compile(r"(?<![\w.])del\s+(?:\w+\.|\w+\[['\"])?([A-Za-z]\w*)['\"]?\]?")
_NONE_RE = re.compile(r"(?<![\w.])(?:\w+\.)?([A-Za-z]\w*)\s*=\s*(?:None|null|nil)\b")
_CODE_COMMENT_RE = re.compile(r"(?m)^([^#\n]*(?:[=(\[{:]|\bdel\b)[^#\n]*?)\s+#(?!\d)[^\n]*$")


def _augmented(m: re.Match) -> str:
    words = re.sub(r"_+", " ", m.group(1)).strip().lower()
    op, value, unit = m.group(2), float(m.group(3)), m.group(4) or key_unit(words) or ""
    if op in ("*=", "/="):
        factor = value if op == "*=" else 1.0 / max(value, 1e-9)
        return (f"increase the {words} by a factor of {factor:g}" if factor >= 1
                else f"reduce the {words} by a factor of {1.0 / max(factor, 1e-9):g}")
    return f"{'raise' if op == '+=' else 'reduce'} the {words} by {m.group(3)} {unit}".rstrip()


# a Python call or dict pasted in: "dict(goal='pad', max_speed=0.2)", "cfg = {'goal': 'back', 'deadline_s': 40}"
# (a call's name touches its bracket, and an argument is named or quoted: "the left half (y > 0)" is prose)
_PYTHON_RE = re.compile(r"\b[A-Za-z_][\w.]*\(\s*(?:[A-Za-z_]\w*\s*=(?!=)|\*\*|['\"])|\{\s*['\"]\w+['\"]\s*:")
_RADIANS_OF_DEGREES_RE = re.compile(r"\b(?:np|numpy|math|torch)\.(?:deg2rad|radians)\(\s*(\d+(?:\.\d+)?)\s*\)")
_ASSIGNED_TO_RE = re.compile(r"(?m)(^|[:;\n])\s*[A-Za-z_][\w.]*\s*=\s*(?=[A-Za-z_][\w.]*\s*\(|\{)")
# "tilt<=10" inside a call: the bound, in the unit the key names
_KEY_BOUND_RE = re.compile(r"\b([A-Za-z_]\w*)\s*(<=|>=|<|>)\s*(\d+(?:\.\d+)?|\.\d+)(?![\d.])"
                           r"(?!\s*(?:°|%|/|(?:mm|cm|m|s|secs?|seconds?|deg|degrees?|rad|min|mins?|minutes?|in|inch\w*|ft|feet|mph)(?![a-z])))")
# "keep_out='cupboard', keep_out_radius=0.2", "avoid='left', boundary_m=0.3": one keep-out and its distance
_KEEP_OUT_KEY_RE = re.compile(r"\b(?:keep_?out(?:_side|_region|_zone)?|avoid|exclude|no_?go(?:_zone)?)\s*[:=]\s*(cupboard|left|right)\b"
                              r"(?:[,;\s]+(?:keep_?out_)?(?:radius|boundary|dist(?:ance)?|margin|clearance)(?:_m)?\s*[:=]\s*(\d+(?:\.\d+)?|\.\d+))?")
_CALL_HEAD_RE = re.compile(r"\b[A-Za-z_][\w.]*\(\s*(?=[A-Za-z_]\w*\s*(?:=|<=|>=|<|>)|\*\*|['\"]|\))")
_SPLAT_RE = re.compile(r"\*\*\s*\w+")


def keep_out_keys_as_one(text: str, alone_as_rule: bool = True) -> str:
    """"keep_out: cupboard" and the radius key after it as one keep-out and its distance; a
    keep-out key with no distance after it as the rule in words (``alone_as_rule``) or as it is."""
    def joined(m: re.Match) -> str:
        if m.group(2):
            return f"keep_out_{m.group(1)}: {m.group(2)} m"
        if not alone_as_rule:
            return m.group(0)
        return f"stay out of the {m.group(1)}" + (" side" if m.group(1) != "cupboard" else "")
    # ("keep_out_cupboard: true" is "keep_out: cupboard": a form's ticked box, its radius in the next field)
    text = re.sub(r"\b(?:keep_?out|avoid)_(cupboard|left|right)\s*[:=]\s*(?:true|yes|on|1)\b", r"keep_out: \1", text)
    # ("keep_out_left_boundary_cm: 20", "avoid_right_side_boundary_m: 0.35": one keep-out and its distance in the key's unit)
    text = re.sub(r"\b(?:keep_?out|avoid)_(cupboard|left|right)(?:_side|_zone)?_(?:boundary|radius|dist(?:ance)?|margin|clearance)"
                  r"(?:_(cm|mm|m))?\s*[:=]\s*(\d+(?:\.\d+)?)", lambda m: f"keep_out_{m.group(1)}: {m.group(3)} {m.group(2) or 'm'}", text)
    return _KEEP_OUT_KEY_RE.sub(joined, text)


def _python_as_lines(text: str) -> str:
    """A pasted call's or dict's arguments as ``key: value`` items: the call's name, the brackets,
    the quotes and ``**kwargs`` are layout."""
    text = re.sub(r"(?m)^\s*#[^\n]*(?:\n|$)", "", text)       # a line of comment in code says why
    text = _RADIANS_OF_DEGREES_RE.sub(r"\1 degrees", text)
    text = _ASSIGNED_TO_RE.sub(r"\1 ", text)
    text = _SPLAT_RE.sub("", _CALL_HEAD_RE.sub("; ", text))
    text = re.sub(r"['\"]\s*(\w[\w ]*?)\s*['\"]\s*:", r"\1:", text)         # 'goal': -> goal:
    text = re.sub(r"([:=])\s*['\"]([^'\"\n]*)['\"]", r"\1 \2", text)          # ='pad' -> = pad
    text = re.sub(r"\b(True|False|None)\b", lambda m: m.group(1).lower(), text)
    text = re.sub(r"\b(goal|task)\s*:\s*(?:region|place_in_region|half)\s*,\s*region\s*:", r"\1:", text)   # the region's goal, then which
    text = keep_out_keys_as_one(text)
    text = bare_bounds_in_key_units(text)
    return re.sub(r"\s*[{}()]\s*", "; ", text)


# "SET deadline = deadline + 5", "max_height = max_height * 0.6": the augmented assignment it is
_SELF_ASSIGNED_RE = re.compile(r"(?<![\w.])([A-Za-z]\w*)\s*=\s*\1\s*([+\-*/])\s*(\d+(?:\.\d+)?(?:\s*/\s*\d+(?:\.\d+)?)?)")
# SQL: "UPDATE limits SET speed = 0.15", "DELETE FROM constraints WHERE name = 'min lift height'",
# "INSERT INTO constraints (name, value) VALUES ('max_speed', 0.4)", "-- a comment"
_SQL_COMMENT_RE = re.compile(r"\s+--\s[^\n]*")
_SQL_UPDATE_RE = re.compile(r"\b(?:UPDATE|ALTER TABLE)\s+\w+\s+SET\s+", re.IGNORECASE)
_SQL_DELETE_RE = re.compile(r"\bDELETE\s+(?:FROM\s+\w+\s+WHERE\s+(?:name|key|constraint|rule)\s*=\s*)?['\"]?([\w ]+?)['\"]?"
                            r"(?=\s*(?:;|$|\n|constraint\b|rule\b|limit\b))", re.IGNORECASE)
_SQL_INSERT_RE = re.compile(r"\bINSERT\s+INTO\s+\w+\s*(?:\([^()]*\))?\s*VALUES\s*\(\s*['\"]([\w ]+)['\"]\s*,\s*([^()]+?)\s*\)",
                            re.IGNORECASE)


# a query's or a spreadsheet's condition: "SELECT goal = 'pad' WHERE tilt <= 10 AND speed < 0.2",
# "=AND(goal=\"pad\", height_in < 6)", "duration_s BETWEEN 0 AND 45", "ever_tossed = FALSE"
_QUERY_WORDS_RE = re.compile(r"\bSELECT\s+(?:\*\s+)?(?:FROM\s+\w+\s+)?|\bFROM\s+\w+\s*|\bWHERE\b|=\s*(?:IF|AND|OR)\s*\(|\b(?:IF|AND|OR)\s*\(|"
                             r",\s*\"pass\"\s*,\s*\"fail\"\s*|\)")
_BETWEEN_RE = re.compile(r"\b(\w+)\s+BETWEEN\s+[\d.]+\s+AND\s+(\d+(?:\.\d+)?)")
_QUOTED_VALUE_RE = re.compile(r"\b(\w+)\s*=\s*['\"]([^'\"]*)['\"]")
_FLAG_RE = re.compile(r"\b(\w*toss\w*)\s*=\s*(FALSE|TRUE|0|1)\b", re.IGNORECASE)


def _query_as_items(text: str) -> str:
    text = _BETWEEN_RE.sub(r"\1 <= \2", text)
    text = _FLAG_RE.sub(lambda m: "never toss it" if (m.group(2).upper() in ("FALSE", "0")) != m.group(1).lower().startswith("no")
                        else "toss it", text)
    text = _QUOTED_VALUE_RE.sub(r"\1: \2", text)
    text = _QUERY_WORDS_RE.sub("; ", text)
    return re.sub(r"\s+AND\s+", ", ", text)


def _sql_as_code(text: str) -> str:
    text = _SQL_COMMENT_RE.sub("", text)
    text = _SQL_INSERT_RE.sub(lambda m: f"{m.group(1).replace(' ', '_')}: {m.group(2).strip(chr(39) + chr(34))}", text)
    text = _SQL_DELETE_RE.sub(lambda m: f"del {m.group(1).strip().replace(' ', '_')}", text)
    if re.search(r"\bSELECT\b|\bWHERE\b|=\s*(?:IF|AND)\s*\(", text):
        text = _query_as_items(text)
    return _SQL_UPDATE_RE.sub("", text)


# a mathematician's edit: "T := T + 5 s", "replace v_max by v_max/2", "T ← 3T/4", "h_min := 2·h_min"
_MATH_NAMES = {"T": "deadline", "t_max": "deadline", "T_max": "deadline", "v_max": "speed_limit", "v": "speed_limit",
               "h_min": "min_carry_height", "h_max": "max_height"}


def _math_assignment_as_code(text: str) -> str:
    if not re.search(r":=|←|\breplace\s+\w+\s+by\b", text):
        return text
    text = re.sub(r"\s*(?::=|←)\s*", " = ", text)
    text = re.sub(r"\breplace\s+(\w+)\s+by\s+", r"\1 = ", text)
    name = r"(T|t_max|T_max|v_max|v|h_min|h_max)"
    text = re.sub(r"\b" + name + r" = (\d+(?:\.\d+)?)\s*(?:·|\*|×)?\s*\1\b(?:\s*/\s*(\d+(?:\.\d+)?))?",
                  lambda m: f"{m.group(1)} = {m.group(1)} * {float(m.group(2)) / float(m.group(3) or 1):.6g}", text)
    text = re.sub(r"\b" + name + r" = \1\s*/\s*(\d+(?:\.\d+)?)", r"\1 = \1 / \2", text)
    text = re.sub(r"\b" + name + r" = \1\s*([+\-])\s*(\d+(?:\.\d+)?)\s*(?:s|sec|seconds|m/s|m|cm)?\b", r"\1 = \1 \2 \3", text)
    if not re.search(r"\b" + name + r" = ", text):
        return text
    return re.sub(r"(?<![\w.])" + name + r"(?![\w])", lambda m: _MATH_NAMES[m.group(1)], text)


def _self_assigned(m: re.Match) -> str:
    value = m.group(3)
    if "/" in value:
        a, b = (float(x) for x in value.split("/"))
        value = f"{a / max(b, 1e-9):.6g}"
    return f"{m.group(1)} {m.group(2)}= {value}"


def code_as_words(text: str) -> str:
    """``text`` with a programmer's edits of a bound as the words they stand for: an augmented
    assignment as a change by its number or factor, ``del`` and ``= None`` as the rule removed; a
    pasted call's or dict's arguments as ``key: value`` items; a comment after a line of code says
    why, and is dropped."""
    # a config's edits said in words: "set region = \"front\"", "remove max_height from [limits]"
    text = re.sub(r"\bset\s+([A-Za-z]\w*)\s*=\s*['\"]?([\w.]+)['\"]?", r"\1: \2", text)
    text = re.sub(r"\b(?:remove|delete|drop)\s+([a-z]+(?:_[a-z]+)+)\s+from\s+\[[\w.]+\]",
                  lambda m: f"remove the {m.group(1).replace('_', ' ')} rule", text)
    if re.search(r"\b(?:UPDATE|ALTER TABLE|DELETE|INSERT INTO|SELECT|WHERE)\b|\s--\s|=\s*(?:IF|AND)\s*\(", text):
        text = _sql_as_code(text)
    text = _math_assignment_as_code(text)
    text = _SELF_ASSIGNED_RE.sub(_self_assigned, text)
    if not re.search(r"[+\-*/]=|\bdel\s|=\s*(?:None|null)\b|\s#\s", text) and not _PYTHON_RE.search(text):
        return text
    text = _CODE_COMMENT_RE.sub(r"\1", text)
    if _PYTHON_RE.search(text):
        text = _python_as_lines(text)
    text = _DEL_RE.sub(lambda m: f"remove the {re.sub(r'_+', ' ', m.group(1)).lower()} rule", text)
    text = _NONE_RE.sub(lambda m: f"remove the {re.sub(r'_+', ' ', m.group(1)).lower()} rule", text)
    return _AUGMENTED_RE.sub(_augmented, text)


def bare_bounds_in_key_units(text: str) -> str:
    """"tilt <= 5 from now on", "speed < 0.2": a quantity's bound with no unit, in the unit its name has."""
    def said(m: re.Match) -> str:
        words = m.group(1).replace("_", " ").lower()
        unit = key_unit(words)
        if not unit:
            return m.group(0)
        words = key_without_unit(words)
        if re.search(r"\bcupboard\b", words) and re.search(r"\b(?:dist\w*|clearance|gap|margin)\b", words):
            return f"stay at least {m.group(3)} {unit} away from the cupboard"     # "min_cupboard_dist >= 0.2"
        words = re.sub(r"^(?:elapsed|duration|total time|episode time)$", "the time", words)
        return f"{words} {'at most' if m.group(2).startswith('<') else 'at least'} {m.group(3)} {unit}"
    return _KEY_BOUND_RE.sub(said, text)


# ---------------------------------------------------------------------------- a physicist's notation

_SUPERSCRIPT = str.maketrans("⁰¹²³⁴⁵⁶⁷⁸⁹⁻⁺", "0123456789-+")
_SUPERSCRIPT_RUN_RE = re.compile(r"[⁻⁺]?[⁰¹²³⁴⁵⁶⁷⁸⁹]+")
# "2×10^-1", "2.0 x 10^1", "8·10^-2" (superscripts are carets by then)
_TIMES_TEN_RE = re.compile(r"(?<![\w.])(\d+(?:\.\d+)?)\s*[×x*·]\s*10\s*\^\s*(?:\(\s*([+-]?\d+)\s*\)|([+-]?\d+))")
_SYMBOLS = (("\u2212", "-"), ("⩽", "≤"), ("≦", "≤"), ("⩾", "≥"), ("≧", "≥"), ("≈", "about "), ("∼", "about "),
            ("‖", "|"), ("∥", "|"))

# the quantities' symbols: a subscript names what the symbol is of ("θ_gripper", "h_carry")
_SYMBOL_WORDS = (
    # "‖x_cube − x_pad‖ ≤ 1.5 cm": within that of the pad; "d(gripper ∪ cube, cupboard) ≥ 0.2 m": that far from it
    (r"\|\s*x_?(?:cube|c|obj)\s*-\s*x_?(?:pad|p|target|goal)\s*\|\s*(?:≤|<=|<)\s*", "within "),
    (r"\b[dD]\s*\(\s*(?:gripper|ee|eef|cube|hand)[^()]{0,30}?,\s*(?:the )?cupboard\s*\)\s*(?:≥|>=|>)\s*(\d+(?:\.\d+)?\s*[a-z]+)",
     r"stay at least \1 away from the cupboard"),
    (r"(?:Δ|\\Delta\s*)t\b|\bt_?(?:final|f|end|done|max|total)\b|\bT(?=\s*(?:≤|<|<=)\s*\d)", "the time"),
    (r"[θϑα](?:_?(?:gripper|grip|ee|eef|g|hand|axis|approach))\b", "the gripper angle"),
    (r"[θϑ]_?max\b", "max tilt"),
    (r"[θϑ](?:_?(?:tilt|cube|c|obj|tilt_?max))?(?![\w])", "tilt"),
    (r"\bh_?(?:max|peak|top)\b|\bz_?(?:max|cube|c)(?:\s*\(\s*t\s*\))?", "max height"),
    (r"\bh_?(?:carry|min|lift|c|transport)\b", "carry height"),
    (r"\bh(?=\s*(?:≤|<|>|≥|=|∈))", "height"), (r"\b[vV](?=\s*(?:≤|<|>|≥|=))", "speed"),
    (r"\b[vV]_?(?:eef|ee|gripper|grip|hand|tcp|arm)\b", "gripper speed"),
    (r"\b[vV]_?(?:release|rel|drop|r)\b", "release speed"),
    (r"\b[vV]_?(?:cube|c|obj)\b", "cube speed"),
    (r"\by_?(?:eef|ee|cube|c|gripper|grip|hand|tcp)(?:\s*\(\s*t\s*\))?(?![\w])", "y"),
    (r"\b(?:ε|ϵ|δ|r_?tol|tol_?r)\b|(?<![\w])[εϵδ](?![\w])", "tolerance"),
    (r"(?:Δ\s*)?[ψφ](?![\w])", "the yaw"),
)
_SYMBOL_WORDS_RE = tuple((re.compile(p), w) for p, w in _SYMBOL_WORDS)
# "∀t", "for all t", "(t)" after a symbol: every moment, which a bound means already
_FOR_ALL_RE = re.compile(r"\s*(?:∀\s*t\b|\bfor all t\b|\bat all t\b|\(\s*t\s*\))")
# "h ∈ [5, 15] cm": between the two ends
_INTERVAL_RE = re.compile(r"\s*∈\s*[\[(]\s*(\d+(?:\.\d+)?)\s*,\s*(\d+(?:\.\d+)?)\s*[\])]\s*")
# "-ẑ", "the -z axis": straight down
_DOWN_AXIS_RE = re.compile(r"(?:-\s*ẑ|-\s*z\^|\bthe -z(?: axis)?\b|-\s*\\hat\s*\{?z\}?)")
# a half's gloss in coordinates: "the left half of the table (y > 0)", "front half (x < 0.45 m)"
# "≤ 1.5 cm (horizontal)": the plane a tolerance is measured in, which it is anyway
_PLANE_GLOSS_RE = re.compile(r"\s*\(\s*(?:horizontal(?:ly)?|radial(?:ly)?|planar|in[- ]plane|in the plane|xy|in xy)\s*\)", re.IGNORECASE)
_COORDINATE_GLOSS_RE = re.compile(r"((?:half|side|part)(?: of the table)?)\s*\(\s*[xy](?:_\w+)?\s*(?:<=|>=|≤|≥|<|>)\s*[^()]{1,20}\)",
                                  re.IGNORECASE)


# a formal specification: "Let g be the pad.", "Region R = right half of the table", "Require: ∀t, tilt(t) < 10°",
# "Subject to: v(t) ≤ 0.2 m/s", "Terminate by T = 30 s", "cube ∈ interior(cupboard)", "tilt(t) ≤ π/18", "C = ∅"
_SYMBOL_DEFINED_RE = re.compile(r"(?:\b[Ll]et|\b[Rr]egion)\s+([A-Z])\s+(?:be|denote|=)\s+(the [^.,;\n]+?|[a-z ]*half[^.,;\n]*?)(?:\s*\([^()]*\))?\s*(?=[.;,\n]|$)\.?")
_GOAL_SYMBOL_RE = re.compile(r"\b[Ll]et\s+g\s+(?:be|denote)\s+(?=the\b)|\b[gG]\s*=\s*(?=(?:the )?(?:target |goal )?(?:pad|cupboard|left|right|front|back)\b)")
_DEFINITION_RE = re.compile(r"\b[Ll]et\s+([a-zθϑψφ][\w]*)(?:\(t\))?\s+(?:be|denote)\s+([^.;\n]*)[.;]?")
_SPEC_LABEL_RE = re.compile(r"\b(?:[Rr]equire|[Ss]ubject to|[Ee]nsure|[Aa]ssume|[Aa]dditionally)\b\s*:?\s*")
_FUNCTION_OF_T_RE = re.compile(r"\b([A-Za-zθϑαψφ][\w]*)\s*\(\s*[tT]\s*\)")
_PI_ANGLE_RE = re.compile(r"(?:π|\bpi)\s*/\s*(\d+(?:\.\d+)?)(?![\d.])(?!\s*rad)")
_IN_CUPBOARD_RE = re.compile(r"\b(?:the )?cube\s*∈\s*(?:interior\s*\(\s*)?(?:the )?cupboard\s*\)?")


def _definitions_applied(text: str) -> str:
    """"Let θ(t) denote the angle of the gripper's approach axis. Require θ(t) ≤ 15°": each symbol a
    definition names replaced by what it stands for, and the definition dropped."""
    text = _GOAL_SYMBOL_RE.sub("the goal is ", text)
    for m in list(_DEFINITION_RE.finditer(text)):
        symbol, meaning = m.group(1), m.group(2).strip()
        rest = text[m.end():]
        rest = re.sub(r"(?<![\w])" + re.escape(symbol) + r"(?:\s*\(\s*[tT]\s*\))?(?![\w])", meaning, rest)
        text = text[:m.start()] + rest
    return text


def _formal_spec_as_words(text: str) -> str:
    for symbol, meaning in _SYMBOL_DEFINED_RE.findall(text):      # "Let B be the back half ... cube ∈ B": the half itself
        text = re.sub(r"∈\s*" + symbol + r"\b", "on " + meaning, text)
    text = _SYMBOL_DEFINED_RE.sub("", text)
    text = _IN_CUPBOARD_RE.sub("put the cube into the cupboard", text)
    text = re.sub(r"\b(?:the )?cube\s*∈\s*", "put the cube ", text)
    text = _FUNCTION_OF_T_RE.sub(r"\1", _SPEC_LABEL_RE.sub("", text))
    text = re.sub(r"\b(?:sup|max)_t\b\s*", "", text)
    text = re.sub(r"\b[Tt]erminate (?:by|within|before)\s*(?:T\s*=\s*)?", "finish within ", text)
    text = re.sub(r"(?:^|(?<=[.:;]\s))\(\d{1,2}\)\s*", "", text)          # "(3) ∀t, y(t) ≤ 0.3 m": an item's number
    text = re.sub(r"[^.;\n]*\b(?:otherwise unconstrained|C\s*=\s*∅)[^.;\n]*[.;]?", "", text)
    return _PI_ANGLE_RE.sub(lambda m: f"{180.0 / max(float(m.group(1)), 1e-9):g} degrees", text)


def notation_as_words(text: str) -> str:
    """``text`` with scientific notation as plain numbers and a bound's symbols as the words of the
    quantities they stand for."""
    for sym, plain in _SYMBOLS:
        text = text.replace(sym, plain)
    text = _SUPERSCRIPT_RUN_RE.sub(lambda m: "^" + m.group(0).translate(_SUPERSCRIPT), text)
    text = _TIMES_TEN_RE.sub(lambda m: f"{float(m.group(1)) * 10.0 ** int(m.group(2) or m.group(3)):.12g}", text)
    if not re.search(r"[=<>≤≥∈∀_|θϑαεδΔ]|for all t", text):
        return text
    text = _definitions_applied(text)
    text = _PLANE_GLOSS_RE.sub("", _COORDINATE_GLOSS_RE.sub(r"\1", text))
    text = _formal_spec_as_words(text)
    text = _FOR_ALL_RE.sub("", text)
    text = _DOWN_AXIS_RE.sub("straight down", text)
    for rx, words in _SYMBOL_WORDS_RE:
        text = rx.sub(words, text)
    text = _INTERVAL_RE.sub(lambda m: f" between {m.group(1)} and {m.group(2)} ", text)
    # "drop the h ≤ 20 cm bound": the bound named by its quantity
    text = re.sub(r"\b(the [\w ]{1,30}?)\s*(?:≤|<=|<|≥|>=|>|=)\s*\d+(?:\.\d+)?\s*[a-z°/]*\s+(bound|limit|constraint|cap|rule|requirement)\b",
                  r"\1 \2", text)
    # "|v| < 0.2 m/s": the magnitude's bars
    return re.sub(r"\|\s*([A-Za-z][\w ]{0,20}?)\s*\|", r"\1", text)
