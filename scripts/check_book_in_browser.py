"""Open every built page in headless Chromium and check what a reader would see, without a kernel.

For each page under ``<html>/notebooks/`` and ``<html>/book/``:

* no JavaScript error (an uncaught exception or a ``console.error``), no local request that
  fails (a 4xx/5xx answer or an aborted load), and no request that leaves the book's own server
  (the book must render offline);
* every ``<img>`` loaded (``naturalWidth > 0``), no cell output shows a Python traceback,
  MathJax typeset the equations, and every embedded widget view was rendered;
* every widget control either works or says it needs a kernel. A control in a view marked
  kernel-only (the notice that ``_static/static_widgets.js`` puts above it) must be disabled.
  Every other control is driven through each of its values (a slider stepped from end to end,
  each toggle button and dropdown option chosen, each tab opened, a button clicked), and each
  move must change what the view shows apart from the control itself (its visible text and
  images): a control whose figure stays the same fails.
* the page fits its width. At 1280 px, no block of code or printed text (a ``<pre>``: a
  cell's code or output, in a widget too, or a literal block of the prose) is wider than its
  box, no HTML output (a table) is wider
  than the column, and no figure is wider than the column, drawn more than
  ``MAX_IMAGE_SCALE`` times wider than it is shown (scaled down so far, its text is too small
  to read) or shown narrower than ``MIN_FIGURE_FRACTION`` of the column (space the figure
  could use); a figure hidden in a widget's stack counts as shown at its drawn width, up to
  the column's. At
  375 px (a phone) the page itself must not scroll sideways: a wide block may scroll only
  inside its own box, and that box must lie within the screen.

``--screenshots DIR`` also saves a full-page screenshot of each page at 1280 px and at 375 px
width (``DIR/<page>-1280.png``, ``DIR/<page>-375.png``).

Usage: python scripts/check_book_in_browser.py _build/html [--screenshots _build/screenshots]
"""

from __future__ import annotations

import argparse
import functools
import http.server
import sys
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TypeVar

from playwright.sync_api import (
    ConsoleMessage,
    Locator,
    Page,
    Request,
    Response,
    sync_playwright,
)
from playwright.sync_api import Error as PlaywrightError

CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]
SCREENSHOT_WIDTHS = (1280, 375)
KERNEL_ONLY_NOTICE = "p.memrl-kernel-only"
# The controls of ipywidgets 8 as they are drawn, and how each is driven.
CONTROLS = {
    "slider": ".noUi-target",
    "toggle-buttons": ".widget-toggle-buttons",
    "dropdown": ".widget-dropdown select",
    "button": "button.widget-button",
    "text": ".widget-text input",
    "checkbox": ".widget-checkbox input",
    "tabs": ".lm-TabBar",
}
# A figure may be shown at most this many times narrower than it is drawn (the browser scales
# it to the column): beyond it its text is smaller than the page's by more than a tenth.
MAX_IMAGE_SCALE = 1.1
# A figure must fill at least this share of the column (a tightly cropped figure drawn at the
# column's width keeps more than 0.8 of it).
MIN_FIGURE_FRACTION = 0.8
WIDE, NARROW = SCREENSHOT_WIDTHS
SETTLE_MS = 120
MAX_SLIDER_STEPS = 200
ACTION_TIMEOUT_MS = 10_000
T = TypeVar("T")

# What a view shows besides its controls: the visible text of its outputs and HTML, and the
# addresses of its visible images (each image widget has its own blob: address).
SHOWN_JS = """view => {
    const visible = el => el.getClientRects().length > 0;
    const texts = [...view.querySelectorAll('.widget-html-content, .widget-output, .widget-label')]
        .filter(visible).map(el => el.innerText);
    const images = [...view.querySelectorAll('img')].filter(visible).map(img => img.src);
    return JSON.stringify([texts, images]);
}"""
# What does not fit the page at the window's width, as one line per block. ``wide``: the
# 1280 px rules (nothing wider than its box or the column); else the 375 px rules (only boxes
# that scroll may hold something wider, and no box runs past the screen).
FIT_JS = """([wide, maxScale, minFraction]) => {
    const problems = [];
    const visible = el => el.getClientRects().length > 0;
    const where = el => {
        const cell = el.closest('.cell');
        if (!cell) {
            const blocks = [...document.querySelectorAll('article pre')]
                .filter(p => !p.closest('.cell'));
            return `literal block ${blocks.indexOf(el) + 1} of the text`;
        }
        const cells = [...document.querySelectorAll('.cell')];
        const kind = el.closest('.cell_input') ? 'code' : 'output';
        return `cell ${cells.indexOf(cell) + 1} ${kind}`;
    };
    const firstLong = pre => {
        const lines = pre.innerText.split('\\n');
        const longest = lines.reduce((a, b) => (b.length > a.length ? b : a), '');
        return JSON.stringify(longest.slice(0, 48)) + ` (${longest.length} characters)`;
    };
    const scrolls = el => {
        for (let box = el; box && box !== document.body; box = box.parentElement) {
            const x = getComputedStyle(box).overflowX;
            if ((x === 'auto' || x === 'scroll') && box.clientWidth < el.scrollWidth + 1) {
                return box;
            }
        }
        return null;
    };
    const screen = document.documentElement.clientWidth;
    if (!wide && document.documentElement.scrollWidth > screen + 1) {
        problems.push(`the page scrolls sideways: ${document.documentElement.scrollWidth} px `
                      + `wide on a ${screen} px screen`);
    }
    for (const pre of document.querySelectorAll('article pre')) {
        if (!visible(pre) || pre.scrollWidth <= pre.clientWidth + 1) continue;
        if (wide) {
            problems.push(`${where(pre)}: a line is wider than its box (${pre.scrollWidth} `
                          + `of ${pre.clientWidth} px): ${firstLong(pre)}`);
        } else if (pre.getBoundingClientRect().right > screen + 1) {
            problems.push(`${where(pre)}: its box runs past the screen`);
        }
    }
    const htmls = document.querySelectorAll(
        '.cell_output .output.text_html > *, .cell_output .widget-html-content');
    for (const block of htmls) {
        const content = block.querySelector('table') || block;
        if (!visible(block) || !visible(content)) continue;
        const column = block.closest('.cell_output').clientWidth;
        const width = content.scrollWidth;
        if (wide && width > column + 1) {
            problems.push(`${where(block)}: an HTML output (${content.tagName.toLowerCase()}) `
                          + `is ${width} px wide in a ${column} px column`);
        } else if (!wide && width > column + 1) {
            const box = scrolls(content);
            if (!box) {
                problems.push(`${where(block)}: an HTML output is ${width} px wide in a `
                              + `${column} px column and its box does not scroll`);
            } else if (box.getBoundingClientRect().right > screen + 1) {
                problems.push(`${where(block)}: the scrolling box of an HTML output runs `
                              + `past the screen`);
            }
        }
    }
    if (wide) {
        for (const img of document.querySelectorAll('.cell_output img')) {
            if (!img.naturalWidth) continue;
            const output = img.closest('.cell_output');
            const column = output.clientWidth;
            const shown = visible(img) ? img.getBoundingClientRect().width
                                       : Math.min(img.naturalWidth, column);
            const src = img.getAttribute('src') || '';
            const name = src.startsWith('data:') ? 'a figure'
                : `figure ${src.split('/').pop().slice(0, 12)}...`;
            if (visible(img) && img.getBoundingClientRect().right
                    > output.getBoundingClientRect().right + 1) {
                problems.push(`${where(img)}: ${name} runs past the column`);
            }
            if (img.naturalWidth > maxScale * shown) {
                problems.push(`${where(img)}: ${name} is drawn ${img.naturalWidth} px wide `
                              + `and shown at ${Math.round(shown)} px (scaled down more than `
                              + `${maxScale} times)`);
            }
            if (shown < minFraction * column) {
                problems.push(`${where(img)}: ${name} is shown at ${Math.round(shown)} px `
                              + `in a ${column} px column (less than ${minFraction} of it)`);
            }
        }
    }
    return problems;
}"""
DISABLED_JS = """el => el.disabled === true || el.hasAttribute('disabled')
    || [...el.querySelectorAll('button, input, select')].every(b => b.disabled)
       && el.querySelectorAll('button, input, select').length > 0"""


class QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: object) -> None:
        pass


class PageLog:
    """The JavaScript errors and bad requests of the page being checked."""

    def __init__(self, page: Page, base: str) -> None:
        self.base = base
        self.problems: list[str] = []
        page.on("console", self.on_console)
        page.on("pageerror", lambda error: self.problems.append(f"JavaScript error: {error}"))
        page.on("request", self.on_request)
        page.on("requestfailed", self.on_request_failed)
        page.on("response", self.on_response)

    def on_console(self, message: ConsoleMessage) -> None:
        if message.type == "error":
            self.problems.append(f"console error: {message.text}")

    def on_request(self, request: Request) -> None:
        if not request.url.startswith((self.base, "data:", "blob:")):
            self.problems.append(f"request outside the book: {request.url[:100]}")

    def on_request_failed(self, request: Request) -> None:
        if request.url.startswith(self.base):
            self.problems.append(f"request failed ({request.failure}): {request.url[:100]}")

    def on_response(self, response: Response) -> None:
        if response.url.startswith(self.base) and response.status >= 400:
            self.problems.append(f"HTTP {response.status}: {response.url[:100]}")


def shown(view: Locator) -> str:
    return view.evaluate(SHOWN_JS)


def settle(page: Page) -> None:
    page.wait_for_timeout(SETTLE_MS)


def drive_slider(page: Page, view: Locator, slider: Locator, name: str) -> list[str]:
    """Step the slider from its first value to its last; every step must change the view."""
    handle = slider.locator(".noUi-handle").first
    handle.focus()
    handle.press("Home")
    settle(page)
    still, steps = [], 0
    before, value = shown(view), handle.get_attribute("aria-valuenow")
    for _ in range(MAX_SLIDER_STEPS):
        handle.press("ArrowRight")
        settle(page)
        new_value = handle.get_attribute("aria-valuenow")
        if new_value == value:
            break
        steps += 1
        after = shown(view)
        if after == before:
            still.append(handle.get_attribute("aria-valuetext"))
        before, value = after, new_value
    handle.press("Home")
    settle(page)
    if not steps:
        return [f"{name}: it does not move"]
    if still:
        return [f"{name}: {len(still)} of its {steps} steps change nothing shown "
                f"(to {', '.join(still[:5])}{', ...' if len(still) > 5 else ''})"]
    return []


def drive_choices(page: Page, view: Locator, options: Sequence[T], choose: Callable[[T], object],
                  name: str, label: Callable[[T], str]) -> list[str]:
    """Choose each option in turn, then the first again; every change must change the view."""
    problems = []
    before = shown(view)
    for option in [*options[1:], *options[:1]]:
        choose(option)
        settle(page)
        after = shown(view)
        if after == before:
            problems.append(f"{name}: choosing {label(option)!r} changes nothing shown")
        before = after
    return problems


def drive(page: Page, view: Locator, kind: str, control: Locator, name: str) -> list[str]:
    if kind == "slider":
        return drive_slider(page, view, control, name)
    if kind == "toggle-buttons":
        buttons = control.locator("button")
        return drive_choices(page, view, [buttons.nth(i) for i in range(buttons.count())],
                             lambda b: b.click(), name, lambda b: b.inner_text())
    if kind == "dropdown":
        values = control.evaluate("s => [...s.options].map(o => o.value)")
        return drive_choices(page, view, values, control.select_option, name, str)
    before = shown(view)
    if kind == "button":
        control.click()
    elif kind == "text":
        control.fill(control.input_value() + "x")
        control.press("Enter")
    else:
        control.click()
    settle(page)
    return [] if shown(view) != before else [f"{name}: using it changes nothing shown"]


def check_view(page: Page, view: Locator, index: int) -> tuple[list[str], int, bool]:
    """The problems of one widget view, how many controls it has, and whether it is marked
    kernel-only."""
    kernel_only = view.evaluate(
        f"v => !!(v.previousElementSibling && v.previousElementSibling.matches("
        f"'{KERNEL_ONLY_NOTICE}'))")
    problems: list[str] = []
    checked: set[tuple[str, int]] = set()

    def visible_unchecked(kinds: tuple[str, ...]) -> list[tuple[str, int]]:
        found = []
        for kind in kinds:
            controls = view.locator(CONTROLS[kind])
            found += [(kind, i) for i in range(controls.count())
                      if (kind, i) not in checked and controls.nth(i).is_visible()]
        return found

    def run() -> None:
        while todo := visible_unchecked(tuple(k for k in CONTROLS if k != "tabs")):
            kind, i = todo[0]
            checked.add((kind, i))
            control = view.locator(CONTROLS[kind]).nth(i)
            name = f"widget {index + 1}, {kind} {i + 1}"
            disabled = control.evaluate(DISABLED_JS)
            if kernel_only:
                if not disabled:
                    problems.append(f"{name}: marked kernel-only but not disabled")
            elif disabled:
                problems.append(f"{name}: disabled, but not marked kernel-only")
            else:
                try:
                    problems.extend(drive(page, view, kind, control, name))
                except PlaywrightError as error:
                    problems.append(f"{name}: could not be used ({error.message.splitlines()[0]})")
        for kind, i in visible_unchecked(("tabs",)):
            checked.add((kind, i))
            tabs = view.locator(CONTROLS[kind]).nth(i).locator(".lm-TabBar-tab")
            before = shown(view)
            run()
            for t in list(range(1, tabs.count())) + [0]:
                tabs.nth(t).click()
                settle(page)
                after = shown(view)
                if after == before:
                    problems.append(f"widget {index + 1}, tab {tabs.nth(t).inner_text()!r}: "
                                    "opening it changes nothing shown")
                run()
                before = shown(view)

    run()
    for kind in CONTROLS:
        total = view.locator(CONTROLS[kind]).count()
        unseen = [i for i in range(total) if (kind, i) not in checked]
        if unseen:
            problems.append(f"widget {index + 1}: {len(unseen)} {kind} control(s) never shown")
    return problems, len(checked), kernel_only


def fit_problems(page: Page) -> list[str]:
    """What does not fit the page, at 1280 px and at 375 px (the window is left at 1280), with
    every folded block (a hidden code cell or output) opened as a reader would open it."""
    problems = []
    folded = page.evaluate("""() => {
        const closed = [...document.querySelectorAll('details:not([open])')];
        closed.forEach(d => { d.open = true; });
        window.memrlOpened = closed;
        return closed.length; }""")
    for width in (WIDE, NARROW):
        page.set_viewport_size({"width": width, "height": 900})
        page.wait_for_timeout(300)
        problems += [f"at {width} px, {p}"
                     for p in page.evaluate(FIT_JS, [width == WIDE, MAX_IMAGE_SCALE,
                                                          MIN_FIGURE_FRACTION])]
    if folded:
        page.evaluate("() => window.memrlOpened.forEach(d => { d.open = false; })")
    page.set_viewport_size({"width": WIDE, "height": 900})
    page.wait_for_timeout(300)
    return problems


def check_page(page: Page, url: str) -> tuple[list[str], int, int]:
    """The problems of a page, how many widget controls it drove and how many it found off."""
    page.goto(url, wait_until="networkidle")
    views = page.locator('script[type="application/vnd.jupyter.widget-view+json"]').count()
    problems = []
    if views:
        try:
            page.wait_for_function(
                f"document.querySelectorAll('.widget-subarea > *').length >= {views}",
                timeout=15_000)
        except Exception:  # noqa: BLE001 - playwright's TimeoutError: reported below
            problems.append(f"{views} widget views embedded but not all rendered")
    page.wait_for_timeout(500)
    broken = page.eval_on_selector_all(
        "img", "imgs => imgs.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src)"
    )
    problems += [f"image did not load: {src[:80]}" for src in broken]
    outputs = page.eval_on_selector_all(".cell_output", "els => els.map(e => e.innerText)")
    problems += [
        "a cell output shows a traceback" for text in outputs if "Traceback (most recent" in text
    ]
    problems += fit_problems(page)
    maths = page.locator("span.math, div.math").count()
    if maths and not page.locator("mjx-container").count():
        problems.append(f"{maths} equations embedded but MathJax rendered none")
    driven = off = 0
    rendered = page.locator(".widget-subarea")
    for i in range(rendered.count()):
        view_problems, n, kernel_only = check_view(page, rendered.nth(i), i)
        problems += view_problems
        off += n if kernel_only else 0
        driven += 0 if kernel_only else n
    return problems, driven, off


def screenshot(page: Page, shots: Path, stem: str) -> None:
    shots.mkdir(parents=True, exist_ok=True)
    # From the top, with nothing focused: the controls just driven leave the page scrolled and
    # a control focused, which shows the theme's "skip to main content" link.
    page.evaluate("() => { document.activeElement.blur(); window.scrollTo(0, 0); }")
    for width in SCREENSHOT_WIDTHS:
        page.set_viewport_size({"width": width, "height": 900})
        page.wait_for_timeout(300)
        page.screenshot(path=str(shots / f"{stem}-{width}.png"), full_page=True)
    page.set_viewport_size({"width": WIDE, "height": 900})


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("html", nargs="?", default="_build/html", help="the built book")
    parser.add_argument("--screenshots", type=Path, metavar="DIR",
                        help="save full-page screenshots at 1280 and 375 px width here")
    args = parser.parse_args(argv)
    root = Path(args.html).resolve()
    pages = sorted((root / "notebooks").glob("*.html")) + sorted((root / "book").glob("*.html"))
    if not pages:
        print(f"no pages found under {root / 'notebooks'} or {root / 'book'}")
        return 1
    handler = functools.partial(QuietHandler, directory=str(root))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    base = f"http://127.0.0.1:{server.server_address[1]}/"
    failed = 0
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path="/usr/bin/chromium", args=CHROMIUM_ARGS)
        for html in pages:
            rel = html.relative_to(root).as_posix()
            # A fresh page for each: nothing stored by one page (theme mode, scroll) hides an
            # error of the next.
            page = browser.new_page(viewport={"width": WIDE, "height": 900})
            page.set_default_timeout(ACTION_TIMEOUT_MS)
            log = PageLog(page, base)
            problems, driven, off = check_page(page, base + rel)
            if args.screenshots:
                screenshot(page, args.screenshots, html.stem)
            problems = log.problems + problems
            page.close()
            failed += bool(problems)
            status = "FAIL" if problems else "ok  "
            note = (f" (widget controls: {driven} driven, {off} kernel-only)"
                    if driven or off else "")
            print(f"{status} {rel}{note}" + "".join(f"\n     {p}" for p in problems))
        browser.close()
    server.shutdown()
    print(f"browser: {len(pages) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
