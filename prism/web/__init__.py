"""PRISM's local web console: the human-feedback channel of the personalization loop and a browser
of finished runs. Both are stdlib-only HTTP servers protected by a per-start random token."""
from prism.web.server import (RunsBrowser, WebFeedback, list_runs, main_ui, safe_resolve,
                              serve_runs_browser)

__all__ = ["WebFeedback", "RunsBrowser", "serve_runs_browser", "main_ui", "list_runs", "safe_resolve"]
