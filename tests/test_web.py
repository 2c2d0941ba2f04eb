"""End-to-end tests of the PRISM web console (prism.web).

The browser tests drive Debian's headless chromium (/usr/bin/chromium) through Playwright for
Python. When either is missing they are installed once through scripts/setup_browser.sh; the tests
are skipped only when that installation fails. The HTTP-level security tests need no browser."""
from __future__ import annotations

import http.client
import importlib
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from prism.personalize.types import Checkpoint, Feedback
from prism.web import WebFeedback, list_runs, serve_runs_browser

REPO = Path(__file__).resolve().parents[1]
CHROMIUM = "/usr/bin/chromium"
SETUP = REPO / "scripts" / "setup_browser.sh"
ARTIFACTS = REPO / "test-artifacts"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]

FEEDBACK = "<b>more upright</b> & gentle"
CODE = '''import numpy as np

def compute_reward(state):
    """Lift the cup and keep it upright -- <not html> & "quoted"."""
    lift = 2.0 * max(0.0, state.cup_height - 0.02)   # lift term
    upright = float(np.dot(state.cup_up, [0, 0, 1]) > 0.95)
    return lift + 0.5 * upright, {"lift": lift, "upright": upright}
'''


# ------------------------------------------------------------------------------------------------
# helpers
# ------------------------------------------------------------------------------------------------

def _make_mp4(path: Path, seed: int = 0, frames: int = 10) -> Path:
    import imageio.v2 as imageio
    import numpy as np
    rng = np.random.default_rng(seed)
    path.parent.mkdir(parents=True, exist_ok=True)
    imgs = [rng.integers(0, 255, (64, 80, 3), dtype=np.uint8) for _ in range(frames)]
    imageio.mimwrite(path, imgs, fps=10, codec="libx264", macro_block_size=16)
    return path


def _checkpoint(cycle: int, history: list[str]) -> Checkpoint:
    metrics = [{"iteration": i, "success": 0.1 * i + 0.05 * cycle, "place_success": 0.12 * i,
                "upright_success": 0.6 - 0.05 * i, "env_steps": 20000 * i,
                "failure_modes": {"dropped": 0.3, "tipped_over": 0.2 / i, "timeout": 0.05}}
               for i in range(1, 3 * cycle + 1)]
    curves = {"lift": [0.02 * k for k in range(10)], "upright": [0.5 + 0.03 * k for k in range(10)],
              "gentle": [-0.4 + 0.02 * k * k for k in range(10)]}
    return Checkpoint(cycle=cycle, iteration=3 * cycle, instruction=f"Put the cup on the shelf, cycle {cycle}",
                      metrics=metrics, reward_curves=curves, best_code=CODE,
                      videos={"success": "videos/best_success.mp4", "failure": "videos/best_failure.mp4"},
                      feedback_history=list(history))


def _http(port: int, method: str, path: str, headers: dict | None = None, body: bytes | None = None):
    """Raw request (no client-side path normalisation): (status, headers, body)."""
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    try:
        conn.putrequest(method, path, skip_accept_encoding=True)
        for k, v in (headers or {}).items():
            conn.putheader(k, v)
        if body is not None and "Content-Length" not in (headers or {}):
            conn.putheader("Content-Length", str(len(body)))
        conn.endheaders()
        if body:
            conn.send(body)
        resp = conn.getresponse()
        return resp.status, {k.lower(): v for k, v in resp.getheaders()}, resp.read()
    finally:
        conn.close()


def _ensure_browser():
    """sync_playwright, installing chromium / playwright through scripts/setup_browser.sh if needed."""
    if not os.path.exists(CHROMIUM) or importlib.util.find_spec("playwright") is None:
        env = dict(os.environ, PRISM_PYTHON=sys.executable)
        try:
            proc = subprocess.run(["bash", str(SETUP)], capture_output=True, text=True, timeout=1800, env=env)
        except (OSError, subprocess.TimeoutExpired) as exc:
            pytest.skip(f"browser installation failed: {exc!r}")
        if proc.returncode != 0 or not os.path.exists(CHROMIUM):
            pytest.skip(f"browser installation failed (rc={proc.returncode}): {proc.stderr[-1500:]}")
        importlib.invalidate_caches()
    try:
        from playwright.sync_api import sync_playwright
    except ImportError as exc:
        pytest.skip(f"playwright not importable after installation: {exc}")
    return sync_playwright


@pytest.fixture(scope="module")
def browser():
    sync_playwright = _ensure_browser()
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        try:
            yield b
        finally:
            b.close()


@pytest.fixture()
def run_dir(tmp_path):
    run = tmp_path / "run"
    _make_mp4(run / "videos" / "best_success.mp4", seed=1)
    _make_mp4(run / "videos" / "best_failure.mp4", seed=2)
    (tmp_path / "secret.txt").write_text("TOP SECRET outside the run dir")
    (run / ".hidden").write_text("dot file")
    os.symlink(tmp_path / "secret.txt", run / "escape.txt")
    return run


# ------------------------------------------------------------------------------------------------
# the feedback console, end to end
# ------------------------------------------------------------------------------------------------

def test_console_end_to_end(browser, run_dir):
    printed: list[str] = []
    channel = WebFeedback(run_dir, open_message=printed.append)
    got: list[Feedback] = []
    first_done, go_second, loop_done = threading.Event(), threading.Event(), threading.Event()

    def fake_loop():
        got.append(channel.request(_checkpoint(1, [])))
        first_done.set()
        channel.progress({"stage": "training candidates", "iteration": 4, "candidate": 2,
                          "num_candidates": 4, "env_steps": 123456, "eta_s": 95})
        go_second.wait(30)
        got.append(channel.request(_checkpoint(2, [got[0].text])))
        loop_done.set()

    loop = threading.Thread(target=fake_loop, daemon=True)
    loop.start()
    ctx = browser.new_context(viewport={"width": 1400, "height": 1000})
    try:
        assert printed and channel.url in printed[0] and "token=" in channel.url
        assert channel.url.startswith("http://127.0.0.1:")
        page = ctx.new_page()
        errors: list[str] = []
        page.on("pageerror", lambda exc: errors.append(str(exc)))
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        resp = page.goto(channel.url)
        assert resp.status == 200 and "text/html" in resp.headers["content-type"]

        # checkpoint 1 rendered: instruction, videos, plots, code, empty history
        page.wait_for_function("() => document.getElementById('cp-cycle').textContent === '1'", timeout=10000)
        assert page.locator("#instruction").text_content() == "Put the cup on the shelf, cycle 1"
        for kind in ("success", "failure"):
            assert page.locator(f"video[data-kind={kind}]").is_visible()
        # the browser really loads the mp4 (MIME type + Range requests work)
        page.wait_for_function("() => [...document.querySelectorAll('video')].every(v => v.readyState >= 2 && v.duration > 0)",
                               timeout=15000)
        assert page.locator("#metrics-plot svg").is_visible()
        assert page.locator("#metrics-plot svg polyline").count() == 3          # success, place, upright
        assert page.locator("#reward-curves svg").count() == 3
        assert page.locator("#reward-curves svg").first.is_visible()
        assert page.locator("#code").is_visible()
        assert page.locator("#code").text_content() == CODE
        assert page.locator("#code").evaluate("e => e.querySelectorAll('not, b').length") == 0
        assert page.locator("#history li").count() == 0
        assert page.locator("#status").text_content() == "waiting for your feedback"

        # the loop is blocked until the person answers
        time.sleep(0.3)
        assert loop.is_alive() and not got
        page.evaluate("window.__noReload = 42")
        page.fill("#feedback-text", FEEDBACK)
        ARTIFACTS.mkdir(exist_ok=True)
        page.screenshot(path=str(ARTIFACTS / "web_console.png"), full_page=True)
        page.click("#submit-btn")
        assert first_done.wait(10), "the loop did not receive the feedback"
        assert got[0] == Feedback(text=FEEDBACK, accept=False, source="human")

        # live progress appears without a reload
        page.wait_for_function("() => document.getElementById('p-env_steps').textContent === '123,456'", timeout=10000)
        assert page.locator("#p-candidate").text_content() == "2 / 4"
        assert page.locator("#p-stage").text_content() == "training candidates"
        assert page.locator("#p-eta_s").text_content() == "1m 35s"
        assert page.locator("#status").text_content() == "training…"
        assert page.locator("#submit-btn").is_disabled()
        assert "Feedback received" in page.locator("#form-msg").text_content()
        assert page.locator("#history li.pending span").first.text_content() == FEEDBACK
        assert page.evaluate("window.__noReload") == 42

        # second checkpoint: history shows the feedback verbatim and escaped; accept
        go_second.set()
        page.wait_for_function("() => document.getElementById('cp-cycle').textContent === '2'", timeout=10000)
        assert page.locator("#history li").count() == 1
        assert page.locator("#history li").first.text_content() == FEEDBACK
        assert page.locator("#history b").count() == 0
        assert page.evaluate("window.__noReload") == 42
        assert page.locator("#accept-btn").is_enabled()
        page.click("#accept-btn")
        assert loop_done.wait(10)
        assert got[1].accept is True and got[1].source == "human" and got[1].text == ""
        page.wait_for_function("() => document.getElementById('form-msg').textContent.includes('Policy accepted')",
                               timeout=10000)
        assert not errors, errors

        # a fresh browser without the token is refused
        ctx2 = browser.new_context()
        try:
            r = ctx2.new_page().goto(channel.url.split("?")[0])
            assert r.status == 403
        finally:
            ctx2.close()
    finally:
        ctx.close()
        go_second.set()
        channel.close()
        loop.join(5)


# ------------------------------------------------------------------------------------------------
# HTTP-level checks (no browser)
# ------------------------------------------------------------------------------------------------

def test_token_traversal_mime_range_and_post_limits(run_dir):
    channel = WebFeedback(run_dir, open_message=None)
    port, tok = channel.port, channel.token
    q = f"token={tok}"
    th = threading.Thread(target=lambda: got.append(channel.request(_checkpoint(1, []))), daemon=True)
    got: list[Feedback] = []
    try:
        # no token / wrong token -> 403 on every kind of resource
        for path in ("/", "/index.html", "/api/state", "/static/console.js", "/files/videos/best_success.mp4",
                     "/files/../secret.txt", "/nope"):
            assert _http(port, "GET", path)[0] == 403, path
            assert _http(port, "GET", path + "?token=wrong" + tok[:5])[0] == 403, path
        assert _http(port, "POST", "/api/feedback", {"Content-Type": "application/json"}, b"{}")[0] == 403

        # token in the query sets an HttpOnly cookie; the cookie alone (or the header) is enough
        status, hdrs, body = _http(port, "GET", "/?" + q)
        assert status == 200 and hdrs["content-type"].startswith("text/html")
        cookie = hdrs["set-cookie"].split(";")[0]
        assert "HttpOnly" in hdrs["set-cookie"] and "SameSite=Strict" in hdrs["set-cookie"]
        assert "content-security-policy" in hdrs and hdrs["x-content-type-options"] == "nosniff"
        assert _http(port, "GET", "/api/state", {"Cookie": cookie})[0] == 200
        assert _http(port, "GET", "/api/state", {"X-Prism-Token": tok})[0] == 200

        # MIME types
        for path, mime in (("/static/console.js", "text/javascript"), ("/static/style.css", "text/css"),
                           ("/files/videos/best_success.mp4", "video/mp4"), ("/api/state", "application/json")):
            status, hdrs, _ = _http(port, "GET", f"{path}?{q}")
            assert status == 200 and hdrs["content-type"].startswith(mime), (path, hdrs["content-type"])

        # Range requests for the video
        size = (run_dir / "videos" / "best_success.mp4").stat().st_size
        full = (run_dir / "videos" / "best_success.mp4").read_bytes()
        status, hdrs, body = _http(port, "GET", f"/files/videos/best_success.mp4?{q}", {"Range": "bytes=0-99"})
        assert status == 206 and hdrs["content-range"] == f"bytes 0-99/{size}" and body == full[:100]
        status, hdrs, body = _http(port, "GET", f"/files/videos/best_success.mp4?{q}", {"Range": "bytes=100-"})
        assert status == 206 and body == full[100:] and hdrs["accept-ranges"] == "bytes"
        status, hdrs, body = _http(port, "GET", f"/files/videos/best_success.mp4?{q}", {"Range": "bytes=-10"})
        assert status == 206 and body == full[-10:]
        status, hdrs, _ = _http(port, "GET", f"/files/videos/best_success.mp4?{q}", {"Range": f"bytes={size}-"})
        assert status == 416 and hdrs["content-range"] == f"bytes */{size}"
        status, hdrs, body = _http(port, "HEAD", f"/files/videos/best_success.mp4?{q}")
        assert status == 200 and hdrs["content-length"] == str(size) and body == b""

        # path traversal, absolute paths, symlinks escaping, dot files, directories -> 404
        for path in ("/files/../secret.txt", "/files/%2e%2e/secret.txt", "/files/%2E%2E%2Fsecret.txt",
                     "/files/videos/../../secret.txt", "/files/videos/%2e%2e/%2e%2e/secret.txt",
                     "/files/..%2f..%2fsecret.txt", "/files//etc/passwd", "/files/%2Fetc%2Fpasswd",
                     "/files/escape.txt", "/files/.hidden", "/files/videos", "/files/", "/files/%00",
                     "/static/../server.py", "/static/%2e%2e/server.py", "/static/%2e%2e/__init__.py",
                     f"/files/{run_dir.parent / 'secret.txt'}"):
            status, _, body = _http(port, "GET", f"{path}?{q}")
            assert status == 404, (path, status)
            assert b"SECRET" not in body

        # POST checks: JSON only, size limit, cross-origin refused, nothing waiting -> 409
        post = {"Content-Type": "application/json", "X-Prism-Token": tok}
        ok_body = json.dumps({"checkpoint_id": 1, "text": "hi", "accept": False}).encode()
        assert _http(port, "POST", "/api/feedback", post, ok_body)[0] == 409
        th.start()
        deadline = time.time() + 5
        while not json.loads(_http(port, "GET", f"/api/state?{q}")[2])["waiting"]:
            assert time.time() < deadline
            time.sleep(0.02)
        assert _http(port, "POST", "/api/feedback", dict(post, **{"Content-Type": "text/plain"}), ok_body)[0] == 415
        big = json.dumps({"checkpoint_id": 1, "text": "x" * 70_000, "accept": False}).encode()
        assert _http(port, "POST", "/api/feedback", post, big)[0] == 413
        assert _http(port, "POST", "/api/feedback", dict(post, Origin="http://evil.example"), ok_body)[0] == 403
        stale = json.dumps({"checkpoint_id": 7, "text": "hi", "accept": False}).encode()
        assert _http(port, "POST", "/api/feedback", post, stale)[0] == 409
        empty = json.dumps({"checkpoint_id": 1, "text": "   ", "accept": False}).encode()
        assert _http(port, "POST", "/api/feedback", post, empty)[0] == 400
        assert _http(port, "POST", "/api/feedback", post, b"{not json")[0] == 400
        assert not got
        weird = "  line1\r\n<script>alert(1)</script> & ünïcode \u2603\n"
        body = json.dumps({"checkpoint_id": 1, "text": weird, "accept": False}).encode()
        assert _http(port, "POST", "/api/feedback", post, body)[0] == 200
        th.join(5)
        assert got == [Feedback(text=weird, accept=False, source="human")]
        assert _http(port, "POST", "/api/feedback", post, body)[0] == 409      # answered already
    finally:
        channel.close()
        if th.is_alive():
            th.join(2)


def test_timeout_fallback_and_close(tmp_path):
    channel = WebFeedback(tmp_path / "run", timeout_s=0.4, open_message=None)
    try:
        t0 = time.monotonic()
        fb = channel.request(_checkpoint(1, []))
        elapsed = time.monotonic() - t0
        assert fb == Feedback(text="", accept=False, source="timeout")
        assert 0.3 <= elapsed < 5
        status, _, body = _http(channel.port, "GET", f"/api/state?token={channel.token}")
        state = json.loads(body)
        assert status == 200 and state["mode"] == "training" and state["last_result"]["source"] == "timeout"
        # missing videos are reported, not served
        assert state["checkpoint"]["videos"]["success"]["exists"] is False
    finally:
        channel.close()

    # close() releases a request that would otherwise wait forever
    channel = WebFeedback(tmp_path / "run2", open_message=None)
    out: list[Feedback] = []
    th = threading.Thread(target=lambda: out.append(channel.request(_checkpoint(1, []))), daemon=True)
    th.start()
    time.sleep(0.2)
    channel.close()
    th.join(5)
    assert out and out[0].source == "timeout"


# ------------------------------------------------------------------------------------------------
# runs browser
# ------------------------------------------------------------------------------------------------

def test_runs_browser(browser, tmp_path, run_dir):
    root = tmp_path / "runs"
    run_a = root / "2024-05-01_cup_upright"
    run_a.mkdir(parents=True)
    (run_a / "videos").mkdir()
    shutil.copy(run_dir / "videos" / "best_success.mp4", run_a / "videos" / "best.mp4")
    (run_a / "summary.json").write_text(json.dumps({
        "instruction": "keep the cup upright", "final_success": 0.83, "upright_success": 0.9,
        "iterations": 6, "accepted": True, "env_steps": 480000, "notes": {"author": "offline"}}))
    (run_a / "report.html").write_text(
        "<!doctype html><title>report</title><h1 id='rep'>Report of cup_upright</h1>"
        "<video src='videos/best.mp4' controls></video>")
    run_b = root / "2024-04-01_only_report"
    run_b.mkdir()
    (run_b / "report.html").write_text("<h1>b</h1>")
    (root / "not_a_run").mkdir()
    assert {r["name"] for r in list_runs(root)} == {run_a.name, run_b.name}

    server = serve_runs_browser(root)
    ctx = browser.new_context(viewport={"width": 1300, "height": 800})
    try:
        port, q = server.port, f"token={server.token}"
        assert "token=" in server.url and server.url.startswith("http://127.0.0.1:")
        assert _http(port, "GET", "/")[0] == 403
        assert _http(port, "GET", "/api/runs")[0] == 403
        assert _http(port, "GET", f"/files/{run_a.name}/report.html")[0] == 403
        assert _http(port, "GET", f"/files/../secret.txt?{q}")[0] == 404
        assert _http(port, "GET", f"/files/{run_a.name}/%2e%2e/%2e%2e/secret.txt?{q}")[0] == 404
        status, hdrs, _ = _http(port, "GET", f"/files/{run_a.name}/videos/best.mp4?{q}", {"Range": "bytes=0-9"})
        assert status == 206 and hdrs["content-type"] == "video/mp4"
        status, hdrs, body = _http(port, "GET", f"/api/runs?{q}")
        data = json.loads(body)
        assert status == 200 and {r["name"] for r in data["runs"]} == {run_a.name, run_b.name}
        run_a_json = next(r for r in data["runs"] if r["name"] == run_a.name)
        assert run_a_json["report_url"] and run_a_json["summary_url"] and len(run_a_json["videos"]) == 1

        page = ctx.new_page()
        assert page.goto(server.url).status == 200
        row = page.locator(f"tr[data-run='{run_a.name}']")
        row.wait_for(timeout=10000)
        assert page.locator("#runs tr").count() == 2
        text = row.text_content()
        assert "0.83" in text and "480,000" in text and "keep the cup upright" in text
        assert page.locator(f"tr[data-run='{run_b.name}']").text_content().count("report") >= 1
        # a video plays in the built-in player
        row.locator("summary").click()
        row.locator("a.video-link").click()
        page.wait_for_function("() => document.getElementById('player').readyState >= 1", timeout=15000)
        # the report link works through the cookie (no token in the link itself)
        row.locator("a.report-link").click()
        page.wait_for_selector("#rep", timeout=10000)
        assert page.locator("#rep").text_content() == "Report of cup_upright"
        assert "token" not in page.url
    finally:
        ctx.close()
        server.close()
