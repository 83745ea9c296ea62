"""Benchmark of the studio (footsim serve): from a slider change to the updated page, and the page load.

    python runners/benchmark_studio.py [--changes 50] [--json FILE]

A ``footsim serve`` subprocess and headless Chromium (the system's, through Playwright; as the
browser tests, footsim.studio.browser). Page load: from the navigation to the first result in the
table (looked for at every animation frame), for a new tab of a server that is up and idle (:data:`IDLE_S` after the last tab closed:
the server builds the next tab's page meanwhile), :data:`LOADS` tabs one after the other: the median
of the first three (the first is Chromium's first visit, its scripts not yet in its cache), and of
the tabs after the first; for each tab, where the time went in the page (:data:`LOAD_MARKS`: the
HTML's first byte, the scripts run, the document received over the websocket, the first result
shown) and the CPU time of the server and of Chromium from the navigation to the first result. Latency: the K_T
slider focused, one arrow key per change, from the key press to the changed peak force in the table
and two animation frames after it (the plots painted), over ``--changes`` changes: p50 and p95.
The same span is also timed inside the page (:data:`IN_PAGE`: from the keydown event to two
animation frames after the table's first change, seen by a MutationObserver), without the
polling and Playwright's round trips that the first includes: their difference is the harness's.
The CPU time the server and the browser spend per change is measured too: on a loaded machine it
says what the latency would be on idle cores. Targets: p95 < 100 ms, load < 1 s. ``run() -> dict`` returns the numbers, ``table(dict)`` prints them.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from footsim.studio import browser  # noqa: E402

CHANGES = 50
LOADS = 5
IDLE_S = 3.0
"""[s] The pause before each new tab (a designer does not open tabs back to back)."""
TARGET_P95_MS = 100.0
TARGET_LOAD_S = 1.0


IN_PAGE = """(sel) => { const find = (root) => { const e = root.querySelector(sel); if (e) return e;
  for (const el of root.querySelectorAll('*')) if (el.shadowRoot) { const f = find(el.shadowRoot); if (f) return f; }
  return null; };
  const box = find(document).getRootNode(), marks = (window.__footsimMarks = []); let key = null;
  document.addEventListener('keydown', () => { key = performance.now(); }, true);
  new MutationObserver(() => { if (key === null) return; const k = key; key = null;
    requestAnimationFrame(() => requestAnimationFrame(() => marks.push(performance.now() - k))); })
    .observe(box, {subtree: true, childList: true, characterData: true, attributes: true}); }"""
"""Times each change inside the page: keydown to two frames after the table's first mutation [ms]."""


DOCUMENT_MARK = """(() => { const W = window.WebSocket; window.WebSocket = class extends W { constructor(...a) {
  super(...a); const got = (e) => { if (typeof e.data === "string" && e.data.includes('"PULL-DOC-REPLY"')) {
    window.__footsimDocument = performance.now(); this.removeEventListener("message", got); } };
  this.addEventListener("message", got); } }; })();"""
"""Marks the arrival of the page's document over the websocket (Bokeh's PULL-DOC-REPLY)."""
LOAD_MARKS = """() => { const n = performance.getEntriesByType("navigation")[0];
  return {html: n.responseStart, scripts: n.domInteractive, document: window.__footsimDocument ?? NaN,
          shown: performance.now()}; }"""
"""[ms] since the navigation started: the HTML's first byte, the scripts run (``domInteractive``),
the document received, the first result shown (read at once after it is found)."""


def _spans(marks: dict) -> dict[str, float]:
    """[ms] A tab's load in its parts: the server's HTML, the scripts, the document's round trip
    over the websocket, Bokeh's views until the first result is shown."""
    return {"html": marks["html"], "scripts": marks["scripts"] - marks["html"],
            "document": marks["document"] - marks["scripts"], "views": marks["shown"] - marks["document"]}


def _percentile(values: list[float], q: float) -> float:
    """The nearest-rank percentile ``q`` (0-100) of ``values``."""
    ordered = sorted(values)
    return ordered[max(0, min(len(ordered) - 1, round(q / 100 * len(ordered)) - 1))]


def _cpu(server_pid: int) -> dict[str, float]:
    """[s] CPU time so far of the server (and its job processes), of the browser (Chromium's
    processes) and of Playwright's driver (the other children of this process)."""
    import psutil

    def total(p: psutil.Process) -> float:
        try:
            t = p.cpu_times()
            return t.user + t.system
        except psutil.NoSuchProcess:
            return 0.0

    def is_chromium(p: psutil.Process) -> bool:
        try:
            return "chrom" in p.name()
        except psutil.NoSuchProcess:
            return False

    server = psutil.Process(server_pid)
    own = {c.pid for c in server.children(recursive=True)}
    mine = [c for c in psutil.Process().children(recursive=True) if c.pid != server_pid and c.pid not in own]
    return {"server": total(server) + sum(total(c) for c in server.children(recursive=True)),
            "browser": sum(total(c) for c in mine if is_chromium(c)),
            "driver": sum(total(c) for c in mine if not is_chromium(c))}


def run(changes: int = CHANGES) -> dict:
    if browser.missing():
        return {"studio_skipped": browser.missing()}
    with browser.studio() as server, browser.chromium() as context:
        loads, spans, load_cpu, refused = [], [], [], []
        for _ in range(LOADS):
            time.sleep(IDLE_S)
            page = context.new_page()
            refused += browser.offline(page)
            page.add_init_script(DOCUMENT_MARK)
            before = _cpu(server.pid)
            t = time.perf_counter()
            page.goto(server.url)
            browser.wait_ready(page)
            loads.append(time.perf_counter() - t)
            after = _cpu(server.pid)
            load_cpu.append({k: 1e3 * (after[k] - before[k]) for k in ("server", "browser")})
            spans.append(_spans(page.evaluate(LOAD_MARKS)))
            page.close()
        time.sleep(IDLE_S)
        page = context.new_page()
        page.goto(server.url)
        browser.wait_ready(page)
        time.sleep(IDLE_S)                                   # the next tab's page built meanwhile
        page.locator(".slider-K_T .noUi-handle").first.focus()
        page.evaluate(IN_PAGE, browser.READY)
        latencies = []
        cpu_before = _cpu(server.pid)
        for i in range(changes):
            old = browser.text(page, browser.READY)
            t = time.perf_counter()
            page.keyboard.press("ArrowRight" if i % 20 < 10 else "ArrowLeft")
            browser.wait_changed(page, browser.READY, old)
            latencies.append(1e3 * (time.perf_counter() - t))
        cpu_after = _cpu(server.pid)
        in_page = page.evaluate("() => window.__footsimMarks")
    cpu = {k: 1e3 * (cpu_after[k] - cpu_before[k]) / changes for k in cpu_before}
    p95 = _percentile(latencies, 95)
    return {
        "studio_changes": changes,
        "studio_p50_ms": statistics.median(latencies),
        "studio_p95_ms": p95,
        "studio_max_ms": max(latencies),
        "studio_in_page_changes": len(in_page),
        "studio_in_page_p50_ms": statistics.median(in_page),
        "studio_in_page_p95_ms": _percentile(in_page, 95),
        "studio_load_s": statistics.median(loads[:3]),
        "studio_load_later_s": statistics.median(loads[1:]),
        "studio_loads_s": loads,
        "studio_load_first_spans_ms": spans[0],
        "studio_load_later_spans_ms": {k: statistics.median(p[k] for p in spans[1:]) for k in spans[0]},
        "studio_load_first_cpu_ms": load_cpu[0],
        "studio_load_later_cpu_ms": {k: statistics.median(c[k] for c in load_cpu[1:]) for k in load_cpu[0]},
        "studio_external_requests": len(refused),
        "studio_server_cpu_ms_per_change": cpu["server"],
        "studio_browser_cpu_ms_per_change": cpu["browser"],
        "studio_driver_cpu_ms_per_change": cpu["driver"],
        "studio_load_average": os.getloadavg()[0],
        "studio_p95_target_met": p95 < TARGET_P95_MS,
        "studio_load_target_met": statistics.median(loads[:3]) < TARGET_LOAD_S,
        "studio_load_later_target_met": statistics.median(loads[1:]) < TARGET_LOAD_S,
    }


def _spans_text(spans: dict[str, float]) -> str:
    return ", ".join(f"{k} {v:.0f}" for k, v in spans.items())


def table(r: dict) -> str:
    if "studio_skipped" in r:
        return f"studio: skipped ({r['studio_skipped']})"
    yes = {True: "met", False: "NOT met"}
    return "\n".join([
        f"studio (footsim serve, headless Chromium), {r['studio_changes']} K_T slider changes:",
        f"  change -> page updated  p50 {r['studio_p50_ms']:6.1f} ms  p95 {r['studio_p95_ms']:6.1f} ms  "
        f"max {r['studio_max_ms']:6.1f} ms   target p95 < {TARGET_P95_MS:g} ms: {yes[r['studio_p95_target_met']]}",
        f"  the same in the page    p50 {r['studio_in_page_p50_ms']:6.1f} ms  p95 {r['studio_in_page_p95_ms']:6.1f} ms"
        "   (keydown to two frames after the table changed: no polling, no Playwright round trips)",
        f"  page load (new tab)     {r['studio_load_s']:6.2f} s (median of the first 3, the first Chromium's first visit)"
        f"   target < {TARGET_LOAD_S:g} s: {yes[r['studio_load_target_met']]}",
        f"  after the first visit   {r['studio_load_later_s']:6.2f} s (median of tabs 2-{len(r['studio_loads_s'])})"
        f"   target < {TARGET_LOAD_S:g} s: {yes[r['studio_load_later_target_met']]}",
        f"  each tab                {', '.join(f'{x:.2f}' for x in r['studio_loads_s'])} s",
        f"  where it went [ms]      {_spans_text(r['studio_load_first_spans_ms'])} (the first visit); "
        f"{_spans_text(r['studio_load_later_spans_ms'])} (median of the later tabs)",
        f"  CPU per tab [ms]        {_spans_text(r['studio_load_first_cpu_ms'])} (the first visit); "
        f"{_spans_text(r['studio_load_later_cpu_ms'])} (median of the later tabs; from the navigation to the first result)",
        f"  CPU per change          server {r['studio_server_cpu_ms_per_change']:.1f} ms, browser "
        f"{r['studio_browser_cpu_ms_per_change']:.1f} ms (Chromium; their sum bounds the latency on idle cores), "
        f"Playwright's driver {r['studio_driver_cpu_ms_per_change']:.1f} ms",
        f"  load average (1 min) at the end: {r['studio_load_average']:.1f}",
        f"  requests beyond 127.0.0.1: {r['studio_external_requests']}",
    ])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--changes", type=int, default=CHANGES)
    ap.add_argument("--json", type=Path, help="write the results to this JSON file")
    args = ap.parse_args()
    result = run(args.changes)
    print(table(result))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
