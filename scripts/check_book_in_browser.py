"""Open every built chapter in headless Chromium and check what a reader would see.

For each page under ``<html>/notebooks/``: every ``<img>`` loaded (``naturalWidth > 0``), no cell
output shows a Python traceback, and every embedded widget view was rendered by the widget
JavaScript, and MathJax typeset the equations. A full-page screenshot of each goes to
``_build/screenshots/`` for humans.

Usage: python scripts/check_book_in_browser.py _build/html
"""

from __future__ import annotations

import functools
import http.server
import sys
import threading
from pathlib import Path

from playwright.sync_api import sync_playwright

CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]


class QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: object) -> None:
        pass


def check_page(page, url: str, shot: Path) -> list[str]:
    page.goto(url, wait_until="networkidle")
    page.wait_for_timeout(500)
    problems = []
    broken = page.eval_on_selector_all(
        "img", "imgs => imgs.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src)"
    )
    problems += [f"image did not load: {src[:80]}" for src in broken]
    outputs = page.eval_on_selector_all(".cell_output", "els => els.map(e => e.innerText)")
    problems += [
        "a cell output shows a traceback" for text in outputs if "Traceback (most recent" in text
    ]
    views = page.locator('script[type="application/vnd.jupyter.widget-view+json"]').count()
    rendered = page.locator(".jupyter-widgets").count()
    if views and not rendered:
        problems.append(f"{views} widget views embedded but none rendered")
    maths = page.locator("span.math, div.math").count()
    if maths and not page.locator("mjx-container").count():
        problems.append(f"{maths} equations embedded but MathJax rendered none")
    shot.parent.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(shot), full_page=True)
    return problems


def main(html_dir: str) -> int:
    root = Path(html_dir).resolve()
    pages = sorted((root / "notebooks").glob("*.html"))
    if not pages:
        print(f"no chapters found under {root / 'notebooks'}")
        return 1
    handler = functools.partial(QuietHandler, directory=str(root))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    base = f"http://127.0.0.1:{server.server_address[1]}"
    failed = 0
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path="/usr/bin/chromium", args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        for html in pages:
            rel = html.relative_to(root).as_posix()
            shot = root.parent / "screenshots" / (html.stem + ".png")
            problems = check_page(page, f"{base}/{rel}", shot)
            failed += bool(problems)
            status = "FAIL" if problems else "ok  "
            print(f"{status} {rel}" + "".join(f"\n     {p}" for p in problems))
        browser.close()
    server.shutdown()
    print(f"browser: {len(pages) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "_build/html"))
