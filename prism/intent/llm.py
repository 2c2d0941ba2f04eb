"""An instruction compiled into an :class:`~prism.intent.schema.Intent` by an LLM.

:class:`LLMIntentCompiler` asks an OpenAI-compatible chat-completions endpoint for the intent as
JSON (never code) and validates the reply with ``Intent.model_validate``. It sends its requests
through an :class:`~prism.personalize.llm_author.LLMAuthor` (the same client, retries with backoff
on 429/5xx/timeouts, :class:`~prism.errors.LLMError` on other 4xx, configuration from
PRISM_LLM_* variables, reply cache); :meth:`LLMIntentCompiler.from_env` builds that author with
:meth:`LLMAuthor.from_env`.

The request is a system message (the scene, the goals and constraints with their units, defaults
and bounds, the rules, the JSON Schema of :class:`Intent`) and a user message with the instruction;
with ``feedback`` the user message carries the current intent as JSON and the person's sentence, and
the model returns the whole revised intent.

Structured outputs: each request carries ``response_format={"type": "json_schema", "json_schema":
{"name": "prism_intent", "schema": Intent.model_json_schema(), "strict": False}}``. When the server
rejects it with HTTP 400 (or 422) the request is repeated without it and the compiler remembers that
(:attr:`LLMIntentCompiler.structured`); the reply is then parsed from text: the first JSON object in
it, inside a ```json fence or not.

A reply that is not JSON or fails validation is answered with a user message listing the errors
("Your reply failed validation: ... Reply with corrected JSON only.") and the model tries again, up
to ``max_retries`` times; when no reply validates :class:`IntentCompileError` is raised and nothing
is returned. Each constraint kind may appear once (``keep_out`` once per region).

In the returned intent ``instruction`` is the instruction given, ``preferences`` and ``unmapped``
are what the model put there, and ``edits`` are PRISM's: none for a new intent; for feedback the
current intent's edits followed by one :class:`~prism.intent.schema.IntentEdit` per difference
between the current and the revised goal and constraints.

The compiler sends its requests through a shallow copy of the author made when it is built (the
author's settings at that time, its client, backoff and ``stats``: the compiler's HTTP calls,
retries and tokens are counted there too). A compiler is not thread-safe (neither is its author).
"""
from __future__ import annotations

import copy
import inspect
import json
import logging
import re
import typing
from dataclasses import dataclass, field
from typing import Any

from pydantic import ValidationError
from pydantic_core import PydanticUndefined

from prism.errors import ConfigError, LLMError
from prism.intent.schema import (CONSTRAINT_TYPES, TABLE_CENTRE_XY, Intent, IntentEdit, PlaceInRegion, PlaceOnPad,
                                 TossIntoCupboard)
from prism.personalize.llm_author import LLMAuthor, _Choice, _short
from prism.tasks.state_api import CONTROL_HZ, CUBE_HALF

__all__ = ["LLMIntentCompiler", "IntentResult", "IntentCompileError", "SYSTEM_PROMPT", "SCHEMA_NAME",
           "intent_json_schema", "response_format", "build_intent_messages", "correction_message", "extract_json",
           "validate_intent",
           "intent_edits"]

log = logging.getLogger(__name__)

SCHEMA_NAME = "prism_intent"
STRUCTURED_REJECTED = frozenset({400, 422})     # statuses meaning "response_format not supported"
MAX_ERRORS_QUOTED = 12                          # validation errors quoted back to the model per attempt
MAX_SENTENCE_CHARS = 4000
_GOAL_TYPES = (PlaceOnPad, TossIntoCupboard, PlaceInRegion)


class IntentCompileError(LLMError, ValueError):
    """No reply validated as an :class:`Intent`; ``attempts``, ``errors`` (one list per failed
    attempt), ``raw_replies`` and ``messages`` (the last request) say what was tried."""

    def __init__(self, message: str, *, attempts: int, errors: list[list[str]], raw_replies: list[str],
                 messages: list[dict], endpoint: str = ""):
        super().__init__(message, endpoint=endpoint, status=None)
        self.attempts = attempts
        self.errors = errors
        self.raw_replies = raw_replies
        self.messages = messages


@dataclass
class IntentResult:
    """A validated intent and how it was obtained."""
    intent: Intent
    messages: list[dict]                      # the last request's messages (earlier requests are prefixes)
    raw_replies: list[str]                    # every reply, in order; the last one validated
    errors: list[list[str]] = field(default_factory=list)   # the validation errors of each failed attempt
    attempts: int = 1                         # replies requested (1 + validation retries)
    structured: bool = False                  # the last request carried response_format
    prompt_tokens: int = 0
    completion_tokens: int = 0
    http_calls: int = 0                       # including failed ones and the rejected response_format
    retries: int = 0                          # HTTP retries (backoff), not validation retries
    cache_hits: int = 0


# ------------------------------------------------------------------------------------------ prompt
def intent_json_schema() -> dict:
    """The JSON Schema the model fills in (``Intent.model_json_schema()``)."""
    return Intent.model_json_schema()


def response_format() -> dict:
    """The ``response_format`` of a structured-output request."""
    return {"type": "json_schema", "json_schema": {"name": SCHEMA_NAME, "schema": intent_json_schema(),
                                                   "strict": False}}


def _doc(cls) -> str:
    doc = inspect.cleandoc(cls.__dict__.get("__doc__") or "")
    return " ".join(doc.split("\n\n")[0].split()).replace("``", "")


def _bounds(finfo) -> str:
    lo = hi = ""
    for m in finfo.metadata:
        if getattr(m, "gt", None) is not None:
            lo = f"{m.gt:g} < "
        elif getattr(m, "ge", None) is not None:
            lo = f"{m.ge:g} <= "
        if getattr(m, "lt", None) is not None:
            hi = f" < {m.lt:g}"
        elif getattr(m, "le", None) is not None:
            hi = f" <= {m.le:g}"
    return f"{lo}value{hi}" if lo or hi else ""


def _fields_doc(cls) -> str:
    parts = []
    for name, finfo in cls.model_fields.items():
        if name == "kind":
            continue
        bits = [finfo.description] if finfo.description else []
        choices = typing.get_args(finfo.annotation) if typing.get_origin(finfo.annotation) is typing.Literal else ()
        if choices:
            bits.append("one of " + ", ".join(f'"{c}"' for c in choices))
        if finfo.default is PydanticUndefined:
            bits.append("required")
        else:
            bits.append(f"default {json.dumps(finfo.default)}")
        if _bounds(finfo):
            bits.append(_bounds(finfo))
        parts.append(f"`{name}` ({'; '.join(bits)})")
    return "; ".join(parts) if parts else "no fields"


def _kind(cls) -> str:
    return cls.model_fields["kind"].default


def _goal_lines() -> list[str]:
    return [f"- `{_kind(g)}`: {_doc(g)} Fields: {_fields_doc(g)}." for g in _GOAL_TYPES]


def _constraint_lines() -> list[str]:
    lines = []
    for kind, cls in CONSTRAINT_TYPES.items():
        what = _doc(cls)
        if not what:
            try:
                text = cls().describe()
            except ValidationError:
                text = ""
            what = text[:1].upper() + text[1:] + "." if text else ""
        note = f"checked {cls.checked}"
        if isinstance(cls.threshold_field, str) and cls.threshold_field and isinstance(cls.stricter, int):
            note += f"; a {'smaller' if cls.stricter < 0 else 'larger'} `{cls.threshold_field}` is stricter"
        lines.append(f"- `{kind}` ({note}): {what + ' ' if what else ''}Fields: {_fields_doc(cls)}.")
    return lines


def _system_prompt() -> str:
    cx, cy = TABLE_CENTRE_XY
    return "\n".join([
        "You translate what a person asks a robot to do into an intent: one goal and any number of "
        "constraints with thresholds, as JSON data. PRISM measures success with the intent (success = the goal "
        "holds and every constraint held), so it must say what the person asked for, no more and no less.",
        "",
        "The scene: a 7-DoF Franka-like arm with a parallel-jaw gripper, simulated in MuJoCo, at a table with a "
        f"{2 * CUBE_HALF * 100:.0f} cm cube, a flat target pad on the table top and a cupboard on the table. "
        "World frame: x points away from the robot, y to the robot's left, z up. Left is +y and right is -y; "
        "the front half of the table is the half nearer the robot, the back half the farther one; the halves "
        f"are split through the table's centre at x = {cx:g} m, y = {cy:g} m. Heights are measured above the "
        f"table top. Control runs at {CONTROL_HZ:.0f} Hz.",
        "",
        "Units: lengths in metres (m), angles in degrees (deg), speeds in metres per second (m/s), times in "
        "seconds (s). Convert what the person says: \"5 cm\" is 0.05, \"half a metre per second\" is 0.5, "
        "\"two minutes\" is 120.",
        "",
        "Goals (exactly one, in `goal`, chosen by `kind`):",
        *_goal_lines(),
        "",
        "Constraints (in `constraints`, each kind at most once, `keep_out` at most once per region):",
        *_constraint_lines(),
        "",
        "Rules:",
        "- Add a constraint only for something the person asks for. Use its default threshold unless the "
        "person gives a number or a degree (\"very slowly\": stricter than the default, \"roughly\": looser).",
        "- `preferences`: short phrases for what the person asks for that no constraint measures but a reward "
        "can encourage (e.g. \"smooth motion\", \"carefully\").",
        "- `unmapped`: phrases of the instruction that map to no goal, constraint or preference.",
        "- Leave out `instruction` and `edits`; PRISM fills them in.",
        "- Reply with the intent as one JSON object that matches the JSON Schema below and nothing else: no "
        "code, no prose, no Markdown.",
        "",
        "JSON Schema of the intent:",
        json.dumps(intent_json_schema(), separators=(",", ":"), sort_keys=True),
    ])


SYSTEM_PROMPT = _system_prompt()


def _intent_json(intent: Intent) -> str:
    return intent.model_dump_json(exclude={"edits", "instruction"}, indent=2)


def _clip(text: str, limit: int = MAX_SENTENCE_CHARS) -> str:
    text = str(text).strip()
    return text if len(text) <= limit else text[:limit] + " ... [truncated]"


def build_intent_messages(instruction: str, *, current: Intent | None = None,
                          feedback: str | None = None) -> list[dict]:
    """``[system, user]`` asking for the intent of ``instruction``; with ``current`` the user message
    carries it as JSON (with ``feedback``: the person's sentence, and the whole revised intent is
    asked for; without: a draft to check and correct)."""
    if feedback is not None and current is None:
        raise ConfigError("feedback needs the current intent (current=...)")
    instruction = (instruction or "").strip() or (current.instruction if current is not None else "")
    if not instruction and feedback is None:
        raise ConfigError("empty instruction")
    parts: list[str] = []
    if instruction:
        parts += ["Instruction:", _clip(instruction), ""]
    if current is not None and feedback is not None:
        parts += ["The current intent:", _intent_json(current), "",
                  "The person now says:", _clip(feedback), "",
                  "Revise the intent to take the person's sentence into account and reply with the whole revised "
                  "intent (keep what the sentence does not change) as one JSON object."]
    elif current is not None:
        parts += ["A draft of the intent:", _intent_json(current), "",
                  "Check the draft against the instruction and reply with the whole corrected intent as one JSON "
                  "object."]
    else:
        parts += ["Reply with the intent as one JSON object."]
    return [{"role": "system", "content": SYSTEM_PROMPT}, {"role": "user", "content": "\n".join(parts)}]


def correction_message(errors: list[str]) -> dict:
    """The follow-up user message after a reply that failed validation."""
    quoted = errors[:MAX_ERRORS_QUOTED]
    more = f"; and {len(errors) - len(quoted)} more" if len(errors) > len(quoted) else ""
    return {"role": "user", "content": f"Your reply failed validation: {'; '.join(quoted)}{more}. "
                                       "Reply with corrected JSON only."}


# ------------------------------------------------------------------------------------ the reply
_FENCE = re.compile(r"```[ \t]*([A-Za-z0-9_+-]*)[^\n]*\n(.*?)(?:```|\Z)", re.DOTALL)
_MAX_SCAN = 64      # '{' positions tried when looking for an object in free text


def _json_error(e: ValueError) -> str:
    if isinstance(e, json.JSONDecodeError):
        return f"{e.msg} at line {e.lineno} column {e.colno}"
    return str(e)


def _first_object(text: str) -> tuple[dict | None, str]:
    """The first JSON object in ``text`` and, when there is none, why."""
    stripped = text.strip()
    try:
        obj = json.loads(stripped)
    except ValueError as e:
        whole = _json_error(e)
    else:
        if isinstance(obj, dict):
            return obj, ""
        whole = f"the JSON is {type(obj).__name__}, not an object"
    decoder = json.JSONDecoder()
    first = ""
    pos, tried = stripped.find("{"), 0
    while pos >= 0 and tried < _MAX_SCAN:
        tried += 1
        try:
            obj, _ = decoder.raw_decode(stripped, pos)
        except json.JSONDecodeError as e:
            first = first or _json_error(e)
        else:
            if isinstance(obj, dict):
                return obj, ""
        pos = stripped.find("{", pos + 1)
    return None, first or whole


def extract_json(text: str) -> dict:
    """The first JSON object in a reply: inside a ```json (or untagged) fence if there is one, else
    the reply itself or the first object in it; ``{"intent": {...}}`` is unwrapped. Raises
    ``ValueError`` saying why when there is none."""
    if not text or not text.strip():
        raise ValueError("the reply is empty")
    why = ""
    for m in _FENCE.finditer(text):
        if m.group(1).lower() not in ("", "json", "json5", "jsonc"):
            continue
        obj, err = _first_object(m.group(2))
        if obj is not None:
            return _unwrap(obj)
        why = why or err
    obj, err = _first_object(text)
    if obj is not None:
        return _unwrap(obj)
    raise ValueError(f"the reply contains no JSON object ({why or err})" if (why or err)
                     else "the reply contains no JSON object")


def _unwrap(obj: dict) -> dict:
    if "goal" not in obj and len(obj) == 1 and isinstance(obj.get("intent"), dict):
        return obj["intent"]
    return obj


def _format_error(err: dict) -> str:
    loc = ".".join(str(p) for p in err.get("loc", ())) or "(the object)"
    text = f"{loc}: {err.get('msg', 'invalid')}"
    if err.get("type") not in ("missing",) and "input" in err:
        try:
            got = json.dumps(err["input"], default=str, ensure_ascii=False)
        except (TypeError, ValueError):
            got = repr(err["input"])
        text += f" (got {_short(got, 120)})"
    return text


def validate_intent(obj: Any) -> tuple[Intent | None, list[str]]:
    """``(intent, [])`` when ``obj`` validates, else ``(None, errors)`` (one line per error)."""
    try:
        intent = Intent.model_validate(obj)
    except ValidationError as e:
        return None, [_format_error(err) for err in e.errors(include_url=False)]
    seen: dict[str, int] = {}
    for c in intent.constraints:
        seen[c.name] = seen.get(c.name, 0) + 1
    dup = [f"constraints: {name!r} appears {n} times; give each constraint once" for name, n in seen.items() if n > 1]
    return (None, dup) if dup else (intent, [])


# ---------------------------------------------------------------------------------------- edits
def _changed_field(before, after) -> tuple[str, Any, Any] | None:
    b, a = before.model_dump(), after.model_dump()
    for key in b:
        if b[key] != a.get(key):
            return key, b[key], a.get(key)
    return None


def intent_edits(before: Intent, after: Intent, sentence: str) -> list[IntentEdit]:
    """One :class:`IntentEdit` per difference of goal and constraints between two intents."""
    edits: list[IntentEdit] = []
    if before.goal != after.goal:
        if before.goal.kind != after.goal.kind:
            edits.append(IntentEdit(sentence=sentence, change="set", item="goal", before=before.goal.kind,
                                    after=after.goal.kind))
        else:
            key, b, a = _changed_field(before.goal, after.goal) or ("", None, None)
            edits.append(IntentEdit(sentence=sentence, change="set", item=f"goal.{key}" if key else "goal",
                                    before=b, after=a))
    old = {c.name: c for c in before.constraints}
    new = {c.name: c for c in after.constraints}
    for name, c in new.items():
        if name not in old:
            edits.append(IntentEdit(sentence=sentence, change="added", item=name, after=c.threshold))
            continue
        prev = old[name]
        if prev == c:
            continue
        if c.threshold is not None and prev.threshold != c.threshold:
            stricter = (c.threshold - prev.threshold) * c.stricter > 0
            edits.append(IntentEdit(sentence=sentence, change="tightened" if stricter else "relaxed", item=name,
                                    before=prev.threshold, after=c.threshold))
        else:
            key, b, a = _changed_field(prev, c) or ("", None, None)
            edits.append(IntentEdit(sentence=sentence, change="set", item=f"{name}.{key}" if key else name,
                                    before=b, after=a))
    for name, c in old.items():
        if name not in new:
            edits.append(IntentEdit(sentence=sentence, change="removed", item=name, before=c.threshold))
    return edits


# ------------------------------------------------------------------------------------- compiler
class _ParamsClient:
    """An openai client whose ``chat.completions.create`` adds ``extra`` to every request."""

    def __init__(self, client):
        self._client = client
        self.extra: dict[str, Any] = {}

    @property
    def chat(self):
        return self

    @property
    def completions(self):
        return self

    def create(self, **params):
        return self._client.chat.completions.create(**{**params, **self.extra})


class LLMIntentCompiler:
    """Compiles instructions (and feedback on an intent) into validated :class:`Intent` objects
    with an OpenAI-compatible endpoint (see the module docs).

    ``author`` supplies the endpoint, model, retries and cache; ``temperature`` overrides its
    sampling temperature for these requests; ``structured_outputs=False`` never sends
    ``response_format``.
    """

    def __init__(self, author: LLMAuthor, *, temperature: float | None = None, structured_outputs: bool = True):
        if not isinstance(author, LLMAuthor):
            raise ConfigError(f"LLMIntentCompiler needs an LLMAuthor, not {type(author).__name__}")
        self.author = author
        # a shallow copy sends the requests: same settings, stats, backoff and cache, its own client wrapper
        self._llm = copy.copy(author)
        if temperature is not None:
            self._llm.temperature = float(temperature)
        self._client: _ParamsClient | None = None
        # None: not known yet (response_format is tried); True: accepted; False: rejected or switched off
        self.structured: bool | None = None if structured_outputs else False

    @classmethod
    def from_env(cls, env: dict[str, str] | None = None, *, temperature: float | None = None,
                 structured_outputs: bool = True, **author_overrides: Any) -> "LLMIntentCompiler":
        """An :class:`LLMAuthor` from PRISM_LLM_* / OPENAI_* variables (``LLMAuthor.from_env``)."""
        return cls(LLMAuthor.from_env(env, **author_overrides), temperature=temperature,
                   structured_outputs=structured_outputs)

    @property
    def endpoint(self) -> str:
        return self.author.endpoint

    # -- one reply --------------------------------------------------------------------------
    def _params_client(self) -> _ParamsClient:
        if self._client is None:
            self._client = _ParamsClient(self.author._get_client())
            self._llm._client = self._client
        return self._client

    def _ask(self, messages: list[dict]) -> tuple[str, str | None, dict[str, int], bool]:
        """``(content, finish_reason, usage, structured)`` of one reply (from the cache or HTTP)."""
        llm = self._llm
        key = llm._cache_key(messages, 1, 0, 0) if llm.cache_dir is not None else None
        if key is not None:
            hit = llm._cache_get(key)
            if hit is not None:
                llm.stats["cache_hits"] += 1
                return hit.content, hit.finish_reason, {}, bool(self.structured)
        client = self._params_client()
        choices = None
        used = False
        if self.structured is not False:
            client.extra = {"response_format": response_format()}
            try:
                choices, usage, rmodel = llm._request(messages, n=1)
                used = True
                self.structured = True
            except LLMError as e:
                if e.status not in STRUCTURED_REJECTED:
                    raise
                log.warning("%s rejected response_format (HTTP %s); asking for plain JSON from now on: %s",
                            self.endpoint, e.status, _short(str(e), 200))
                self.structured = False
            finally:
                client.extra = {}
        if choices is None:
            choices, usage, rmodel = llm._request(messages, n=1)
        ch = choices[0] if choices else _Choice("", None)
        if key is not None:
            llm._cache_put(key, ch, usage, rmodel)
        return ch.content, ch.finish_reason, usage, used

    # -- the loop ---------------------------------------------------------------------------
    def compile(self, instruction: str, *, current: Intent | None = None, feedback: str | None = None,
                max_retries: int = 2) -> IntentResult:
        """The validated intent of ``instruction`` (revised by ``feedback`` when given, which needs
        ``current``). Raises :class:`IntentCompileError` when none of the ``1 + max_retries``
        replies validates, :class:`LLMError` when the endpoint fails."""
        if max_retries < 0:
            raise ConfigError(f"max_retries must be >= 0, got {max_retries}")
        messages = build_intent_messages(instruction, current=current, feedback=feedback)
        stats = self._llm.stats
        before = dict(stats)
        raw: list[str] = []
        failures: list[list[str]] = []
        prompt_tokens = completion_tokens = 0
        structured = False
        for attempt in range(max_retries + 1):
            content, finish, usage, structured = self._ask(messages)
            prompt_tokens += usage.get("prompt_tokens", 0)
            completion_tokens += usage.get("completion_tokens", 0)
            raw.append(content)
            try:
                obj = extract_json(content)
            except ValueError as e:
                intent, errors = None, [str(e)]
            else:
                intent, errors = validate_intent(obj)
            if intent is not None:
                text = (instruction or "").strip() or (current.instruction if current is not None else "")
                intent.instruction = text
                if current is None:
                    intent.edits = []
                elif feedback is not None:
                    intent.edits = list(current.edits) + intent_edits(current, intent, feedback.strip())
                else:
                    intent.edits = list(current.edits)
                return IntentResult(intent=intent, messages=messages, raw_replies=raw, errors=failures,
                                    attempts=attempt + 1, structured=structured, prompt_tokens=prompt_tokens,
                                    completion_tokens=completion_tokens,
                                    http_calls=stats["http_calls"] - before["http_calls"],
                                    retries=stats["retries"] - before["retries"],
                                    cache_hits=stats["cache_hits"] - before["cache_hits"])
            if finish == "length":
                errors.append("the reply was cut off at the token limit (finish_reason=length)")
            failures.append(errors)
            if attempt < max_retries:
                log.info("intent reply %d from %s failed validation: %s", attempt + 1, self.endpoint,
                         "; ".join(errors[:3]))
                messages = messages + [{"role": "assistant", "content": content}, correction_message(errors)]
        n = max_retries + 1
        last = "; ".join(failures[-1][:MAX_ERRORS_QUOTED]) if failures else "?"
        raise IntentCompileError(
            f"no valid intent from {self.endpoint} (model {self._llm.model}) after {n} attempt{'s' * (n != 1)}; "
            f"last errors: {_short(last, 800)}",
            attempts=n, errors=failures, raw_replies=raw, messages=messages, endpoint=self.endpoint)
