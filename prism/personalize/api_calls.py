"""A request written as a call to the robot's API, turned into the mapping it sends.

Developers paste the call itself: a GraphQL mutation's arguments (``mutation { runTask(goal: PAD,
constraints: {maxSpeedMps: 0.2}) { id } }``), a protobuf text message (``goal: REGION_LEFT
max_height { value: 0.2 unit: METERS }``), a Python call with nested arguments
(``requests.post(url, json={...})``, ``robot.run(goal="back", keep_out={"side": "left"})``) or a
shell line's environment variables (``GOAL=pad MAX_TILT_DEG=10 ./run.sh``). Each is parsed into
the plain mapping it stands for, with camelCase keys in snake_case, so that
:mod:`prism.personalize.structured` walks it like any other nested data. A JSON-RPC envelope
(``jsonrpc``, ``method``, ``id``) says nothing; its ``params`` are the request.
"""
from __future__ import annotations

import ast
import json
import re

_ENVELOPE_KEYS = frozenset(("jsonrpc", "method", "id", "operation_name", "query_id"))
_BODY_KEYWORDS = frozenset(("json", "data", "params", "payload", "body", "input", "request"))


def snake_case(key: str) -> str:
    """``maxSpeedMps`` as ``max_speed_mps``, ``radiusCm`` as ``radius_cm``; snake_case as it is."""
    return re.sub(r"(?<=[a-z0-9])([A-Z])", r"_\1", key).lower() if re.search(r"[a-z][A-Z]", key) else key


def request_mapping(obj):
    """A parsed request with its keys in snake_case and its JSON-RPC envelope taken off."""
    if isinstance(obj, list):
        return [request_mapping(v) for v in obj]
    if not isinstance(obj, dict):
        return obj
    if "jsonrpc" in obj and isinstance(obj.get("params"), dict):
        obj = obj["params"]
    return {snake_case(str(k)): request_mapping(v) for k, v in obj.items() if str(k).lower() not in _ENVELOPE_KEYS}


# "mutation { runTask(goal: PAD, constraints: {...}) { id status } }": the field's arguments
_GRAPHQL_RE = re.compile(r"^\s*(?:mutation|query|subscription)\b[^{(]*\{\s*[A-Za-z_]\w*\s*\((.*)\)\s*(?:\{[^{}]*\})?\s*\}\s*$", re.DOTALL)
# a protobuf text message: "goal: REGION_LEFT  max_height { value: 0.2 unit: METERS }"
_PROTO_RE = re.compile(r"^\s*[A-Za-z_]\w*\s*(?::\s*[\w.\"'-]+|\{)[^\n]*(?:\}|[\w\"'])\s*$", re.DOTALL)
# environment variables before a command: "GOAL=pad MAX_TILT_DEG=10 ./run.sh"
_ENV_RE = re.compile(r"(?<![\w-])(?:export\s+)?([A-Z][A-Z0-9_]*)=(\"[^\"]*\"|'[^']*'|\S+)")
_ENV_LINE_RE = re.compile(r"^\s*(?:(?:export\s+)?[A-Z][A-Z0-9_]*=(?:\"[^\"]*\"|'[^']*'|\S+)\s*[;\s]\s*)+(?:[./\w-][^\n]*)?$")


def _loose_object(body: str) -> dict | None:
    """GraphQL's and protobuf text's object syntax as JSON: bare keys and enum values quoted, a
    nested message's missing colon and the commas between fields put in."""
    s = re.sub(r"([A-Za-z_]\w*)\s*\{", r"\1: {", body)                   # (protobuf: "max_height { ... }")
    s = re.sub(r"'([^'\n]*)'", r'"\1"', s)
    s = re.sub(r"(?<![\"\w])([A-Za-z_]\w*)\s*:", r'"\1":', s)
    s = re.sub(r":\s*([A-Za-z_]\w*)\b(?!\")",
               lambda m: ": " + (m.group(1).lower() if m.group(1).lower() in ("true", "false", "null") else f'"{m.group(1)}"'), s)
    s = re.sub(r"(?<=[\"\d}\]el])\s+(?=\")", ", ", s)                    # a field after a value, with no comma
    try:
        obj = json.loads(s)
    except ValueError:
        return None
    return obj if isinstance(obj, dict) else None


def _python_call(text: str) -> dict | None:
    """A Python call's body (``json=``, ``data=`` or a dict argument) and its keyword arguments, when
    one of them is nested data (a flat call is read by :mod:`prism.personalize.notation`)."""
    try:
        node = ast.parse(text.strip().rstrip(";"), mode="eval").body
    except (SyntaxError, ValueError):
        return None
    if not isinstance(node, ast.Call):
        return None
    out: dict = {}
    nested = False
    for arg in node.args:
        try:
            value = ast.literal_eval(arg)
        except (ValueError, SyntaxError):
            continue
        if isinstance(value, dict):
            out.update(value)
            nested = True
    for kw in node.keywords:
        try:
            value = ast.literal_eval(kw.value) if kw.arg else None
        except (ValueError, SyntaxError):
            continue
        if kw.arg in _BODY_KEYWORDS and isinstance(value, dict):
            out.update(value)
            nested = True
        elif kw.arg and kw.arg not in ("url", "headers", "timeout", "auth", "verify"):
            out[kw.arg] = value
            nested = nested or isinstance(value, (dict, list))
    return out if nested else None


def api_call_mapping(text: str) -> dict | None:
    """The mapping a pasted API call sends, or None when ``text`` is no such call."""
    if (m := _GRAPHQL_RE.match(text)) is not None:
        obj = _loose_object("{" + m.group(1) + "}")
    elif "(" in text and text.rstrip().rstrip(";").endswith(")") and re.match(r"\s*[A-Za-z_][\w.]*\s*\(", text):
        obj = _python_call(text)
    elif _ENV_LINE_RE.match(text) and len(_ENV_RE.findall(text)) >= 2:
        obj = {k.lower(): v.strip("'\"") for k, v in _ENV_RE.findall(text)}
    elif "{" in text and not text.lstrip().startswith(("{", "[")) and _PROTO_RE.match(text) and text.count("{") == text.count("}"):
        obj = _loose_object("{" + text + "}")
    else:
        return None
    return request_mapping(obj) if obj else None
