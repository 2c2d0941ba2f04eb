"""The runs browser of ``prism ui RUNS_ROOT``: lists finished runs (summary numbers, report, videos)
under a runs root and serves their files. The HTTP side is :mod:`prism.web.http`.
"""
from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Callable

from prism.web.http import App, file_url, json_safe, safe_resolve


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
    return [[k, json_safe(v)] for k, v in flat[:limit]]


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


class _RunsApp(App):
    page = "runs.html"

    def api_get(self, req, name):
        if name == "runs":
            return self.send_json(req, {"root": str(self.root), "runs": list_runs(self.root)})
        return self.send_error(req, 404, "not found")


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
