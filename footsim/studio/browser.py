"""A studio server in a subprocess and headless Chromium on it: for the browser tests, the latency
benchmark (runners/benchmark_studio.py) and the screenshot (scripts/studio_screenshot.py).

    with browser.studio() as server, browser.chromium() as context:
        page = context.new_page(); page.goto(server.url)
        browser.wait_ready(page)

Chromium is the system's (Debian's ``chromium`` package, :data:`CHROMIUM`), driven by Playwright
for Python (the test extra); nothing is downloaded. Every request beyond 127.0.0.1 is refused and
counted (:func:`offline`): the page must work offline.
"""
from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
READY = "#design-peak_contact_force_N"
"""The design's peak force in the table: there once the page has its first result."""


def missing() -> str | None:
    """Why no browser can run here (None: it can)."""
    if not Path(CHROMIUM).exists():
        return "no chromium found (Debian: apt-get install chromium; .ci/run installs it)"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "Playwright for Python is not installed (pip install footsim[test])"
    return None


def free_port() -> int:
    """A TCP port nothing listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass(frozen=True)
class Server:
    """A running ``footsim serve``: its URL and process id."""

    url: str
    pid: int


@contextmanager
def studio(*args: str, timeout: float = 120.0) -> Iterator[Server]:
    """``footsim serve ARGS`` on a free port in a subprocess; yields it, stops it after."""
    port = free_port()
    proc = subprocess.Popen([sys.executable, "-m", "footsim.cli", "serve", "--port", str(port), *args],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env=dict(os.environ, PYTHONUNBUFFERED="1"))
    try:
        deadline = time.monotonic() + timeout
        for line in proc.stdout:
            if "footsim studio at" in line:
                break
            if time.monotonic() > deadline:
                raise RuntimeError("footsim serve did not start in time")
        else:
            raise RuntimeError(f"footsim serve stopped (status {proc.wait()})")
        _wait_listening(port, deadline)
        yield Server(f"http://127.0.0.1:{port}/", proc.pid)
    finally:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
        proc.stdout.close()


def _wait_listening(port: int, deadline: float) -> None:
    while time.monotonic() < deadline:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.05)
    raise RuntimeError(f"nothing listens on port {port}")


@contextmanager
def chromium(width: int = 1400, height: int = 1000) -> Iterator:
    """A headless Chromium context with a fresh profile (downloads accepted)."""
    from playwright.sync_api import sync_playwright
    with tempfile.TemporaryDirectory(prefix="footsim-chromium-") as profile, sync_playwright() as p:
        context = p.chromium.launch_persistent_context(profile, executable_path=CHROMIUM, args=ARGS, headless=True,
                                                       viewport={"width": width, "height": height},
                                                       accept_downloads=True)
        try:
            yield context
        finally:
            context.close()


def offline(page) -> list[str]:
    """Refuse every request of ``page`` beyond 127.0.0.1; the list fills with their URLs."""
    refused: list[str] = []

    def route(r) -> None:
        if r.request.url.startswith(("http://127.0.0.1", "ws://127.0.0.1", "data:", "blob:")):
            r.continue_()
        else:
            refused.append(r.request.url)
            r.abort()

    page.route("**/*", route)
    return refused


def wait_ready(page, timeout_ms: float = 120_000) -> None:
    """Until the page shows its first result (looked for at every animation frame: Playwright's own
    wait for a selector looks again only every 500 ms after its first few tries)."""
    page.wait_for_function(f"() => ({_DEEP})({READY!r}) !== null", polling="raf", timeout=timeout_ms)


def text(page, selector: str) -> str | None:
    """The text of the first element matching ``selector``, searched through the shadow roots."""
    return page.evaluate(_DEEP, selector)


def wait_changed(page, selector: str, old: str | None, timeout_ms: float = 60_000) -> str:
    """Until the text of ``selector`` differs from ``old`` (checked every animation frame), then two
    frames more (painted); returns the new text."""
    page.wait_for_function(f"([sel, old]) => {{ const t = ({_DEEP})(sel); return t !== null && t !== old; }}",
                           arg=[selector, old], polling="raf", timeout=timeout_ms)
    page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
    return text(page, selector)


_DEEP = """(sel) => { const roots = (window.__footsimRoots ??= new Map()); const root = roots.get(sel);
  if (root && root.isConnected) { const e = root.querySelector(sel); if (e) return e.textContent; }
  const find = (root) => { const e = root.querySelector(sel); if (e) return e;
  for (const el of root.querySelectorAll('*')) if (el.shadowRoot) { const f = find(el.shadowRoot); if (f) return f; }
  return null; }; const e = find(document); if (e) roots.set(sel, e.getRootNode()); return e ? e.textContent : null; }"""
"""The text of the first element matching a selector through the shadow roots (None: none); the
root it was found in is searched first the next time (a poll every frame costs little)."""

SOLE_HANDLES = """() => { const doc = Bokeh.documents[0]; const fig = doc.get_model_by_name('sole');
  const find = (v) => { if (v.model === fig) return v; for (const c of (v.child_views ?? [])) { const f = find(c); if (f) return f; } return null; };
  let v = null; for (const r of Bokeh.index.roots) { v = find(r); if (v) break; }
  const box = v.canvas_view.el.getBoundingClientRect(); const h = doc.get_model_by_name('sole_handles').data;
  return Object.fromEntries(Array.from(h.name).map((n, i) =>
    [n, [box.x + v.frame.x_scale.compute(h.x[i]), box.y + v.frame.y_scale.compute(h.y[i])]])); }"""
"""The sole's handles in page pixels, by the variable each sets."""
