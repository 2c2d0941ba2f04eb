"""The HTTP layer of PRISM's web console: a hardened stdlib server and the ``App`` base class the
console (:mod:`prism.web.console`) and the runs browser (:mod:`prism.web.runs`) build on -- token
check, routing, static files, files of one root folder (with byte ranges), JSON bodies and responses,
errors.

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
from pathlib import Path
from urllib.parse import parse_qs, quote, unquote, urlsplit

STATIC_DIR = Path(__file__).resolve().parent / "static"
MAX_BODY_BYTES = 64 * 1024          # largest POST body accepted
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
CSP_APP = ("default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
           "media-src 'self'; connect-src 'self'; base-uri 'none'; form-action 'none'; "
           "frame-ancestors 'none'")
# Files of a run (report.html may carry inline styles/scripts of its own): same origin only.
CSP_FILES = ("default-src 'self' data: blob: 'unsafe-inline'; connect-src 'self'; "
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


def json_safe(obj):
    """JSON-serialisable copy of ``obj``: NaN/inf -> None, dataclasses/paths/numpy scalars handled."""
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, int):
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return json_safe(dataclasses.asdict(obj))
    if isinstance(obj, dict):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, set)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    for attr in ("item", "tolist"):               # numpy scalars / arrays without importing numpy
        fn = getattr(obj, attr, None)
        if callable(fn):
            try:
                return json_safe(fn())
            except Exception:  # pragma: no cover - exotic objects
                break
    return str(obj)


# ----------------------------------------------------------------------------------------------
# server, request, app base
# ----------------------------------------------------------------------------------------------

class _Server(http.server.ThreadingHTTPServer):
    daemon_threads = True
    allow_reuse_address = True

    def __init__(self, address, app: "App"):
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


class Request:
    """One request: method, decoded ``path``, parsed ``query`` and headers; ``h`` is the handler."""

    def __init__(self, handler: _Handler, method: str):
        self.h = handler
        self.method = method
        parts = urlsplit(handler.path)
        self.raw_path = parts.path
        self.path = unquote(parts.path, errors="strict") if "%" in parts.path else parts.path
        self.query = parse_qs(parts.query, keep_blank_values=True)
        self.headers = handler.headers


class App:
    """Token-checked router: ``/`` (page), ``/static/*``, ``/files/*`` (inside ``root``), ``/api/*``.

    An app sets ``page`` (its HTML file in ``static/``) and overrides ``api_get`` / ``api_post``,
    answering with ``send_json`` or ``send_error``."""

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
    def _given_token(self, req: Request) -> tuple[str, bool]:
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

    def _authorized(self, req: Request) -> tuple[bool, bool]:
        given, from_query = self._given_token(req)
        ok = bool(given) and secrets.compare_digest(given.encode("utf-8", "replace"), self.token.encode())
        return ok, ok and from_query

    # -- responses -------------------------------------------------------------------------
    def _send(self, req: Request, status: int, body: bytes = b"", ctype: str = "text/plain; charset=utf-8",
              headers: dict | None = None, csp: str = CSP_APP):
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

    def _common_headers(self, req: Request, csp: str):
        h = req.h
        h.send_header("X-Content-Type-Options", "nosniff")
        h.send_header("Referrer-Policy", "no-referrer")
        h.send_header("Content-Security-Policy", csp)
        if getattr(req, "set_cookie", False):
            h.send_header("Set-Cookie", f"{self.cookie_name}={self.token}; Path=/; HttpOnly; SameSite=Strict")

    def send_json(self, req: Request, obj, status: int = 200):
        body = json.dumps(json_safe(obj), ensure_ascii=False, allow_nan=False).encode("utf-8")
        self._send(req, status, body, "application/json; charset=utf-8", {"Cache-Control": "no-store"})

    def send_error(self, req: Request, status: int, msg: str):
        if req.path.startswith("/api/"):
            self.send_json(req, {"error": msg}, status)
        else:
            self._send(req, status, f"{status} {msg}\n".encode(), headers={"Cache-Control": "no-store"})

    def _send_file(self, req: Request, path: Path, csp: str):
        h = req.h
        try:
            st = path.stat()
            f = open(path, "rb")
        except OSError:
            return self.send_error(req, 404, "not found")
        with f:
            size = st.st_size
            start, end, status = 0, size - 1, 200
            rng = req.headers.get("Range")
            if rng and req.method in ("GET", "HEAD"):
                parsed = parse_range(rng, size)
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

    def _read_json_body(self, req: Request):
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
            req = Request(handler, method)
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
                return self.send_error(req, 403, "forbidden: missing or wrong token")
            req.set_cookie = from_query
            self.route(req)
        except (BrokenPipeError, ConnectionResetError):
            handler.close_connection = True
        except Exception as exc:  # never let one bad request kill the console
            try:
                self.send_error(req, 500, f"internal error: {type(exc).__name__}")
            except Exception:
                handler.close_connection = True

    def route(self, req: Request):
        p = req.path
        if req.method in ("GET", "HEAD"):
            if p in ("/", "/index.html"):
                return self._send_static(req, self.page)
            if p.startswith("/static/"):
                return self._send_static(req, p[len("/static/"):])
            if p.startswith("/files/"):
                target = safe_resolve(self.root, p[len("/files/"):])
                if target is None:
                    return self.send_error(req, 404, "not found")
                return self._send_file(req, target, CSP_FILES)
            if p.startswith("/api/"):
                return self.api_get(req, p[len("/api/"):])
            return self.send_error(req, 404, "not found")
        if req.method == "POST" and p.startswith("/api/"):
            body = self._read_json_body(req)
            if isinstance(body, tuple):
                return self.send_error(req, *body)
            return self.api_post(req, p[len("/api/"):], body)
        return self.send_error(req, 405, "method not allowed")

    def _send_static(self, req: Request, rel: str):
        target = safe_resolve(STATIC_DIR, rel)
        if target is None:
            return self.send_error(req, 404, "not found")
        return self._send_file(req, target, CSP_APP)

    def api_get(self, req: Request, name: str):
        """GET /api/<name>."""
        return self.send_error(req, 404, "not found")

    def api_post(self, req: Request, name: str, body: dict):
        """POST /api/<name> with its JSON object ``body``."""
        return self.send_error(req, 404, "not found")


def parse_range(header: str, size: int):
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
