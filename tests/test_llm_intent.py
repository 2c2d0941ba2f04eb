"""LLMIntentCompiler against a real HTTP server on 127.0.0.1 that speaks the chat-completions API.

The server scripts its replies (valid / invalid intent JSON, fenced replies, HTTP errors, a server
that rejects ``response_format``) and records every request body.
"""
from __future__ import annotations

import json

import pytest

from chat_server import completion, no_proxies, serve, status  # noqa: F401 (no_proxies: autouse fixture)

from prism.errors import ConfigError, LLMError
from prism.intent.llm import (SCHEMA_NAME, SYSTEM_PROMPT, IntentCompileError, IntentResult, LLMIntentCompiler,
                              build_intent_messages, extract_json, intent_edits, validate_intent)
from prism.intent.schema import Intent
from prism.personalize.llm_author import LLMAuthor

INSTRUCTION = "Put the cube on the pad, keep it upright, and move smoothly. Also sing a song."

VALID = {"goal": {"kind": "place_on_pad", "tolerance_m": 0.03},
         "constraints": [{"kind": "upright", "max_tilt_deg": 15.0}],
         "preferences": ["smooth motion"], "unmapped": ["sing a song"],
         "instruction": "the model's own text"}

INVALID = {"goal": {"kind": "place_on_pad", "tolerance_m": 0.5},
           "constraints": [{"kind": "levitate"}]}


# ------------------------------------------------------------------------------ loopback server
def reply(content, finish_reason: str = "stop"):
    """Reply with ``content`` (a dict is sent as JSON text)."""
    text = json.dumps(content) if isinstance(content, dict) else content

    def act(body):
        return 200, {}, completion(body, [text], finish_reason), 0.0
    return act


def rejects_response_format(then):
    """HTTP 400 when the request carries response_format, else ``then``."""
    def act(body):
        if "response_format" in body:
            return status(400, "response_format is not supported")(body)
        return then(body)
    return act


@pytest.fixture
def server():
    with serve(default=reply(VALID)) as httpd:
        yield httpd


def make_author(server, **kw) -> LLMAuthor:
    params = dict(model="test-model", base_url=server.base_url, api_key="sk-test", timeout_s=5.0,
                  max_retries=3, backoff_base_s=0.01, backoff_max_s=0.05, jitter_seed=0)
    params.update(kw)
    return LLMAuthor(**params)


def make_compiler(server, **kw) -> LLMIntentCompiler:
    return LLMIntentCompiler(make_author(server, **kw))


# ------------------------------------------------------------------------------------ the tests
def test_valid_first_reply_with_structured_output(server):
    comp = make_compiler(server)
    res = comp.compile(INSTRUCTION)
    assert isinstance(res, IntentResult) and isinstance(res.intent, Intent)
    assert len(server.script.requests) == 1
    body = server.script.requests[0]
    assert body["model"] == "test-model"
    rf = body["response_format"]
    assert rf["type"] == "json_schema" and rf["json_schema"]["name"] == SCHEMA_NAME == "prism_intent"
    assert rf["json_schema"]["strict"] is False
    assert rf["json_schema"]["schema"] == Intent.model_json_schema()
    assert [m["role"] for m in body["messages"]] == ["system", "user"] and body["messages"] == res.messages
    system, user = body["messages"][0]["content"], body["messages"][1]["content"]
    assert system == SYSTEM_PROMPT
    for word in ("5 cm", "target pad", "cupboard", "metres", "m/s", "degrees", "place_on_pad", "max_tilt_deg",
                 "keep_out", "no code", json.dumps(Intent.model_json_schema(), separators=(",", ":"),
                                                   sort_keys=True)):
        assert word in system
    assert INSTRUCTION in user
    intent = res.intent
    assert intent.goal.kind == "place_on_pad" and intent.get("upright").max_tilt_deg == 15.0
    assert intent.instruction == INSTRUCTION                      # not the model's own text
    assert intent.preferences == ["smooth motion"] and intent.unmapped == ["sing a song"]
    assert intent.edits == []
    assert res.attempts == 1 and res.errors == [] and res.structured and comp.structured is True
    assert res.raw_replies == [json.dumps(VALID)]
    assert res.prompt_tokens == 100 and res.completion_tokens == 10
    assert res.http_calls == 1 and res.retries == 0 and res.cache_hits == 0


def test_invalid_then_valid_sends_the_errors_back(server):
    server.script.push(reply(INVALID), reply(VALID))
    res = make_compiler(server).compile(INSTRUCTION)
    reqs = server.script.requests
    assert len(reqs) == 2
    second = reqs[1]["messages"]
    assert [m["role"] for m in second] == ["system", "user", "assistant", "user"]
    assert second[:2] == reqs[0]["messages"]
    assert second[2]["content"] == json.dumps(INVALID)
    follow = second[3]["content"]
    assert follow.startswith("Your reply failed validation: ") and follow.endswith("Reply with corrected JSON only.")
    assert "goal.place_on_pad.tolerance_m" in follow and "0.2" in follow      # the bound broken
    assert "levitate" in follow                                                  # the unknown kind
    assert "response_format" in reqs[1]
    assert res.attempts == 2 and len(res.errors) == 1 and len(res.raw_replies) == 2
    assert any("tolerance_m" in e for e in res.errors[0])
    assert res.messages == second
    assert res.intent.goal.tolerance_m == 0.03
    assert res.prompt_tokens == 200 and res.completion_tokens == 20


def test_never_valid_raises_with_attempt_count(server):
    server.script.push(reply("I would put the cube on the pad."), reply(INVALID), reply(INVALID))
    comp = make_compiler(server)
    with pytest.raises(IntentCompileError) as ei:
        comp.compile(INSTRUCTION, max_retries=2)
    err = ei.value
    assert isinstance(err, LLMError)
    assert len(server.script.requests) == 3
    msg = str(err)
    assert "after 3 attempts" in msg and "tolerance_m" in msg and "test-model" in msg
    assert err.attempts == 3 and len(err.errors) == 3 and len(err.raw_replies) == 3
    assert "no JSON object" in err.errors[0][0]
    assert len(err.messages) == 2 + 2 * 2                     # system, user + 2 corrections


def test_max_retries_zero_makes_one_request(server):
    server.script.push(reply(INVALID))
    with pytest.raises(IntentCompileError, match="after 1 attempt;"):
        make_compiler(server).compile(INSTRUCTION, max_retries=0)
    assert len(server.script.requests) == 1


def test_response_format_rejected_falls_back_to_plain_json(server):
    plain = rejects_response_format(reply("Here is the intent:\n" + json.dumps(VALID) + "\nHope it helps."))
    server.script.push(plain, plain, plain)
    comp = make_compiler(server)
    res = comp.compile(INSTRUCTION)
    reqs = server.script.requests
    assert len(reqs) == 2
    assert "response_format" in reqs[0] and "response_format" not in reqs[1]
    assert reqs[0]["messages"] == reqs[1]["messages"]
    assert "JSON object" in reqs[1]["messages"][0]["content"]
    assert res.intent.get("upright") is not None and res.structured is False and comp.structured is False
    assert res.http_calls == 2
    comp.compile("Toss the cube into the cupboard.")             # remembered: no response_format tried again
    assert len(reqs) == 3 and "response_format" not in reqs[2]


def test_client_errors_other_than_400_do_not_fall_back(server):
    server.script.push(status(401, "invalid api key"))
    comp = make_compiler(server)
    with pytest.raises(LLMError) as ei:
        comp.compile(INSTRUCTION)
    assert not isinstance(ei.value, IntentCompileError) and ei.value.status == 401
    assert len(server.script.requests) == 1 and comp.structured is None


def test_http_retries_come_from_the_author(server):
    server.script.push(status(429, "slow down"), status(503, "unavailable"))
    author = make_author(server)
    res = LLMIntentCompiler(author).compile(INSTRUCTION)
    assert len(server.script.requests) == 3 and res.retries == 2 and res.http_calls == 3 and res.attempts == 1
    assert author.stats["http_calls"] == 3 and len(author.delays) == 2


def test_fenced_reply_is_parsed(server):
    server.script.push(reply("Sure! Here it is:\n\n```json\n" + json.dumps(VALID, indent=2) + "\n```\n\nDone."))
    res = make_compiler(server).compile(INSTRUCTION)
    assert res.attempts == 1 and res.intent.goal.kind == "place_on_pad"


def test_extract_json_variants():
    obj = {"goal": {"kind": "toss_into_cupboard"}}
    text = json.dumps(obj)
    assert extract_json(text) == obj
    assert extract_json(f"```json\n{text}\n```") == obj
    assert extract_json(f"```\n{text}\n```") == obj
    assert extract_json(f"```JSON\n{text}") == obj                        # unterminated fence
    assert extract_json(f"```python\nx = {{1: 2}}\n```\nThe intent: {text}") == obj
    assert extract_json(f"The intent is {text} as asked. {{\"other\": 1}}") == obj
    assert extract_json(json.dumps({"intent": obj})) == obj
    for bad, why in (("", "empty"), ("no json here", "no JSON object"), ("[1, 2]", "not an object"),
                     ('```json\n{"goal": \n```', "no JSON object")):
        with pytest.raises(ValueError, match=why):
            extract_json(bad)


def test_duplicate_constraint_is_a_validation_error(server):
    dup = dict(VALID, constraints=[{"kind": "upright"}, {"kind": "upright", "max_tilt_deg": 5}])
    server.script.push(reply(dup))
    res = make_compiler(server).compile(INSTRUCTION)
    assert res.attempts == 2 and "appears 2 times" in res.errors[0][0]
    assert "appears 2 times" in server.script.requests[1]["messages"][-1]["content"]
    intent, errors = validate_intent({"goal": {"kind": "place_in_region", "region": "left"},
                                      "constraints": [{"kind": "keep_out", "region": "left"},
                                                      {"kind": "keep_out", "region": "cupboard"}]})
    assert intent is not None and errors == []


def test_truncated_reply_says_so(server):
    server.script.push(reply('{"goal": {"kind": "place_on', finish_reason="length"))
    res = make_compiler(server).compile(INSTRUCTION)
    assert res.attempts == 2 and any("finish_reason=length" in e for e in res.errors[0])


def test_feedback_mode_sends_current_intent_and_sentence(server):
    current = Intent.model_validate({"goal": {"kind": "place_on_pad"},
                                     "constraints": [{"kind": "upright", "max_tilt_deg": 15.0},
                                                     {"kind": "speed_limit", "max_speed_mps": 0.25}],
                                     "preferences": ["smooth motion"], "instruction": INSTRUCTION})
    sentence = "Tilt it at most 10 degrees, don't go near the cupboard, and the speed limit can go."
    revised = {"goal": {"kind": "place_on_pad"},
               "constraints": [{"kind": "upright", "max_tilt_deg": 10.0}, {"kind": "keep_out", "region": "cupboard"}],
               "preferences": ["smooth motion"]}
    server.script.push(reply(revised))
    res = make_compiler(server).compile("", current=current, feedback=sentence)
    user = server.script.requests[0]["messages"][1]["content"]
    assert sentence in user and INSTRUCTION in user
    assert current.model_dump_json(exclude={"edits", "instruction"}, indent=2) in user
    assert '"max_tilt_deg": 15.0' in user and "whole revised intent" in user
    intent = res.intent
    assert intent.instruction == INSTRUCTION                      # kept from the current intent
    assert intent.get("upright").max_tilt_deg == 10.0 and intent.get("speed_limit") is None
    edits = {(e.item, e.change, e.before, e.after) for e in intent.edits}
    assert edits == {("upright", "tightened", 15.0, 10.0), ("keep_out_cupboard", "added", None, 0.15),
                     ("speed_limit", "removed", 0.25, None)}
    assert all(e.sentence == sentence for e in intent.edits)
    # the edits accumulate over feedback rounds
    server.script.push(reply(dict(revised, constraints=[{"kind": "upright", "max_tilt_deg": 20.0},
                                                        {"kind": "keep_out", "region": "cupboard"}])))
    again = make_compiler(server).compile(INSTRUCTION, current=intent, feedback="Tilting a bit more is fine.")
    assert len(again.intent.edits) == 4 and again.intent.edits[-1].change == "relaxed"


def test_intent_edits_goal_changes():
    a = Intent.model_validate({"goal": {"kind": "place_on_pad"}})
    b = Intent.model_validate({"goal": {"kind": "place_on_pad", "tolerance_m": 0.01}})
    c = Intent.model_validate({"goal": {"kind": "toss_into_cupboard"}})
    assert [(e.item, e.before, e.after) for e in intent_edits(a, b, "s")] == [("goal.tolerance_m", 0.03, 0.01)]
    assert [(e.item, e.before, e.after) for e in intent_edits(a, c, "s")] == [("goal", "place_on_pad",
                                                                              "toss_into_cupboard")]
    assert intent_edits(a, a, "s") == []


def test_messages_and_argument_checks():
    with pytest.raises(ConfigError, match="current intent"):
        build_intent_messages("x", feedback="slower")
    with pytest.raises(ConfigError, match="empty instruction"):
        build_intent_messages("  ")
    draft = Intent.model_validate({"goal": {"kind": "place_on_pad"}})
    user = build_intent_messages("Put it on the pad.", current=draft)[1]["content"]
    assert "draft" in user and '"place_on_pad"' in user
    assert build_intent_messages("a") == build_intent_messages("a")               # deterministic


def test_cache_makes_a_rerun_free(server, tmp_path):
    server.script.push(reply(INVALID), reply(VALID))
    first = make_compiler(server, cache_dir=tmp_path).compile(INSTRUCTION)
    assert len(server.script.requests) == 2 and len(list(tmp_path.glob("*.json"))) == 2
    second = make_compiler(server, cache_dir=tmp_path).compile(INSTRUCTION)
    assert len(server.script.requests) == 2
    assert second.cache_hits == 2 and second.http_calls == 0 and second.intent == first.intent


def test_from_env_and_temperature_override(server):
    env = {"PRISM_LLM_BASE_URL": server.base_url, "PRISM_LLM_API_KEY": "k", "PRISM_LLM_MODEL": "env-model",
           "PRISM_LLM_TEMPERATURE": "0.9"}
    comp = LLMIntentCompiler.from_env(env, temperature=0.0, max_retries=1)
    assert comp.author.model == "env-model" and comp.author.max_retries == 1 and comp.author.temperature == 0.9
    comp.compile(INSTRUCTION)
    body = server.script.requests[0]
    assert body["model"] == "env-model" and body["temperature"] == 0.0
    off = LLMIntentCompiler.from_env(env, structured_outputs=False)
    off.compile(INSTRUCTION)
    assert "response_format" not in server.script.requests[1] and server.script.requests[1]["temperature"] == 0.9
    with pytest.raises(LLMError, match="PRISM_LLM_MODEL"):
        LLMIntentCompiler.from_env({})
