"""Client code in any curly-brace language, said as ``key: value`` lines.

A developer pastes the call they would make: ``await robot.run({ goal: 'pad', maxSpeed: 0.2 })``
(JavaScript), ``RunRequest.newBuilder().setGoal(Goal.LEFT_HALF).setMaxTiltDeg(10).build()`` (Java),
``new Task { Goal = Goal.Cupboard, DeadlineS = 20 }`` (C#), ``runRequest { goal = Goal.RIGHT_HALF;
gripperDown = GripperDown(maxAngleDeg = 15.0) }`` (Kotlin). Whatever the language, the request is
in a few shapes: named fields (``key: value``, ``key = value``), setter and builder calls
(``.setX(v)``, ``.withX(v)``, ``.x(v)``), enum members (``Goal.LEFT_HALF``), a constructor named
for a constraint with its one field (``Upright(maxTiltDeg = 5)``), and durations and units as
calls (``TimeSpan.FromMinutes(1.5)``). Identifiers in camelCase or PascalCase are made snake_case,
the words the key readers know; declarations, ``await``, ``new``, ``.build()`` and the braces
themselves say nothing. Python calls and JSON are parsed elsewhere
(:mod:`prism.personalize.api_calls`); logic programs too (:mod:`prism.personalize.logic_programs`).
"""
from __future__ import annotations

import re

# (feedback as code edits: "intent.speedLimit = 0.15;", "delete constraints.upright;", "task.setDeadlineSec(18)")
_MEMBER_EDIT_RE = re.compile(r"(?m)^\s*(?:[a-z]\w*(?:\.\w+)+\s*(?:[+\-*/]?=(?!=)|\()|delete\s+[a-z]\w*(?:\.\w+)+\s*;?\s*$)")
_CONTAINERS = r"(?:intent|task|req|request|cfg|config|conf|limits|constraints|opts|options|robot|params|spec|self|this|settings|job|arm)"
_CODE_CUES = (r"\.\s*(?:set|with|add)?[A-Za-z]\w*\([^()]*\)\s*\.", r"\bnew\s+[A-Z]\w*", r"\b(?:await|const|let|var|val)\s",
              r"\b[A-Z][A-Za-z]+\.[A-Za-z_]\w*\b", r"\w\s*\(\s*\{", r"\b[a-z]+[A-Z]\w*\s*[:=]\s*[^\s]")
_IDENTIFIER_RE = re.compile(r"\b[A-Za-z][A-Za-z0-9]*\b")
_DURATION_RE = re.compile(r"\b(?:TimeSpan|Duration|Time|time)\s*\.\s*(?:From|of)?(Minutes|Seconds|Millis(?:econds)?|Ms|Mins|Secs)\s*"
                          r"\(\s*(\d+(?:\.\d+)?)\s*\)", re.IGNORECASE)
_UNIT_CALL_RE = re.compile(r"\b(cm|mm|m|deg|degrees|rad|s|sec|seconds|minutes|min|ms|cm_per_s|m_per_s|mm_per_s|cms|mps)\s*\(\s*"
                           r"(\d+(?:\.\d+)?)\s*\)")
_ENUM_CALL_RE = re.compile(r"\b([A-Z][A-Za-z]+)\.([A-Z][A-Za-z]+)\s*\(")          # KeepOut.Left(boundaryCm = 20)
_ENUM_RE = re.compile(r"\b(?!Math\b|JSON\b|System\b|Console\b)[A-Z][A-Za-z]*\.([A-Za-z_][A-Za-z0-9_]*)\b(?!\s*\()")
_SETTER_RE = re.compile(r"\.\s*(?:set|with|add|use)?([A-Za-z]\w*)\s*\(\s*([^()]+?)\s*\)")
_ONE_FIELD_CALL_RE = re.compile(r"\b([A-Za-z][A-Za-z_]*)\s*\(\s*([a-z][a-z0-9_]*)\s*[=:]\s*(-?\d+(?:\.\d+)?)\s*\)")
_GOAL_ARG_RE = re.compile(r"\(\s*(pad|cupboard|toss_into_cupboard|place_on_pad|(?:left|right|front|back)(?:_half)?)\s*(?=[,)])")
_NOISE_RE = re.compile(r"\b(?:await|const|let|var|val|return|final|auto)\s+|\bnew\s+(?=[A-Za-z])|\bsatisfies\s+\w+|"
                       r"\.\s*(?:build|run|execute|start|send|submit)\s*\(\s*\)|\b[a-z]\w*\s*:\s*[A-Z]\w*\s*=|"
                       r"\b[A-Z]\w*\s+[a-z]\w*\s*=(?=\s*[A-Z])|\b[a-z]\w*\s*=\s*(?=[A-Z]\w*\s*[.({])|\bJSON\.stringify\b|listOf|arrayOf|mapOf")
_ENVELOPE_RE = re.compile(r"\b(?:method|headers|content_type)\s*[:=]\s*[^,;{}()\n]*")


def _snake(word: str) -> str:
    return re.sub(r"(?<=[a-z0-9])(?=[A-Z])|(?<=[A-Z])(?=[A-Z][a-z])", "_", word).lower()


def looks_like_code(text: str) -> bool:
    return sum(bool(re.search(cue, text)) for cue in _CODE_CUES) >= 2 or bool(re.search(_CODE_CUES[0], text)) \
        or bool(_MEMBER_EDIT_RE.search(text))


def _setter(m: re.Match) -> str:
    name, args = re.sub(r"^(?:set|with|add|use)_", "", _snake(m.group(1))), m.group(2)
    if re.search(r"[=:]", args):        # "robot.run(goal = back_half, ...)": named arguments, each its own field
        return "\n" + args + "\n"
    return f"\n{name}: {args}\n"


def _last_assignment_wins(lines: list[str]) -> list[str]:
    """Of a field assigned twice, the last assignment: "x = 0.12; x = 0.05  // reverted" sets 0.05."""
    key_of = [m.group(1) if (m := re.match(r"([a-z]\w*)\s*(?::|=(?!=))", line)) else None for line in lines]
    return [line for i, (line, key) in enumerate(zip(lines, key_of)) if key is None or key not in key_of[i + 1:]]


def program_code_as_words(text: str) -> str:
    """``text`` as ``key: value`` lines if it is client code (above), else unchanged."""
    if not looks_like_code(text) or re.search(r":-|\)\.(?:\s|$)", text):     # (a logic program's facts are not code)
        return text
    s = _DURATION_RE.sub(lambda m: f"{m.group(2)} {m.group(1).lower()}", text)
    s = re.sub(r"(['\"`])([^'\"`\n]{0,40})\1", r"\2", s)                     # 'pad', "8cm": the value
    s = _ENUM_CALL_RE.sub(lambda m: f"{_snake(m.group(1))}_{_snake(m.group(2))}(", s)
    s = _ENUM_RE.sub(lambda m: _snake(m.group(1)), s)
    s = _IDENTIFIER_RE.sub(lambda m: _snake(m.group(0)) if re.search(r"[a-z][A-Z]", m.group(0)) else m.group(0), s)
    s = _UNIT_CALL_RE.sub(lambda m: f"{m.group(2)} {m.group(1).replace('_per_', '/')}", s)
    s = re.sub(r"//[^\n]*", "", s)                                                  # a comment says why, not what
    # "push({ kind: no_toss })", "{ kind: gripper_down, max_angle_deg: 25 }": the item its kind names
    s = re.sub(r"\{\s*(?:kind|type|name)\s*:\s*(\w+)\s*(?:,\s*(\w+)\s*:\s*(-?[\d.]+)\s*)?\}",
               lambda m: f"\n{m.group(1)}_{m.group(2)}: {m.group(3)}\n" if m.group(2) else f"\n{m.group(1)}: true\n", s)
    s = re.sub(r"\.\s*(?:push|append|add|insert)\s*\(", "(", s)
    s = _NOISE_RE.sub(" ", s)
    s = _ONE_FIELD_CALL_RE.sub(lambda m: f"\n{m.group(2)}: {m.group(3)}\n" if re.fullmatch(_CONTAINERS, _snake(m.group(1))) else
                               f"\n{_snake(m.group(1))}_{m.group(2)}: {m.group(3)}\n", s)     # Upright(max_tilt_deg = 5)
    for _ in range(3):      # (chained: ".set_goal(left_half).set_max_tilt_deg(10)")
        s = _SETTER_RE.sub(_setter, s)
    s = re.sub(r"\b" + _CONTAINERS + r"(?:\s*\.\s*" + _CONTAINERS + r")*\s*\.\s*(?=[a-z])", "", s)   # intent.speed_limit: the field
    s = re.sub(r"\b([a-z]\w*)\s*\.\s*([a-z]\w*)(?=\s*(?:[+\-*/]?=|;|$))", r"\1_\2", s, flags=re.MULTILINE)   # gripper_down.max_angle_deg
    s = re.sub(r"\bdelete\s+([a-z]\w*)", r"\nremove: \1\n", s)
    s = _GOAL_ARG_RE.sub(lambda m: f"(\ngoal: {m.group(1)}\n", s)                          # execute(left_half, ...)
    s = _ENVELOPE_RE.sub(" ", s)
    s = re.sub(r"[{}()\[\];]+", "\n", s)
    s = re.sub(r"\s*,\s*", "\n", s)
    lines = [line for line in (line.strip(" .") for line in s.split("\n")) if line and not _SAYS_NOTHING_RE.match(line)]
    return "\n".join(_last_assignment_wins(lines))


# what is left of the code around the request: a container's key ("limits:"), a declaration
# ("req = run_request", "task = Task"), the callee ("robot.execute", "run_spec")
_SAYS_NOTHING_RE = re.compile(r"^(?:[\w.]+|.*[:=]|[\w.]+\s+[\w.]+\s*=\s*[\w.]+|(?:[a-z]\w*\s*[:=]\s*)?(?:[a-z]\w*\s*[:=]\s*)?(?:[A-Z]\w*|[\w.]*(?:request|req|spec|task|options|"
                              r"opts|job|intent|run|execute|run_async|submit|list_of))|/[\w/.-]*|[a-z_]+(?:\.[a-z_]+)+)$")
