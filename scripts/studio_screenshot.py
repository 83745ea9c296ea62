"""docs/studio.png: the studio's page in headless Chromium, as a newcomer sees it after pinning the
preset and stiffening the pylon (a baseline dashed, the paper's bands in the table).

    python scripts/studio_screenshot.py [--out docs/studio.png]

Starts ``footsim serve`` on a free port and the system's chromium (footsim.studio.browser).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from footsim.studio import browser  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "studio.png")
    args = ap.parse_args()
    if browser.missing():
        print(f"studio_screenshot: {browser.missing()}", file=sys.stderr)
        return 2
    with browser.studio() as server, browser.chromium(width=1300, height=1020) as context:
        page = context.new_page()
        page.goto(server.url)
        browser.wait_ready(page)
        page.locator(".pin button").first.click()
        page.wait_for_function(f"() => ({browser._DEEP})('table.summary').includes('baseline 1')", polling="raf")
        before = browser.text(page, browser.READY)
        field = page.locator(".field-K_T input").first
        field.fill("600000.0")
        field.press("Enter")
        browser.wait_changed(page, browser.READY, before)
        page.locator(".player input[type=range]").first.fill("30")     # the animation a quarter into the stance
        page.wait_for_function(f"() => !({browser._DEEP})('.player').includes('NaN')")
        page.evaluate("() => { document.activeElement?.blur(); window.scrollTo(0, 0); }")
        page.wait_for_timeout(800)
        page.screenshot(path=str(args.out), full_page=False)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
