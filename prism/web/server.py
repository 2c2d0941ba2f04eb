"""Local web console of PRISM.

Two small apps share one hardened stdlib HTTP server:

* :class:`WebFeedback` -- a :class:`~prism.personalize.types.FeedbackChannel`: at each checkpoint the
  personalization loop calls :meth:`WebFeedback.request`, which publishes the checkpoint to a page and
  blocks until the person submits feedback (or accepts the policy), or until ``timeout_s`` elapses.
  Between checkpoints :meth:`WebFeedback.progress` feeds a live "training..." view (the page polls a
  JSON endpoint every second).
* :func:`serve_runs_browser` / :func:`main_ui` -- browse finished runs under a runs root.

Security model: the server binds 127.0.0.1 by default and every request -- pages, API, static files,
videos -- must carry a random token (``?token=``, an ``X-Prism-Token`` header, or the HttpOnly
cookie the server sets from it); otherwise 403. Files are only served from inside one root folder
(the run dir or the runs root): paths are resolved (symlinks included) and anything outside, any
``..`` segment, absolute path or dot-file gives 404. POST bodies are size-limited, JSON-only and
same-origin. User text is stored verbatim and the page only ever renders it with ``textContent``.
"""
from __future__ import annotations

import dataclasses
import email.utils
import http.server
import json
import math
import mimetypes
import os
import re
import secrets
import socket
import threading
import time
from pathlib import Path
from typing import Callable
from urllib.parse import parse_qs, quote, unquote, urlsplit

from prism.personalize.types import Checkpoint, Feedback

STATIC_DIR = Path(__file__).resolve().parent / "static"
MAX_BODY_BYTES = 64 * 1024          # largest POST body accepted
MAX_FEEDBACK_CHARS = 20_000
_CHUNK = 64 * 1024

_MIME = {
    ".html": "text/html; charset=utf-8", ".htm": "text/html; charset=utf-8",
    ".js": "text/javascript; charset=utf-8", ".mjs": "text/javascript; charset=utf-8",
    ".css": "text/css; charset=utf-8", ".json": "application/json; charset=utf-8",
    ".jsonl": "application/x-ndjson; charset=utf-8",
    ".txt": "text/plain; charset=utf-8", ".log": "text/plain; charset=utf-8",
    ".py": "text/plain; charset=utf-8", ".md": "text/plain; charset=utf-8",
    ".yaml": "text/plain; charset=utf-8", ".yml": "text/plain; charset=utf-8",
    ".csv": "text/csv; charset=utf-8",
    ".svg": "image/svg+xml", ".png": "image/png", ".jpg": "image/jpeg", ".jpeg": "image/jpeg",
    ".gif": "image/gif", ".webp": "image/webp", ".ico": "image/x-icon",
    ".mp4": "video/mp4", ".m4v": "video/mp4", ".webm": "video/webm", ".ogv": "video/ogg",
}

# Our own pages: everything from this origin, nothing inline, nothing from elsewhere.
_CSP_APP = ("default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
            "media-src 'self'; connect-src 'self'; base-uri 'none'; form-action 'none'; "
            "frame-ancestors 'none'")
# Files of a run (report.html may carry inline styles/scripts of its own): same origin only.
_CSP_FILES = ("default-src 'self' data: blob: 'unsafe-inline'; connect-src 'self'; "
              "object-src 'none'; base-uri 'none'; form-action 'none'; frame-ancestors 'self'")


def guess_mime(path: str | os.PathLike) -> str:
    ext = os.path.splitext(str(path))[1].lower()
    if ext in _MIME:
        return _MIME[ext]
    guessed, _ = mimetypes.guess_type(str(path))
    return guessed or "application/octet-stream"


def safe_resolve(root: str | os.PathLike, rel: str) -> Path | None:
    """The regular file ``rel`` names inside ``root``, or None when it is missing or would escape.

    ``rel`` is an already percent-decoded, '/'-separated relative path. Refused: empty paths, NUL
    bytes, absolute paths, any ``..`` or dot-file segment, and anything whose real path (symlinks
    resolved) is not inside the real path of ``root``."""
    if not rel or "\x00" in rel or rel.startswith(("/", "\\")) or os.path.isabs(rel):
        return None
    parts = [p for p in rel.split("/") if p not in ("", ".")]
    if not parts or any(p == ".." or p.startswith(".") for p in parts):
        return None
    root_real = os.path.realpath(os.fspath(root))
    full = os.path.realpath(os.path.join(root_real, *parts))
    try:
        if os.path.commonpath([root_real, full]) != root_real or full == root_real:
            return None
    except ValueError:
        return None
    if not os.path.isfile(full):
        return None
    return Path(full)


def file_url(rel: str, prefix: str = "/files/") -> str:
    return prefix + quote(rel.replace(os.sep, "/").lstrip("/"), safe="/")


def _json_safe(obj):
    """JSON-serialisable copy of ``obj``: NaN/inf -> None, dataclasses/paths/numpy scalars handled."""
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, int):
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return _json_safe(dataclasses.asdict(obj))
    if isinstance(obj, dict):
        return {str(k): _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, set)):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    for attr in ("item", "tolist"):               # numpy scalars / arrays without importing numpy
        fn = getattr(obj, attr, None)
        if callable(fn):
            try:
                return _json_safe(fn())
            except Exception:  # pragma: no cover - exotic objects
                break
    return str(obj)


# ----------------------------------------------------------------------------------------------
# HTTP plumbing shared by both apps
# ----------------------------------------------------------------------------------------------

class _Server(http.server.ThreadingHTTPServer):
    daemon_threads = True
    allow_reuse_address = True

    def __init__(self, address, app: "_App"):
        self.app = app
        if ":" in address[0]:
            self.address_family = socket.AF_INET6
        super().__init__(address, _Handler)

    def handle_error(self, request, client_address):   # a browser dropping a video stream etc.
        pass


class _Handler(http.server.BaseHTTPRequestHandler):
    protocol_version = "HTTP/1.1"
    server_version = "PRISM"
    sys_version = ""
    timeout = 60                      # idle keep-alive connections are closed after this

    def log_message(self, format, *args):   # noqa: A002 - keep the console quiet
        pass

    def do_GET(self):
        self.server.app.dispatch(self, "GET")

    def do_HEAD(self):
        self.server.app.dispatch(self, "HEAD")

    def do_POST(self):
        self.server.app.dispatch(self, "POST")

    def do_PUT(self):
        self.server.app.dispatch(self, "PUT")

    do_DELETE = do_PATCH = do_OPTIONS = do_PUT


class _Request:
    def __init__(self, handler: _Handler, method: str):
        self.h = handler
        self.method = method
        parts = urlsplit(handler.path)
        self.raw_path = parts.path
        self.path = unquote(parts.path, errors="strict") if "%" in parts.path else parts.path
        self.query = parse_qs(parts.query, keep_blank_values=True)
        self.headers = handler.headers


class _App:
    """Token-checked router: ``/`` (page), ``/static/*``, ``/files/*`` (inside ``root``), ``/api/*``."""

    page = "index.html"

    def __init__(self, root: str | os.PathLike, host: str, port: int):
        self.root = Path(root).resolve()
        self.token = secrets.token_urlsafe(24)
        self.httpd = _Server((host, port), self)
        self.host = host
        self.port = self.httpd.server_address[1]
        shown = "127.0.0.1" if host in ("", "0.0.0.0") else ("::1" if host == "::" else host)
        shown = f"[{shown}]" if ":" in shown else shown
        self.base_url = f"http://{shown}:{self.port}"
        self.url = f"{self.base_url}/?token={self.token}"
        self.cookie_name = f"prism_token_{self.port}"   # cookies are per host, not per port
        self._thread = threading.Thread(target=self.httpd.serve_forever, kwargs={"poll_interval": 0.2},
                                        name=f"prism-web-{self.port}", daemon=True)
        self._closed = False

    def start(self):
        self._thread.start()
        return self

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self.httpd.shutdown()
        self.httpd.server_close()
        self._thread.join(timeout=5)

    # -- auth ------------------------------------------------------------------------------
    def _given_token(self, req: _Request) -> tuple[str, bool]:
        """(token presented, whether it came in the query string)."""
        q = req.query.get("token")
        if q:
            return q[0], True
        hdr = req.headers.get("X-Prism-Token")
        if hdr:
            return hdr, False
        for part in (req.headers.get("Cookie") or "").split(";"):
            name, _, value = part.strip().partition("=")
            if name == self.cookie_name:
                return value, False
        return "", False

    def _authorized(self, req: _Request) -> tuple[bool, bool]:
        given, from_query = self._given_token(req)
        ok = bool(given) and secrets.compare_digest(given.encode("utf-8", "replace"), self.token.encode())
        return ok, ok and from_query

    # -- responses -------------------------------------------------------------------------
    def _send(self, req: _Request, status: int, body: bytes = b"", ctype: str = "text/plain; charset=utf-8",
              headers: dict | None = None, csp: str = _CSP_APP):
        h = req.h
        h.send_response(status)
        h.send_header("Content-Type", ctype)
        h.send_header("Content-Length", str(len(body)))
        self._common_headers(req, csp)
        for k, v in (headers or {}).items():
            h.send_header(k, v)
        h.end_headers()
        if req.method != "HEAD" and body:
            h.wfile.write(body)

    def _common_headers(self, req: _Request, csp: str):
        h = req.h
        h.send_header("X-Content-Type-Options", "nosniff")
        h.send_header("Referrer-Policy", "no-referrer")
        h.send_header("Content-Security-Policy", csp)
        if getattr(req, "set_cookie", False):
            h.send_header("Set-Cookie", f"{self.cookie_name}={self.token}; Path=/; HttpOnly; SameSite=Strict")

    def _json(self, req: _Request, obj, status: int = 200):
        body = json.dumps(_json_safe(obj), ensure_ascii=False, allow_nan=False).encode("utf-8")
        self._send(req, status, body, "application/json; charset=utf-8", {"Cache-Control": "no-store"})

    def _error(self, req: _Request, status: int, msg: str):
        if req.path.startswith("/api/"):
            self._json(req, {"error": msg}, status)
        else:
            self._send(req, status, f"{status} {msg}\n".encode(), headers={"Cache-Control": "no-store"})

    def _send_file(self, req: _Request, path: Path, csp: str):
        h = req.h
        try:
            st = path.stat()
            f = open(path, "rb")
        except OSError:
            return self._error(req, 404, "not found")
        with f:
            size = st.st_size
            start, end, status = 0, size - 1, 200
            rng = req.headers.get("Range")
            if rng and req.method in ("GET", "HEAD"):
                parsed = _parse_range(rng, size)
                if parsed == "unsatisfiable":
                    return self._send(req, 416, b"", headers={"Content-Range": f"bytes */{size}",
                                                              "Accept-Ranges": "bytes"})
                if parsed is not None:
                    start, end = parsed
                    status = 206
            length = max(0, end - start + 1)
            h.send_response(status)
            h.send_header("Content-Type", guess_mime(path))
            h.send_header("Content-Length", str(length))
            h.send_header("Accept-Ranges", "bytes")
            h.send_header("Last-Modified", email.utils.formatdate(st.st_mtime, usegmt=True))
            h.send_header("Cache-Control", "no-cache")
            if status == 206:
                h.send_header("Content-Range", f"bytes {start}-{end}/{size}")
            self._common_headers(req, csp)
            h.end_headers()
            if req.method == "HEAD" or length == 0:
                return
            f.seek(start)
            left = length
            try:
                while left > 0:
                    chunk = f.read(min(_CHUNK, left))
                    if not chunk:
                        break
                    h.wfile.write(chunk)
                    left -= len(chunk)
            except (BrokenPipeError, ConnectionResetError, TimeoutError):
                h.close_connection = True

    def _read_json_body(self, req: _Request):
        """The POSTed JSON object, or an (status, message) error tuple."""
        ctype = (req.headers.get("Content-Type") or "").split(";")[0].strip().lower()
        if ctype != "application/json":
            return (415, "expected application/json")
        origin = req.headers.get("Origin")
        if origin and origin != "null" and urlsplit(origin).netloc != (req.headers.get("Host") or ""):
            return (403, "cross-origin request refused")
        if req.headers.get("Transfer-Encoding"):
            req.h.close_connection = True
            return (411, "chunked bodies not accepted")
        try:
            n = int(req.headers.get("Content-Length", ""))
        except ValueError:
            req.h.close_connection = True
            return (411, "Content-Length required")
        if n < 0 or n > MAX_BODY_BYTES:
            req.h.close_connection = True       # do not read (or wait for) the oversized body
            return (413, f"body larger than {MAX_BODY_BYTES} bytes")
        raw = req.h.rfile.read(n)
        try:
            obj = json.loads(raw.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError):
            return (400, "invalid JSON")
        if not isinstance(obj, dict):
            return (400, "expected a JSON object")
        return obj

    # -- routing ---------------------------------------------------------------------------
    def dispatch(self, handler: _Handler, method: str):
        try:
            req = _Request(handler, method)
        except UnicodeDecodeError:
            req = None
        if req is None:
            handler.send_error(400)
            return
        try:
            ok, from_query = self._authorized(req)
            if not ok:
                if method == "POST":
                    handler.close_connection = True
                return self._error(req, 403, "forbidden: missing or wrong token")
            req.set_cookie = from_query
            self.route(req)
        except (BrokenPipeError, ConnectionResetError):
            handler.close_connection = True
        except Exception as exc:  # never let one bad request kill the console
            try:
                self._error(req, 500, f"internal error: {type(exc).__name__}")
            except Exception:
                handler.close_connection = True

    def route(self, req: _Request):
        p = req.path
        if req.method in ("GET", "HEAD"):
            if p in ("/", "/index.html"):
                return self._send_static(req, self.page)
            if p.startswith("/static/"):
                return self._send_static(req, p[len("/static/"):])
            if p.startswith("/files/"):
                target = safe_resolve(self.root, p[len("/files/"):])
                if target is None:
                    return self._error(req, 404, "not found")
                return self._send_file(req, target, _CSP_FILES)
            if p.startswith("/api/"):
                return self.api_get(req, p[len("/api/"):])
            return self._error(req, 404, "not found")
        if req.method == "POST" and p.startswith("/api/"):
            body = self._read_json_body(req)
            if isinstance(body, tuple):
                return self._error(req, *body)
            return self.api_post(req, p[len("/api/"):], body)
        return self._error(req, 405, "method not allowed")

    def _send_static(self, req: _Request, rel: str):
        target = safe_resolve(STATIC_DIR, rel)
        if target is None:
            return self._error(req, 404, "not found")
        return self._send_file(req, target, _CSP_APP)

    def api_get(self, req: _Request, name: str):
        return self._error(req, 404, "not found")

    def api_post(self, req: _Request, name: str, body: dict):
        return self._error(req, 404, "not found")


def _parse_range(header: str, size: int):
    """(start, end) inclusive for a single ``bytes=`` range, "unsatisfiable", or None (ignore)."""
    m = re.fullmatch(r"\s*bytes\s*=\s*(\d*)\s*-\s*(\d*)\s*", header)
    if not m:
        return None                                 # multi-range or other units: send it all
    s, e = m.groups()
    if s == "" and e == "":
        return None
    if s == "":
        n = int(e)
        if n == 0 or size == 0:
            return "unsatisfiable"
        return max(0, size - n), size - 1
    start = int(s)
    end = min(int(e), size - 1) if e else size - 1
    if start >= size or start > end:
        return "unsatisfiable"
    return start, end


# ----------------------------------------------------------------------------------------------
# The feedback console
# ----------------------------------------------------------------------------------------------

class _FeedbackApp(_App):
    page = "index.html"

    def __init__(self, owner: "WebFeedback", root, host, port):
        super().__init__(root, host, port)
        self.owner = owner

    def api_get(self, req, name):
        if name == "state":
            return self._json(req, self.owner._state())
        return self._error(req, 404, "not found")

    def api_post(self, req, name, body):
        if name != "feedback":
            return self._error(req, 404, "not found")
        status, reply = self.owner._submit(body)
        return self._json(req, reply, status)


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
            self._progress = _json_safe(dict(info or {}))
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
        return _json_safe({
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


# ----------------------------------------------------------------------------------------------
# Runs browser
# ----------------------------------------------------------------------------------------------

_KEY_HINTS = ("success", "place", "upright", "iteration", "cycle", "env_steps", "steps", "accept",
              "instruction", "task", "author", "best", "reward", "time", "duration", "token", "cost")


def _key_numbers(summary: dict, limit: int = 12) -> list[list]:
    """[[key, value], ...]: scalar entries of a summary (one nesting level flattened), the
    interesting ones first."""
    flat: list[tuple[str, object]] = []
    for k, v in summary.items():
        if isinstance(v, dict):
            for k2, v2 in v.items():
                if isinstance(v2, (int, float, bool)) or (isinstance(v2, str) and len(v2) <= 120):
                    flat.append((f"{k}.{k2}", v2))
        elif isinstance(v, (int, float, bool)) or (isinstance(v, str) and len(v) <= 200):
            flat.append((str(k), v))

    def rank(item):
        key = item[0].lower()
        for i, hint in enumerate(_KEY_HINTS):
            if hint in key:
                return i
        return len(_KEY_HINTS)

    flat.sort(key=rank)
    return [[k, _json_safe(v)] for k, v in flat[:limit]]


def list_runs(runs_root: str | os.PathLike, max_videos: int = 40) -> list[dict]:
    """Runs below ``runs_root`` (folders, up to two levels deep, that hold a summary.json and/or a
    report.html), newest first."""
    root = Path(runs_root).resolve()
    found: list[Path] = []
    if root.is_dir():
        for child in sorted(root.iterdir()):
            if not child.is_dir() or child.name.startswith("."):
                continue
            if (child / "summary.json").is_file() or (child / "report.html").is_file():
                found.append(child)
                continue
            for grand in sorted(child.iterdir()):
                if grand.is_dir() and not grand.name.startswith(".") and (
                        (grand / "summary.json").is_file() or (grand / "report.html").is_file()):
                    found.append(grand)
    runs = []
    for d in found:
        real = d.resolve()
        if os.path.commonpath([str(root), str(real)]) != str(root):
            continue                                    # a symlinked run pointing outside
        rel = real.relative_to(root).as_posix()
        entry: dict = {"name": rel, "mtime": d.stat().st_mtime, "summary_url": None, "report_url": None,
                       "key_numbers": [], "videos": [], "summary_error": None}
        if safe_resolve(root, f"{rel}/summary.json"):
            entry["summary_url"] = file_url(f"{rel}/summary.json")
            try:
                summary = json.loads((d / "summary.json").read_text(encoding="utf-8"))
                if isinstance(summary, dict):
                    entry["key_numbers"] = _key_numbers(summary)
                    entry["mtime"] = max(entry["mtime"], (d / "summary.json").stat().st_mtime)
            except (OSError, ValueError) as exc:
                entry["summary_error"] = f"{type(exc).__name__}"
        if safe_resolve(root, f"{rel}/report.html"):
            entry["report_url"] = file_url(f"{rel}/report.html")
        vids = []
        for mp4 in sorted(d.rglob("*.mp4")):
            vrel = mp4.relative_to(root).as_posix() if mp4.is_relative_to(root) else None
            if vrel and safe_resolve(root, vrel):
                vids.append({"name": mp4.relative_to(d).as_posix(), "url": file_url(vrel)})
            if len(vids) >= max_videos:
                break
        entry["videos"] = vids
        runs.append(entry)
    runs.sort(key=lambda r: r["mtime"], reverse=True)
    return runs


class _RunsApp(_App):
    page = "runs.html"

    def api_get(self, req, name):
        if name == "runs":
            return self._json(req, {"root": str(self.root), "runs": list_runs(self.root)})
        return self._error(req, 404, "not found")


class RunsBrowser:
    """A running runs-browser server (``url`` carries the token); ``close()`` stops it."""

    def __init__(self, runs_root: str | os.PathLike, host: str = "127.0.0.1", port: int = 0):
        self.runs_root = Path(runs_root).resolve()
        self._app = _RunsApp(self.runs_root, host, port).start()
        self.url = self._app.url
        self.token = self._app.token
        self.port = self._app.port

    def close(self) -> None:
        self._app.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def serve_runs_browser(runs_root: str | os.PathLike, host: str = "127.0.0.1", port: int = 0) -> RunsBrowser:
    """Start browsing the runs under ``runs_root`` in a background thread; returns the server."""
    return RunsBrowser(runs_root, host=host, port=port)


def main_ui(runs_root: str | os.PathLike = "runs", host: str = "127.0.0.1", port: int = 0,
            open_message: Callable[[str], object] | None = print) -> int:
    """Blocking entry point of ``prism ui RUNS_ROOT``: serve the runs browser until Ctrl-C."""
    if not Path(runs_root).is_dir():
        if open_message is not None:
            open_message(f"prism ui: no such directory: {runs_root}")
        return 2
    server = serve_runs_browser(runs_root, host=host, port=port)
    if open_message is not None:
        open_message(f"PRISM runs browser: {server.url}  (Ctrl-C to stop)")
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        pass
    finally:
        server.close()
    return 0
