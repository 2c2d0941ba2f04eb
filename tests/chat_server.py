"""A real chat-completions server on 127.0.0.1 for the tests of PRISM's LLM clients.

It answers ``POST /v1/chat/completions`` from a script: a queue of actions, each turning a request
body into ``(status, headers, payload, delay_s)``, then the script's default action. Every request
body is recorded, so a test can count the HTTP calls and read what the client sent.
"""
from __future__ import annotations

import json
import threading
import time
from collections import deque
from contextlib import contextmanager
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import pytest


class Script:
    """Scripted replies: the queued actions in order, then ``default``."""

    def __init__(self, default):
        self.default = default
        self.actions: deque = deque()
        self.requests: list[dict] = []
        self.lock = threading.Lock()

    def push(self, *actions):
        self.actions.extend(actions)

    def next_action(self, body: dict):
        with self.lock:
            self.requests.append(body)
            action = self.actions.popleft() if self.actions else self.default
        return action(body)


def completion(body: dict, contents: list[str], finish_reason: str = "stop") -> dict:
    """A chat.completion payload with one choice per text (100 prompt tokens, 10 per choice)."""
    prompt_tokens, completion_tokens = 100, 10 * len(contents)
    return {
        "id": f"chatcmpl-{int(time.time() * 1000)}", "object": "chat.completion", "created": int(time.time()),
        "model": body.get("model", "?"),
        "choices": [{"index": i, "message": {"role": "assistant", "content": c}, "finish_reason": finish_reason}
                    for i, c in enumerate(contents)],
        "usage": {"prompt_tokens": prompt_tokens, "completion_tokens": completion_tokens,
                  "total_tokens": prompt_tokens + completion_tokens},
    }


def status(code: int, message: str = "scripted error", headers: dict | None = None):
    """An HTTP error reply in the API's error shape."""
    def act(body):
        return code, dict(headers or {}), {"error": {"message": message, "type": "scripted", "code": code}}, 0.0
    return act


class _Handler(BaseHTTPRequestHandler):
    protocol_version = "HTTP/1.1"

    def log_message(self, *args):  # keep pytest output clean
        pass

    def do_POST(self):
        length = int(self.headers.get("Content-Length") or 0)
        body = json.loads(self.rfile.read(length) or b"{}")
        if self.path != "/v1/chat/completions":
            code, headers, payload, delay = 404, {}, {"error": {"message": f"no route {self.path}"}}, 0.0
        else:
            code, headers, payload, delay = self.server.script.next_action(body)
        if delay:
            time.sleep(delay)
        data = json.dumps(payload).encode()
        try:
            self.send_response(code)
            self.send_header("Content-Type", "application/json")
            self.send_header("Content-Length", str(len(data)))
            for k, v in headers.items():
                self.send_header(k, v)
            self.end_headers()
            self.wfile.write(data)
        except (BrokenPipeError, ConnectionResetError):
            pass                                    # the client gave up (timeout tests)


@contextmanager
def serve(default):
    """A running server whose script falls back to ``default``; ``.base_url`` ends in /v1."""
    httpd = ThreadingHTTPServer(("127.0.0.1", 0), _Handler)
    httpd.daemon_threads = True
    httpd.script = Script(default)
    thread = threading.Thread(target=httpd.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True)
    thread.start()
    httpd.base_url = f"http://127.0.0.1:{httpd.server_address[1]}/v1"
    try:
        yield httpd
    finally:
        httpd.shutdown()
        httpd.server_close()
        thread.join(5)


@pytest.fixture(autouse=True)
def no_proxies(monkeypatch):
    """The loopback server is reached directly, whatever proxy the machine sets."""
    for var in ("HTTP_PROXY", "HTTPS_PROXY", "ALL_PROXY", "http_proxy", "https_proxy", "all_proxy"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setenv("NO_PROXY", "127.0.0.1,localhost")
