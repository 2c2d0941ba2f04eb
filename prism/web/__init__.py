"""PRISM's local web console: the human-feedback channel of the personalization loop and a browser
of finished runs. Both are stdlib-only HTTP servers protected by a per-start random token
(the HTTP layer is prism.web.http; the apps are prism.web.console and prism.web.runs)."""
from prism.web.console import WebFeedback
from prism.web.http import safe_resolve
from prism.web.runs import RunsBrowser, list_runs, main_ui, serve_runs_browser

__all__ = ["WebFeedback", "RunsBrowser", "serve_runs_browser", "main_ui", "list_runs", "safe_resolve"]
