"""The feedback console: :class:`WebFeedback`, a :class:`~prism.personalize.types.FeedbackChannel`.

At each checkpoint the personalization loop calls :meth:`WebFeedback.request`, which publishes the
checkpoint to a page and blocks until the person submits feedback (or accepts the policy), or until
``timeout_s`` elapses. Between checkpoints :meth:`WebFeedback.progress` feeds a live "training..."
view (the page polls ``/api/state`` every second). The HTTP side is :mod:`prism.web.http`.
"""
from __future__ import annotations

import os
import threading
import time
from pathlib import Path
from typing import Callable

from prism.personalize.types import Checkpoint, Feedback
from prism.web.http import App, file_url, json_safe, safe_resolve

MAX_FEEDBACK_CHARS = 20_000


class _FeedbackApp(App):
    page = "index.html"

    def __init__(self, owner: "WebFeedback", root, host, port):
        super().__init__(root, host, port)
        self.owner = owner

    def api_get(self, req, name):
        if name == "state":
            return self.send_json(req, self.owner._state())
        return self.send_error(req, 404, "not found")

    def api_post(self, req, name, body):
        if name != "feedback":
            return self.send_error(req, 404, "not found")
        status, reply = self.owner._submit(body)
        return self.send_json(req, reply, status)


class WebFeedback:
    """Feedback channel that asks a person through a local web page.

    ``request(checkpoint)`` blocks until the person submits feedback or accepts the policy; with
    ``timeout_s`` set it gives up after that many seconds and returns ``Feedback(source="timeout")``
    so the loop can go on automatically. ``progress(info)`` updates the live "training..." view."""

    name = "web"

    def __init__(self, run_dir: str | os.PathLike, host: str = "127.0.0.1", port: int = 0,
                 timeout_s: float | None = None, open_message: Callable[[str], object] | None = print):
        self.run_dir = Path(run_dir).resolve()
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.timeout_s = timeout_s
        self._cond = threading.Condition()
        self._seq = 0                         # id of the latest published checkpoint
        self._checkpoint: dict | None = None
        self._waiting = False
        self._deadline: float | None = None
        self._answer: Feedback | None = None
        self._last_result: dict | None = None
        self._progress: dict | None = None
        self._progress_t: float | None = None
        self._closed = False
        self._app = _FeedbackApp(self, self.run_dir, host, port).start()
        self.url = self._app.url
        self.token = self._app.token
        self.port = self._app.port
        if open_message is not None:
            open_message(f"PRISM feedback console: {self.url}")

    # -- FeedbackChannel --------------------------------------------------------------------
    def request(self, checkpoint: Checkpoint) -> Feedback:
        data = self._checkpoint_json(checkpoint)
        with self._cond:
            if self._closed:
                return Feedback(source="timeout")
            self._seq += 1
            seq = self._seq
            data["id"] = seq
            self._checkpoint = data
            self._answer = None
            self._waiting = True
            self._deadline = None if self.timeout_s is None else time.monotonic() + float(self.timeout_s)
            self._cond.notify_all()
            try:
                while self._answer is None and not self._closed:
                    if self._deadline is None:
                        self._cond.wait(1.0)
                    else:
                        left = self._deadline - time.monotonic()
                        if left <= 0:
                            break
                        self._cond.wait(min(left, 1.0))
                answer = self._answer
                if answer is None:
                    answer = Feedback(source="timeout")
                    self._last_result = {"checkpoint_id": seq, "source": "timeout", "accept": False,
                                         "text": "", "closed": self._closed}
            finally:
                self._waiting = False
                self._deadline = None
                self._answer = None
            return answer

    def progress(self, info: dict) -> None:
        with self._cond:
            self._progress = json_safe(dict(info or {}))
            self._progress_t = time.time()

    def close(self) -> None:
        with self._cond:
            if self._closed:
                return
            self._closed = True
            self._cond.notify_all()
        self._app.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- internals --------------------------------------------------------------------------
    def _checkpoint_json(self, cp: Checkpoint) -> dict:
        videos = {}
        for kind, rel in (cp.videos or {}).items():
            if not rel:
                continue
            p = Path(rel)
            if p.is_absolute():
                try:
                    p = p.resolve().relative_to(self.run_dir)
                except ValueError:
                    videos[kind] = {"path": str(rel), "url": None, "exists": False}
                    continue
            relstr = p.as_posix()
            target = safe_resolve(self.run_dir, relstr)
            url = None
            if target is not None:
                st = target.stat()
                url = f"{file_url(relstr)}?v={st.st_mtime_ns:x}{st.st_size:x}"
            videos[kind] = {"path": relstr, "url": url, "exists": target is not None}
        return json_safe({
            "cycle": cp.cycle, "iteration": cp.iteration, "instruction": cp.instruction,
            "intent": getattr(cp, "intent_text", "") or "",
            "metrics": cp.metrics or [], "reward_curves": cp.reward_curves or {},
            "best_code": cp.best_code or "", "videos": videos,
            "feedback_history": list(cp.feedback_history or []),
            "published_at": time.time(),
        })

    def _state(self) -> dict:
        with self._cond:
            left = None
            if self._waiting and self._deadline is not None:
                left = max(0.0, self._deadline - time.monotonic())
            return {
                "mode": "closed" if self._closed else ("checkpoint" if self._waiting else "training"),
                "checkpoint_id": self._seq,
                "waiting": self._waiting,
                "timeout_left_s": left,
                "checkpoint": self._checkpoint,
                "progress": self._progress,
                "progress_age_s": None if self._progress_t is None else max(0.0, time.time() - self._progress_t),
                "last_result": self._last_result,
                "server_time": time.time(),
            }

    def _submit(self, body: dict) -> tuple[int, dict]:
        text = body.get("text", "")
        accept = body.get("accept", False)
        cid = body.get("checkpoint_id")
        if not isinstance(text, str) or not isinstance(accept, bool) or not isinstance(cid, int):
            return 400, {"error": "expected {checkpoint_id: int, text: str, accept: bool}"}
        if len(text) > MAX_FEEDBACK_CHARS:
            return 413, {"error": f"feedback longer than {MAX_FEEDBACK_CHARS} characters"}
        if not accept and not text.strip():
            return 400, {"error": "empty feedback: type something or accept the policy"}
        with self._cond:
            if not self._waiting or self._answer is not None:
                return 409, {"error": "no checkpoint is waiting for feedback"}
            if cid != self._seq:
                return 409, {"error": "this checkpoint is no longer current"}
            self._answer = Feedback(text=text, accept=accept, source="human")
            self._last_result = {"checkpoint_id": cid, "source": "human", "accept": accept, "text": text}
            self._cond.notify_all()
        return 200, {"ok": True, "accept": accept}
