"""Local web console of PRISM: the public names of its three modules, importable from one place.

Two small apps share one hardened stdlib HTTP server:

* :mod:`prism.web.http` -- the HTTP layer: server, token check, routing, static files, files of one
  root folder, JSON bodies and responses, errors (its docstring states the security model).
* :mod:`prism.web.console` -- :class:`WebFeedback`, the feedback channel of the personalization
  loop: it publishes each checkpoint to a page and blocks until the person answers.
* :mod:`prism.web.runs` -- :func:`serve_runs_browser` / :func:`main_ui`: browse finished runs
  under a runs root.
"""
from __future__ import annotations

from prism.web.console import MAX_FEEDBACK_CHARS, WebFeedback
from prism.web.http import (CSP_APP, CSP_FILES, MAX_BODY_BYTES, STATIC_DIR, App, Request, file_url,
                            guess_mime, json_safe, parse_range, safe_resolve)
from prism.web.runs import RunsBrowser, list_runs, main_ui, serve_runs_browser

__all__ = ["WebFeedback", "RunsBrowser", "serve_runs_browser", "main_ui", "list_runs", "safe_resolve",
           "file_url", "guess_mime", "json_safe", "parse_range", "App", "Request", "STATIC_DIR",
           "MAX_BODY_BYTES", "MAX_FEEDBACK_CHARS", "CSP_APP", "CSP_FILES"]
