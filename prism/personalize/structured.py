"""A YAML block, a JSON object or a TOML / INI file pasted as the request, parsed with a real
parser and said as ``key: value`` lines.

A nested block (``task:`` / ``  limits:`` / ``    max_tilt_deg: 10``, or ``{"goal": {"type":
"place_in_region", "region": "right"}, "constraints": {...}}``) is walked to its leaves. A
container's key (*task*, *limits*, *params*) says nothing; a field under a constraint's name
(``upright: {max_tilt: 20 deg}``, ``gentle_release: {max_release_speed_mps: 0.05}``) is that
constraint's threshold, in the unit the field's name has; a keep-out's region names which keep-out
(``keep_out: {region: cupboard, radius_m: 0.2}``); a typed item (``{"type": "min_carry_height",
"value": "8 cm"}``) is the item its type names. Text that is not such a block is left as it is.
"""
from __future__ import annotations

import json
import re
import tomllib
import xml.etree.ElementTree as ElementTree
from html.parser import HTMLParser
from urllib.parse import parse_qsl

import yaml

from prism.personalize.api_calls import api_call_mapping, request_mapping
from prism.personalize.notation import keep_out_keys_as_one, key_unit

# the schema's constraint names and the names a config gives them: a leaf under one of them is its threshold
_ITEMS = frozenset("upright tilt gripper_down gripper gentle_release release speed_limit speed max_speed max_height height ceiling "
                   "min_carry_height min_lift lift carry_height deadline time_limit timeout no_toss keep_out avoid tolerance "
                   "tol".split())
_GOAL_KEYS = frozenset(("goal", "target", "task_goal", "destination"))
_TYPE_KEYS = ("type", "kind", "name", "constraint", "id")
_REGION_KEYS = ("region", "side", "zone", "area")
_FENCE_RE = re.compile(r"```[a-zA-Z]*\n(.*?)```", re.DOTALL)
# a nested YAML block: a key alone on its line, then an indented key under it
_NESTED_YAML_RE = re.compile(r"(?m)^[ \t]*[\w-]+:[ \t]*(?:#[^\n]*)?\n[ \t]+(?:[\w-]+:|-[ \t])")


# a TOML or INI file: "[limits]" headers over "key = value" lines, or dotted keys ("task.goal = \"pad\"")
_TOML_SECTION_RE = re.compile(r"(?m)^[ \t]*\[[\w.]+\][ \t]*(?:\n|(?=\s*\w+\s*=))")
_TOML_DOTTED_RE = re.compile(r"(?m)^[ \t]*\w+\.\w+[\w.]*[ \t]*=")


def _toml(body: str):
    """``body`` as a TOML document, from the first section header or dotted key on (INI's ``;``
    comments and bare values are made TOML's)."""
    start = min((m.start() for m in (_TOML_SECTION_RE.search(body), _TOML_DOTTED_RE.search(body)) if m), default=-1)
    if start < 0:
        return None
    lines = []
    for line in body[start:].split("\n"):
        line = re.sub(r"\s;\s.*$", "", line)                                  # an INI comment
        line = re.sub(r"^(\s*\[[\w.]+\])\s+(?=\w+\s*=)", r"\1\n", line)         # "[limits] speed = 0.15"
        m = re.match(r"^(\s*[\w.]+\s*=\s*)([^\s\"'\[{\d.+\-#][^#]*?|\d[^#]*?[a-z%][^#]*?)\s*(#.*)?$", line)
        if m and not re.fullmatch(r"true|false", m.group(2).strip()):
            line = f'{m.group(1)}"{m.group(2).strip()}"'                     # a bare word or a number with its unit: a string
        lines.append(line)
    try:
        return tomllib.loads("\n".join(lines))
    except (tomllib.TOMLDecodeError, ValueError):
        return None


# XML or HTML: "<task><goal>pad</goal><max_tilt unit=\"deg\">10</max_tilt></task>", "<input name=\"goal\" value=\"pad\">"
_XML_RE = re.compile(r"<([A-Za-z_][\w.-]*)(?:\s[^<>]*)?/?>")


def _xml_lines(text: str) -> list[str] | None:
    """Each element of an XML or HTML snippet as a ``key: value`` line: its tag (or ``name``
    attribute) and its text (or ``value`` attribute) in the unit its ``unit`` attribute says."""
    if not _XML_RE.search(text) or not re.search(r"</\w|/>", text):
        return None
    body = re.sub(r"<(input|br|hr|img|meta)\b([^<>]*?)\s*/?>", r"<\1\2/>", text)        # HTML's void elements closed
    try:
        root = ElementTree.fromstring(f"<root>{body}</root>")
    except ElementTree.ParseError:
        return None
    lines = []
    for el in root.iter():
        if el is root:
            continue
        attrs = {k.lower(): v for k, v in el.attrib.items()}
        key = attrs.get("name") or attrs.get("type") if el.tag.lower() in ("input", "constraint", "field", "param", "item") else None
        key = key or el.tag
        value = (attrs.get("value") or (el.text or "").strip())
        unit = attrs.get("unit", "")
        rest = {k: v for k, v in attrs.items() if k not in ("name", "value", "unit", "class", "id")}
        if key.lower() in ("goal", "target", "task", "region", "type") and not value and rest:
            value = next(iter(rest.values()))                          # <goal region="back"/>, <goal type="toss_into_cupboard"/>
            rest = {}
        numbers = {k: v for k, v in rest.items() if re.fullmatch(r"-?\d+(?:\.\d+)?", v.strip())}
        if value:
            lines.append(f"{key}: {value}{' ' + unit if unit else ''}")
        elif not list(el) and not numbers and key.lower() not in ("div", "span", "label", "form", "br", "p"):
            lines.append(f"{key}: true")                               # <no_toss/>
        for k, v in numbers.items():                                   # <constraint name="gripper_down" max_angle_deg="15"/>
            unit_of = key_unit(k.replace("_", " "))
            lines.append(f"{key}: {v}{' ' + unit_of if unit_of else ''}")
    # an HTML form's label and its value: "<label>Goal</label><span>Toss into cupboard</span>"
    return [re.sub(r"^(?:label|span|div|p|td|th): ", "", line) for line in lines]


def _parsed(text: str):
    """The mapping ``text`` (or its fenced block) holds, if it is nested data; else None."""
    fenced = _FENCE_RE.search(text)
    body = fenced.group(1) if fenced else text
    call = api_call_mapping(body)       # (a GraphQL mutation, a protobuf message, a Python call, env vars)
    if call:
        return call
    # (a statement of code, "intent.minCarryHeight = 0.12;", is no TOML dotted key)
    toml = (_TOML_SECTION_RE.search(body) or _TOML_DOTTED_RE.search(body)) and not re.search(r"(?<=[\w)\]'\"]);|//", body)
    obj = _toml(body) if toml else None
    brace = body.find("{")
    if obj is None and brace >= 0 and body.rstrip().endswith("}"):
        try:
            obj = json.loads(body[brace:])
        except ValueError:
            obj = None
    if obj is None and _NESTED_YAML_RE.search(body):
        try:
            obj = yaml.safe_load(body)
        except yaml.YAMLError:
            obj = None
    nested = isinstance(obj, dict) and any(isinstance(v, (dict, list)) for v in obj.values())
    return request_mapping(obj) if nested else None


def _walk(node, path: list[str], out: list[tuple[list[str], object]]) -> None:
    if isinstance(node, dict) and set(node) == {"value", "unit"} and isinstance(node["value"], (int, float)):
        # {"value": 40, "unit": "s"}, protobuf's {value: 0.05, unit: METERS_PER_SECOND}: one quantity
        out.append((path, f"{node['value']} {str(node['unit']).lower().replace('_', ' ')}"))
        return
    if isinstance(node, dict):
        kind = next((node[k] for k in _TYPE_KEYS if isinstance(node.get(k), str)), None)
        if kind is not None:        # {"type": "min_carry_height", "value": "8 cm"}: the item its type names
            rest = {k: v for k, v in node.items() if k not in _TYPE_KEYS}
            if not rest or any(p in _GOAL_KEYS for p in path) and not any(k in rest for k in _REGION_KEYS):
                out.append((path + [kind], True))
            if rest:
                _walk(rest, path + [kind], out)
            return
        region = next((node[k] for k in _REGION_KEYS if isinstance(node.get(k), str)), None)
        if region and path and path[-1] in ("keep_out", "avoid"):
            rest = {k: v for k, v in node.items() if k not in _REGION_KEYS}
            _walk(rest or True, path[:-1] + [f"keep_out_{region.lower()}"], out)
            return
        for k, v in node.items():
            if path and path[-1] in ("keep_out", "avoid") and str(k).lower() in ("cupboard", "left", "right"):
                _walk(v, path[:-1] + [f"keep_out_{str(k).lower()}"], out)     # [keep_out.cupboard] radius = 0.4
            else:
                _walk(v, path + [str(k)], out)
    elif isinstance(node, list):
        for v in node:
            if isinstance(v, (dict, list)):
                _walk(v, path, out)
            else:
                out.append((path + [str(v)], True))      # a list of flags: [no_toss, upright]
    else:
        out.append((path, node))


def _line(path: list[str], value) -> str:
    if not path:
        return ""
    said = "true" if value is True else "false" if value is False else str(value)
    if path[-1] in _GOAL_KEYS or value is True and any(p in _GOAL_KEYS for p in path):
        return f"goal: {path[-1] if value is True else said}"
    leaf = path[-1]
    if value is True and any(p.lower() in ("remove", "delete", "drop", "disable") for p in path[:-1]):
        return f"remove: {leaf}"                        # {"remove": ["max_height"]}
    owner = next((p for p in reversed(path[:-1]) if p in _ITEMS or p.startswith("keep_out_")), None)
    if owner and leaf not in _ITEMS and not leaf.startswith("keep_out_"):
        unit = key_unit(leaf.replace("_", " ").lower()) if isinstance(value, (int, float)) and not isinstance(value, bool) else None
        return f"{owner}: {said}{' ' + unit if unit else ''}"
    return f"{leaf}: {said}"


# an HTML form's controls: "<input name=\"max_speed\" value=\"0.2\"> m/s", "<select name=\"goal\"><option selected>pad"
_FORM_CONTROL_RE = re.compile(r"<(?:input|select|textarea)\b", re.IGNORECASE)
_UNIT_TEXT_RE = re.compile(r"^\s*\(?\s*(m/s|cm/s|mm/s|mm|cm|m|s|sec|secs|seconds?|min|minutes?|ms|deg|degrees?|°|rad|radians?|%)\s*\)?\s*$",
                           re.IGNORECASE)
_LABEL_UNIT_RE = re.compile(r"\((m/s|cm/s|mm/s|mm|cm|m|s|sec|seconds?|min|minutes?|deg|degrees?|°|rad|radians?)\)", re.IGNORECASE)


class _FormReader(HTMLParser):
    """An HTML form's filled-in state, as a browser would submit it: each control's name and value
    (a ticked box ``true``, an unticked one ``false``, a radio group's checked value, a select's
    selected option), with the unit its label or the text after it says; a textarea's prose as it is."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.lines: list[str] = []
        self._label = ""            # the text of the label before the control
        self._in: str | None = None     # "label" | "option" | "textarea" | "after" (the text after a control)
        self._select: dict | None = None
        self._last: int | None = None   # the line the text after a number field may give a unit to

    def handle_starttag(self, tag, attrs):
        a = {k.lower(): (v if v is not None else "") for k, v in attrs}
        tag = tag.lower()
        if tag == "label":
            self._in, self._label = "label", ""
        elif tag == "input":
            self._input(a)
        elif tag == "select":
            self._select = {"name": a.get("name") or a.get("id") or "goal", "chosen": None}
        elif tag == "option" and self._select is not None:
            self._in = "option"
            self._option = a
            self._option_text = ""
        elif tag == "textarea":
            self._in, self._text = "textarea", ""
        elif tag in ("button", "form", "br", "div", "span", "p", "fieldset", "legend"):
            self._in = None if self._in == "after" else self._in

    def _input(self, a: dict) -> None:
        kind, name, value = a.get("type", "text").lower(), a.get("name") or a.get("id") or "", a.get("value", "")
        self._last = None
        if kind in ("submit", "button", "reset", "image") or not name:
            self._in = None
        elif kind == "checkbox":
            self.lines.append(f"{name}: {'true' if 'checked' in a else 'false'}")
            self._in = "label_after"        # its label follows it, and says nothing more
        elif kind == "radio":
            if "checked" in a:
                self.lines.append(f"{name}: {value}")
            self._in = "label_after"
        elif value.strip():
            unit = a.get("unit") or a.get("data-unit") or (m.group(1) if (m := _LABEL_UNIT_RE.search(self._label)) else "")
            self.lines.append(f"{name}: {value}{' ' + unit if unit else ''}")
            self._last = None if unit else len(self.lines) - 1
            self._in = "after"
        self._label = ""

    def handle_endtag(self, tag):
        tag = tag.lower()
        if tag == "option" and self._select is not None:
            if "selected" in self._option and "disabled" not in self._option:
                self._select["chosen"] = self._option.get("value") or self._option_text.strip()
            self._in = None
        elif tag == "select" and self._select is not None:
            if self._select["chosen"]:
                self.lines.append(f"{self._select['name']}: {self._select['chosen']}")
            self._select = None
        elif tag == "textarea" and self._in == "textarea":
            self.lines.append(self._text.strip().rstrip(".") + ".")
            self._in = None
        elif tag == "label" and self._in in ("label", "label_after"):
            self._in = None

    def handle_data(self, data):
        if self._in == "label":
            self._label += data
        elif self._in == "option":
            self._option_text += data
        elif self._in == "textarea":
            self._text += data
        elif self._in == "after" and data.strip():
            m = _UNIT_TEXT_RE.match(data)
            if m and self._last is not None:
                self.lines[self._last] += f" {m.group(1)}"
            self._in = None
        # the other text beside the controls is their labels


def _html_form_lines(text: str) -> list[str] | None:
    if not _FORM_CONTROL_RE.search(text):
        return None
    reader = _FormReader()
    reader.feed(text)
    reader.close()
    return reader.lines


# a request sent to the robot's web API: "https://robot.local/run?goal=left&max_height_cm=20",
# "curl -X POST https://robot.local/run -d 'goal=back&no_toss=on'", "POST /api/run {\"goal\": \"pad\"}"
_URL_QUERY_RE = re.compile(r"(?:https?://|(?<![\w/])/)[\w.:/-]*\?([^\s'\"]+)")
_CURL_DATA_RE = re.compile(r"\bcurl\b[^\n]*?\s(?:-d|--data(?:-urlencode|-raw)?)\s+(?:'([^']+)'|\"([^\"]+)\")")
_HTTP_LEAD_RE = re.compile(r"^\s*(?:curl\s+(?:-\w+\s+\S+\s+)*)?(?:(?:GET|POST|PUT|PATCH)\s+)?(?:https?://\S+|/[\w./-]+)\s+(?=[{\[])")


_PATH_BODY_RE = re.compile(r"^\s*(?:(?:GET|POST|PUT|PATCH)\s+)?(/[\w./-]*?/?([A-Za-z_]+))\s+(\{.*\})\s*(?:#[^\n]*)?$", re.DOTALL)
_KEEP_OUT_NAMES = frozenset(("keep_out_cupboard", "keep_out_left", "keep_out_right"))


def _request_lines(text: str) -> str:
    """A web request's query string or form body as ``key: value`` lines; its method, host and path,
    which ask nothing, taken out."""
    m = _CURL_DATA_RE.search(text)
    data = (m.group(1) or m.group(2)) if m else ""
    if data.lstrip().startswith("{"):
        return data                # (a JSON body: the request is its data)
    query = data if "=" in data else None
    if query is None and (m := _URL_QUERY_RE.search(text)) and "=" in m.group(1):
        query = m.group(1)
    if query is None:
        # "PATCH /intent/constraints/gripper_down {"max_angle_deg": 20}": the body is the named item's
        if (m := _PATH_BODY_RE.match(text)) and m.group(2).lower() in _ITEMS | _KEEP_OUT_NAMES:
            return f'{{"{m.group(2)}": {m.group(3)}}}'
        return _HTTP_LEAD_RE.sub("", text)
    start = m.start()       # (with the method said before the address: "GET /run?...")
    if lead := re.search(r"(?:\b(?:GET|POST|PUT|PATCH)\s+)$", text[:start]):
        start = lead.start()
    lines = "\n".join(f"{k}: {v}" for k, v in parse_qsl(query, keep_blank_values=True))
    return f"{text[:start].rstrip()}\n{lines}\n{text[m.end():].lstrip()}".strip()


def structured_as_lines(text: str) -> str:
    """``text`` as ``key: value`` lines if it is a nested YAML block, a JSON object, a TOML / INI
    file, an XML / HTML snippet, an HTML form or a web request, else unchanged."""
    form_lines = _html_form_lines(text)
    if form_lines:
        return keep_out_keys_as_one("\n".join(_region_goal(form_lines)))
    text = _request_lines(text)
    xml_lines = _xml_lines(text) if "<" in text and ">" in text else None
    if xml_lines is not None:
        labels = [line for line in xml_lines if ":" not in line]
        pairs = [f"{labels[i]}: {labels[i + 1]}" for i in range(0, len(labels) - 1, 2)] if labels else []
        return keep_out_keys_as_one("\n".join(_region_goal([line for line in xml_lines if ":" in line] + pairs)))
    obj = _parsed(text)
    if obj is None:
        return text
    leaves: list[tuple[list[str], object]] = []
    _walk(obj, [], leaves)
    lines = _region_goal([_line(path, value) for path, value in leaves])
    return keep_out_keys_as_one("\n".join(line for line in lines if line))


def _region_goal(lines: list[str]) -> list[str]:
    """"goal: place_in_region" and "region: back" as the one goal "goal: back"."""
    region = next((line.split(":", 1)[1].strip() for line in lines if re.match(r"(?:region|side):", line)), None)
    said = next((line for line in lines if line in ("goal: place_in_region", "goal: region")), None)
    if not region or said is None:
        return lines
    return [f"goal: {region}" if line == said else line for line in lines
            if not re.match(r"(?:region|side):", line)]
