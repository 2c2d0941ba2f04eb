"""LLMAuthor against a real HTTP server on 127.0.0.1 that speaks the chat-completions API.

Everything goes through the official openai SDK (LLMAuthor's only transport); the server scripts
its replies (success, 429/500/timeout then success, 401, replies without code, ignoring ``n``) and
records every request, so the tests can count the HTTP calls.
"""
from __future__ import annotations

import json
import socket
import time

import pytest

from chat_server import completion, no_proxies, serve, status  # noqa: F401 (no_proxies: autouse fixture)

from prism.personalize.llm_author import LLMAuthor, LLMAuthorReply, LLMError
from prism.personalize.prompts import NoCodeError, SYSTEM_PROMPT, build_messages, extract_code, strip_code_blocks
from prism.personalize.sandbox import compile_reward, make_sample_state, validate_source
from prism.personalize.types import AuthorReply, AuthorRequest
from prism.tasks.state_api import REWARD_SIGNATURE

BASE_TERMS = "task_success (sparse, weight 10): 1 when the task's success predicate holds"


def code_reply(i: int) -> str:
    return (f"Candidate {i}: reward reaching the cube, then lifting it.\n\n"
            "```python\n"
            "import numpy as np\n\n"
            f"LIFT_WEIGHT = {1.0 + i}\n\n\n"
            "def compute_reward(state):\n"
            "    d = np.linalg.norm(state[\"eef_to_cube\"], axis=-1)\n"
            "    reach = 1.0 - np.tanh(5.0 * d)\n"
            "    lift = LIFT_WEIGHT * np.clip(state[\"cube_height\"] - 0.025, 0.0, 0.2)\n"
            "    return reach + lift, {\"reach\": reach, \"lift\": lift}\n"
            "```\n")


PROSE_REPLY = "I think the robot should move carefully. Reward smoothness and the grasp."


def ok(contents=None, *, ignore_n: bool = False, finish_reason: str = "stop"):
    """Reply with ``n`` choices (code_reply(i) by default, or contents(i) / the given list)."""
    def act(body):
        n = 1 if ignore_n else int(body.get("n") or 1)
        if contents is None:
            texts = [code_reply(i) for i in range(n)]
        elif callable(contents):
            texts = [contents(i) for i in range(n)]
        else:
            texts = list(contents)
        return 200, {}, completion(body, texts, finish_reason), 0.0
    return act


def slow(delay_s: float):
    def act(body):
        return 200, {}, completion(body, [code_reply(0)] * int(body.get("n") or 1)), delay_s
    return act


@pytest.fixture
def server():
    with serve(default=ok()) as httpd:
        yield httpd


def make_author(server, **kw) -> LLMAuthor:
    params = dict(model="test-model", base_url=server.base_url, api_key="sk-test", timeout_s=5.0,
                  max_retries=3, backoff_base_s=0.01, backoff_max_s=0.2, jitter_seed=0,
                  base_terms_doc=BASE_TERMS)
    params.update(kw)
    return LLMAuthor(**params)


def request(k: int = 3, **kw) -> AuthorRequest:
    return AuthorRequest(instruction=kw.pop("instruction", "Pick up the cube and place it upright on the pad."),
                         num_candidates=k, iteration=kw.pop("iteration", 0), **kw)


# ------------------------------------------------------------------------------------------
# success paths
# ------------------------------------------------------------------------------------------

def test_success_with_n_choices(server):
    author = make_author(server)
    reply = author.propose(request(3))
    assert isinstance(reply, LLMAuthorReply) and isinstance(reply, AuthorReply)
    assert len(server.script.requests) == 1
    body = server.script.requests[0]
    assert body["model"] == "test-model" and body["n"] == 3 and body["temperature"] == 1.0
    assert [m["role"] for m in body["messages"]] == ["system", "user"]
    assert body["messages"] == reply.messages
    assert len(reply.candidates) == 3 and reply.dropped == []
    s = make_sample_state(4, seed=0)
    for i, cand in enumerate(reply.candidates):
        assert cand.author == "openai"
        assert "import" not in cand.code                  # the `import numpy as np` line is dropped
        assert validate_source(cand.code) == []
        assert cand.rationale.startswith(f"Candidate {i}:")
        r, comps = compile_reward(cand.code)(s)
        assert set(comps) == {"reach", "lift"} and r.shape == (4,)
    assert f"LIFT_WEIGHT = {1.0 + 2}" in reply.candidates[2].code
    assert reply.prompt_tokens == 100 and reply.completion_tokens == 30
    assert reply.http_calls == 1 and reply.retries == 0 and reply.cache_hits == 0
    assert len(reply.raw_replies) == 3


def test_fewer_choices_than_n_falls_back_to_separate_requests(server):
    server.script.push(ok(ignore_n=True))             # the first request's n is ignored ...
    author = make_author(server)
    reply = author.propose(request(3))
    reqs = server.script.requests
    assert len(reqs) == 3                              # ... so 2 more single requests follow
    assert reqs[0]["n"] == 3 and all(r.get("n", 1) == 1 for r in reqs[1:])
    assert len(reply.candidates) == 3
    assert author.n_supported is False
    assert reply.prompt_tokens == 300 and reply.completion_tokens == 30
    # next propose goes straight to single requests
    author.propose(request(2, instruction="another task"))
    assert len(server.script.requests) == 5 and all(r.get("n", 1) == 1 for r in server.script.requests[3:])


def test_n_rejected_with_400_falls_back(server):
    server.script.push(status(400, "n must be 1"))
    reply = make_author(server).propose(request(2))
    assert len(reply.candidates) == 2
    assert [r.get("n", 1) for r in server.script.requests] == [2, 1, 1]


# ------------------------------------------------------------------------------------------
# retries
# ------------------------------------------------------------------------------------------

def test_429_then_success_retries_and_honours_retry_after(server):
    server.script.push(status(429, "slow down", headers={"Retry-After": "0.05"}))
    author = make_author(server)
    reply = author.propose(request(2))
    assert len(server.script.requests) == 2
    assert reply.retries == 1 and reply.http_calls == 2
    assert len(author.delays) == 1 and author.delays[0] >= 0.05
    assert len(reply.candidates) == 2


def test_500_then_success(server):
    server.script.push(status(500, "boom"), status(503, "unavailable"))
    author = make_author(server)
    reply = author.propose(request(1))
    assert len(server.script.requests) == 3
    assert reply.retries == 2 and len(reply.candidates) == 1
    # exponential backoff with jitter in [d/2, d], d = base * 2**attempt
    assert 0.005 <= author.delays[0] <= 0.01 and 0.01 <= author.delays[1] <= 0.02


def test_timeout_then_success(server):
    server.script.push(slow(2.0))
    author = make_author(server, timeout_s=0.5)
    t0 = time.perf_counter()
    reply = author.propose(request(1))
    elapsed = time.perf_counter() - t0
    assert reply.retries == 1 and len(reply.candidates) == 1
    assert len(server.script.requests) == 2
    assert elapsed < 1.9                                # did not wait for the slow reply


def test_retries_exhausted_and_deterministic_jitter(server):
    server.script.push(*[status(502, "bad gateway")] * 3)
    author = make_author(server, max_retries=2, jitter_seed=7)
    with pytest.raises(LLMError) as ei:
        author.propose(request(1))
    assert "failed after 3 attempts" in str(ei.value) and "HTTP 502" in str(ei.value)
    assert len(server.script.requests) == 3
    twin = LLMAuthor(model="m", base_url=server.base_url, backoff_base_s=0.01, backoff_max_s=0.2, jitter_seed=7)
    assert [twin._backoff(a, None) for a in range(2)] == author.delays


def test_connection_error_retries_then_fails():
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    port = sock.getsockname()[1]
    sock.close()                                        # nothing listens there now
    sleeps: list[float] = []
    author = LLMAuthor(model="m", base_url=f"http://127.0.0.1:{port}/v1", api_key="k", timeout_s=2.0,
                       max_retries=2, backoff_base_s=0.01, jitter_seed=0, sleep=sleeps.append)
    with pytest.raises(LLMError, match="connection error"):
        author.propose(request(1))
    assert len(sleeps) == 2 and author.stats["http_calls"] == 3


# ------------------------------------------------------------------------------------------
# immediate failures
# ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("code", [401, 403, 400])
def test_client_errors_fail_immediately(server, code):
    server.script.push(status(code, "invalid api key" if code == 401 else "nope"))
    sleeps: list[float] = []
    author = make_author(server, sleep=sleeps.append)
    with pytest.raises(LLMError) as ei:
        author.propose(request(1))
    msg = str(ei.value)
    assert f"{server.base_url}/chat/completions" in msg and f"HTTP {code}" in msg
    assert ei.value.status == code and ei.value.endpoint == f"{server.base_url}/chat/completions"
    assert "sk-test" not in msg
    assert len(server.script.requests) == 1 and sleeps == []


def test_missing_api_key_for_openai_and_missing_model():
    with pytest.raises(LLMError, match="PRISM_LLM_MODEL"):
        LLMAuthor(model=None)
    author = LLMAuthor(model="gpt-x", api_key=None)
    with pytest.raises(LLMError, match="no API key"):
        author.propose(request(1))


# ------------------------------------------------------------------------------------------
# replies without code
# ------------------------------------------------------------------------------------------

def test_reply_without_code_is_dropped_with_reason(server):
    server.script.push(ok(lambda i: PROSE_REPLY if i == 1 else code_reply(i)))
    reply = make_author(server).propose(request(3))
    assert len(reply.candidates) == 2
    assert len(reply.dropped) == 1 and reply.dropped[0].startswith("candidate 1:")
    assert "no ```python block" in reply.dropped[0]
    assert len(reply.raw_replies) == 3 and PROSE_REPLY in reply.raw_replies


def test_truncated_reply_reason_mentions_length(server):
    cut = "```python\ndef reward(state):\n    return"
    server.script.push(ok([cut, code_reply(1)], finish_reason="length"))
    reply = make_author(server).propose(request(2))
    assert len(reply.candidates) == 1 and "finish_reason=length" in reply.dropped[0]


def test_all_replies_without_code_raise_after_retries(server):
    server.script.push(ok(lambda i: PROSE_REPLY), ok(lambda i: PROSE_REPLY))
    author = make_author(server, no_code_retries=1)
    with pytest.raises(NoCodeError) as ei:
        author.propose(request(2))
    assert len(server.script.requests) == 2            # first attempt + one no-code retry
    assert "none of the 4 replies" in str(ei.value) and "no ```python block" in str(ei.value)


def test_no_code_then_code_on_retry(server):
    server.script.push(ok(lambda i: PROSE_REPLY))
    reply = make_author(server, no_code_retries=2).propose(request(2))
    assert len(reply.candidates) == 2 and len(reply.dropped) == 2
    assert len(server.script.requests) == 2


# ------------------------------------------------------------------------------------------
# cache
# ------------------------------------------------------------------------------------------

def test_cache_hit_on_rerun_makes_no_http_calls(server, tmp_path):
    cache = tmp_path / "llm-cache"
    req = request(3, iteration=1, reflection="success rate 0.1; the cube tips over",
                  previous_best_code="def compute_reward(state):\n    return state['cube_height'], {}\n",
                  errors=["line 3: import statement is not allowed"])
    first = make_author(server, cache_dir=cache).propose(req)
    n_requests = len(server.script.requests)
    assert n_requests == 1
    files = sorted(cache.glob("*.json"))
    assert len(files) == 3 and not list(cache.glob(".*.tmp*"))
    assert all(len(f.stem) == 64 for f in files)
    entry = json.loads(files[0].read_text())
    assert "compute_reward" in entry["content"] and entry["finish_reason"] == "stop"

    second = make_author(server, cache_dir=cache).propose(req)     # a fresh author: a rerun
    assert len(server.script.requests) == n_requests                # the server saw nothing new
    assert [c.code for c in second.candidates] == [c.code for c in first.candidates]
    assert second.cache_hits == 3 and second.http_calls == 0
    assert second.prompt_tokens == 0 and second.completion_tokens == 0

    # anything that changes the request misses the cache
    make_author(server, cache_dir=cache, temperature=0.5).propose(req)
    make_author(server, cache_dir=cache).propose(request(3, instruction="Toss the cube into the cupboard."))
    assert len(server.script.requests) == n_requests + 2


def test_cache_partial_hit_and_corrupt_entry(server, tmp_path):
    cache = tmp_path / "c"
    author = make_author(server, cache_dir=cache)
    author.propose(request(2))
    files = sorted(cache.glob("*.json"))
    files[0].write_text("{not json")                               # a damaged entry is a miss
    before = len(server.script.requests)
    reply = make_author(server, cache_dir=cache).propose(request(2))
    assert len(server.script.requests) == before + 1
    assert server.script.requests[-1].get("n", 1) == 1             # only the missing candidate
    assert reply.cache_hits == 1 and len(reply.candidates) == 2


# ------------------------------------------------------------------------------------------
# configuration
# ------------------------------------------------------------------------------------------

def test_from_env_precedence(tmp_path):
    env = {"OPENAI_BASE_URL": "http://fallback:1/v1", "OPENAI_API_KEY": "k-fallback", "PRISM_LLM_MODEL": "m1"}
    a = LLMAuthor.from_env(env)
    assert a.base_url == "http://fallback:1/v1" and a.api_key == "k-fallback" and a.model == "m1"
    assert a.temperature == 1.0 and a.cache_dir is None
    env.update({"PRISM_LLM_BASE_URL": "http://primary:2/v1/", "PRISM_LLM_API_KEY": "k-primary",
                "PRISM_LLM_TEMPERATURE": "0.7", "PRISM_LLM_CACHE_DIR": str(tmp_path), "PRISM_LLM_TIMEOUT": "9"})
    b = LLMAuthor.from_env(env, max_retries=1)
    assert b.base_url == "http://primary:2/v1" and b.endpoint == "http://primary:2/v1/chat/completions"
    assert b.api_key == "k-primary" and b.temperature == 0.7 and b.timeout_s == 9.0 and b.max_retries == 1
    assert str(b.cache_dir) == str(tmp_path)
    assert LLMAuthor.from_env(env, model="override").model == "override"
    with pytest.raises(LLMError, match="PRISM_LLM_MODEL"):
        LLMAuthor.from_env({"PRISM_LLM_API_KEY": "k"})
    with pytest.raises(LLMError, match="PRISM_LLM_TEMPERATURE"):
        LLMAuthor.from_env({"PRISM_LLM_MODEL": "m", "PRISM_LLM_TEMPERATURE": "hot"})


# ------------------------------------------------------------------------------------------
# prompts
# ------------------------------------------------------------------------------------------

def test_build_messages_contents():
    req = request(4, iteration=2, reflection="place success 0.3; max_tilt often above 1 rad",
                  human_feedback="Please move more slowly near the cube.",
                  previous_best_code="def compute_reward(state):\n    return state['cube_height'], {}\n",
                  errors=[f"candidate {i}: line 2: while loop is not allowed" for i in range(12)])
    msgs = build_messages(req, BASE_TERMS)
    assert [m["role"] for m in msgs] == ["system", "user"] and msgs[0]["content"] == SYSTEM_PROMPT
    system, user = msgs[0]["content"], msgs[1]["content"]
    assert REWARD_SIGNATURE in system and "```python" in system and "MuJoCo" in system and "Franka" in system
    assert "`np`" in system and "no imports" in system
    for field in ("eef_pos", "cube_tilt", "cupboard_pos"):
        assert f"`{field}`" in user
    assert req.instruction in user and BASE_TERMS in user
    assert "state['cube_height'], {}" in user
    assert "max_tilt often above 1 rad" in user and "Please move more slowly" in user
    assert user.index("Feedback from the person") > user.index("Training feedback")
    assert "candidate 7: line 2" in user and "candidate 8:" not in user and "and 4 more" in user
    first = build_messages(request(1), "")[1]["content"]
    assert "Best reward code so far" not in first and "Errors in previous" not in first and "(none)" in first
    assert build_messages(request(1), BASE_TERMS) == build_messages(request(1), BASE_TERMS)   # deterministic


def test_extract_code_variants():
    fenced = extract_code(code_reply(0))
    assert fenced.startswith("LIFT_WEIGHT") and "import numpy" not in fenced
    two = "```python\nX = 1\n```\ntext\n```python\ndef compute_reward(state):\n    return 1\n```"
    assert extract_code(two) == "def compute_reward(state):\n    return 1\n"
    untagged = "```\ndef compute_reward(state):\n    return 2\n```"
    assert extract_code(untagged) == "def compute_reward(state):\n    return 2\n"
    bare = ("Sure! Here:\n\nW = 2.0\n\ndef helper(x):\n    return x\n\n"
            "def compute_reward(state):\n    return helper(state['cube_height']) * W, {}\n\nThis rewards height.")
    got = extract_code(bare)
    assert got.startswith("W = 2.0") and got.rstrip().endswith("* W, {}") and validate_source(got) == []
    unterminated = "```python\ndef compute_reward(state):\n    return state['cube_height'], {}\n"
    assert validate_source(extract_code(unterminated)) == []
    other_import = "```python\nimport math\ndef compute_reward(state):\n    return 1\n```"
    assert "import math" in extract_code(other_import)          # left for the sandbox to reject
    with pytest.raises(NoCodeError, match="no ```python block"):
        extract_code(PROSE_REPLY)
    with pytest.raises(NoCodeError, match="does not define compute_reward"):
        extract_code("```python\ndef reward(state):\n    return 1\n```")
    with pytest.raises(NoCodeError, match="empty"):
        extract_code("   ")
    assert strip_code_blocks(code_reply(3)) == "Candidate 3: reward reaching the cube, then lifting it."
