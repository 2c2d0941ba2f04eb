"""A reward author backed by any OpenAI-compatible chat-completions endpoint.

:class:`LLMAuthor` implements the :class:`~prism.personalize.types.RewardAuthor` protocol with the
official ``openai`` SDK (its own retries are switched off; this module retries with exponential
backoff and jitter on 429, 408/409, 5xx, timeouts and connection errors, and fails at once with a
clear :class:`LLMError` on other statuses such as 400/401/403/404).

Configuration comes from arguments or the environment (:meth:`LLMAuthor.from_env`):

====================  =================================================  =====================
variable              meaning                                            fallback
====================  =================================================  =====================
PRISM_LLM_BASE_URL    endpoint base URL, e.g. ``http://host:8000/v1``    OPENAI_BASE_URL, then
                                                                         api.openai.com
PRISM_LLM_API_KEY     API key                                            OPENAI_API_KEY
PRISM_LLM_MODEL       model name (required)                              --
PRISM_LLM_CACHE_DIR   on-disk reply cache directory (optional)           no cache
PRISM_LLM_TEMPERATURE sampling temperature (optional)                    1.0
PRISM_LLM_TIMEOUT     per-request timeout in seconds (optional)          120
====================  =================================================  =====================

K candidates are requested with one ``n=K`` request; when the server returns fewer choices (many
OpenAI-compatible servers ignore ``n``) or rejects ``n`` with HTTP 400, the rest are requested one
by one.  Replies without code are dropped and the reason recorded in
:attr:`LLMAuthorReply.dropped`; when *no* reply has code the request is repeated up to
``no_code_retries`` times before :class:`~prism.personalize.prompts.NoCodeError` is raised.

With ``cache_dir`` every reply is stored as one JSON file named by the sha256 of (base_url, model,
messages, temperature, n=K, candidate index [, no-code retry number]); a rerun with the same
requests makes no HTTP calls.  Writes are atomic (temp file + ``os.replace``).
"""
from __future__ import annotations

import hashlib
import json
import logging
import os
import random
import time
from dataclasses import dataclass, field
from email.utils import parsedate_to_datetime
from pathlib import Path
from typing import Any, Callable

from prism.errors import LLMError
from prism.io import atomic_file
from prism.personalize.prompts import NoCodeError, build_messages, extract_code, strip_code_blocks
from prism.personalize.types import AuthorReply, AuthorRequest, RewardCandidate

__all__ = ["LLMAuthor", "LLMAuthorReply", "LLMError", "NoCodeError", "DEFAULT_BASE_URL"]

log = logging.getLogger(__name__)

DEFAULT_BASE_URL = "https://api.openai.com/v1"
RETRY_STATUSES = frozenset({408, 409, 429})       # plus every 5xx


@dataclass
class LLMAuthorReply(AuthorReply):
    """An :class:`AuthorReply` with the reasons candidates were dropped and request statistics."""
    dropped: list[str] = field(default_factory=list)   # "candidate i: why" for replies without code
    http_calls: int = 0                                 # HTTP requests made (including failed ones)
    retries: int = 0                                    # of which were retries
    cache_hits: int = 0                                 # replies served from the cache


@dataclass
class _Choice:
    content: str
    finish_reason: str | None


class _NRejected(Exception):
    """HTTP 400 to a request with n > 1 (the server may not support n)."""


class LLMAuthor:
    """Reward author using an OpenAI-compatible chat-completions endpoint (see the module docs)."""

    def __init__(self, model: str | None = None, *, base_url: str | None = None, api_key: str | None = None,
                 temperature: float = 1.0, timeout_s: float = 120.0, max_retries: int = 5,
                 backoff_base_s: float = 1.0, backoff_max_s: float = 60.0, jitter_seed: int | None = None,
                 cache_dir: str | os.PathLike | None = None, use_n: bool = True, base_terms_doc: str = "",
                 max_tokens: int | None = None, no_code_retries: int = 2,
                 sleep: Callable[[float], None] = time.sleep, name: str = "openai"):
        if not model:
            raise LLMError("no model given: pass model= or set PRISM_LLM_MODEL")
        self.model = model
        self.base_url = (base_url or DEFAULT_BASE_URL).rstrip("/")
        self.endpoint = f"{self.base_url}/chat/completions"
        self.api_key = api_key
        self.temperature = float(temperature)
        self.timeout_s = float(timeout_s)
        self.max_retries = int(max_retries)
        self.backoff_base_s = float(backoff_base_s)
        self.backoff_max_s = float(backoff_max_s)
        self.cache_dir = Path(cache_dir) if cache_dir is not None else None
        self.use_n = use_n
        self.base_terms_doc = base_terms_doc
        self.max_tokens = max_tokens
        self.no_code_retries = int(no_code_retries)
        self.name = name
        self._sleep = sleep
        self._rng = random.Random(jitter_seed)
        self._client = None
        self.n_supported: bool | None = None          # learned from the server's replies
        self.delays: list[float] = []                  # every backoff delay slept (for inspection)
        self.stats = {"http_calls": 0, "retries": 0, "cache_hits": 0, "prompt_tokens": 0,
                      "completion_tokens": 0}

    @classmethod
    def from_env(cls, env: dict[str, str] | None = None, **overrides: Any) -> "LLMAuthor":
        """Build from PRISM_LLM_* (falling back to OPENAI_*) variables; keyword arguments win."""
        env = dict(os.environ if env is None else env)
        kw: dict[str, Any] = {
            "model": env.get("PRISM_LLM_MODEL") or None,
            "base_url": env.get("PRISM_LLM_BASE_URL") or env.get("OPENAI_BASE_URL") or None,
            "api_key": env.get("PRISM_LLM_API_KEY") or env.get("OPENAI_API_KEY") or None,
        }
        if env.get("PRISM_LLM_CACHE_DIR"):
            kw["cache_dir"] = env["PRISM_LLM_CACHE_DIR"]
        for var, key in (("PRISM_LLM_TEMPERATURE", "temperature"), ("PRISM_LLM_TIMEOUT", "timeout_s")):
            if env.get(var):
                try:
                    kw[key] = float(env[var])
                except ValueError:
                    raise LLMError(f"{var}={env[var]!r} is not a number") from None
        kw.update(overrides)
        return cls(**kw)

    # -- the RewardAuthor protocol ----------------------------------------------------------
    def propose(self, request: AuthorRequest) -> LLMAuthorReply:
        messages = build_messages(request, self.base_terms_doc)
        k = max(1, int(request.num_candidates))
        before = dict(self.stats)
        candidates: list[RewardCandidate] = []
        raw: list[str] = []
        dropped: list[str] = []
        for attempt in range(self.no_code_retries + 1):
            for i, ch in enumerate(self._sample(messages, k, attempt)):
                raw.append(ch.content)
                try:
                    code = extract_code(ch.content)
                except NoCodeError as e:
                    why = str(e)
                    if ch.finish_reason == "length":
                        why += " (the reply was cut off at the token limit: finish_reason=length)"
                    dropped.append(f"candidate {i}" + (f" (retry {attempt})" if attempt else "") + f": {why}")
                    continue
                rationale = strip_code_blocks(ch.content)
                candidates.append(RewardCandidate(code=code, author=self.name, rationale=rationale[:1000]))
            if candidates:
                break
            if attempt < self.no_code_retries:
                log.warning("none of %d replies from %s contained code; asking again", k, self.endpoint)
        delta = {key: self.stats[key] - before[key] for key in self.stats}
        if not candidates:
            raise NoCodeError(f"none of the {len(raw)} replies from {self.endpoint} (model {self.model}) "
                              f"contained compute_reward code: " + "; ".join(dropped[-k:]))
        return LLMAuthorReply(candidates=candidates, prompt_tokens=delta["prompt_tokens"],
                              completion_tokens=delta["completion_tokens"], messages=messages,
                              raw_replies=raw, dropped=dropped, http_calls=delta["http_calls"],
                              retries=delta["retries"], cache_hits=delta["cache_hits"])

    # -- sampling with the cache -------------------------------------------------------------
    def _cache_key(self, messages: list[dict], k: int, index: int, attempt: int) -> str:
        key: dict[str, Any] = {"base_url": self.base_url, "model": self.model, "messages": messages,
                               "temperature": self.temperature, "n": k, "index": index}
        if attempt:
            key["no_code_retry"] = attempt
        blob = json.dumps(key, sort_keys=True, ensure_ascii=False, separators=(",", ":"))
        return hashlib.sha256(blob.encode("utf-8")).hexdigest()

    def _cache_get(self, key: str) -> _Choice | None:
        if self.cache_dir is None:
            return None
        path = self.cache_dir / f"{key}.json"
        try:
            with open(path, encoding="utf-8") as f:
                entry = json.load(f)
            return _Choice(str(entry["content"]), entry.get("finish_reason"))
        except FileNotFoundError:
            return None
        except (OSError, ValueError, KeyError, TypeError) as e:
            log.warning("ignoring unreadable cache entry %s (%s)", path, e)
            return None

    def _cache_put(self, key: str, choice: _Choice, usage: dict[str, int], response_model: str) -> None:
        if self.cache_dir is None:
            return
        self.cache_dir.mkdir(parents=True, exist_ok=True)
        entry = {"content": choice.content, "finish_reason": choice.finish_reason, "usage": usage,
                 "model": self.model, "response_model": response_model, "base_url": self.base_url,
                 "temperature": self.temperature, "created": time.time()}
        with atomic_file(self.cache_dir / f"{key}.json", encoding="utf-8", durable=True) as f:
            json.dump(entry, f, ensure_ascii=False)

    def _sample(self, messages: list[dict], k: int, attempt: int) -> list[_Choice]:
        keys = [self._cache_key(messages, k, i, attempt) for i in range(k)]
        results: list[_Choice | None] = [self._cache_get(key) for key in keys]
        self.stats["cache_hits"] += sum(r is not None for r in results)
        missing = [i for i, r in enumerate(results) if r is None]
        if len(missing) > 1 and self.use_n and self.n_supported is not False:
            try:
                choices, usage, rmodel = self._request(messages, n=len(missing))
            except _NRejected:
                log.warning("%s rejected n=%d; requesting candidates one by one", self.endpoint, len(missing))
                self.n_supported = False
                choices, usage, rmodel = [], {}, ""
            got = choices[: len(missing)]
            if choices:
                self.n_supported = len(choices) >= len(missing)
                if not self.n_supported:
                    log.info("%s returned %d of %d choices; requesting the rest one by one",
                             self.endpoint, len(choices), len(missing))
            for j, (i, ch) in enumerate(zip(missing, got)):
                results[i] = ch
                self._cache_put(keys[i], ch, usage if j == 0 else {}, rmodel)
            missing = missing[len(got):]
        for i in missing:
            try:
                choices, usage, rmodel = self._request(messages, n=1)
            except _NRejected:  # pragma: no cover - only raised for n > 1
                raise LLMError(f"{self.endpoint} returned HTTP 400", endpoint=self.endpoint, status=400) from None
            ch = choices[0] if choices else _Choice("", None)
            results[i] = ch
            self._cache_put(keys[i], ch, usage, rmodel)
        return [r if r is not None else _Choice("", None) for r in results]

    # -- HTTP with retries -------------------------------------------------------------------
    def _get_client(self):
        if self._client is None:
            import openai

            key = self.api_key
            if not key:
                if self.base_url == DEFAULT_BASE_URL:
                    raise LLMError(f"no API key for {self.endpoint}: set PRISM_LLM_API_KEY or OPENAI_API_KEY",
                                   endpoint=self.endpoint)
                key = "EMPTY"            # self-hosted OpenAI-compatible servers often need no key
            self._client = openai.OpenAI(base_url=self.base_url, api_key=key, timeout=self.timeout_s,
                                         max_retries=0)
        return self._client

    def _backoff(self, attempt: int, retry_after: float | None) -> float:
        delay = min(self.backoff_max_s, self.backoff_base_s * (2.0 ** attempt))
        delay *= 0.5 + 0.5 * self._rng.random()            # jitter in [delay/2, delay]
        if retry_after is not None:
            delay = max(delay, min(retry_after, self.backoff_max_s))
        return delay

    @staticmethod
    def _retry_after(err) -> float | None:
        try:
            value = err.response.headers.get("retry-after")
        except AttributeError:
            return None
        if not value:
            return None
        try:
            return max(0.0, float(value))
        except ValueError:
            pass
        try:
            return max(0.0, parsedate_to_datetime(value).timestamp() - time.time())
        except (TypeError, ValueError):
            return None

    def _request(self, messages: list[dict], n: int) -> tuple[list[_Choice], dict[str, int], str]:
        import openai

        client = self._get_client()
        params: dict[str, Any] = {"model": self.model, "messages": messages, "temperature": self.temperature}
        if n != 1:
            params["n"] = n
        if self.max_tokens is not None:
            params["max_tokens"] = self.max_tokens
        last = ""
        for attempt in range(self.max_retries + 1):
            retry_after = None
            self.stats["http_calls"] += 1
            try:
                resp = client.chat.completions.create(**params)
            except openai.APIStatusError as e:
                status = e.status_code
                detail = _short(getattr(e, "message", "") or str(e))
                if status in RETRY_STATUSES or status >= 500:
                    last = f"HTTP {status}: {detail}"
                    retry_after = self._retry_after(e)
                elif status == 400 and n > 1:
                    raise _NRejected() from None
                else:
                    hint = {401: " (check PRISM_LLM_API_KEY)", 403: " (the key lacks access to this model?)",
                            404: " (check PRISM_LLM_BASE_URL and PRISM_LLM_MODEL)"}.get(status, "")
                    raise LLMError(f"{self.endpoint} returned HTTP {status}{hint}: {detail}",
                                   endpoint=self.endpoint, status=status) from None
            except openai.APITimeoutError:
                last = f"timed out after {self.timeout_s:g} s"
            except openai.APIConnectionError as e:
                last = f"connection error: {_short(str(e.__cause__ or e))}"
            except openai.APIError as e:  # malformed response and the like
                raise LLMError(f"{self.endpoint}: {_short(str(e))}", endpoint=self.endpoint) from None
            else:
                return self._parse(resp)
            if attempt == self.max_retries:
                break
            delay = self._backoff(attempt, retry_after)
            log.warning("%s: %s; retry %d/%d in %.2f s", self.endpoint, last, attempt + 1,
                        self.max_retries, delay)
            self.stats["retries"] += 1
            self.delays.append(delay)
            self._sleep(delay)
        raise LLMError(f"{self.endpoint} failed after {self.max_retries + 1} attempts; last error: {last}",
                       endpoint=self.endpoint, status=None)

    def _parse(self, resp) -> tuple[list[_Choice], dict[str, int], str]:
        choices = sorted(resp.choices or [], key=lambda c: c.index or 0)
        out = [_Choice((c.message.content if c.message is not None else None) or "", c.finish_reason)
               for c in choices]
        usage: dict[str, int] = {}
        if resp.usage is not None:
            usage = {"prompt_tokens": int(resp.usage.prompt_tokens or 0),
                     "completion_tokens": int(resp.usage.completion_tokens or 0)}
            self.stats["prompt_tokens"] += usage["prompt_tokens"]
            self.stats["completion_tokens"] += usage["completion_tokens"]
        return out, usage, str(resp.model or "")


def _short(text: str, limit: int = 300) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[:limit] + "..."
